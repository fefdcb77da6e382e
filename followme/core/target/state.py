"""TargetState: who the target is and where, frame by frame -- model, identity, filter, calibration.

One object owns the target's whole lifecycle, which perception_node only feeds and publishes:

* the :class:`~followme.core.target.model.TargetModel` (calibrated here, loaded from a profile or
  set), with every model held re-thresholded to the current ``threshold_k``;
* the identity rule, an injected strategy (:mod:`followme.core.target.identity_rules`: the
  paper's per-frame rule, the same with an
  :class:`~followme.core.target.adaptation.AdaptiveIdentifier`, or track identity) or its name;
* the map-frame :class:`~followme.core.target.filter.TargetFilter`;
* while calibrating, a :class:`~followme.core.target.model.CalibrationCollector`.

Per frame, :meth:`TargetState.step` takes the perception pipeline's result (run without a target
model: the decision is made here), each person's map-frame position and the stamp, and does

1. *calibrating*: the rule gives the frame's calibration sample (the paper's: the person alone in
   view -- people localised farther than ``calibration_max_distance`` from the camera do not
   count, bystanders in the background; the track rule's: the calibration track's person) and
   nobody is identified;
2. otherwise *identify*: the rule's decision (the paper's argmin d, accepted when d <= lambda; the
   adapter's, which also learns from the frame with the filter's prediction and the positions;
   the track identity's);
3. *update* the filter with the target's position (only the target's, only when it has one);
4. *predict* the filtered position at the stamp (None once the filter has expired; where last
   measured while the rule holds the target).

It returns a :class:`TargetUpdate`: the result with the identification applied (each person's
distance, the target index), the filtered position, the model in use and whether it is calibrating.

The result is read, never modified: ``result.persons[i].feature`` and ``.centroid_camera``
(camera optical frame, for the calibration distance rule), and ``result.stage_ms``; it is a
``followme.core.perception.pipeline.FrameResult`` (perception imports target, not the reverse, so
this module relies on those attributes only and rebuilds the result with ``dataclasses.replace``).

:meth:`TargetState.plan` runs first (after localisation, before Re-ID): the rule says who needs a
feature (the paper's: everybody; the track rule's: its tracker associates the persons and asks
only where identity needs it).

Thread safety: every public method holds the instance's lock, so a node's worker thread
(:meth:`~TargetState.step`) and its service / reconfigure threads (calibration, profiles, reset,
live parameters) may call it concurrently. What it returns are immutable snapshots.
"""
import dataclasses
import threading
import time
from dataclasses import dataclass
from typing import Any, Dict, Optional, Sequence, Union

import numpy as np

from followme.core.checks import check_int, check_number, check_positive
from followme.core.target.adaptation import AdaptiveIdentifier
from followme.core.target.calibration_report import CalibrationOutcome, CalibrationProgress
from followme.core.target.filter import T_EXP_DEFAULT, TargetFilter
from followme.core.target.identity_rules import IdentityRule, make_identity
from followme.core.target.metric import metric_params_checked
from followme.core.target.model import (
    CalibrationCollector,
    CalibrationError,
    Identification,
    TargetModel,
)
from followme.core.target.tracked import TrackedIdentity


