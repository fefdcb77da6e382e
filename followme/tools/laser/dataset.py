"""Labelled leg / not-leg clusters from leg_tracker's training bags.

Positive bags (``--pos BAG TOPIC``): scans with a geometry_msgs/PoseArray of labelled leg
positions (leg_tracker's extract_positive_training_clusters wrote each label at the mean of a leg
cluster made with the same clustering). A cluster whose mean lies within ``label_tolerance`` of a
label is a leg; the other clusters of those scans are *not* used (people may stand outside the
labelled area). Negative bags (``--neg BAG TOPIC``): scans of rooms with nobody; every cluster is
a non-leg. Each (bag, topic) is one cross-validation group.

Only clusters the detector would classify count (at most ``max_leg_width`` wide, within
``max_range``), with the detector's own code (:meth:`LegDetector.candidates`).
"""
import os
from dataclasses import dataclass
from typing import List, Sequence, Tuple

import numpy as np

from followme.core.laser.detector import DetectorParams
from followme.core.laser.features import FEATURE_NAMES, scan_features
from followme.core.laser.scan import cluster_points
from followme.tools.laser.bags import read_scans

LABEL_TOPIC = "/leg_cluster_positions"
DEFAULT_LABEL_TOLERANCE = 0.01


@dataclass
class ClusterSet:
    """Features (n, len(FEATURE_NAMES)), is_leg (n,), group (n,) names, scan (n,) index within its
    group; ``labels``: labelled leg positions seen, ``labels_matched``: those given a cluster."""

    features: np.ndarray
    is_leg: np.ndarray
    group: np.ndarray
    scan: np.ndarray
    labels: int = 0
    labels_matched: int = 0

    def __len__(self) -> int:
        return len(self.is_leg)

    def subset(self, rows) -> "ClusterSet":
        return ClusterSet(self.features[rows], self.is_leg[rows], self.group[rows], self.scan[rows])

    @classmethod
    def concatenate(cls, sets: Sequence["ClusterSet"]) -> "ClusterSet":
        sets = list(sets)
        return cls(np.concatenate([s.features for s in sets]).reshape(-1, len(FEATURE_NAMES)),
                   np.concatenate([s.is_leg for s in sets]).astype(bool),
                   np.concatenate([s.group for s in sets]).astype(str),
                   np.concatenate([s.scan for s in sets]).astype(int),
                   sum(s.labels for s in sets), sum(s.labels_matched for s in sets))


def group_name(path: str, topic: str) -> str:
    return f"{os.path.splitext(os.path.basename(path))[0]}:{topic}"


def _clusters(scan, params: DetectorParams):
    points = scan.points(params.max_range)
    clusters = cluster_points(points, params.cluster_distance, params.min_points)
    narrow = [c for c in clusters if np.ptp(points.xy[c], axis=0).max() <= params.max_leg_width]
    means = np.array([points.xy[c].mean(axis=0) for c in narrow]).reshape(-1, 2)
    return points, narrow, means


def load_positive(path: str, topic: str, params: DetectorParams,
                  tolerance: float = DEFAULT_LABEL_TOLERANCE) -> ClusterSet:
    """The labelled legs of a positive bag (see the module doc)."""
    data = read_scans(path, topic, LABEL_TOPIC)
    rows, scans = [], []
    labels = matched = 0
    for k, (scan, truth) in enumerate(zip(data.scans, data.truth)):
        positions = np.concatenate([t.positions for t in truth]).reshape(-1, 2)
        if not len(positions):
            continue
        points, clusters, means = _clusters(scan, params)
        labels += len(positions)
        if not clusters:
            continue
        gaps = np.linalg.norm(positions[:, None, :] - means[None, :, :], axis=2)
        chosen = sorted({int(np.argmin(g)) for g in gaps if g.min() <= tolerance})
        matched += len(chosen)
        # features of every candidate (nearest_cluster looks at the others), rows of the legs
        if chosen:
            rows.append(scan_features(points, clusters, scan.ranges)[chosen])
            scans.extend([k] * len(chosen))
    features = np.concatenate(rows) if rows else np.zeros((0, len(FEATURE_NAMES)))
    return ClusterSet(features, np.ones(len(features), bool),
                      np.full(len(features), group_name(path, topic)),
                      np.array(scans, dtype=int), labels, matched)


def load_negative(path: str, topic: str, params: DetectorParams) -> ClusterSet:
    """Every candidate cluster of a bag of scans with nobody in them."""
    data = read_scans(path, topic)
    rows, scans = [], []
    for k, scan in enumerate(data.scans):
        points, clusters, _ = _clusters(scan, params)
        if clusters:
            rows.append(scan_features(points, clusters, scan.ranges))
            scans.extend([k] * len(clusters))
    features = np.concatenate(rows) if rows else np.zeros((0, len(FEATURE_NAMES)))
    return ClusterSet(features, np.zeros(len(features), bool),
                      np.full(len(features), group_name(path, topic)),
                      np.array(scans, dtype=int))


def load_sets(positives: List[Tuple[str, str]], negatives: List[Tuple[str, str]],
              params: DetectorParams, tolerance: float = DEFAULT_LABEL_TOLERANCE) -> ClusterSet:
    """All positive and negative (bag, topic) sources, in the order given."""
    sets = [load_positive(p, t, params, tolerance) for p, t in positives]
    sets += [load_negative(p, t, params) for p, t in negatives]
    return ClusterSet.concatenate(sets)
