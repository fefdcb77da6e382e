"""The target's last sighting on disk: where a respawned perception re-acquires the target.

The track identity keeps the target's last clean measurement (map position, stamp, its track's
median d / lambda); when the target is lost, re-acquisition looks there
(:mod:`followme.core.tracking.identity`). That memory dies with the process, so a perception node
that crashes and respawns would have to confirm the target again from scratch, on the strict
evidence. :class:`SightingFile` writes the sighting to a small JSON file at most every ``period``
s of stamps (atomically: a temporary file renamed over it) and reads it back at start; a file that
is missing, unreadable or malformed is no sighting (the reason is logged), never an exception.
"""
import json
import logging
import math
import os
from dataclasses import dataclass
from typing import Optional, Tuple

log = logging.getLogger(__name__)

MAX_SIGHTING_BYTES = 4096


@dataclass(frozen=True)
class Sighting:
    """``position`` (map x, y[, z]), ``stamp`` (s, the clock of the frames) and ``ratio`` (the
    target track's median d / lambda then)."""

    position: Tuple[float, ...]
    stamp: float
    ratio: float


def parse_sighting(text: str) -> Sighting:
    """A :class:`Sighting` from the file's JSON text; ValueError says what is wrong."""
    data = json.loads(text)
    if not isinstance(data, dict):
        raise ValueError("not a JSON object")
    try:
        position = tuple(float(v) for v in data["position"])
        stamp, ratio = float(data["stamp"]), float(data["ratio"])
    except (KeyError, TypeError) as exc:
        raise ValueError(f"missing or non-numeric field: {exc}") from exc
    if (len(position) not in (2, 3) or not all(math.isfinite(v) for v in position + (stamp, ratio))
            or ratio < 0):
        raise ValueError("position must be 2 or 3 finite numbers, stamp and ratio finite, "
                         "ratio >= 0")
    return Sighting(position, stamp, ratio)


class SightingFile:
    """Reads and writes the last sighting at ``path`` (None: neither)."""

    def __init__(self, path: Optional[str], period: float = 1.0):
        self.path, self.period = path, float(period)
        self._written: Optional[float] = None
        self._failing = False

    def load(self) -> Optional[Sighting]:
        """The sighting on disk, None when there is none or it cannot be used (logged)."""
        if not self.path or not os.path.exists(self.path):
            return None
        try:
            if not os.path.isfile(self.path) or os.path.getsize(self.path) > MAX_SIGHTING_BYTES:
                raise ValueError(f"not a regular file of at most {MAX_SIGHTING_BYTES} bytes")
            with open(self.path) as stream:
                return parse_sighting(stream.read())
        except (OSError, ValueError) as exc:
            log.warning("last sighting %s not used: %s", self.path, exc)
            return None

    def save(self, sighting: Sighting) -> None:
        """Write ``sighting`` unless one was written (or tried) less than ``period`` s of stamps
        before (the clock going back writes at once); an OSError is logged once, the file
        left as it was."""
        if not self.path or (self._written is not None
                             and 0.0 <= sighting.stamp - self._written < self.period):
            return
        temporary = f"{self.path}.tmp"
        try:
            os.makedirs(os.path.dirname(os.path.abspath(self.path)), exist_ok=True)
            with open(temporary, "w") as stream:
                json.dump({"position": list(sighting.position), "stamp": sighting.stamp,
                           "ratio": sighting.ratio}, stream)
            os.replace(temporary, self.path)
            self._failing = False
        except OSError as exc:
            # said once until a write succeeds again; retried every period
            (log.debug if self._failing else log.warning)("last sighting not written to %s: %s",
                                                          self.path, exc)
            self._failing = True
        self._written = sighting.stamp

    def remove(self) -> None:
        """Forget the sighting on disk (a new calibration: a new target)."""
        self._written = None
        if self.path and os.path.isfile(self.path):
            try:
                os.remove(self.path)
            except OSError as exc:
                log.warning("last sighting %s not removed: %s", self.path, exc)
