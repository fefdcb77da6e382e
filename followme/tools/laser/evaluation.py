"""``scripts/evaluate_leg_tracking``: the laser people tracker run on a recorded bag, scored.

Every scan of ``--scan-topic`` goes through :class:`~followme.core.laser.tracker.LaserPeople`
(stamps from the scans' headers, or bag time where headers are not increasing) in a fixed frame
when the bag has one (``--fixed-frame``, default auto: odom, map or world from the bag's /tf and
/tf_static, looked up at each scan's stamp, as laser_node does with tf2; a scan whose transform is
missing is skipped and counted in ``tf_skipped_scans``), else, with ``--scan-odometry``, in the
first scan's frame with poses estimated by scan matching (``frame`` "scan_odometry",
:mod:`followme.tools.laser.scan_odometry`), else in the scan's frame. Ground truth
(``--gt-topic``, any message type, see :mod:`followme.tools.laser.bags`) in the scan's frame (or
no header frame) is moved with the scan, in another frame through the bag's tf; each message is
matched to the scan nearest in bag time; per scan, gt positions and confirmed tracks are paired
one-to-one (Hungarian, on distance) within ``MATCH_DISTANCE`` m. Scores:

* ``matched_fraction``: matched gt positions / gt positions; ``mean_error_m``: their mean distance;
* ``detection_recall``: the same pairing with the scan's person candidates (the detector and leg
  pairing alone, before tracking): a miss here is the classifier's, a miss only in
  ``matched_fraction`` the tracker's;
* ``false_tracks_per_scan``: confirmed tracks farther than ``FALSE_DISTANCE`` m from every gt
  position of their scan, per scan with gt; only with ``--gt-complete`` (the gt covers everyone),
  else null;
* ``tracks_per_scan``: confirmed tracks per scan (the number to look at without gt: in an empty
  room every track is false); ``confirmed_tracks``: distinct confirmed track ids (without gt, a
  measure of fragmentation);
* ``by_range``: per band of distance from the scanner (``RANGE_BANDS``: "0-3", "3-5", "5-8" m) the
  gt count, matched fraction, detection recall, false tracks and tracks per scan;
* ``frame``: the tracking frame (null: the scan's); ``hz``: scans per second of the detector +
  tracker alone (bag reading excluded).

``--static-time S`` leaves out confirmed tracks that stood still (within 0.3 m) from their start for
at least S s (laser_node's static filter, :class:`~followme.core.laser.static_filter.StaticTracks`).

``--gt-merge D`` first merges the gt positions of one scan closer than D m into their mean (leg
labels -> one position per person).
"""
import argparse
import json
import math
import sys
import time
from typing import List, Optional

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.sparse.csgraph import connected_components

from followme.core.laser.classifier import LegClassifier
from followme.core.laser.detector import DetectorParams, LegDetector
from followme.core.laser.local_map import LocalMap
from followme.core.laser.static_filter import StaticTracks
from followme.core.laser.tracker import (
    LaserPeople,
    LaserPeopleTracker,
    LaserTrackerParams,
    Transform2D,
    to_frame,
)
from followme.package_data import share_path
from followme.tools.laser.bags import GroundTruth, pose_2d, read_scans, read_transforms
from followme.tools.laser.scan_odometry import scan_poses

DEFAULT_MODEL = share_path("data", "laser", "leg_detector.onnx")
MATCH_DISTANCE = 0.3
FALSE_DISTANCE = 1.0
RANGE_BANDS = ((0.0, 3.0), (3.0, 5.0), (5.0, 8.0))    # m from the scanner
AUTO_FRAMES = ("odom", "map", "world")
SCAN_ODOMETRY = "scan_odometry"    # the frame of the first scan, poses by scan matching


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


def tracking_frame(buffer, requested: str, scan_frame: str, stamps) -> Optional[str]:
    """The frame to track in: ``requested`` ("auto": the first of AUTO_FRAMES that the bag's tf
    links to the scan's frame; "none" / "": the scan's frame, None); ValueError when a named frame
    is not linked to the scan's frame at any of ``stamps``."""
    if requested in ("", "none") or (requested == "auto" and buffer is None):
        return None
    names = AUTO_FRAMES if requested == "auto" else (requested,)
    probes = [float(stamps[k]) for k in np.linspace(0, len(stamps) - 1, 5).astype(int)]
    for name in names:
        if buffer is not None and any(pose_2d(buffer, name, scan_frame, t) for t in probes):
            return name
    if requested == "auto":
        return None
    raise ValueError(f"the bag's tf does not link '{scan_frame}' to --fixed-frame '{requested}'")


