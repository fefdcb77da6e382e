"""Identity rules: who of a frame's people is the target, one strategy per rule, for TargetState.

:class:`~followme.core.target.state.TargetState` holds the model, the filter and the calibration;
the :class:`IdentityRule` it is given decides who the target is. One small interface, one
implementation per rule:

* :class:`PaperRule` (``~identity: paper``): the paper's per-frame rule, argmin d accepted when
  d <= lambda; a calibration sample is a frame with one person near enough.
* :class:`AdaptiveRule` (``paper`` with ``~adapt``): the same, decided by an
  :class:`~followme.core.target.adaptation.AdaptiveIdentifier` that learns from the frame.
* :class:`TrackRule` (``~identity: track``): track-level identity
  (:class:`~followme.core.target.tracked.TrackedIdentity`): people tracked before Re-ID, the target
  a confirmed track, held while someone is close; the calibration follows one track. With
  ``~adapt`` its :class:`Adaptation` learns from the target track's person.

:func:`make_identity` builds one from the node's parameter values. TargetState calls a rule with
its lock held and the model in use (the adapted one with an adaptation, else the calibrated one).
"""
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from followme.core.target.adaptation import AdaptiveIdentifier
from followme.core.target.model import Identification, TargetModel
from followme.core.target.tracked import TrackedIdentity
from followme.core.tracking.calibration import CLOSE, USED
from followme.core.tracking.identity import HELD, IdentityResult

#: the identity rules by name (perception_node's ``~identity``)
IDENTITIES = ("paper", "track")


def check_adapt_params(params: Dict[str, Any]) -> Dict[str, Any]:
    """``params`` as AdaptiveIdentifier keyword arguments, checked now (not at the first model)."""
    if not isinstance(params, dict):
        raise ValueError(f"adapt_params must be a dict, got {params!r}")
    probe = TargetModel(mu=np.zeros(1), sigma=np.ones(1), threshold=1.0, mu_d=0.5, sigma_d=0.25,
                        k=2.0, extractor_name="probe", n_calibration=2, n_threshold=2, created=0.0,
                        sigma_shrinkage=0.2, sigma_floor=0.05)
    try:
        AdaptiveIdentifier(probe, **params)
    except (TypeError, ValueError) as exc:  # TypeError: an unknown name
        raise ValueError(f"adapt_params: {exc}") from exc
    return dict(params)


class Adaptation:
    """The online adaptation inside a rule: an AdaptiveIdentifier (``params``: its keyword
    arguments, checked here) started from each model, its calibration features the first
    positives; :attr:`identifier` None without a model."""

    def __init__(self, params: Optional[Dict[str, Any]] = None):
        self.params = check_adapt_params({} if params is None else params)
        self.identifier: Optional[AdaptiveIdentifier] = None

    def start(self, model: Optional[TargetModel], calibration_features=None) -> None:
        self.identifier = None if model is None else AdaptiveIdentifier(
            model, calibration_features=calibration_features, **self.params)

    def describe(self) -> str:
        if self.identifier is None:
            return "on: no model yet"
        return f"on: {self.identifier.updates} updates, {self.identifier.refused} refused"