@dataclass(frozen=True)
class TargetUpdate:
    """What one :meth:`TargetState.step` gives the node to publish.

    ``result``: a copy of the frame result with this frame's identification applied (its
    ``identification`` None while calibrating, before a model or without people; the time taken
    added to ``stage_ms["identification"]``); ``position``: the filtered map-frame position at the
    stamp, None when the filter is not valid; ``model``: the target model after the frame (the
    adapted one with ``adapt``), None before calibration; ``calibrating``: the frame went to the
    calibration; ``measured``: the target's position corrected the filter; ``identity``: with the
    track rule the frame's :class:`~followme.core.tracking.identity.IdentityResult` (state, target
    track, evidence), else None; ``track_ids``: with the track rule each person's track id (None:
    untracked), else None.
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
        """The frame's :class:`Identification`, None when nobody was identified
        (no model, no one)."""
        return self.result.identification

    @property
    def target_index(self) -> Optional[int]:
        """The target among ``result.persons``, or None."""
        return self.result.target_index

    @property
    def threshold(self) -> Optional[float]:
        """lambda of :attr:`model`, None without one."""
        return None if self.model is None else self.model.threshold


class TargetState:
    """The target's model, identity rule, filter and calibration (see the module docstring).

    ``extractor_name`` / ``feature_dim``: the Re-ID extractor the features come from (profiles made
    with another are refused; ``feature_dim`` None skips that check); ``threshold_k``: lambda =
    mu_d + k sigma_d for every model held; ``t_exp``, ``process_noise``, ``measurement_noise``,
    ``dims``: the :class:`TargetFilter`; ``calibration_max_distance``: metres from the camera
    beyond which a person does not spoil "alone in view" (the track rule: the farthest the
    calibration person may stand); ``identity``: an
    :class:`~followme.core.target.identity_rules.IdentityRule`, or its name ("paper", "track")
    for :func:`~followme.core.target.identity_rules.make_identity` with ``adapt`` /
    ``adapt_params`` (online adaptation, :class:`AdaptiveIdentifier` keyword arguments) and, for
    "track", ``tracker_params`` / ``identity_params`` / ``sighting_path`` (these five only with a
    name: a rule object has its own); ``metric`` / ``metric_params``: the target metric and its
    parameters (:mod:`followme.core.target.metric`).
    """

    def __init__(self, extractor_name: str, feature_dim: Optional[int] = None,
                 threshold_k: float = 2.0, t_exp: float = T_EXP_DEFAULT, process_noise: float = 0.5,
                 measurement_noise: float = 0.1, dims: int = 3, adapt: bool = False,
                 adapt_params: Optional[Dict[str, Any]] = None,
                 calibration_max_distance: float = 3.5,
                 identity: Union[str, IdentityRule] = "paper",
                 tracker_params: Optional[Dict[str, Any]] = None,
                 identity_params: Optional[Dict[str, Any]] = None,
                 sighting_path: Optional[str] = None, metric: str = "paper",
                 metric_params: Optional[Dict[str, Any]] = None):
        if not isinstance(extractor_name, str) or not extractor_name:
            raise ValueError(f"extractor_name must be a non-empty string, got {extractor_name!r}")
        self.extractor_name = extractor_name
        self.feature_dim = (None if feature_dim is None
                            else check_int("feature_dim", feature_dim, low=1))
        self._threshold_k = check_number("threshold_k", threshold_k, low=0.0)
        self.calibration_max_distance = check_positive("calibration_max_distance",
                                                       calibration_max_distance)
        self.metric_params = metric_params_checked(metric, metric_params)
        self._filter = TargetFilter(t_exp=t_exp, process_noise=process_noise,
                                    measurement_noise=measurement_noise, dims=dims)
        self._identity = _identity_rule(identity, adapt=adapt, adapt_params=adapt_params,
                                        tracker_params=tracker_params,
                                        identity_params=identity_params,
                                        sighting_path=sighting_path)
        if self.adapt and metric != "paper":
            raise ValueError(f"adapt works with the paper's metric only, not metric {metric!r}")
        self._lock = threading.RLock()
        self._calibrated: Optional[TargetModel] = None   # as calibrated / loaded (at threshold_k)
        self._calibration_features: Optional[np.ndarray] = None
        self._collector: Optional[CalibrationCollector] = None
        self._calibration_goal = 0

    # -- what it holds -----------------------------------------------------------------------------
    @property
    def model(self) -> Optional[TargetModel]:
        """The model in use: the adapted one with ``adapt``, else the calibrated one;
        None before either."""
        with self._lock:
            return self._model_in_use()

    def _model_in_use(self) -> Optional[TargetModel]:
        adapter = self._identity.adapter
        return self._calibrated if adapter is None else adapter.model

    @property
    def calibrated_model(self) -> Optional[TargetModel]:
        """The model as calibrated or loaded (at the current ``threshold_k``),
        before any adaptation."""
        return self._calibrated

    @property
    def identity(self) -> IdentityRule:
        """The identity rule."""
        return self._identity

    @property
    def adapt(self) -> bool:
        """Whether the rule adapts the model online."""
        return self._identity.adaptation is not None

    @property
    def adapter(self) -> Optional[AdaptiveIdentifier]:
        """The AdaptiveIdentifier (with ``adapt`` and a model), else None."""
        return self._identity.adapter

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
        """The filtered position at ``stamp`` without a frame
        (None when the filter is not valid)."""
        with self._lock:
            return self._filter.predict(stamp)

    def diagnostics(self):
        """The identity rule's (key, value) diagnostics lines (track state, re-acquisition,
        adaptation), read under the lock."""
        with self._lock:
            return self._identity.diagnostics()

    @property
    def tracked(self) -> Optional[TrackedIdentity]:
        """The tracker and track-level identity with the track rule, else None."""
        return self._identity.tracked

    # -- per frame ---------------------------------------------------------------------------------
    def plan(self, persons: Sequence, positions: Sequence[Optional[Sequence[float]]], stamp: float):
        """The indices of ``persons`` (before Re-ID: boxes and camera centroids) that need a feature
        this frame: all of them with the paper's rule, else the tracker's choice (all with
        ``adapt``)."""
        stamp = check_number("stamp", stamp)
        with self._lock:
            return self._identity.plan(persons, list(positions), stamp, self._collector is not None)

    def step(self, result, positions: Optional[Sequence[Optional[Sequence[float]]]],
             stamp: float) -> TargetUpdate:
        """One frame: calibrate or identify -> update the filter from the target -> predict.

        ``positions``: each person's map-frame position (None: not localised, e.g. no depth or no
        tf), aligned with ``result.persons``; None for all unknown. ``stamp``: the frame's time (s).
        """
        persons = list(result.persons)
        positions = [None] * len(persons) if positions is None else list(positions)
        if len(positions) != len(persons):
            raise ValueError(f"positions must have one entry per person ({len(persons)}), "
                             f"got {len(positions)}")
        stamp = check_number("stamp", stamp)
        with self._lock:
            start = time.perf_counter()
            rule = self._identity
            calibrating = self._collector is not None
            identification = None
            rule.begin_frame(persons, positions, stamp)
            model = self._model_in_use()
            if calibrating:
                self._collect(persons)
            elif model is not None:
                predicted = self._filter.predict(stamp)
                identification = rule.identify(persons, positions, stamp, model, predicted)
            elapsed_ms = (time.perf_counter() - start) * 1000.0
            index = None if identification is None else identification.index
            if index is not None and rule.adapter is None:  # cosine: who is beside it is not it
                self._calibrated = self._calibrated.with_negatives(_beside(identification))
            measured = index is not None and positions[index] is not None
            if measured:
                self._filter.update(positions[index], stamp)
            position = self._filter.predict(stamp)
            if position is not None and not calibrating and rule.holds_position():
                # where the target was last measured, not extrapolated (no new goal while unsure)
                position = self._filter.predict(self._filter.last_update)
            model = self._model_in_use()
            identity = None if calibrating else rule.last_identity
            track_ids = rule.track_ids
        return TargetUpdate(_with_identification(result, persons, identification, elapsed_ms),
                            position, model, calibrating, measured, identity, track_ids)

    def _collect(self, persons) -> None:
        if self._calibration_goal and self._collector.used >= self._calibration_goal:
            return
        sample = self._identity.calibration_sample(persons, self.calibration_max_distance)
        self._collector.add_frame(sample)

    # -- calibration -------------------------------------------------------------------------------
    def start_calibration(self, samples: int = 0) -> bool:
        """Start collecting: each later :meth:`step` with one person near enough is a sample, up
        to ``samples`` (0: until :meth:`finish_calibration`). False (nothing changes) if one
        is running."""
        samples = check_int("samples", samples, low=0)
        with self._lock:
            if self._collector is not None:
                return False
            self._collector = CalibrationCollector(extractor_name=self.extractor_name)
            self._calibration_goal = samples
            self._identity.start_calibration(self.calibration_max_distance)
        return True

    def calibration_progress(self) -> Optional[CalibrationProgress]:
        """The running calibration's counts, None when none runs."""
        with self._lock:
            c = self._collector
            if c is None:
                return None
            return CalibrationProgress(c.used, c.skipped_none, c.skipped_many,
                                       self._calibration_goal, c.summary())

    def cancel_calibration(self) -> bool:
        """Stop a running calibration without building a model (the current one stays);
        False if none runs."""
        with self._lock:
            running, self._collector = self._collector is not None, None
            if running:
                self._identity.stop_calibration()
        return running

    def finish_calibration(self) -> CalibrationOutcome:
        """Stop collecting and build the model from the samples; on success it is in use at once
        (a new adapter, the filter reset). RuntimeError when no calibration runs."""
        with self._lock:
            collector, self._collector = self._collector, None
            if collector is None:
                raise RuntimeError("finish_calibration: no calibration is running")
            calibration_track = self._identity.stop_calibration()
            k = self._threshold_k
        skipped = collector.skipped_none + collector.skipped_many
        try:
            model = collector.build(k=k, **self.metric_params)
        except CalibrationError as exc:
            return CalibrationOutcome(None, str(exc), collector.used, skipped, collector.features,
                                      collector.split, collector.summary())
        self.set_model(model, calibration_features=collector.features,
                       target_track=calibration_track)
        return CalibrationOutcome(model, None, collector.used, skipped, collector.features,
                                  collector.split, collector.summary())

    # -- models, reset, live parameters ------------------------------------------------------------
    def set_model(self, model: Optional[TargetModel],
                  calibration_features: Optional[np.ndarray] = None,
                  target_track: Optional[int] = None) -> None:
        """Use ``model`` (None: none) at the current ``threshold_k``; with ``adapt`` a new adapter
        starts from it (``calibration_features`` are its first positives). The filter is reset.
        With the track rule, ``target_track`` (the calibration's person) is the target at once, if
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
            self._identity.use(model, self._calibration_features, target_track)
            self._filter.reset()

    def load_profile(self, path: str) -> TargetModel:
        """Load the profile at ``path`` and use it (:meth:`set_model`); ProfileError (the current
        model kept) when it is missing, corrupt or made with another extractor."""
        model = TargetModel.load(path, expected_extractor=self.extractor_name,
                                 expected_dim=self.feature_dim)
        self.set_model(model)
        return self.model

    def reset(self) -> bool:
        """Forget the filtered position, the target track and its last sighting (also on disk) and
        restart the adaptation from the calibration (the model stays); True when there was an
        adaptation to restart."""
        with self._lock:
            self._filter.reset()
            return self._identity.reset()

    def set_threshold_k(self, k: float) -> None:
        """lambda = mu_d + k sigma_d from now on; the adaptation, if any, restarts from the
        calibrated model at the new k (its bounds are relative to the calibrated lambda). The
        filter is kept."""
        k = check_number("threshold_k", k, low=0.0)
        with self._lock:
            if k == self._threshold_k:
                return
            self._threshold_k = k
            if self._calibrated is not None:
                self._calibrated = self._calibrated.with_k(k)
                self._identity.rethreshold(self._calibrated, self._calibration_features)

    def set_t_exp(self, t_exp: float) -> None:
        """The filter's expiry (s) from now on."""
        t_exp = check_positive("t_exp", t_exp)
        with self._lock:
            self._filter.t_exp = t_exp


