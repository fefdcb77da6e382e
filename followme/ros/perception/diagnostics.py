"""perception_node's diagnostics: frame counts and rates (FrameStats) and its two
diagnostic_updater tasks."""
import time

from diagnostic_msgs.msg import DiagnosticStatus

RECENT_ERROR_S = 5.0   # an error this recent makes the input WARN


class FrameStats:
    """Counts and rates of frames received, processed, dropped and rejected, and the last error."""

    def __init__(self):
        self.received = self.processed = self.dropped = self.rejected = 0
        self.stage_ms = {}
        self.last_error = ""
        self.last_error_time = 0.0
        self._stamps = []

    def mark_processed(self, stage_ms):
        self.processed += 1
        self.stage_ms = dict(stage_ms)
        now = time.monotonic()
        self._stamps = [t for t in self._stamps if now - t < 5.0] + [now]

    def reject(self, message):
        self.rejected += 1
        self.last_error = message
        self.last_error_time = time.monotonic()

    def rate(self):
        """Processed frames per second over the last 5 s."""
        if len(self._stamps) < 2:
            return 0.0
        span = self._stamps[-1] - self._stamps[0]
        return (len(self._stamps) - 1) / span if span > 0 else 0.0

    def drop_rate(self):
        return self.dropped / float(self.received) if self.received else 0.0


def diagnose_input(stat, stats, camera_info_topic, have_camera_info):
    """The "input" task: camera_info and frames arriving, rates, the last error, ms per stage."""
    s = stats
    recent_error = s.last_error and time.monotonic() - s.last_error_time < RECENT_ERROR_S
    if not have_camera_info:
        stat.summary(DiagnosticStatus.ERROR, f"no camera_info on {camera_info_topic}")
    elif s.received == 0:
        stat.summary(DiagnosticStatus.ERROR, "no synchronised colour + depth frames")
    elif recent_error:
        stat.summary(DiagnosticStatus.WARN, s.last_error)
    else:
        stat.summary(DiagnosticStatus.OK, f"{s.rate():.1f} Hz")
    stat.add("frames received", s.received)
    stat.add("frames processed", s.processed)
    stat.add("frames rejected", s.rejected)
    stat.add("drop rate", f"{s.drop_rate():.2f}")
    stat.add("rate (Hz)", f"{s.rate():.2f}")
    stat.add("last error", s.last_error or "none")
    for stage, ms in sorted(s.stage_ms.items()):
        stat.add(f"{stage} (ms)", f"{ms:.1f}")
    return stat


def diagnose_target(stat, target, profile_message, tf_ok, map_frame):
    """The "target" task: profile (WARN without one), tf to the map (ERROR when failing),
    calibrating, tracking, the track identity's state and re-acquisition, adaptation; ``target`` is
    the node's :class:`followme.core.target.state.TargetState`."""
    if target.model is None:
        stat.summary(DiagnosticStatus.WARN, profile_message)
    elif tf_ok is False:
        stat.summary(DiagnosticStatus.ERROR, f"tf to {map_frame} failing")
    else:
        stat.summary(DiagnosticStatus.OK, profile_message)
    stat.add("profile", profile_message)
    stat.add("tf ok", str(tf_ok))
    stat.add("calibrating", str(target.calibrating))
    stat.add("tracking", str(target.last_measurement is not None))
    for key, value in target.diagnostics():      # the identity rule's: track state, adaptation
        stat.add(key, value)
    return stat