class IdentityRule:
    """Who of a frame's people is the target (see the module docstring): the interface and what
    the rules share (the optional :class:`Adaptation`).

    Per frame: :meth:`plan` (before Re-ID: who needs a feature), :meth:`begin_frame`, then
    :meth:`calibration_sample` while calibrating or :meth:`identify` with a model;
    :meth:`holds_position`, :attr:`last_identity` and :attr:`track_ids` say what the frame gave.
    """

    name = ""
    #: the track identity (:class:`TrackRule`), else None
    tracked: Optional[TrackedIdentity] = None

    def __init__(self, adaptation: Optional[Adaptation] = None):
        self.adaptation = adaptation

    @property
    def adapter(self) -> Optional[AdaptiveIdentifier]:
        """The adaptation's AdaptiveIdentifier (its model is the one in use), None without."""
        return None if self.adaptation is None else self.adaptation.identifier

    def use(self, model: Optional[TargetModel], calibration_features=None,
            target_track: Optional[int] = None) -> None:
        """A new calibrated model (None: none): the adaptation restarts from it, a track identity
        forgets its target and takes ``target_track`` (the calibration's person) if it has it."""
        self.rethreshold(model, calibration_features)

    def rethreshold(self, model: Optional[TargetModel], calibration_features=None) -> None:
        """The calibrated model at a new k: the adaptation restarts from it, the target stays."""
        if self.adaptation is not None:
            self.adaptation.start(model, calibration_features)

    def reset(self) -> bool:
        """Restart the adaptation (True when there is one to restart) and forget the target."""
        adapter = self.adapter
        if adapter is not None:
            adapter.reset()
        return adapter is not None

    def plan(self, persons: Sequence, positions: List, stamp: float,
             calibrating: bool) -> List[int]:
        """The indices of ``persons`` that need a Re-ID feature this frame (default: everybody)."""
        return list(range(len(persons)))

    def begin_frame(self, persons: Sequence, positions: List, stamp: float) -> None:
        """The frame before its calibration sample or decision (after or without :meth:`plan`)."""

    def start_calibration(self, max_distance: float) -> None:
        """A calibration starts; ``max_distance``: m, the farthest its person may stand."""

    def stop_calibration(self) -> Optional[int]:
        """The calibration stopped; its person's track id, None when none was followed."""
        return None

    def calibration_sample(self, persons: Sequence, max_distance: float) -> np.ndarray:
        """The frame's features for the calibration collector (it counts the rows: one is a
        sample; none, "no person"; several, "several")."""
        raise NotImplementedError

    def identify(self, persons: Sequence, positions: List, stamp: float, model: TargetModel,
                 predicted: Optional[np.ndarray]) -> Optional[Identification]:
        """The frame's decision with ``model``, the one in use (``predicted``: the filter's position
        at ``stamp``); None when nobody was identified."""
        raise NotImplementedError

    def holds_position(self) -> bool:
        """Whether the target's position stays where it was last measured (no extrapolation)."""
        return False

    @property
    def last_identity(self) -> Optional[IdentityResult]:
        """The track identity's last decision, None for a per-frame rule."""
        return None

    @property
    def track_ids(self) -> Optional[List[Optional[int]]]:
        """Each person's track id this frame, None for a per-frame rule."""
        return None

    def diagnostics(self) -> List[Tuple[str, str]]:
        """(key, value) lines for the node's diagnostics."""
        return [("adaptation", "off" if self.adaptation is None else self.adaptation.describe())]


class PaperRule(IdentityRule):
    """The paper's rule: each frame on its own, argmin d accepted when d <= lambda."""

    name = "paper"

    def __init__(self):
        super().__init__(None)

    def calibration_sample(self, persons: Sequence, max_distance: float) -> np.ndarray:
        """Everybody in "alone in view" but people localised beyond ``max_distance`` m."""
        near = [p.feature for p in persons if p.centroid_camera is None
                or float(np.linalg.norm(p.centroid_camera)) <= max_distance]
        return np.stack(near) if near else np.zeros((0, 1), np.float32)

    def identify(self, persons, positions, stamp, model, predicted) -> Optional[Identification]:
        if not persons:
            return None
        features = np.stack([p.feature for p in persons])
        return self._decide(features, positions, stamp, model, predicted)

    def _decide(self, features: np.ndarray, positions, stamp, model, predicted) -> Identification:
        return model.identify(features)


class AdaptiveRule(PaperRule):
    """The paper's rule decided by an :class:`AdaptiveIdentifier`, which learns from each frame
    (with the filter's prediction and the positions for its position check)."""

    def __init__(self, adaptation: Adaptation):
        IdentityRule.__init__(self, adaptation)

    def _decide(self, features: np.ndarray, positions, stamp, model, predicted) -> Identification:
        return self.adapter.identify(features, predicted_position=predicted, positions=positions,
                                     stamp=stamp)


