"""Which target positions were really seen: pairs perception's poses with its per-frame ``seen`` flags.

perception_node publishes ``target_pose`` (the filtered position) on every frame while its filter
is valid, i.e. also up to ``t_exp`` after the last re-identification, when the pose is only the
filter's extrapolation; and ``target_status`` on every frame, whose ``seen`` says whether the
target was re-identified in that frame. Both carry the camera frame's stamp. :class:`SightingMatcher`
pairs them by stamp (they travel on two topics, so either may arrive first) and keeps the latest
*sighting*: the pose of a frame in which the target was seen. The follower's last seen spot and the
target's motion prediction are fed only with sightings; following still uses every pose.
"""
from collections import OrderedDict
from typing import Optional, Tuple

from followme.core.checks import check_int, check_number, check_point

Sighting = Tuple[float, float, float]        # (x, y, stamp) in the map frame
PENDING = 32                                 # unmatched stamps kept per stream (about 2 s at 15 Hz)


class SightingMatcher:
    """Pairs poses and ``seen`` flags of the same stamp; :attr:`latest` is the newest sighting.

    ``pending``: how many unmatched stamps of each stream are kept (the oldest are dropped). A
    stamp not newer than the latest sighting never becomes one (no sighting goes back in time).
    """

    def __init__(self, pending: int = PENDING) -> None:
        self.pending = check_int("pending", pending, low=1)
        self._poses: OrderedDict[float, Tuple[float, float]] = OrderedDict()
        self._flags: OrderedDict[float, bool] = OrderedDict()
        self.latest: Optional[Sighting] = None
        self.statuses = 0             # flags received (0: perception reports none, see has_status)

    @property
    def has_status(self) -> bool:
        """Whether any ``seen`` flag arrived since the start (or :meth:`reset`)."""
        return self.statuses > 0

    def add_pose(self, x: float, y: float, stamp: float) -> Optional[Sighting]:
        """A pose at ``stamp``; returns the new sighting when its frame's flag said seen."""
        x, y = (float(v) for v in check_point("pose (x, y)", (x, y), 2))
        stamp = check_number("stamp", stamp)
        if stamp in self._flags:
            return self._sighting(x, y, stamp) if self._flags.pop(stamp) else None
        self._keep(self._poses, stamp, (x, y))
        return None

    def add_status(self, seen: bool, stamp: float) -> Optional[Sighting]:
        """The ``seen`` flag of the frame at ``stamp``; returns the new sighting when its pose came first."""
        stamp = check_number("stamp", stamp)
        self.statuses += 1
        if stamp in self._poses:
            x, y = self._poses.pop(stamp)
            return self._sighting(x, y, stamp) if seen else None
        self._keep(self._flags, stamp, bool(seen))
        return None

    def reset(self) -> None:
        """Forget everything (a clock jump back, a restarted follower)."""
        self._poses.clear()
        self._flags.clear()
        self.latest = None
        self.statuses = 0

    def _keep(self, store: OrderedDict, stamp: float, value) -> None:
        store[stamp] = value
        while len(store) > self.pending:
            store.popitem(last=False)

    def _sighting(self, x: float, y: float, stamp: float) -> Optional[Sighting]:
        if self.latest is not None and stamp <= self.latest[2]:
            return None
        self.latest = (x, y, stamp)
        return self.latest
