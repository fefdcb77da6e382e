"""Which target positions were really seen: target poses paired with perception's ``seen`` flags.

perception_node publishes ``target_pose`` (the filtered position) on every frame while its filter
is valid, i.e. also up to ``t_exp`` after the last re-identification, when the pose is only the
filter's extrapolation; and ``target_status`` on every frame, whose ``seen`` says whether the
target was re-identified in that frame. Both carry the camera frame's stamp, and travel on two
topics, so either may arrive first. :class:`SightingMatcher` keeps the latest *sighting*: an
accepted pose that was seen. A pose is judged by the status of its own stamp when there is one;
a pose with no status of its own stamp (laser_node's ``fused_target_pose``: the laser track,
stamped with the scan) is seen when a ``seen`` status lies within ``tolerance`` of it, judged once
the statuses have gone ``tolerance`` past it. The follower's last seen spot and the target's
motion prediction are fed only with sightings; following still uses every pose.
"""
from collections import OrderedDict
from typing import Optional, Tuple

from followme.core.checks import check_int, check_number, check_point

Sighting = Tuple[float, float, float]        # (x, y, stamp) in the map frame
PENDING = 32                                 # poses / statuses kept (about 2 s at 15 Hz)
TOLERANCE = 0.1                              # s: a camera frame period (10 Hz) either side


class SightingMatcher:
    """Pairs poses and ``seen`` flags by stamp; :attr:`latest` is the newest sighting.

    ``pending``: how many poses and statuses are kept (the oldest are dropped); ``tolerance``
    (s): how near a seen status must be to a pose without a status of its own. A sighting
    never goes back in time.
    """

    def __init__(self, pending: int = PENDING, tolerance: float = TOLERANCE) -> None:
        self.pending = check_int("pending", pending, low=1)
        self.tolerance = check_number("tolerance", tolerance, low=0.0)
        self._poses: OrderedDict[float, Tuple[float, float]] = OrderedDict()   # not judged yet
        self._flags: OrderedDict[float, bool] = OrderedDict()                  # recent statuses
        self._last_status: Optional[float] = None
        self.latest: Optional[Sighting] = None

    @property
    def has_status(self) -> bool:
        """Whether any ``seen`` flag arrived since the start (or :meth:`reset`)."""
        return self._last_status is not None

    def add_pose(self, x: float, y: float, stamp: float) -> Optional[Sighting]:
        """A pose at ``stamp``; returns the new sighting when it is judged seen at once."""
        x, y = (float(v) for v in check_point("pose (x, y)", (x, y), 2))
        stamp = check_number("stamp", stamp)
        self._keep(self._poses, stamp, (x, y))
        return self._judge()

    def add_status(self, seen: bool, stamp: float) -> Optional[Sighting]:
        """The ``seen`` flag of the frame at ``stamp``; returns the newest sighting it settles,
        if any."""
        stamp = check_number("stamp", stamp)
        self._keep(self._flags, stamp, bool(seen))
        self._last_status = stamp if self._last_status is None else max(self._last_status, stamp)
        return self._judge()

    def reset(self) -> None:
        """Forget everything (a clock jump back, a restarted follower)."""
        self._poses.clear()
        self._flags.clear()
        self._last_status = None
        self.latest = None

    def _keep(self, store: OrderedDict, stamp: float, value) -> None:
        store[stamp] = value
        while len(store) > self.pending:
            store.popitem(last=False)

    def _verdict(self, stamp: float) -> Optional[bool]:
        """Seen / not seen for a pose at ``stamp``, or None while it cannot be told yet."""
        if stamp in self._flags:
            return self._flags[stamp]
        if self._last_status is None or self._last_status < stamp + self.tolerance:
            return None
        return any(seen and abs(t - stamp) <= self.tolerance for t, seen in self._flags.items())

    def _judge(self) -> Optional[Sighting]:
        found = None
        for stamp in list(self._poses):
            verdict = self._verdict(stamp)
            if verdict is None:
                continue
            x, y = self._poses.pop(stamp)
            if verdict and (self.latest is None or stamp > self.latest[2]):
                self.latest = found = (x, y, stamp)
        return found
