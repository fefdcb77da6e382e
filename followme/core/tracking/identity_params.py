"""IdentityParams: the checked parameters of :mod:`followme.core.tracking.identity`."""
from dataclasses import dataclass

from followme.core.checks import check_int, check_number, check_positive


@dataclass(frozen=True)
class IdentityParams:
    """TargetIdentity parameters (see the module docstring for how each is used).

    window: clean judged frames a track's evidence is summed over.
    confirm_evidence: the evidence (sum of vote weights, <= window) a track needs to become the
        target.
    agree_margin: how far under lambda (as a fraction of it) a frame's d must be to count a full
        vote.
    rejudge_votes: clean frames of each involved track before a re-judgement.
    switch_margin: lower median d / lambda another track needs to take the target over.
    rejudge_tolerance: relative rise of the target's median d / lambda still accepted after a hold.
    ambiguity_radius: m, another localised person this close holds the target.
    max_overlap: fraction of a box another visible person's box may cover (more: the target is
        held and the frame's vote of the covered track is not counted).
    rejudge_after_miss: s, a miss of the target this long is re-judged like a crossing.
    max_hold: s, the longest the target is held before it is dropped.
    near_radius: m, tracks this close to the target get features every frame.
    reid_period: frames between features of settled tracks (1 = every track every frame).
    outlier_tolerance: a tracked target's frame with d / lambda above 1 and above (1 + this) times
        the track's median is an outlier: identity kept, position not measured.
    reacquire_slack: re-acquisition after a loss votes against lambda x (1 + this x the lost
        target's median d / lambda clipped to [1, 2]) (0: against lambda).
    reacquire_time: s after the loss the re-acquisition is open.
    reacquire_speed: m/s, how fast the lost target may have walked away from its last sighting.
    """

    window: int = 12
    confirm_evidence: float = 5.0
    agree_margin: float = 0.15
    rejudge_votes: int = 3
    switch_margin: float = 0.2
    rejudge_tolerance: float = 0.3
    ambiguity_radius: float = 1.0
    max_overlap: float = 0.3
    rejudge_after_miss: float = 0.5
    max_hold: float = 10.0
    near_radius: float = 2.0
    reid_period: int = 5
    outlier_tolerance: float = 0.3
    reacquire_slack: float = 0.5
    reacquire_time: float = 30.0
    reacquire_speed: float = 1.5

    def __post_init__(self):
        object.__setattr__(self, "window", check_int("window", self.window, low=1, high=1000))
        object.__setattr__(self, "confirm_evidence",
                           check_number("confirm_evidence", self.confirm_evidence,
                                        low=0.1, high=self.window))
        object.__setattr__(self, "agree_margin", check_number("agree_margin", self.agree_margin,
                                                              low=0.01, high=1.0))
        object.__setattr__(self, "rejudge_votes", check_int("rejudge_votes", self.rejudge_votes,
                                                            low=1, high=self.window))
        object.__setattr__(self, "reid_period",
                           check_int("reid_period", self.reid_period, low=1, high=1000))
        for name in ("switch_margin", "rejudge_tolerance", "rejudge_after_miss",
                     "outlier_tolerance", "reacquire_slack", "reacquire_time", "reacquire_speed"):
            object.__setattr__(self, name, check_number(name, getattr(self, name), low=0.0))
        for name in ("ambiguity_radius", "max_hold", "near_radius"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        object.__setattr__(self, "max_overlap",
                           check_number("max_overlap", self.max_overlap, low=0.0, high=1.0))
