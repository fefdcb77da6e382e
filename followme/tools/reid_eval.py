"""Re-ID evaluation: the FollowMe paper's scene protocol, retrieval metrics and a drift protocol.

Data: :mod:`followme.tools.reid_data` (labelled person images and their features).

Protocol (:func:`build_trials`), every identity with enough images in turn is the target:

* calibration: ``calibration_images`` of its images (drawn at random, or the first ones in time
  order with ``drift``; from camera A with ``camera_split=(A, B)``) go to
  :meth:`TargetModel.calibrate` (split 2/3 mu / sigma : 1/3 lambda); its remaining images (those
  of camera B with a camera split) are the test images;
* distractor pool: the images of every other identity (of camera B with a split; with ``drift``, a
  fixed group of up to 2K "companion" identities, those sharing a camera with the target first);
* ``scenes`` target scenes: test image ``floor(i * T / scenes)`` (T test images) placed at a
  random position among K distractors; and ``scenes`` no-target scenes: K distractors only. The K
  distractors of a scene are distinct identities, one random image each. Scene order is random, or
  with ``drift`` time order alternating target / no-target, so an adaptive model sees a stream.

Scoring one scene, with ``chosen`` the candidate the identifier returns (or nobody):

* target scene, target chosen: Target TP (correct);
* target scene, nobody chosen: Target FN and No-Target FP;
* target scene, another person chosen: Target FN and Target FP (a false follow);
* no-target scene, nobody chosen: No-Target TP (correct);
* no-target scene, someone chosen: Target FP (a false follow) and No-Target FN.

Precision = TP / (TP + FP), recall = TP / (TP + FN), F1 their harmonic mean (0 when undefined),
accuracy = correct scenes / scenes; each computed per target identity, then averaged over the
identities. The confusion matrix sums the scenes of all identities: rows = truth (target present,
absent), columns = decision (target chosen, another person chosen, nobody).

Retrieval (extractor only, :func:`retrieval_metrics`): each test image of a target is a query; the
gallery is the target's calibration images plus its distractor pool; cosine distance; rank-1 =
the nearest gallery image is the target; AP over the calibration images' ranks; both averaged over
all queries.
"""
import logging
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from followme.core.checks import check_int
from followme.core.target.adaptation import AdaptiveIdentifier
from followme.core.target.model import CalibrationError, TargetModel
from followme.tools.reid_data import Sample

log = logging.getLogger(__name__)

#: what the protocol identifies with: :class:`TargetModel` or :class:`AdaptiveIdentifier`
Identifier = Union[TargetModel, AdaptiveIdentifier]


@dataclass(frozen=True)
class Scene:
    """Candidates (sample indices) of one test scene; ``target`` = the target's position among
    them, None in a no-target scene."""

    candidates: Tuple[int, ...]
    target: Optional[int]


@dataclass(frozen=True)
class Trial:
    """One identity as the target: calibration and test sample indices, its distractor pool and
    its scenes in the order they are shown."""

    identity: str
    calibration: Tuple[int, ...]
    test: Tuple[int, ...]
    pool: Tuple[int, ...]
    scenes: Tuple[Scene, ...]


def _split_arg(camera_split: Optional[Sequence[str]]) -> Optional[Tuple[str, str]]:
    if camera_split is None:
        return None
    if len(camera_split) != 2 or camera_split[0] == camera_split[1]:
        raise ValueError("camera_split must be two different cameras (calibration, test), "
                         f"got {camera_split!r}")
    return str(camera_split[0]), str(camera_split[1])


def _draw_distractors(rng: np.random.Generator, pool_by_id: Dict[str, List[int]],
                      pool_ids: Sequence[str], count: int) -> List[int]:
    """``count`` distinct identities of the pool, one random image (sample index) of each."""
    picked = rng.choice(len(pool_ids), count, replace=False)
    return [int(rng.choice(pool_by_id[pool_ids[p]])) for p in picked]


