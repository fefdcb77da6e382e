"""Reacquisition: where, for how long and how loosely a lost target may be taken back.

The track identity (:mod:`followme.core.tracking.identity`) records the target's last clean
sighting (map position, stamp, its track's median d / lambda) every tracked frame. When the target
is lost (its track ended, or it was held too long) re-acquisition opens there for
``reacquire_time`` s: a track born after that sighting and localised within ``ambiguity_radius +
reacquire_speed * (elapsed s)`` m of it may be confirmed on votes against a larger lambda,
:meth:`Reacquisition.limit` = 1 + ``reacquire_slack`` x m, m the lost track's median clipped to
[1, 2] (the target comes back looking as it left: at range, from behind). While it is open, a
localised track beyond that reach is not confirmed at all, on any evidence (:meth:`excludes`: a
twin across the room is not the target who left the view seconds ago). A sighting saved by an
earlier process (:mod:`followme.core.tracking.sighting`) can open it too (:meth:`resume`).
"""
import logging
from typing import Callable, Optional

import numpy as np

from followme.core.tracking.sighting import Sighting
from followme.core.tracking.tracker import Track

log = logging.getLogger(__name__)


class Reacquisition:
    """The last sighting of the target and, once it is lost, the open re-acquisition there.

    ``params``: a callable giving the current
    :class:`~followme.core.tracking.identity.IdentityParams` (``reacquire_slack``,
    ``reacquire_time``, ``reacquire_speed``, ``ambiguity_radius``; live reconfiguration
    replaces them).
    """

    def __init__(self, params: Callable):
        self._params = params
        self.reset()

    @property
    def params(self):
        return self._params()

    def reset(self) -> None:
        # the target's last clean measurement, while it is the target
        self.sighting: Optional[Sighting] = None
        # that sighting once lost: where re-acquisition looks
        self.lost: Optional[Sighting] = None

    def seen(self, position, stamp: float, ratio: float) -> None:
        """The target track's clean, localised measurement of this frame."""
        self.sighting = Sighting(tuple(float(v) for v in position), float(stamp), float(ratio))

    def lose(self, open_here: bool) -> None:
        """The target is gone: re-acquisition opens at its last sighting when ``open_here`` (its
        track ended, or it was held too long; not when a re-judgement rejected it: that sighting
        may be someone else's)."""
        self.lost = self.sighting if open_here else None
        self.sighting = None

    def close(self) -> None:
        """A target is found (confirmed, re-acquired or adopted): nothing to look for."""
        self.sighting = self.lost = None

    def resume(self, sighting: Sighting) -> None:
        """Open re-acquisition at a sighting saved before this process started."""
        self.lost = sighting
        log.info("re-acquisition open at the saved sighting (%.2f, %.2f) of t = %.1f",
                 sighting.position[0], sighting.position[1], sighting.stamp)

    def expire(self, stamp: float) -> None:
        """Close it ``reacquire_time`` s after the sighting
        (or when the clock went back before it)."""
        if (self.lost is not None
                and not 0.0 <= stamp - self.lost.stamp <= self.params.reacquire_time):
            self.lost = None

    @property
    def open(self) -> bool:
        return self.lost is not None

    def limit(self) -> float:
        """The d / lambda votes are judged against while open (1: lambda itself, when closed)."""
        if self.lost is None:
            return 1.0
        return 1.0 + self.params.reacquire_slack * min(max(1.0, self.lost.ratio), 2.0)

    def reachable(self, track: Track, stamp: float) -> bool:
        """``track`` was born after the lost sighting and is where the target can
        have walked since."""
        if self.lost is None or track.position is None or track.first_seen <= self.lost.stamp:
            return False
        return self._within_reach(track, stamp)

    def excludes(self, track: Track, stamp: float) -> bool:
        """While open, a localised ``track`` farther than the target can have walked since its last
        sighting cannot be the target, whatever it looks like (a twin across the room)."""
        return (self.lost is not None and track.position is not None
                and not self._within_reach(track, stamp))

    def _within_reach(self, track: Track, stamp: float) -> bool:
        radius = (self.params.ambiguity_radius
                  + self.params.reacquire_speed * max(stamp - self.lost.stamp, 0.0))
        return float(np.linalg.norm(np.asarray(track.position)[:2]
                                    - np.asarray(self.lost.position)[:2])) <= radius
