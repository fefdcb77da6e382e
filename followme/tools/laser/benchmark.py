"""``scripts/benchmark_leg_tracking``: how fast the laser people tracker runs, stage by stage.

Runs :class:`~followme.core.laser.tracker.LaserPeople` over the scans of a bag (several passes,
a fresh tracker each) and prints scans per second and the mean milliseconds of its stages:
points + clustering + features, classification, pairing + tracking. Numbers only; nothing asserted.
"""
import argparse
import json
import sys
import time

import numpy as np

from followme.core.laser.classifier import LegClassifier
from followme.core.laser.detector import LegDetector, pair_legs
from followme.core.laser.tracker import LaserPeopleTracker
from followme.tools.laser.bags import read_scans
from followme.tools.laser.evaluation import DEFAULT_MODEL, stamps_of


def run(scans, stamps, detector: LegDetector, passes: int) -> dict:
    """Stage timings (ms per scan) and scans / s over ``passes`` passes of ``scans``."""
    stages = {"clusters_features_ms": 0.0, "classify_ms": 0.0, "pair_track_ms": 0.0}
    legs = people = 0
    started = time.perf_counter()
    for _ in range(passes):
        tracker = LaserPeopleTracker()
        for scan, stamp in zip(scans, stamps):
            t0 = time.perf_counter()
            points, clusters, features, _ = detector.candidates(scan)
            t1 = time.perf_counter()
            probability = detector.classifier.leg_probability(features)
            t2 = time.perf_counter()
            keep = np.flatnonzero(probability >= detector.params.leg_threshold)
            positions = np.array([points.xy[clusters[k]].mean(axis=0) for k in keep]).reshape(-1, 2)
            candidates = pair_legs(positions, probability[keep], detector.params.max_pair_distance)
            tracker.update([c.position for c in candidates], stamp,
                           [c.confidence for c in candidates])
            t3 = time.perf_counter()
            stages["clusters_features_ms"] += t1 - t0
            stages["classify_ms"] += t2 - t1
            stages["pair_track_ms"] += t3 - t2
            legs += len(keep)
            people += len(candidates)
    elapsed = time.perf_counter() - started
    count = passes * len(scans)
    result = {"scans": count, "hz": count / elapsed}
    result.update({k: 1000.0 * v / count for k, v in stages.items()})
    result.update({"legs_per_scan": legs / count, "candidates_per_scan": people / count})
    return result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="benchmark_leg_tracking",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("bag")
    parser.add_argument("--scan-topic", required=True)
    parser.add_argument("--model", default=DEFAULT_MODEL)
    parser.add_argument("--passes", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    try:
        data = read_scans(args.bag, args.scan_topic)
        detector = LegDetector(LegClassifier.load(args.model))
    except (OSError, ValueError) as exc:
        print(f"benchmark_leg_tracking: {exc}", file=sys.stderr)
        return 2
    result = run(data.scans, stamps_of(data.scans, data.bag_times), detector, args.passes)
    print(json.dumps(result) if args.json
          else "\n".join(f"{k}: {v:.3f}" if isinstance(v, float) else f"{k}: {v}"
                         for k, v in result.items()))
    return 0