class TrackRule(IdentityRule):
    """Track-level identity (``tracked``: a :class:`TrackedIdentity`): the target is a confirmed
    track; with an ``adaptation``, every person gets a feature and the adapter learns from the
    target track's person (the track identity's decision, not its own)."""

    name = "track"

    def __init__(self, tracked: TrackedIdentity, adaptation: Optional[Adaptation] = None):
        super().__init__(adaptation)
        self.tracked = tracked

    def use(self, model, calibration_features=None, target_track=None) -> None:
        self.rethreshold(model, calibration_features)
        self.tracked.reset()
        if model is not None:
            self.tracked.adopt(target_track)

    def reset(self) -> bool:
        """Also forget the target's last sighting (on disk too)."""
        restarted = super().reset()
        self.tracked.forget_sighting()
        self.tracked.reset()
        return restarted

    def plan(self, persons, positions, stamp, calibrating) -> List[int]:
        return self.tracked.plan(persons, positions, stamp,
                                 all_features=self.adapter is not None and not calibrating)

    def begin_frame(self, persons, positions, stamp) -> None:
        frame = self.tracked.frame
        if frame is None or frame.stamp != stamp:            # no plan() for this frame: track here
            self.tracked.plan(persons, positions, stamp)

    def start_calibration(self, max_distance: float) -> None:
        self.tracked.start_calibration(max_distance)

    def stop_calibration(self) -> Optional[int]:
        calibration = self.tracked.stop_calibration()
        return None if calibration is None else calibration.track_id

    def calibration_sample(self, persons, max_distance) -> np.ndarray:
        """The calibration track's person; someone close is "several", lost is "no person"."""
        decision = self.tracked.calibration_decision
        used = decision is not None and decision.outcome == USED
        person = persons[decision.detection] if used else None
        if person is not None and person.feature is not None:
            return person.feature[None, :]
        rows = 2 if decision is not None and decision.outcome == CLOSE else 0
        return np.zeros((rows, 1), np.float32)

    def identify(self, persons, positions, stamp, model, predicted) -> Identification:
        """Also with nobody in view: the target is then missed."""
        adapter = self.adapter
        if adapter is None or not persons or any(p.feature is None for p in persons):
            return self.tracked.decide(persons, model, stamp)
        features = np.stack([p.feature for p in persons])
        ident = self.tracked.decide(persons, model, stamp, adapter.model.distance(features))
        if ident.index is not None:
            adapter.observe(features, ident, predicted, positions, stamp)
        return ident

    def holds_position(self) -> bool:
        """Held for someone close or a rival (not merely missed: extrapolated, as the paper)."""
        last = self.tracked.last
        return last is not None and last.state == HELD and last.ambiguous

    @property
    def last_identity(self) -> Optional[IdentityResult]:
        return self.tracked.last

    @property
    def track_ids(self) -> Optional[List[Optional[int]]]:
        return list(self.tracked.frame.track_ids)

    def diagnostics(self) -> List[Tuple[str, str]]:
        """The identity's state and track, where a lost target is looked for, the adaptation."""
        last = self.tracked.last
        if last is None:
            state = "no frame judged yet"
        else:
            state = last.state if last.track_id is None else f"{last.state}, track {last.track_id}"
        reacquisition = self.tracked.identity.reacquisition
        lost = reacquisition.lost
        where = "closed" if lost is None else (
            f"open near ({lost.position[0]:.2f}, {lost.position[1]:.2f}), last seen at t = "
            f"{lost.stamp:.1f}, votes against {reacquisition.limit():.2f} lambda")
        return [("identity", state), ("re-acquisition", where)] + super().diagnostics()


def make_identity(name: str = "paper", adapt: bool = False,
                  adapt_params: Optional[Dict[str, Any]] = None,
                  tracker_params: Optional[Dict[str, Any]] = None,
                  identity_params: Optional[Dict[str, Any]] = None,
                  sighting_path: Optional[str] = None) -> IdentityRule:
    """The rule ``name`` (:data:`IDENTITIES`) as the node's parameters give it: ``adapt`` /
    ``adapt_params`` (checked even when ``adapt`` is off); with "track", the fields of
    :class:`~followme.core.tracking.tracker.TrackerParams` /
    :class:`~followme.core.tracking.identity_params.IdentityParams` and the file of the target's
    last sighting (:mod:`followme.core.tracking.sighting`)."""
    adaptation = Adaptation(adapt_params) if adapt else None
    if adaptation is None:      # a bad value is an error while the adaptation is off too
        check_adapt_params({} if adapt_params is None else adapt_params)
    if name not in IDENTITIES:
        raise ValueError(f"identity must be 'paper' or 'track', got {name!r}")
    if name == "track":
        tracked = TrackedIdentity(tracker_params, identity_params, sighting_path)
        return TrackRule(tracked, adaptation)
    return PaperRule() if adaptation is None else AdaptiveRule(adaptation)
