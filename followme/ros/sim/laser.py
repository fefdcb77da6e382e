"""SimLaser: the simulator's 2D laser scanner topic (sensor_msgs/LaserScan) and its static tf.

Casts one scan of the world (:class:`followme.sim.laser.LaserRenderer`, the scenario's
``robot.laser``) at the first world step at or after each multiple of ``1 / rate`` s of
simulated time, stamped with the world's time at that step, in the laser frame; base_link ->
laser is a static transform (the scanner is level, ``z`` above the floor).
"""
import math

import rospy
from sensor_msgs.msg import LaserScan

from followme.ros.sim import messages as msgs
from followme.sim.laser import LaserRenderer


def laser_scan(ranges, spec, stamp, frame_id):
    """The LaserScan of ``ranges`` (m, inf = no return) cast by ``spec`` (a LaserSpec)."""
    msg = LaserScan(angle_min=spec.angle_min,
                    angle_max=spec.angle_min + spec.angle_increment * (len(ranges) - 1),
                    angle_increment=spec.angle_increment, time_increment=0.0,
                    scan_time=1.0 / spec.rate,
                    range_min=spec.min_range, range_max=spec.max_range, ranges=ranges.tolist())
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    return msg


class SimLaser:
    """The scan publisher, the next scan's time and the static mount transform."""

    def __init__(self, spec, static, base_frame, laser_frame, topic="scan"):
        self.spec, self.frame_id, self.base_frame = spec, laser_frame, base_frame
        self.renderer = LaserRenderer(spec, static)
        self.period = 1.0 / spec.rate
        self.next_t = 0.0
        self.scans = 0
        self.pub = rospy.Publisher(topic, LaserScan, queue_size=5)

    def mount(self, stamp):
        """The static base_link -> laser TransformStamped."""
        s = self.spec
        return msgs.transform(self.base_frame, self.frame_id, stamp, s.x, s.y, s.z,
                              msgs.yaw_quaternion(s.yaw))

    def step(self, world, people, stamp):
        """Cast and publish a scan when one is due at the world's time; True when one was sent."""
        if world.t + 1e-9 < self.next_t:
            return False
        self.next_t = (math.floor(world.t / self.period + 1e-9) + 1) * self.period
        primitives, _ = world.primitives(people)
        self.pub.publish(laser_scan(self.renderer.ranges(world.base.pose, primitives), self.spec,
                                    stamp, self.frame_id))
        self.scans += 1
        return True
