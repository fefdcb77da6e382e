"""``scripts/record_laser_sim_bag``: a simulated laser bag with the people's true positions.

Runs a scenario's world (:class:`followme.sim.world.World`, no ROS graph: the same world, scanner
and legs that sim_node publishes, :class:`followme.sim.laser.LaserRenderer`) for its duration and
writes, at the scanner's rate, ``/scan`` (sensor_msgs/LaserScan, frame ``laser``) and
``/people_gt`` (geometry_msgs/PoseArray, the same stamp and frame: the floor position of every
person whose legs at least ``min_beams`` beams hit within ``gt_range`` m (default: the leg
detector's ``max_range``), i.e. everyone the tracker can see; hidden, far and out-of-view people
are left out, so ``evaluate_leg_tracking --gt-complete`` counts false tracks), and the robot's
motion as a real robot's bag has it: ``/tf`` odom -> base_link (the base's true pose, the world's
origin as odom) at each scan's stamp and ``/tf_static`` base_link -> laser (the scanner's mount),
so evaluate_leg_tracking tracks in odom while the gt stays in the moving scan frame.

The robot: with ``--follow`` (default) a simple controller drives it after the target (turn toward
it, keep ``FOLLOW_DISTANCE`` m) so the scans are those of a following robot; ``--no-follow``
leaves it where the scenario starts it. Deterministic: the scanner's seed (``--seed``).
Example::

    scripts/record_laser_sim_bag test/scenarios/distractors.yaml /tmp/distractors_laser.bag
    scripts/evaluate_leg_tracking /tmp/distractors_laser.bag --scan-topic /scan \\
        --gt-topic /people_gt --gt-complete
"""
import argparse
import dataclasses
import math
import sys

import genpy
import numpy as np
import rosbag
from geometry_msgs.msg import Pose, PoseArray, TransformStamped
from sensor_msgs.msg import LaserScan
from tf2_msgs.msg import TFMessage

from followme.core.laser.detector import DetectorParams
from followme.sim.laser import LaserRenderer
from followme.sim.scenario import load_scenario
from followme.sim.world import World

FOLLOW_DISTANCE = 1.3      # m
DT = 0.02                  # s, the world step (sim_node's default)
START = 1.0                # s, the first stamp (0 is ROS's "no stamp")


def follow_command(base, target, v_max, w_max):
    """(v, w) that turns the base (x, y, yaw) toward ``target`` (x, y) and keeps FOLLOW_DISTANCE."""
    x, y, yaw = base
    bearing = math.atan2(target[1] - y, target[0] - x) - yaw
    bearing = math.atan2(math.sin(bearing), math.cos(bearing))
    distance = math.hypot(target[0] - x, target[1] - y)
    w = max(-w_max, min(w_max, 1.5 * bearing))
    v = max(0.0, min(v_max, 0.8 * (distance - FOLLOW_DISTANCE))) if abs(bearing) < 0.6 else 0.0
    return v, w


def to_laser_frame(points, laser_pose):
    """Map points (n, 2) in the frame of the scanner at ``laser_pose`` (x, y, yaw)."""
    x, y, yaw = laser_pose
    c, s = math.cos(yaw), math.sin(yaw)
    rel = np.asarray(points, np.float64).reshape(-1, 2) - (x, y)
    return np.stack([c * rel[:, 0] + s * rel[:, 1], -s * rel[:, 0] + c * rel[:, 1]], axis=1)


def transform(parent, child, pose, stamp) -> TransformStamped:
    """geometry_msgs/TransformStamped of ``child`` at ``pose`` (x, y, yaw) in ``parent``."""
    t = TransformStamped()
    t.header.stamp, t.header.frame_id, t.child_frame_id = stamp, parent, child
    t.transform.translation.x, t.transform.translation.y = float(pose[0]), float(pose[1])
    t.transform.rotation.z, t.transform.rotation.w = math.sin(pose[2] / 2), math.cos(pose[2] / 2)
    return t


