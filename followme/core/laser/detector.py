"""LegDetector: one laser scan -> leg clusters with their probability -> person candidates.

A scan's valid points (:mod:`~followme.core.laser.scan`) are clustered by jump distance, each
cluster of plausible size gets the features of :mod:`~followme.core.laser.features` and a leg
probability from the :class:`~followme.core.laser.classifier.LegClassifier`; clusters at or above
``leg_threshold`` are legs. Clusters wider than ``max_leg_width`` (walls, furniture) are never
legs and are not classified (this is also what keeps a scan fast).

Pairing: legs closer than ``max_pair_distance`` are paired, nearest pairs first, each leg in at
most one pair; a pair is a person candidate at its midpoint, and a leg left over is a candidate
on its own (the other leg hidden behind it, or lost in clutter) at the leg's position. A
candidate's ``confidence`` is the mean leg probability of its legs.
"""
from dataclasses import dataclass
from typing import List, Optional, Tuple

import numpy as np

from followme.core.checks import check_int, check_number, check_positive
from followme.core.laser.classifier import LegClassifier
from followme.core.laser.features import scan_features
from followme.core.laser.scan import (
    DEFAULT_CLUSTER_DISTANCE,
    DEFAULT_MIN_POINTS,
    Scan,
    cluster_points,
)


@dataclass(frozen=True)
class Leg:
    """A cluster judged a leg: ``position`` (x, y) m in the scan frame (its points' mean),
    ``probability``, ``points`` (its number of points), ``beams`` (first, last beam index)."""

    position: Tuple[float, float]
    probability: float
    points: int
    beams: Tuple[int, int]


@dataclass(frozen=True)
class PersonCandidate:
    """One person seen in one scan: ``position`` (x, y) m in the scan frame, ``legs`` (indices
    into the detection's legs: two for a pair, one for a lone leg), ``confidence`` in [0, 1]."""

    position: Tuple[float, float]
    legs: Tuple[int, ...]
    confidence: float


@dataclass(frozen=True)
class ScanDetections:
    """What :meth:`LegDetector.detect` found in one scan (``clusters``: how many were formed)."""

    stamp: float
    legs: List[Leg]
    people: List[PersonCandidate]
    clusters: int


@dataclass(frozen=True)
class DetectorParams:
    """LegDetector parameters (see the module doc). Distances in metres.

    cluster_distance / min_points: the clustering (the model's training values by default).
    max_range: points beyond are ignored. min_range: clusters whose mean is nearer are never legs
        (0: none; parts of the robot itself that the scanner sees: leg_tracker's rear scanner
        sees its wheelchair at 0.26 m, a third of its false tracks in an empty room).
    max_leg_width: wider clusters are never legs.
    leg_threshold: least leg probability of a leg (0.5: below the tracker's ``birth_confidence``,
        0.7, that a candidate needs to start a track; weaker legs only keep a person tracked,
        data/laser/README.md).
    max_pair_distance: farthest two legs of one person.
    """

    cluster_distance: float = DEFAULT_CLUSTER_DISTANCE
    min_points: int = DEFAULT_MIN_POINTS
    max_range: float = 8.0
    min_range: float = 0.0
    max_leg_width: float = 0.5
    leg_threshold: float = 0.5
    max_pair_distance: float = 0.7

    def __post_init__(self):
        for name in ("cluster_distance", "max_range", "max_leg_width", "max_pair_distance"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        object.__setattr__(self, "min_range",
                           check_number("min_range", self.min_range, 0.0, self.max_range))
        object.__setattr__(self, "min_points",
                           check_int("min_points", self.min_points, low=3, high=1000))
        object.__setattr__(self, "leg_threshold",
                           check_number("leg_threshold", self.leg_threshold, 0.0, 1.0))


def pair_legs(positions: np.ndarray, probabilities: np.ndarray,
              max_distance: float) -> List[PersonCandidate]:
    """Person candidates of legs at ``positions`` (n, 2) with ``probabilities`` (n,):
    see the module doc."""
    positions = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
    n = len(positions)
    people = []
    used = np.zeros(n, dtype=bool)
    if n > 1:
        gaps = np.linalg.norm(positions[:, None, :] - positions[None, :, :], axis=2)
        first, second = np.triu_indices(n, k=1)
        order = np.argsort(gaps[first, second], kind="stable")
        for i, j in zip(first[order], second[order]):
            if gaps[i, j] >= max_distance:
                break
            if used[i] or used[j]:
                continue
            used[i] = used[j] = True
            middle = (positions[i] + positions[j]) / 2.0
            people.append(PersonCandidate((float(middle[0]), float(middle[1])), (int(i), int(j)),
                                          float((probabilities[i] + probabilities[j]) / 2.0)))
    for i in np.flatnonzero(~used):
        people.append(PersonCandidate((float(positions[i, 0]), float(positions[i, 1])), (int(i),),
                                      float(probabilities[i])))
    return people


class LegDetector:
    """Legs and person candidates in laser scans (see the module doc)."""

    def __init__(self, classifier: LegClassifier, params: Optional[DetectorParams] = None,
                 **overrides):
        if not isinstance(classifier, LegClassifier):
            raise ValueError(f"classifier must be a LegClassifier, got {type(classifier).__name__}")
        if params is None:
            params = DetectorParams(**overrides)
        elif overrides:
            params = DetectorParams(**{**params.__dict__, **overrides})
        self.classifier = classifier
        self.params = params

    def candidates(self, scan: Scan):
        """(points, clusters, features) of the clusters of ``scan`` narrow enough to be legs."""
        points = scan.points(self.params.max_range)
        clusters = cluster_points(points, self.params.cluster_distance, self.params.min_points)
        width = self.params.max_leg_width
        narrow = [c for c in clusters if np.ptp(points.xy[c], axis=0).max() <= width]
        if self.params.min_range > 0.0:
            narrow = [c for c in narrow
                      if np.hypot(*points.xy[c].mean(axis=0)) >= self.params.min_range]
        return points, narrow, scan_features(points, narrow, scan.ranges), len(clusters)

    def detect(self, scan: Scan) -> ScanDetections:
        """The legs and person candidates of one scan."""
        if not isinstance(scan, Scan):
            raise ValueError(f"scan must be a Scan, got {type(scan).__name__}")
        points, clusters, features, formed = self.candidates(scan)
        probability = self.classifier.leg_probability(features)
        keep = np.flatnonzero(probability >= self.params.leg_threshold)
        legs = []
        for k in keep:
            cluster = clusters[k]
            mean = points.xy[cluster].mean(axis=0)
            legs.append(Leg((float(mean[0]), float(mean[1])), float(probability[k]), len(cluster),
                            (int(points.index[cluster[0]]), int(points.index[cluster[-1]]))))
        positions = np.array([leg.position for leg in legs]).reshape(-1, 2)
        people = pair_legs(positions, probability[keep], self.params.max_pair_distance)
        return ScanDetections(stamp=scan.stamp, legs=legs, people=people, clusters=formed)