def truth_in_frame(truth: List[GroundTruth], scan_frame: str, frame: Optional[str],
                   scan_pose: Transform2D, buffer, stamp: float) -> Optional[np.ndarray]:
    """The positions (n, 2) of one scan's gt messages in the tracking frame (``frame``, None: the
    scan's, whose pose there is ``scan_pose``); None when a message's frame cannot be looked up."""
    moved = []
    for message in truth:
        if message.frame in ("", scan_frame):
            moved.append(to_frame(message.positions, scan_pose if frame else None))
        elif message.frame == (frame or scan_frame):
            moved.append(message.positions)
        else:
            pose = (pose_2d(buffer, frame or scan_frame, message.frame, message.stamp or stamp)
                    if buffer is not None else None)
            if pose is None:
                return None
            moved.append(to_frame(message.positions, pose))
    return np.concatenate(moved).reshape(-1, 2) if moved else np.zeros((0, 2))


def pair(truth: np.ndarray, found: np.ndarray):
    """(matched truth indices, their distances) of a one-to-one pairing of ``truth`` and
    ``found`` (Hungarian) within MATCH_DISTANCE."""
    if not len(truth) or not len(found):
        return np.zeros(0, dtype=int), np.zeros(0)
    gaps = np.linalg.norm(truth[:, None] - found[None], axis=2)
    rows, cols = linear_sum_assignment(np.where(gaps <= MATCH_DISTANCE, gaps, 1e6))
    good = gaps[rows, cols] <= MATCH_DISTANCE
    return rows[good], gaps[rows, cols][good]


def band_of(distances: np.ndarray) -> np.ndarray:
    """The index into RANGE_BANDS of each distance (-1: beyond them)."""
    out = np.full(len(distances), -1)
    for k, (low, high) in enumerate(RANGE_BANDS):
        out[(distances >= low) & (distances < high)] = k
    return out


def evaluate(path: str, scan_topic: str, gt_topic: str = None, model: str = DEFAULT_MODEL,
             gt_merge: float = 0.0, gt_complete: bool = False,
             detector_params: DetectorParams = None, tracker: LaserPeopleTracker = None,
             static_time: float = 0.0, fixed_frame: str = "auto",
             scan_odometry: bool = False, local_map: bool = False) -> dict:
    """The scores of the module doc for one bag."""
    data = read_scans(path, scan_topic, gt_topic)
    people = LaserPeople(LegDetector(LegClassifier.load(model), detector_params), tracker,
                         local_map=LocalMap() if local_map else None)
    stamps = stamps_of(data.scans, data.bag_times)
    buffer = read_transforms(path) if fixed_frame not in ("", "none") else None
    header = [s.stamp if s.stamp > 0.0 else t for s, t in zip(data.scans, data.bag_times)]
    scan_frame = data.scans[0].frame_id.lstrip("/") if data.scans else ""
    frame = tracking_frame(buffer, fixed_frame, scan_frame, header) if data.scans else None
    estimated = None
    if scan_odometry and frame is None and data.scans:
        estimated, frame = scan_poses(data.scans), SCAN_ODOMETRY
    static = StaticTracks(static_time) if static_time > 0 else None
    frames, elapsed, confirmed_ids = [], 0.0, set()
    for k, (scan, stamp, tf_stamp, truth) in enumerate(zip(data.scans, stamps, header,
                                                             data.truth)):
        pose = (0.0, 0.0, 0.0) if estimated is None else estimated[k]
        if frame is not None and estimated is None:
            pose = pose_2d(buffer, frame, scan.frame_id.lstrip("/"), tf_stamp)
            if pose is None:
                frames.append(None)
                continue
        if scan.stamp != stamp:
            scan = type(scan)(scan.ranges, scan.angle_min, scan.angle_increment, scan.range_min,
                              scan.range_max, float(stamp), scan.frame_id)
        started = time.perf_counter()
        live = people.update(scan, pose if frame is not None else None)
        still = static.update(live, float(stamp)) if static is not None else {}
        elapsed += time.perf_counter() - started
        kept = [t for t in live if t.confirmed and not still.get(t.track_id)]
        confirmed_ids.update(t.track_id for t in kept)
        candidates = to_frame(np.array([p.position for p in people.detections.people]),
                              pose if frame is not None else None)
        positions = None
        if truth:
            positions = truth_in_frame(truth, scan_frame, frame, pose, buffer, tf_stamp)
            positions = merge_close(positions, gt_merge) if positions is not None else None
        frames.append((np.array([t.position for t in kept]).reshape(-1, 2), candidates,
                       np.array(pose[:2]), positions, bool(truth)))
    return score(frames, len(data.scans), elapsed, gt_complete, frame, len(confirmed_ids))


