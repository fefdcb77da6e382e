"""Route the core's standard ``logging`` records (logger ``followme``) to rosout.

followme.core logs with :mod:`logging` and knows nothing of ROS; each node calls
:func:`route_core_logging` once after ``rospy.init_node`` so those records reach rosout (and so
``rqt_console`` and the node's log file) at the matching severity.
"""
import logging

import rospy

_ROSPY_BY_LEVEL = (
    (logging.ERROR, rospy.logerr),
    (logging.WARNING, rospy.logwarn),
    (logging.INFO, rospy.loginfo),
)


class RosoutHandler(logging.Handler):
    """A logging handler that forwards each record to rospy's logger of the same severity."""

    def emit(self, record):
        try:
            message = f"[{record.name}] {self.format(record)}"
            for level, log_function in _ROSPY_BY_LEVEL:
                if record.levelno >= level:
                    log_function(message)
                    return
            rospy.logdebug(message)
        except Exception:  # a log call must never take the node down
            self.handleError(record)


def route_core_logging(level=logging.INFO, logger_name="followme"):
    """Attach one :class:`RosoutHandler` to ``logger_name`` (idempotent) and return the logger."""
    logger = logging.getLogger(logger_name)
    logger.setLevel(level)
    if not any(isinstance(h, RosoutHandler) for h in logger.handlers):
        logger.addHandler(RosoutHandler())
    logger.propagate = False
    return logger
