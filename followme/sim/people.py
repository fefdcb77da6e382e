"""Scripted people: where a walker is at time t, and the 3D body it shows the camera.

:class:`Walker` follows a :class:`~followme.sim.scenario.PersonSpec`: it stands at the first
waypoint until ``start_time``, walks each segment at its speed, waits at waypoints that ask for it
and stays at the last one. Its heading is the walking direction (the last one while standing; the
spec's ``yaw`` before it first moves). :func:`body` builds the person from primitives: two legs
that swing with the distance walked, an elliptic torso, arms, neck and a head with hair; while a
gesture is shown the right forearm is raised with the hand beside the shoulder, and that hand's
3D point is returned for the landmark publisher.
"""
import math
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from followme.sim.conditions import GestureTimeline
from followme.sim.render import Cylinder, Sphere, head_material
from followme.sim.scenario import Material

STRIDE = 1.3            # m walked per full leg cycle
BODY_RADIUS = 0.25      # m: a person's footprint for collisions and planning


@dataclass(frozen=True)
class PersonState:
    """A person at one instant: position, heading, walking phase and the gesture shown (or None)."""

    x: float
    y: float
    yaw: float
    moving: bool
    distance: float
    gesture: Optional[str]


class Walker:
    """The scripted motion of one person; its gestures come from ``timeline`` (a
    :class:`~followme.sim.conditions.GestureTimeline`; by default one of the spec's gestures, which
    shows the timed ones and waits for conditions nobody reports)."""

    def __init__(self, spec, timeline=None):
        self.spec = spec
        self.timeline = GestureTimeline(spec.gestures) if timeline is None else timeline
        self.segments = []            # (t0, t1, p0, p1, distance walked at t0)
        t, walked = spec.start_time, 0.0
        first_yaw = spec.yaw
        for i in range(len(spec.path) - 1):
            if spec.waits[i] > 0:
                self.segments.append((t, t + spec.waits[i], spec.path[i], spec.path[i], walked))
                t += spec.waits[i]
            p0, p1 = np.asarray(spec.path[i]), np.asarray(spec.path[i + 1])
            length = float(np.linalg.norm(p1 - p0))
            if length > 0:
                if first_yaw is None:
                    first_yaw = math.atan2(p1[1] - p0[1], p1[0] - p0[0])
                self.segments.append((t, t + length / spec.speeds[i], spec.path[i],
                                      spec.path[i + 1], walked))
                t += length / spec.speeds[i]
                walked += length
        self.end_time = t
        self.first_yaw = 0.0 if first_yaw is None else first_yaw

    def state(self, t):
        """The :class:`PersonState` at time ``t`` (seconds of simulated time)."""
        gesture = self.timeline.gesture_at(t)
        x, y = self.spec.path[0]
        yaw, moving, walked = self.first_yaw, False, 0.0
        for t0, t1, p0, p1, d0 in self.segments:
            if t < t0:
                break
            length = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
            if length > 0:
                yaw = math.atan2(p1[1] - p0[1], p1[0] - p0[0])
            fraction = min(1.0, (t - t0) / (t1 - t0))
            x, y = p0[0] + fraction * (p1[0] - p0[0]), p0[1] + fraction * (p1[1] - p0[1])
            walked = d0 + fraction * length
            moving = length > 0 and t < t1
        return PersonState(float(x), float(y), float(yaw), moving, walked, gesture)


def _local(state, forward, left):
    c, s = math.cos(state.yaw), math.sin(state.yaw)
    return (state.x + c * forward - s * left, state.y + s * forward + c * left)


def body(spec, state, instance):
    """(primitives, hand point or None) of person ``spec`` in ``state``,
    all with id ``instance``."""
    k = spec.height / 1.75
    clothes = spec.clothing
    skin = Material(clothes.skin)
    swing = 0.12 * k * math.sin(2 * math.pi * state.distance / STRIDE) if state.moving else 0.0
    parts = []

    def cylinder(forward, left, radius, z0, z1, material, a=None):
        parts.append(Cylinder(_local(state, forward, left), state.yaw, a or radius, radius,
                              z0 * k, z1 * k, material, instance))

    for side in (1, -1):                                      # legs, left then right
        cylinder(side * swing, side * 0.095 * k, 0.07 * k, 0.0, 0.86, clothes.pants)
    cylinder(0.0, 0.0, 0.19 * k, 0.84, 1.44, clothes.shirt, a=0.12 * k)     # torso
    cylinder(0.0, 0.0, 0.05 * k, 1.42, 1.52, skin)                          # neck
    hand = None
    cylinder(-0.6 * swing, 0.245 * k, 0.045 * k, 0.86, 1.42, clothes.shirt)  # left arm
    cylinder(-0.6 * swing, 0.245 * k, 0.04 * k, 0.74, 0.86, skin)
    if state.gesture is None:
        cylinder(0.6 * swing, -0.245 * k, 0.045 * k, 0.86, 1.42, clothes.shirt)
        cylinder(0.6 * swing, -0.245 * k, 0.04 * k, 0.74, 0.86, skin)
    else:                                                      # right forearm up, palm to the front
        cylinder(0.0, -0.245 * k, 0.045 * k, 1.16, 1.42, clothes.shirt)
        cylinder(0.16 * k, -0.27 * k, 0.045 * k, 1.16, 1.52, clothes.shirt)
        hx, hy = _local(state, 0.18 * k, -0.27 * k)
        hand = (hx, hy, 1.60 * k)
        parts.append(Sphere(hand, 0.065 * k, skin, state.yaw, instance))
    head = (state.x, state.y, 1.635 * k)
    parts.append(Sphere(head, 0.11 * k, head_material(clothes.skin, clothes.hair), state.yaw,
                        instance))
    return parts, hand


def hand_wrist(spec, hand) -> Tuple[float, float, float]:
    """The wrist below a raised hand's centre (where MediaPipe's landmark 0 sits)."""
    return (hand[0], hand[1], hand[2] - 0.06 * spec.height / 1.75)