def score(frames, scans: int, elapsed: float, gt_complete: bool, frame: Optional[str],
          confirmed: int) -> dict:
    """The JSON of the module doc from each scan's (tracks, candidates, scanner position, gt
    positions or None, whether it had a gt message), None for a scan skipped for its tf."""
    bands = len(RANGE_BANDS)
    gt_count, matched, detected = np.zeros(bands + 1), np.zeros(bands + 1), np.zeros(bands + 1)
    false_tracks, tracks_by_band = np.zeros(bands + 1), np.zeros(bands + 1)
    errors, scans_with_gt, used, track_counts = [], 0, 0, []
    for entry in frames:
        if entry is None:
            continue
        found, candidates, scanner, truth, has_gt = entry
        used += 1
        track_counts.append(len(found))
        track_band = band_of(np.linalg.norm(found - scanner, axis=1))
        np.add.at(tracks_by_band, track_band, 1)
        if not has_gt or truth is None:
            continue
        scans_with_gt += 1
        gt_band = band_of(np.linalg.norm(truth - scanner, axis=1))
        np.add.at(gt_count, gt_band, 1)
        rows, gaps = pair(truth, found)
        np.add.at(matched, gt_band[rows], 1)
        errors.extend(gaps.tolist())
        np.add.at(detected, gt_band[pair(truth, candidates)[0]], 1)
        if len(truth):
            far = np.linalg.norm(truth[:, None] - found[None], axis=2).min(axis=0) > FALSE_DISTANCE
        else:
            far = np.ones(len(found), dtype=bool)
        np.add.at(false_tracks, track_band[far], 1)
    total = int(gt_count.sum())
    result = {"scans": scans, "gt": total,
              "matched_fraction": float(matched.sum() / total) if total else None,
              "mean_error_m": float(np.mean(errors)) if errors else None,
              "false_tracks_per_scan": (float(false_tracks.sum() / scans_with_gt)
                                        if gt_complete and scans_with_gt else None),
              "hz": used / elapsed if elapsed > 0 else None,
              "tracks_per_scan": float(np.mean(track_counts)) if track_counts else None,
              "detection_recall": float(detected.sum() / total) if total else None,
              "frame": frame, "tf_skipped_scans": scans - used, "confirmed_tracks": confirmed,
              "by_range": {}}
    for k, (low, high) in enumerate(RANGE_BANDS):
        n = int(gt_count[k])
        result["by_range"][f"{low:g}-{high:g}"] = {
            "gt": n, "matched_fraction": float(matched[k] / n) if n else None,
            "detection_recall": float(detected[k] / n) if n else None,
            "false_tracks_per_scan": (float(false_tracks[k] / scans_with_gt)
                                      if gt_complete and scans_with_gt else None),
            "tracks_per_scan": float(tracks_by_band[k] / used) if used else None}
    return result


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
    parser.add_argument("--min-range", type=float, default=DetectorParams().min_range,
                        help="m, clusters nearer the scanner are never legs (the robot itself)")
    parser.add_argument("--birth-confidence", type=float,
                        default=LaserTrackerParams().birth_confidence,
                        help="least candidate confidence that starts a track")
    births = parser.add_mutually_exclusive_group()
    births.add_argument("--weak-births", action="store_true", default=None,
                        help="every candidate starts a tentative track, confirmed by a match of "
                             "--birth-confidence (default: the tracker's weak_births)")
    births.add_argument("--no-weak-births", dest="weak_births", action="store_false",
                        help="only candidates of --birth-confidence start tracks")
    parser.add_argument("--min-hits", type=int, default=LaserTrackerParams().min_hits,
                        help="scans matched before a track is confirmed")
    parser.add_argument("--fixed-frame", default="auto", metavar="FRAME",
                        help="track in FRAME, the scans moved there with the bag's /tf at their "
                             "stamps (auto: odom, map or world when the bag's tf has one; none: "
                             "the scan's frame)")
    parser.add_argument("--scan-odometry", action="store_true",
                        help="a bag without tf: track in the first scan's frame, the scanner's "
                             "motion estimated by scan matching (followme.tools.laser."
                             "scan_odometry)")
    parser.add_argument("--local-map", action="store_true",
                        help="candidates on static cells of a local occupancy grid only continue "
                             "tracks (followme.core.laser.local_map)")
    parser.add_argument("--static-time", type=float, default=0.0, metavar="S",
                        help="leave out tracks standing still from their start for S s "
                             "(0: keep all)")
    args = parser.parse_args(argv)
    try:
        result = evaluate(args.bag, args.scan_topic, args.gt_topic, args.model, args.gt_merge,
                          args.gt_complete, DetectorParams(leg_threshold=args.leg_threshold,
                                                         min_range=args.min_range),
                          LaserPeopleTracker(birth_confidence=args.birth_confidence,
                                             min_hits=args.min_hits,
                                             weak_births=(LaserTrackerParams().weak_births
                                                          if args.weak_births is None
                                                          else args.weak_births)),
                          static_time=args.static_time, fixed_frame=args.fixed_frame,
                          scan_odometry=args.scan_odometry, local_map=args.local_map)
    except (OSError, ValueError) as exc:
        print(f"evaluate_leg_tracking: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(result))
    else:
        bands = result.pop("by_range")
        print("\n".join(_text(k, v) for k, v in result.items()))
        for band, values in bands.items():
            print(f"{band} m: " + ", ".join(_text(k, v) for k, v in values.items()))
    return 0
