"""What a running or finished calibration reports (TargetState's calibration API, the
calibrate service)."""
from dataclasses import dataclass
from typing import Optional

import numpy as np

from followme.core.target.model import TargetModel


@dataclass(frozen=True)
class CalibrationProgress:
    """A running calibration: frames used and skipped so far, and the frames it wants (0: no count,
    the caller ends it)."""

    used: int
    skipped_none: int
    skipped_many: int
    goal: int
    summary: str

    @property
    def done(self) -> bool:
        """Whether ``goal`` frames were collected (further frames are not added)."""
        return bool(self.goal) and self.used >= self.goal

    @property
    def skipped(self) -> int:
        """Frames skipped with nobody or several people in view."""
        return self.skipped_none + self.skipped_many


@dataclass(frozen=True)
class CalibrationOutcome:
    """The end of a calibration: the new model (None when it failed, ``error`` says why), the frames
    used and skipped, the kept features [used, D] and the calibration split (for the plot)."""

    model: Optional[TargetModel]
    error: Optional[str]
    used: int
    skipped: int
    features: np.ndarray
    split: float
    summary: str

    @property
    def success(self) -> bool:
        return self.model is not None
