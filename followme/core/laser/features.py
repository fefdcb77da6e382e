"""Geometric features of one laser cluster, for the leg classifier.

The feature set of Arras et al. ("Using Boosted Features for the Detection of People in 2D Range
Data", ICRA 2007) as extended by Leigh et al.'s leg_tracker (ICRA 2015), computed here in numpy
from their definitions (:data:`FEATURE_NAMES`, in this order, the classifier's columns):

points (number of points); std (root mean squared distance to the centroid); median_deviation (mean
distance to the coordinate-wise median); width (first to last point); length (extent along the
cluster's principal axis); linearity (sum of squared residuals to the total-least-squares line);
circularity (sum of squared residuals to the least-squares circle); radius (of that circle, capped
at :data:`MAX_RADIUS`); boundary_length (sum of consecutive point gaps); boundary_regularity (std of
those gaps); mean_curvature (signed Menger curvature of consecutive point triples, summed over the
points and divided by their number; negative where the cluster bulges towards the scanner, as a leg
does); mean_angle_difference (mean turning angle of consecutive triples); inscribed_angle and
inscribed_angle_std (mean and std of the angle first-point / point / last-point); distance (of the
median point from the scanner); distance_per_point; occluded_before / occluded_after (1 when the
neighbouring beam outside the cluster returned nearer, i.e. something in front may hide part of the
cluster); and one of the cluster's surroundings, added here: nearest_cluster (the distance from the
cluster's mean to the mean of the nearest other candidate cluster of the scan, capped at
:data:`MAX_GAP`: a leg usually has its partner within 0.5 m, a chair or table leg its siblings, a
wall fragment its wall). On leg_tracker's bags, grouped by bag, it raises the precision at 0.5 from
0.27 to 0.42 at the same recall (data/laser/README.md). (Continuous background jumps before / after
the cluster raised it to 0.47 there but lost standing people in the simulator: left out.)

Points must be in beam order. Degenerate clusters (collinear points: no circle) get
radius = :data:`MAX_RADIUS` and circularity from that capped fit, never NaN or inf.
"""
import math
from typing import Sequence

import numpy as np

from followme.core.laser.scan import ScanPoints

FEATURE_NAMES = ("points", "std", "median_deviation", "width", "length", "linearity", "circularity",
                 "radius", "boundary_length", "boundary_regularity", "mean_curvature",
                 "mean_angle_difference", "inscribed_angle", "inscribed_angle_std", "distance",
                 "distance_per_point", "occluded_before", "occluded_after", "nearest_cluster")
#: m, the radius given to (nearly) straight clusters
MAX_RADIUS = 10.0
#: m, the cap of nearest_cluster (and its value when there is no other cluster)
MAX_GAP = 3.0


