"""The scanner's motion estimated from the scans themselves, for bags recorded without tf.

``evaluate_leg_tracking --scan-odometry`` tracks in the frame of the first scan with these poses
where a bag has no /tf (leg_tracker's empty-room bag was recorded while its robot drove, with no
odometry): each scan is aligned to a key scan by point-to-point ICP (scipy's k-d tree for the
nearest points, the 2-d Kabsch fit of the pairs in closed form; pairs farther than
``max_pair`` m left out), starting from the previous motion; the key scan is replaced when the
scanner has moved ``key_distance`` m or turned ``key_turn`` rad from it, so the drift grows per key
scan, not per scan. Offline evaluation only: laser_node takes the robot's odometry from tf.
"""
import math
from typing import List, Sequence

import numpy as np
from scipy.spatial import cKDTree

from followme.core.laser.scan import Scan
from followme.core.laser.tracker import Transform2D, to_frame


def compose(a: Transform2D, b: Transform2D) -> Transform2D:
    """The pose ``b`` (given in the frame of pose ``a``) in the frame ``a`` is given in."""
    x, y = to_frame([[b[0], b[1]]], a)[0]
    yaw = math.atan2(math.sin(a[2] + b[2]), math.cos(a[2] + b[2]))
    return float(x), float(y), yaw


def relative(a: Transform2D, b: Transform2D) -> Transform2D:
    """The pose ``b`` in the frame of pose ``a`` (both in one frame)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    dx, dy = b[0] - a[0], b[1] - a[1]
    yaw = b[2] - a[2]
    return c * dx + s * dy, -s * dx + c * dy, math.atan2(math.sin(yaw), math.cos(yaw))


def align(source: np.ndarray, target_tree: cKDTree, target: np.ndarray, guess: Transform2D,
          max_pair: float = 0.3, iterations: int = 30) -> Transform2D:
    """The pose (x, y, yaw) of the ``source`` points' frame in the ``target`` points' frame that
    lays the first on the second (point-to-point ICP from ``guess``); ``guess`` when fewer than
    10 pairs are found."""
    pose = tuple(float(v) for v in guess)
    for _ in range(iterations):
        moved = to_frame(source, pose)
        gap, index = target_tree.query(moved, distance_upper_bound=max_pair)
        pairs = np.isfinite(gap)
        if pairs.sum() < 10:
            return pose
        a, b = moved[pairs], target[index[pairs]]
        ca, cb = a.mean(axis=0), b.mean(axis=0)
        da, db = a - ca, b - cb                 # the rigid fit in 2-d (Kabsch): its angle
        turn = math.atan2(float(np.sum(da[:, 0] * db[:, 1] - da[:, 1] * db[:, 0])),
                          float(np.sum(da * db)))
        c, s = math.cos(turn), math.sin(turn)
        shift = cb - np.array([[c, -s], [s, c]]) @ ca
        step = (float(shift[0]), float(shift[1]), turn)
        pose = compose(step, pose)
        if math.hypot(step[0], step[1]) < 1e-4 and abs(turn) < 1e-5:
            break
    return pose


def scan_poses(scans: Sequence[Scan], max_range: float = 8.0, key_distance: float = 0.3,
               key_turn: float = 0.15, max_pair: float = 0.3) -> List[Transform2D]:
    """Each scan's pose (x, y, yaw) in the frame of the first scan (see the module doc)."""
    poses: List[Transform2D] = []
    key_points = key_tree = None
    key_pose = (0.0, 0.0, 0.0)
    last_motion = (0.0, 0.0, 0.0)
    for scan in scans:
        points = scan.points(max_range).xy
        if key_tree is None:
            key_points, key_tree = points, cKDTree(points)
            poses.append(key_pose)
            continue
        guess = compose(relative(key_pose, poses[-1]), last_motion)
        in_key = align(points, key_tree, key_points, guess, max_pair)
        pose = compose(key_pose, in_key)
        last_motion = relative(poses[-1], pose)
        poses.append(pose)
        if math.hypot(in_key[0], in_key[1]) > key_distance or abs(in_key[2]) > key_turn:
            key_points, key_tree, key_pose = points, cKDTree(points), pose
    return poses