def build_trials(samples: Sequence[Sample], calibration_images: int = 5, distractors: int = 5,
                 scenes: int = 20, seed: int = 0, camera_split: Optional[Tuple[str, str]] = None,
                 drift: bool = False) -> Tuple[List[Trial], List[str]]:
    """The protocol's trials (module docstring) and the identities skipped for too few images."""
    calibration_images = check_int("calibration_images", calibration_images, low=2)
    distractors = check_int("distractors", distractors, low=1)
    scenes = check_int("scenes", scenes, low=1)
    split = _split_arg(camera_split)
    by_identity: Dict[str, List[int]] = {}
    for index in sorted(range(len(samples)), key=lambda i: (samples[i].identity, samples[i].key)):
        by_identity.setdefault(samples[index].identity, []).append(index)
    identities = sorted(by_identity)
    trials, skipped = [], []
    for number, identity in enumerate(identities):
        rng = np.random.default_rng([int(seed), number])
        own = by_identity[identity]
        if split is None:
            candidates, rest = own, own
        else:
            candidates = [i for i in own if samples[i].camera == split[0]]
            rest = [i for i in own if samples[i].camera == split[1]]
        if len(candidates) < calibration_images:
            skipped.append(identity)
            continue
        if drift:
            calibration = candidates[:calibration_images]
        else:
            chosen = set(rng.choice(candidates, calibration_images, replace=False).tolist())
            calibration = [i for i in candidates if i in chosen]
        test = [i for i in rest if i not in set(calibration)]
        pool_by_id = {other: [i for i in by_identity[other]
                              if split is None or samples[i].camera == split[1]]
                      for other in identities if other != identity}
        pool_by_id = {k: v for k, v in pool_by_id.items() if v}
        if drift:
            cameras = {samples[i].camera for i in test}
            near = [k for k in pool_by_id if cameras & {samples[i].camera for i in pool_by_id[k]}]
            far = [k for k in pool_by_id if k not in set(near)]
            order = ([near[i] for i in rng.permutation(len(near))]
                     + [far[i] for i in rng.permutation(len(far))])
            pool_by_id = {k: pool_by_id[k] for k in order[:2 * distractors]}
        if not test or len(pool_by_id) < distractors:
            skipped.append(identity)
            continue
        pool_ids = sorted(pool_by_id)
        with_target, without = [], []
        for i in range(scenes):
            people = _draw_distractors(rng, pool_by_id, pool_ids, distractors)
            position = int(rng.integers(0, distractors + 1))
            people.insert(position, test[(i * len(test)) // scenes])
            with_target.append(Scene(tuple(people), position))
            without.append(Scene(tuple(_draw_distractors(rng, pool_by_id, pool_ids,
                                                         distractors)), None))
        if drift:
            stream = [s for pair in zip(with_target, without) for s in pair]
        else:
            both = with_target + without
            stream = [both[i] for i in rng.permutation(len(both))]
        pool = tuple(i for k in pool_ids for i in pool_by_id[k])
        trials.append(Trial(identity, tuple(calibration), tuple(test), pool, tuple(stream)))
    if skipped:
        log.info("%d identities skipped (fewer than %d calibration images, no test image or "
                 "fewer than %d distractor identities)", len(skipped), calibration_images,
                 distractors)
    return trials, skipped


def _ratio(num: float, den: float) -> float:
    return num / den if den else 0.0


def _prf(tp: int, fp: int, fn: int) -> Dict[str, float]:
    precision, recall = _ratio(tp, tp + fp), _ratio(tp, tp + fn)
    return {"precision": precision, "recall": recall,
            "f1": _ratio(2 * precision * recall, precision + recall)}


@dataclass
class SceneCounts:
    """Target / No-Target TP, FP, FN, correct scenes
    and the 2x3 confusion matrix of one identity."""

    target_tp: int = 0
    target_fp: int = 0
    target_fn: int = 0
    none_tp: int = 0
    none_fp: int = 0
    none_fn: int = 0
    correct: int = 0
    scenes: int = 0
    confusion: np.ndarray = field(default_factory=lambda: np.zeros((2, 3), dtype=int))

    def add(self, scene: Scene, chosen: Optional[int]) -> None:
        """Score one scene given the candidate position chosen (None: nobody)."""
        self.scenes += 1
        row = 0 if scene.target is not None else 1
        column = 2 if chosen is None else (0 if chosen == scene.target else 1)
        self.confusion[row, column] += 1
        if scene.target is not None:
            if column == 0:
                self.target_tp += 1
                self.correct += 1
            else:
                self.target_fn += 1
                if column == 2:
                    self.none_fp += 1
                else:
                    self.target_fp += 1
        elif chosen is None:
            self.none_tp += 1
            self.correct += 1
        else:
            self.target_fp += 1
            self.none_fn += 1

    def metrics(self) -> Dict[str, object]:
        """Accuracy and P/R/F1 of Target and No-Target for this identity."""
        return {"accuracy": _ratio(self.correct, self.scenes),
                "target": _prf(self.target_tp, self.target_fp, self.target_fn),
                "no_target": _prf(self.none_tp, self.none_fp, self.none_fn)}


def summarise(per_identity: Sequence[SceneCounts]) -> Dict[str, object]:
    """Metrics averaged over identities,
    plus the pooled counts, confusion matrix and false follows."""
    metrics = [c.metrics() for c in per_identity]
    if not metrics:
        raise ValueError("per_identity is empty: no identity could be evaluated")
    summary = {"accuracy": float(np.mean([m["accuracy"] for m in metrics]))}
    for part in ("target", "no_target"):
        summary[part] = {key: float(np.mean([m[part][key] for m in metrics]))
                         for key in ("precision", "recall", "f1")}
    summary["identities"] = len(metrics)
    confusion = sum((c.confusion for c in per_identity), np.zeros((2, 3), dtype=int))
    summary["confusion"] = confusion.tolist()
    summary["false_follows"] = int(sum(c.target_fp for c in per_identity))
    summary["scenes"] = int(sum(c.scenes for c in per_identity))
    return summary


def paper_identifier(k: float = 2.0, split: float = 2.0 / 3.0, extractor: str = "unknown",
                     **metric: object) -> Callable[[np.ndarray], TargetModel]:
    """A factory: calibration features -> the paper's :class:`TargetModel` (or, with ``metric``
    keyword arguments of :meth:`TargetModel.calibrate`, e.g. ``metric="cosine"``, another
    metric's)."""
    return lambda calibration: TargetModel.calibrate(calibration, k=k, split=split,
                                                     extractor=extractor, **metric)


def adaptive_identifier(k: float = 2.0, split: float = 2.0 / 3.0, extractor: str = "unknown",
                        **params: float) -> Callable[[np.ndarray], AdaptiveIdentifier]:
    """A factory: calibration features -> an :class:`AdaptiveIdentifier` with ``params``."""
    def make(calibration: np.ndarray) -> AdaptiveIdentifier:
        model = TargetModel.calibrate(calibration, k=k, split=split, extractor=extractor)
        return AdaptiveIdentifier(model, calibration_features=calibration, **params)
    return make


def run_trials(trials: Sequence[Trial], features: np.ndarray,
               make_identifier: Callable[[np.ndarray], Identifier]) -> List[SceneCounts]:
    """Calibrate one identifier per trial and score its scenes in order (a trial whose
    calibration fails is skipped with a warning)."""
    results = []
    for trial in trials:
        try:
            identifier = make_identifier(features[list(trial.calibration)])
        except CalibrationError as exc:
            log.warning("%s: calibration failed, identity skipped: %s", trial.identity, exc)
            continue
        counts = SceneCounts()
        for scene in trial.scenes:
            counts.add(scene, identifier.identify(features[list(scene.candidates)]).index)
        results.append(counts)
    return results


def retrieval_metrics(trials: Sequence[Trial], features: np.ndarray) -> Dict[str, float]:
    """rank-1 and mAP of the raw features (module docstring)."""
    unit = features / np.maximum(np.linalg.norm(features, axis=1, keepdims=True), 1e-12)
    hits, precisions = [], []
    for trial in trials:
        gallery = np.array(trial.calibration + trial.pool)
        positive = np.arange(len(gallery)) < len(trial.calibration)
        for query in trial.test:
            order = np.argsort(1.0 - unit[gallery] @ unit[query], kind="stable")
            relevant = positive[order]
            hits.append(float(relevant[0]))
            ranks = np.flatnonzero(relevant) + 1
            precisions.append(float(np.mean(np.arange(1, len(ranks) + 1) / ranks)))
    if not hits:
        raise ValueError("trials have no test images")
    return {"rank1": float(np.mean(hits)), "mAP": float(np.mean(precisions))}


def save_confusion_png(confusion: Sequence[Sequence[int]], path: str, title: str = "") -> None:
    """The 2x3 scene confusion matrix (counts and row fractions) as a PNG (matplotlib Agg)."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    matrix = np.asarray(confusion, dtype=float)
    if matrix.shape != (2, 3):
        raise ValueError(f"confusion must be 2x3, got shape {matrix.shape}")
    fractions = matrix / np.maximum(matrix.sum(axis=1, keepdims=True), 1.0)
    figure, axes = plt.subplots(figsize=(5.5, 3.2))
    axes.imshow(fractions, cmap="Blues", vmin=0.0, vmax=1.0)
    for (row, column), value in np.ndenumerate(matrix):
        axes.text(column, row, f"{value:.0f}\n{fractions[row, column]:.2f}", ha="center",
                  va="center", color="white" if fractions[row, column] > 0.5 else "black")
    axes.set_xticks(range(3), ["target chosen", "other chosen", "nobody"])
    axes.set_yticks(range(2), ["target present", "target absent"])
    axes.set_xlabel("decision")
    axes.set_ylabel("truth")
    axes.set_title(title)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