def record(scenario_path, out_path, follow=True, seed=None, min_beams=3, duration=None,
           gt_range=DetectorParams.max_range) -> dict:
    """Write the bag of the module doc; returns {scans, gt_positions, duration_s}."""
    scenario = load_scenario(scenario_path)
    spec = (scenario.robot.laser if seed is None
            else dataclasses.replace(scenario.robot.laser, seed=int(seed)))
    world = World(scenario)
    renderer = LaserRenderer(spec, world.static)
    period, next_t, scans, positions = 1.0 / spec.rate, 0.0, 0, 0
    end = scenario.duration if duration is None else float(duration)
    target = scenario.target_index
    with rosbag.Bag(out_path, "w") as bag:
        people = world.people()
        mount = TFMessage([transform("base_link", "laser", renderer.pose((0.0, 0.0, 0.0)),
                                     genpy.Time.from_sec(START))])
        bag.write("/tf_static", mount, genpy.Time.from_sec(START))
        while world.t < end:
            command = (0.0, 0.0)
            if follow:
                command = follow_command(world.base.pose, (people[target].x, people[target].y),
                                         world.base.v_max, world.base.w_max)
            people = world.step(DT, *command)
            if world.t + 1e-9 < next_t:
                continue
            next_t = (math.floor(world.t / period + 1e-9) + 1) * period
            stamp = genpy.Time.from_sec(START + world.t)
            ranges, instance = renderer.cast(world.base.pose, world.primitives(people)[0])
            last = spec.angle_min + spec.angle_increment * (len(ranges) - 1)
            scan = LaserScan(angle_min=spec.angle_min, angle_max=last,
                             angle_increment=spec.angle_increment, scan_time=period,
                             range_min=spec.min_range, range_max=spec.max_range,
                             ranges=ranges.tolist())
            scan.header.stamp, scan.header.frame_id = stamp, "laser"
            hits = np.bincount(np.where(np.isfinite(ranges), instance, 0),
                               minlength=len(people) + 1)
            local = to_laser_frame([(p.x, p.y) for p in people], renderer.pose(world.base.pose))
            seen = [k for k in range(len(people))
                    if hits[k + 1] >= min_beams and np.hypot(*local[k]) <= gt_range]
            local = local[seen]
            gt = PoseArray()
            gt.header.stamp, gt.header.frame_id = stamp, "laser"
            for x, y in local:
                pose = Pose()
                pose.position.x, pose.position.y, pose.orientation.w = float(x), float(y), 1.0
                gt.poses.append(pose)
            bag.write("/tf", TFMessage([transform("odom", "base_link", world.base.pose, stamp)]),
                      stamp)
            bag.write("/scan", scan, stamp)
            bag.write("/people_gt", gt, stamp)
            scans += 1
            positions += len(seen)
    return {"scans": scans, "gt_positions": positions, "duration_s": round(world.t, 2)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="record_laser_sim_bag",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario")
    parser.add_argument("bag")
    parser.add_argument("--no-follow", dest="follow", action="store_false",
                        help="the robot stays where it starts")
    parser.add_argument("--seed", type=int,
                        help="the scanner's noise seed (default: the scenario's)")
    parser.add_argument("--min-beams", type=int, default=3,
                        help="beams on a person's legs to count as seen")
    parser.add_argument("--duration", type=float, help="s (default: the scenario's)")
    parser.add_argument("--gt-range", type=float, default=DetectorParams.max_range,
                        help="m, people farther are left out of the gt (default: the detector's "
                             "max_range)")
    args = parser.parse_args(argv)
    try:
        print(record(args.scenario, args.bag, args.follow, args.seed, args.min_beams,
                     args.duration, args.gt_range))
    except (OSError, ValueError) as exc:
        print(f"record_laser_sim_bag: {exc}", file=sys.stderr)
        return 2
    return 0