def _beside(identification: Identification) -> list:
    """The distances of the people farther than the identified target (negatives for the metric)."""
    d = identification.distances
    return [float(x) for i, x in enumerate(d)
            if i != identification.index and x > d[identification.index]]


def _identity_rule(identity: Union[str, IdentityRule], **factory) -> IdentityRule:
    """``identity`` itself, or the rule of that name built by ``make_identity(**factory)``."""
    if isinstance(identity, IdentityRule):
        given = sorted(name for name, value in factory.items() if value not in (None, False))
        if given:
            raise ValueError(f"{', '.join(given)}: only with identity given by name; "
                             f"the identity rule {type(identity).__name__} has its own")
        return identity
    if not isinstance(identity, str):
        raise ValueError(f"identity must be an IdentityRule or a name, got {identity!r}")
    return make_identity(identity, **factory)


def _with_identification(result, persons, identification: Optional[Identification],
                         elapsed_ms: float):
    """``result`` with ``identification``'s target index and distances (None: nobody identified) and
    the identification time added to ``stage_ms``."""
    stage_ms = dict(result.stage_ms)
    stage_ms["identification"] = stage_ms.get("identification", 0.0) + elapsed_ms
    # NaN: no feature this frame
    distances = [None] * len(persons) if identification is None else \
        [float(d) if np.isfinite(d) else None for d in identification.distances]
    return dataclasses.replace(
        result, persons=[dataclasses.replace(p, distance=d) for p, d in zip(persons, distances)],
        target_index=None if identification is None else identification.index,
        identification=identification, stage_ms=stage_ms)
