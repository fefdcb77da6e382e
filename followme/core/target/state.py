"""TargetState: who the target is and where, frame after frame -- model, adaptation, filter, calibration.

One object owns the target's whole lifecycle, which perception_node only feeds and publishes:

* the :class:`~followme.core.target.model.TargetModel` (calibrated here, loaded from a profile or
  set), with every model held re-thresholded to the current ``threshold_k``;
* with ``adapt``, an :class:`~followme.core.target.adaptation.AdaptiveIdentifier` started from it;
* the map-frame :class:`~followme.core.target.filter.TargetFilter`;
* while calibrating, a :class:`~followme.core.target.model.CalibrationCollector`.

Per frame, :meth:`TargetState.step` takes the perception pipeline's result (run without a target
model: the decision is made here), each person's map-frame position and the stamp, and does

1. *calibrating*: the frame is a calibration sample when the person is alone in view -- people
   localised farther than ``calibration_max_distance`` from the camera do not count (bystanders in
   the background) -- and nobody is identified;
2. otherwise *identify*: the paper's rule (argmin d, accepted when d <= lambda) or, with
   ``adapt``, the adapter's decision, which also learns from the frame (it gets the filter's
   prediction and the positions for its position check);
3. *update* the filter with the target's position (only the target's, only when it has one);
4. *predict* the filtered position at the stamp (None once the filter has expired).

It returns a :class:`TargetUpdate`: the result with the identification applied (each person's
distance, the target index), the filtered position, the model in use and whether it is calibrating.

The result is read, never modified: ``result.persons[i].feature`` and ``.centroid_camera``
(camera optical frame, for the calibration distance rule), and ``result.stage_ms``; it is a
``followme.core.perception.pipeline.FrameResult`` (perception imports target, not the reverse, so
this module relies on those attributes only and rebuilds the result with ``dataclasses.replace``).

Track-level identity (issue 12, ``identity="track"``): :meth:`TargetState.plan` runs first (after
localisation, before Re-ID): the people tracker associates the persons and says who needs a
feature. :meth:`~TargetState.step` then decides with :class:`~followme.core.target.tracked.
TrackedIdentity`: the target is a confirmed track and feeds the filter only while *tracking*; held
for someone close or a rival, the position stays where last measured (no new goal while unsure).
The calibration follows one track (:class:`~followme.core.tracking.calibration.CalibrationTrack`).

Thread safety: every public method holds the instance's lock, so a node's worker thread
(:meth:`~TargetState.step`) and its service / reconfigure threads (calibration, profiles, reset,
live parameters) may call it concurrently. What it returns are immutable snapshots.
"""
import dataclasses
import threading
import time
from dataclasses import dataclass
from typing import Any, Dict, Optional, Sequence

import numpy as np

from followme.core.checks import check_int, check_number, check_positive
from followme.core.target.adaptation import AdaptiveIdentifier
from followme.core.target.calibration_report import CalibrationOutcome, CalibrationProgress
from followme.core.target.filter import T_EXP_DEFAULT, TargetFilter
from followme.core.target.metric import metric_params_checked
from followme.core.target.model import CalibrationCollector, CalibrationError, Identification, TargetModel
from followme.core.target.tracked import TrackedIdentity
from followme.core.tracking.calibration import CLOSE, USED
from followme.core.tracking.identity import HELD


@dataclass(frozen=True)
class TargetUpdate:
    """What one :meth:`TargetState.step` gives the node to publish.

    ``result``: a copy of the frame result with this frame's identification applied (its
    ``identification`` None while calibrating, before a model or without people; the time taken
    added to ``stage_ms["identification"]``); ``position``: the filtered map-frame position at the stamp, None when the
    filter is not valid; ``model``: the target model after the frame (the adapted one with
    ``adapt``), None before calibration; ``calibrating``: the frame went to the calibration;
    ``measured``: the target's position corrected the filter; ``identity``: with
    ``identity="track"`` the frame's :class:`~followme.core.tracking.identity.IdentityResult` (state,
    target track, evidence), else None; ``track_ids``: each person's track id (None: untracked).
    """

    result: Any
    position: Optional[np.ndarray]
    model: Optional[TargetModel]
    calibrating: bool
    measured: bool
    identity: Any = None
    track_ids: Optional[Sequence[Optional[int]]] = None

    @property
    def identification(self) -> Optional[Identification]:
        """The frame's :class:`Identification`, None when nobody was identified (no model, no one)."""
        return self.result.identification

    @property
    def target_index(self) -> Optional[int]:
        """The target among ``result.persons``, or None."""
        return self.result.target_index

    @property
    def threshold(self) -> Optional[float]:
        """lambda of :attr:`model`, None without one."""
        return None if self.model is None else self.model.threshold


