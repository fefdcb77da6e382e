"""``scripts/evaluate_leg_tracking``: the laser people tracker run on a recorded bag, scored.

Every scan of ``--scan-topic`` goes through :class:`~followme.core.laser.tracker.LaserPeople` (in
the scan's frame, stamps from the scans' headers, or bag time where headers are not increasing).
Ground truth (``--gt-topic``, any message type, see :mod:`followme.tools.laser.bags`): each message
is matched to the scan nearest in bag time; per scan, gt positions and confirmed tracks are paired
one-to-one (Hungarian, on distance) within ``MATCH_DISTANCE`` m. Scores:

* ``matched_fraction``: matched gt positions / gt positions; ``mean_error_m``: their mean distance;
* ``false_tracks_per_scan``: confirmed tracks farther than ``FALSE_DISTANCE`` m from every gt
  position of their scan, per scan with gt; only with ``--gt-complete`` (the gt covers everyone),
  else null;
* ``tracks_per_scan``: confirmed tracks per scan (the number to look at without gt);
* ``hz``: scans per second of the detector + tracker alone (bag reading excluded).

``--static-time S`` leaves out confirmed tracks that stood still (within 0.3 m) from their start for
at least S s (laser_node's static filter, :class:`~followme.core.laser.static_filter.StaticTracks`).

``--gt-merge D`` first merges the gt positions of one message closer than D m into their mean (leg
labels -> one position per person).
"""
import argparse
import json
import math
import sys
import time
from typing import List

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.sparse.csgraph import connected_components

from followme.core.laser.classifier import LegClassifier
from followme.core.laser.detector import DetectorParams, LegDetector
from followme.core.laser.static_filter import StaticTracks
from followme.core.laser.tracker import LaserPeople, LaserPeopleTracker, LaserTrackerParams
from followme.package_data import share_path
from followme.tools.laser.bags import read_scans

DEFAULT_MODEL = share_path("data", "laser", "leg_detector.onnx")
MATCH_DISTANCE = 0.3
FALSE_DISTANCE = 1.0


def merge_close(positions: np.ndarray, distance: float) -> np.ndarray:
    """``positions`` (n, 2) with every group closer than ``distance`` (transitively) replaced
    by its mean."""
    positions = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
    if distance <= 0.0 or len(positions) < 2:
        return positions
    close = np.linalg.norm(positions[:, None] - positions[None], axis=2) < distance
    count, labels = connected_components(close, directed=False)
    return np.array([positions[labels == k].mean(axis=0) for k in range(count)])


def stamps_of(scans, bag_times: np.ndarray) -> np.ndarray:
    """The scans' header stamps when they increase strictly, else their bag times."""
    header = np.array([s.stamp for s in scans])
    if len(header) and header[0] > 0.0 and np.all(np.diff(header) > 0.0):
        return header
    return bag_times


def evaluate(path: str, scan_topic: str, gt_topic: str = None, model: str = DEFAULT_MODEL,
             gt_merge: float = 0.0, gt_complete: bool = False,
             detector_params: DetectorParams = None, tracker: LaserPeopleTracker = None,
             static_time: float = 0.0) -> dict:
    """The scores of the module doc for one bag."""
    data = read_scans(path, scan_topic, gt_topic)
    people = LaserPeople(LegDetector(LegClassifier.load(model), detector_params), tracker)
    stamps = stamps_of(data.scans, data.bag_times)
    tracks: List[np.ndarray] = []
    static = StaticTracks(static_time) if static_time > 0 else None
    started = time.perf_counter()
    for scan, stamp in zip(data.scans, stamps):
        if scan.stamp != stamp:
            scan = type(scan)(scan.ranges, scan.angle_min, scan.angle_increment, scan.range_min,
                              scan.range_max, float(stamp), scan.frame_id)
        live = people.update(scan)
        still = static.update(live, float(stamp)) if static is not None else {}
        confirmed = [t.position for t in live if t.confirmed and not still.get(t.track_id)]
        tracks.append(np.array(confirmed).reshape(-1, 2))
    elapsed = time.perf_counter() - started
    gt_count = matched = 0
    errors, false_tracks, scans_with_gt = [], 0, 0
    for truth, found in zip(data.truth, tracks):
        if not truth:
            continue
        scans_with_gt += 1
        positions = merge_close(np.concatenate([t.positions for t in truth]).reshape(-1, 2),
                                gt_merge)
        gt_count += len(positions)
        if len(positions) and len(found):
            gaps = np.linalg.norm(positions[:, None] - found[None], axis=2)
            rows, cols = linear_sum_assignment(np.where(gaps <= MATCH_DISTANCE, gaps, 1e6))
            good = gaps[rows, cols] <= MATCH_DISTANCE
            matched += int(good.sum())
            errors.extend(gaps[rows, cols][good].tolist())
            false_tracks += int((gaps.min(axis=0) > FALSE_DISTANCE).sum())
        else:
            false_tracks += len(found)
    scans = len(data.scans)
    return {"scans": scans, "gt": gt_count,
            "matched_fraction": matched / gt_count if gt_count else None,
            "mean_error_m": float(np.mean(errors)) if errors else None,
            "false_tracks_per_scan": (false_tracks / scans_with_gt
                                      if gt_complete and scans_with_gt else None),
            "hz": scans / elapsed if elapsed > 0 else None,
            "tracks_per_scan": float(np.mean([len(t) for t in tracks])) if tracks else None}


def _text(name: str, value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return f"{name}: n/a"
    return f"{name}: {value:.3f}" if isinstance(value, float) else f"{name}: {value}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="evaluate_leg_tracking",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("bag")
    parser.add_argument("--scan-topic", required=True)
    parser.add_argument("--gt-topic",
                        help="ground-truth positions (scan frame); omit for a bag without gt")
    parser.add_argument("--json", action="store_true", help="print one JSON line")
    parser.add_argument("--model", default=DEFAULT_MODEL)
    parser.add_argument("--gt-merge", type=float, default=0.0, metavar="D",
                        help="merge gt positions of one message closer than D m "
                             "(leg labels -> people)")
    parser.add_argument("--gt-complete", action="store_true",
                        help="the gt covers everyone: count false tracks")
    parser.add_argument("--leg-threshold", type=float, default=DetectorParams().leg_threshold)
    parser.add_argument("--birth-confidence", type=float,
                        default=LaserTrackerParams().birth_confidence,
                        help="least candidate confidence that starts a track")
    parser.add_argument("--min-hits", type=int, default=LaserTrackerParams().min_hits,
                        help="scans matched before a track is confirmed")
    parser.add_argument("--static-time", type=float, default=0.0, metavar="S",
                        help="leave out tracks standing still from their start for S s "
                             "(0: keep all)")
    args = parser.parse_args(argv)
    try:
        result = evaluate(args.bag, args.scan_topic, args.gt_topic, args.model, args.gt_merge,
                          args.gt_complete, DetectorParams(leg_threshold=args.leg_threshold),
                          LaserPeopleTracker(birth_confidence=args.birth_confidence,
                                             min_hits=args.min_hits),
                          static_time=args.static_time)
    except (OSError, ValueError) as exc:
        print(f"evaluate_leg_tracking: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(result))
    else:
        print("\n".join(_text(k, v) for k, v in result.items()))
    return 0