def _angles_at(mid: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The counter-clockwise angle in [0, 2 pi) at ``mid`` from the ray to ``b`` to the ray
    to ``a``."""
    u, v = a - mid, b - mid
    angle = np.arctan2(v[:, 0] * u[:, 1] - v[:, 1] * u[:, 0], (u * v).sum(axis=1))
    return np.where(angle < 0.0, angle + 2.0 * math.pi, angle)


def cluster_features(xy: np.ndarray, before: float = math.nan, after: float = math.nan,
                     nearest: float = math.inf) -> np.ndarray:
    """The :data:`FEATURE_NAMES` of one cluster: ``xy`` (k >= 3, 2) points in beam order (m, scan
    frame); ``before`` / ``after``: the range of the beam just before the first / after the last
    point (NaN when that beam returned nothing or is outside the scan); ``nearest``: m to the
    nearest other candidate cluster's mean (inf: none)."""
    xy = np.asarray(xy, dtype=np.float64)
    k = len(xy)
    if xy.ndim != 2 or xy.shape[1] != 2 or k < 3:
        raise ValueError(f"xy must be (k >= 3, 2) points, got shape {xy.shape}")
    mean = xy.mean(axis=0)
    centred = xy - mean
    median = np.median(xy, axis=0)
    std = math.sqrt((centred ** 2).sum() / (k - 1))
    median_deviation = float(np.linalg.norm(xy - median, axis=1).mean())
    width = float(np.linalg.norm(xy[-1] - xy[0]))
    # principal axes: the first is the line of best fit
    _, singular, axes = np.linalg.svd(centred, full_matrices=False)
    along = centred @ axes[0]
    length = float(along.max() - along.min())
    linearity = float(singular[1] ** 2) if singular.size > 1 else 0.0
    # algebraic least-squares circle: x^2 + y^2 = 2 a x + 2 b y + c
    design = np.column_stack([2.0 * centred, np.ones(k)])
    target = (centred ** 2).sum(axis=1)
    (a, b, c), _, rank, _ = np.linalg.lstsq(design, target, rcond=None)
    radius_sq = c + a * a + b * b
    if rank == 3 and radius_sq > 0.0 and math.sqrt(radius_sq) < MAX_RADIUS:
        radius, centre = math.sqrt(radius_sq), np.array([a, b])
    else:   # straight: a circle of MAX_RADIUS tangent at the centroid, on the scanner's side
        normal = axes[1] if singular.size > 1 else np.array([0.0, 1.0])
        if normal @ mean > 0.0:
            normal = -normal
        radius, centre = MAX_RADIUS, normal * MAX_RADIUS
    circularity = float(((np.linalg.norm(centred - centre, axis=1) - radius) ** 2).sum())
    gaps = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    boundary_length = float(gaps.sum())
    boundary_regularity = float(gaps.std(ddof=1)) if gaps.size > 1 else 0.0
    left, mid, right = xy[2:], xy[1:-1], xy[:-2]
    turning = _angles_at(mid, left, right)
    side_lr = np.linalg.norm(left - right, axis=1)
    cross = (left - mid)[:, 0] * (right - mid)[:, 1] - (left - mid)[:, 1] * (right - mid)[:, 0]
    denominator = gaps[1:] * gaps[:-1] * side_lr
    with np.errstate(divide="ignore", invalid="ignore"):
        curvature = np.where(denominator > 0.0, 2.0 * np.abs(cross) / denominator, 0.0)
    signed = np.where(turning > math.pi, -curvature, curvature)
    mean_curvature = float(signed.sum() / k)
    mean_angle_difference = float(turning.sum() / k)
    inscribed = _angles_at(xy[1:-1], np.repeat(xy[:1], k - 2, axis=0),
                           np.repeat(xy[-1:], k - 2, axis=0))
    inscribed_angle = float(inscribed.sum() / k)
    inscribed_angle_std = float(inscribed.std(ddof=1)) if inscribed.size > 1 else 0.0
    distance = float(np.linalg.norm(median))
    first_range, last_range = float(np.linalg.norm(xy[0])), float(np.linalg.norm(xy[-1]))
    occluded_before = float(math.isfinite(before) and before < first_range)
    occluded_after = float(math.isfinite(after) and after < last_range)
    return np.array([k, std, median_deviation, width, length, linearity, circularity, radius,
                     boundary_length, boundary_regularity, mean_curvature, mean_angle_difference,
                     inscribed_angle, inscribed_angle_std, distance, distance / k, occluded_before,
                     occluded_after, min(float(nearest), MAX_GAP)])


def scan_features(points: ScanPoints, clusters: Sequence[np.ndarray],
                  ranges: np.ndarray) -> np.ndarray:
    """(len(clusters), len(FEATURE_NAMES)) features of ``clusters`` (indices into ``points``: every
    candidate cluster of the scan, nearest_cluster is taken among them) of a scan whose raw
    ``ranges`` give the neighbouring beams (invalid ones count as no return)."""
    valid = np.zeros(points.beams, dtype=bool)
    valid[points.index] = True
    rows = np.zeros((len(clusters), len(FEATURE_NAMES)))
    nearest = np.full(len(clusters), np.inf)
    if len(clusters) > 1:
        means = np.array([points.xy[c].mean(axis=0) for c in clusters])
        gaps = np.linalg.norm(means[:, None] - means[None], axis=2)
        np.fill_diagonal(gaps, np.inf)
        nearest = gaps.min(axis=1)
    for row, cluster in enumerate(clusters):
        first, last = int(points.index[cluster[0]]), int(points.index[cluster[-1]])
        before = float(ranges[first - 1]) if first > 0 and valid[first - 1] else math.nan
        after = float(ranges[last + 1]) if last + 1 < points.beams and valid[last + 1] else math.nan
        rows[row] = cluster_features(points.xy[cluster], before, after, float(nearest[row]))
    return rows