def _check_adapt_params(params: Dict[str, Any]) -> Dict[str, Any]:
    """``params`` as AdaptiveIdentifier keyword arguments, checked now (not at the first calibration)."""
    if not isinstance(params, dict):
        raise ValueError(f"adapt_params must be a dict, got {params!r}")
    probe = TargetModel(mu=np.zeros(1), sigma=np.ones(1), threshold=1.0, mu_d=0.5, sigma_d=0.25, k=2.0,
                        extractor_name="probe", n_calibration=2, n_threshold=2, created=0.0,
                        sigma_shrinkage=0.2, sigma_floor=0.05)
    try:
        AdaptiveIdentifier(probe, **params)
    except (TypeError, ValueError) as exc:  # TypeError: an unknown name
        raise ValueError(f"adapt_params: {exc}") from exc
    return dict(params)


class TargetState:
    """The target's model, optional adaptation, filter and calibration (see the module docstring).

    ``extractor_name`` / ``feature_dim``: the Re-ID extractor the features come from (profiles made
    with another are refused; ``feature_dim`` None skips that check); ``threshold_k``: lambda =
    mu_d + k sigma_d for every model held; ``t_exp``, ``process_noise``, ``measurement_noise``,
    ``dims``: the :class:`TargetFilter`; ``adapt`` / ``adapt_params``: online adaptation
    (:class:`AdaptiveIdentifier` keyword arguments, checked here); ``calibration_max_distance``:
    metres from the camera beyond which a person does not spoil "alone in view" (with
    ``identity="track"``: the farthest the calibration person may stand); ``identity``: "paper"
    (per-frame rule) or "track" (track-level, with ``tracker_params`` / ``identity_params``, the
    fields of :class:`~followme.core.tracking.tracker.TrackerParams` /
    :class:`~followme.core.tracking.identity.IdentityParams`); ``sighting_path``: with "track", the
    file that keeps the target's last sighting for a restarted node (:mod:`followme.core.tracking.sighting`);
    ``metric`` / ``metric_params``: the target metric and its parameters (:mod:`followme.core.target.metric`).
    """

    def __init__(self, extractor_name: str, feature_dim: Optional[int] = None, threshold_k: float = 2.0,
                 t_exp: float = T_EXP_DEFAULT, process_noise: float = 0.5, measurement_noise: float = 0.1,
                 dims: int = 3, adapt: bool = False, adapt_params: Optional[Dict[str, Any]] = None,
                 calibration_max_distance: float = 3.5, identity: str = "paper",
                 tracker_params: Optional[Dict[str, Any]] = None, identity_params: Optional[Dict[str, Any]] = None,
                 sighting_path: Optional[str] = None, metric: str = "paper",
                 metric_params: Optional[Dict[str, Any]] = None):
        if not isinstance(extractor_name, str) or not extractor_name:
            raise ValueError(f"extractor_name must be a non-empty string, got {extractor_name!r}")
        self.extractor_name = extractor_name
        self.feature_dim = None if feature_dim is None else check_int("feature_dim", feature_dim, low=1)
        self._threshold_k = check_number("threshold_k", threshold_k, low=0.0)
        self.calibration_max_distance = check_positive("calibration_max_distance", calibration_max_distance)
        self.adapt = bool(adapt)
        self.adapt_params = _check_adapt_params({} if adapt_params is None else adapt_params)
        self.metric_params = metric_params_checked(metric, metric_params)
        if self.adapt and metric != "paper":
            raise ValueError(f"adapt works with the paper's metric only, not metric {metric!r}")
        self._filter = TargetFilter(t_exp=t_exp, process_noise=process_noise,
                                    measurement_noise=measurement_noise, dims=dims)
        self._lock = threading.RLock()
        self._calibrated: Optional[TargetModel] = None   # as calibrated / loaded (at threshold_k)
        self._calibration_features: Optional[np.ndarray] = None
        self._adapter: Optional[AdaptiveIdentifier] = None
        self._collector: Optional[CalibrationCollector] = None
        self._calibration_goal = 0
        if identity not in ("paper", "track"):
            raise ValueError(f"identity must be 'paper' or 'track', got {identity!r}")
        self._tracked = None if identity == "paper" else TrackedIdentity(
            tracker_params, identity_params, self.calibration_max_distance, sighting_path)

    # -- what it holds --------------------------------------------------------------------------------
    @property
    def model(self) -> Optional[TargetModel]:
        """The model in use: the adapted one with ``adapt``, else the calibrated one; None before either."""
        with self._lock:
            return self._adapter.model if self._adapter is not None else self._calibrated

    @property
    def calibrated_model(self) -> Optional[TargetModel]:
        """The model as calibrated or loaded (at the current ``threshold_k``), before any adaptation."""
        return self._calibrated

    @property
    def adapter(self) -> Optional[AdaptiveIdentifier]:
        """The AdaptiveIdentifier (with ``adapt`` and a model), else None."""
        return self._adapter

    @property
    def threshold_k(self) -> float:
        return self._threshold_k

    @property
    def t_exp(self) -> float:
        return self._filter.t_exp

    @property
    def calibrating(self) -> bool:
        return self._collector is not None

    @property
    def last_measurement(self) -> Optional[float]:
        """Stamp of the filter's last update, None before the first or since :meth:`reset`."""
        return self._filter.last_update

    def predict(self, stamp: float) -> Optional[np.ndarray]:
        """The filtered position at ``stamp`` without a frame (None when the filter is not valid)."""
        with self._lock:
            return self._filter.predict(stamp)

    @property
    def tracked(self) -> Optional[TrackedIdentity]:
        """The tracker and track-level identity with ``identity="track"``, else None."""
        return self._tracked

    # -- per frame ------------------------------------------------------------------------------------
    def plan(self, persons: Sequence, positions: Sequence[Optional[Sequence[float]]], stamp: float):
        """The indices of ``persons`` (before Re-ID: boxes and camera centroids) that need a feature
        this frame: all of them with ``identity="paper"``, else the tracker's choice (all with ``adapt``)."""
        stamp = check_number("stamp", stamp)
        with self._lock:
            if self._tracked is None:
                return list(range(len(persons)))
            return self._tracked.plan(persons, list(positions), stamp,
                                      all_features=self._adapter is not None and self._collector is None)

    def step(self, result, positions: Optional[Sequence[Optional[Sequence[float]]]], stamp: float) -> TargetUpdate:
        """One frame: calibrate or identify -> update the filter from the target -> predict.

        ``positions``: each person's map-frame position (None: not localised, e.g. no depth or no
        tf), aligned with ``result.persons``; None for all unknown. ``stamp``: the frame's time (s).
        """
        persons = list(result.persons)
        positions = [None] * len(persons) if positions is None else list(positions)
        if len(positions) != len(persons):
            raise ValueError(f"positions must have one entry per person ({len(persons)}), got {len(positions)}")
        stamp = check_number("stamp", stamp)
        with self._lock:
            start = time.perf_counter()
            calibrating = self._collector is not None
            identification = None
            tracked = self._tracked
            if tracked is not None and (tracked.frame is None or tracked.frame.stamp != stamp):
                tracked.plan(persons, positions, stamp)         # step() without plan(): track here
            if calibrating:
                self._collect(persons)
            elif self.model is not None and tracked is not None:     # also with nobody: the target is missed
                identification = self._decide_tracked(persons, positions, stamp)
            elif self.model is not None and persons:
                identification = self._decide(np.stack([p.feature for p in persons]), positions, stamp)
            elapsed_ms = (time.perf_counter() - start) * 1000.0
            index = None if identification is None else identification.index
            if index is not None and self._adapter is None:     # cosine: who is beside the target is not it
                self._calibrated = self._calibrated.with_negatives(_beside(identification))
            measured = index is not None and positions[index] is not None
            if measured:
                self._filter.update(positions[index], stamp)
            position = self._filter.predict(stamp)
            if position is not None and tracked is not None and not calibrating and tracked.last is not None \
                    and tracked.last.state == HELD and tracked.last.ambiguous:
                # held for someone close or a rival: where the target was last measured, not extrapolated
                # (no new goal while unsure); merely missed (walked out of view): extrapolated as the paper
                position = self._filter.predict(self._filter.last_update)
            model = self.model
            identity = None if tracked is None or calibrating else tracked.last
            track_ids = None if tracked is None else list(tracked.frame.track_ids)
        return TargetUpdate(_with_identification(result, persons, identification, elapsed_ms), position, model,
                            calibrating, measured, identity, track_ids)

    def _decide_tracked(self, persons, positions, stamp: float) -> Identification:
        """The track-level decision; with ``adapt`` on the adapted model's distances, after which the
        adapter learns from the track identity's decision (the target track's person), not its own."""
        adapter = self._adapter
        if adapter is None or not persons or any(p.feature is None for p in persons):
            return self._tracked.decide(persons, self.model, stamp)
        features = np.stack([p.feature for p in persons])
        ident = self._tracked.decide(persons, self.model, stamp, adapter.model.distance(features))
        if ident.index is not None:
            adapter.observe(features, ident, self._filter.predict(stamp), positions, stamp)
        return ident

    def _decide(self, features: np.ndarray, positions, stamp: float) -> Identification:
        """Who of the frame's people is the target: the adapter's decision (it learns from the frame)
        or the paper's rule."""
        if self._adapter is not None:
            return self._adapter.identify(features, predicted_position=self._filter.predict(stamp),
                                          positions=positions, stamp=stamp)
        return self._calibrated.identify(features)

    def _collect(self, persons) -> None:
        if self._calibration_goal and self._collector.used >= self._calibration_goal:
            return
        if self._tracked is not None:
            decision = self._tracked.calibration_decision
            person = None if decision is None or decision.outcome != USED else persons[decision.detection]
            if person is not None and person.feature is not None:
                self._collector.add_frame(person.feature[None, :])
            else:       # the collector's counts: someone close = "several", lost / nobody = "no person"
                rows = 2 if decision is not None and decision.outcome == CLOSE else 0
                self._collector.add_frame(np.zeros((rows, 1), np.float32))
            return
        near = [p.feature for p in persons if self._counts_for_calibration(p)]
        self._collector.add_frame(np.stack(near) if near else np.zeros((0, 1), np.float32))

    def _counts_for_calibration(self, person) -> bool:
        """A person counts for "alone in view" unless localised beyond ``calibration_max_distance``."""
        centroid = person.centroid_camera
        return centroid is None or float(np.linalg.norm(centroid)) <= self.calibration_max_distance

    # -- calibration ----------------------------------------------------------------------------------
    def start_calibration(self, samples: int = 0) -> bool:
        """Start collecting: each later :meth:`step` with one person near enough is a sample, up to
        ``samples`` (0: until :meth:`finish_calibration`). False (nothing changes) if one is running."""
        samples = check_int("samples", samples, low=0)
        with self._lock:
            if self._collector is not None:
                return False
            self._collector = CalibrationCollector(extractor_name=self.extractor_name)
            self._calibration_goal = samples
            if self._tracked is not None:
                self._tracked.start_calibration()
        return True

    def calibration_progress(self) -> Optional[CalibrationProgress]:
        """The running calibration's counts, None when none runs."""
        with self._lock:
            c = self._collector
            if c is None:
                return None
            return CalibrationProgress(c.used, c.skipped_none, c.skipped_many, self._calibration_goal, c.summary())

    def cancel_calibration(self) -> bool:
        """Stop a running calibration without building a model (the current one stays); False if none runs."""
        with self._lock:
            running, self._collector = self._collector is not None, None
            if running and self._tracked is not None:
                self._tracked.stop_calibration()
        return running

    def finish_calibration(self) -> CalibrationOutcome:
        """Stop collecting and build the model from the samples; on success it is in use at once
        (a new adapter, the filter reset). RuntimeError when no calibration runs."""
        with self._lock:
            collector, self._collector = self._collector, None
            if collector is None:
                raise RuntimeError("finish_calibration: no calibration is running")
            calibration_track = None
            if self._tracked is not None:
                calibration = self._tracked.stop_calibration()
                calibration_track = None if calibration is None else calibration.track_id
            k = self._threshold_k
        skipped = collector.skipped_none + collector.skipped_many
        try:
            model = collector.build(k=k, **self.metric_params)
        except CalibrationError as exc:
            return CalibrationOutcome(None, str(exc), collector.used, skipped, collector.features,
                                      collector.split, collector.summary())
        self.set_model(model, calibration_features=collector.features, target_track=calibration_track)
        return CalibrationOutcome(model, None, collector.used, skipped, collector.features, collector.split,
                                  collector.summary())

    # -- models, reset, live parameters ---------------------------------------------------------------
    def set_model(self, model: Optional[TargetModel], calibration_features: Optional[np.ndarray] = None,
                  target_track: Optional[int] = None) -> None:
        """Use ``model`` (None: none) at the current ``threshold_k``; with ``adapt`` a new adapter starts
        from it (``calibration_features`` are its first positives). The filter is reset. With
        ``identity="track"``, ``target_track`` (the calibration's person) is the target at once, if
        the tracker still has it; else the target must be confirmed."""
        if model is not None and not isinstance(model, TargetModel):
            raise ValueError(f"model must be a TargetModel or None, got {type(model).__name__}")
        if model is not None and self.feature_dim is not None and model.dim != self.feature_dim:
            raise ValueError(f"model has D={model.dim}, the features have D={self.feature_dim}")
        with self._lock:
            if model is not None and model.k != self._threshold_k:
                model = model.with_k(self._threshold_k)
            self._calibrated = model
            self._calibration_features = None if model is None else calibration_features
            self._adapter = self._new_adapter()
            self._filter.reset()
            if self._tracked is not None:
                self._tracked.reset()
                if model is not None:
                    self._tracked.adopt(target_track)

    def load_profile(self, path: str) -> TargetModel:
        """Load the profile at ``path`` and use it (:meth:`set_model`); ProfileError (the current model
        kept) when it is missing, corrupt or made with another extractor."""
        model = TargetModel.load(path, expected_extractor=self.extractor_name, expected_dim=self.feature_dim)
        self.set_model(model)
        return self.model

    def _new_adapter(self) -> Optional[AdaptiveIdentifier]:
        if self._calibrated is None or not self.adapt:
            return None
        return AdaptiveIdentifier(self._calibrated, calibration_features=self._calibration_features,
                                  **self.adapt_params)

    def reset(self) -> bool:
        """Forget the filtered position, the target track and its last sighting (also on disk) and
        restart the adaptation from the calibration (the model stays); True when there was an
        adaptation to restart."""
        with self._lock:
            self._filter.reset()
            if self._adapter is not None:
                self._adapter.reset()
            if self._tracked is not None:
                self._tracked.forget_sighting()
                self._tracked.reset()
            return self._adapter is not None

    def set_threshold_k(self, k: float) -> None:
        """lambda = mu_d + k sigma_d from now on; the adaptation, if any, restarts from the calibrated
        model at the new k (its bounds are relative to the calibrated lambda). The filter is kept."""
        k = check_number("threshold_k", k, low=0.0)
        with self._lock:
            if k == self._threshold_k:
                return
            self._threshold_k = k
            if self._calibrated is not None:
                self._calibrated = self._calibrated.with_k(k)
                self._adapter = self._new_adapter()

    def set_t_exp(self, t_exp: float) -> None:
        """The filter's expiry (s) from now on."""
        t_exp = check_positive("t_exp", t_exp)
        with self._lock:
            self._filter.t_exp = t_exp


def _beside(identification: Identification) -> list:
    """The distances of the people farther than the identified target (negatives for the metric)."""
    d = identification.distances
    return [float(x) for i, x in enumerate(d) if i != identification.index and x > d[identification.index]]


def _with_identification(result, persons, identification: Optional[Identification], elapsed_ms: float):
    """``result`` with ``identification``'s target index and distances (None: nobody identified) and
    the identification time added to ``stage_ms``."""
    stage_ms = dict(result.stage_ms)
    stage_ms["identification"] = stage_ms.get("identification", 0.0) + elapsed_ms
    distances = [None] * len(persons) if identification is None else \
        [float(d) if np.isfinite(d) else None for d in identification.distances]   # NaN: no feature this frame
    return dataclasses.replace(
        result, persons=[dataclasses.replace(p, distance=d) for p, d in zip(persons, distances)],
        target_index=None if identification is None else identification.index,
        identification=identification, stage_ms=stage_ms)
