"""Scenario files: the YAML that drives the simulator, loaded into validated dataclasses.

A scenario names the map (size, walls, boxes), the robot (start pose, radius, limits) and the
people (body, clothing, scripted path, scripted gestures). Every error is a ValueError that names
the offending field by its path in the file, e.g. ``people[1].path[2]``. Format (metres, radians,
seconds of simulated time, colours as [r, g, b] 0-255)::

    name: follow_l
    duration: 60.0                   # how long the scenario lasts (tests and the demo stop there)
    map:
      size: [12.0, 9.0]              # x, y extent of the map
      origin: [-1.0, -4.5]           # map-frame position of the map's lower-left corner
      resolution: 0.05               # occupancy grid cell size
      border: true                   # walls all around the map
      wall_height: 2.5
      walls: [{from: [4, -1], to: [4, 2], thickness: 0.1, color: [200, 200, 190]}]
      boxes: [{center: [2, 1], size: [0.6, 0.4], yaw: 0.0, height: 0.8, color: [140, 90, 50]}]
    # robot also takes laser: {...} (followme.sim.laser_spec)
    robot: {pose: [0, 0, 0], radius: 0.25, v_max: 0.5, w_max: 1.5}
    people:
      - name: target
        target: true                 # exactly one person is the target
        height: 1.75
        yaw: 3.14                    # heading while standing before the first move
        start_time: 5.0              # leaves the first waypoint at t = 5 s
        speed: 0.5                   # one speed, or one per path segment
        path: [[2, 0], [6, 0, 1.0], [6, 3]]   # waypoints; a third value waits there (s)
        clothing:
          shirt: {color: [200, 30, 30], pattern: hstripes, color2: [240, 240, 240], scale: 0.1}
          pants: {color: [30, 40, 120]}
          skin: [224, 172, 135]
          hair: [50, 30, 20]
        gestures:                    # in list order, never overlapping
          - {t: 7.0, after: calibrated, delay: 1.0, gesture: follow, duration: 2.0}
          - {t: 19.5, gesture: wait}
        appearance_changes:          # optional: the clothing changes over [t, t + duration]
          - {t: 20.0, duration: 10.0, clothing: {shirt: {color: [120, 20, 20]}}}
    lighting:                        # optional: the light changes over [t, t + duration]
      - {t: 20.0, duration: 15.0, gain: 0.6, tint: [255, 220, 170]}

Appearance changes (:mod:`followme.sim.appearance`): ``clothing`` names only what changes (any of
shirt, pants, skin, hair; the rest stays as it was); during ``duration`` (s, 0 = at once) colours
blend linearly from the previous clothing, a new pattern or scale shows from halfway. Lighting:
every rendered colour is scaled per channel by ``gain * tint / 255`` (1 before the first change),
ramped linearly from the previous value over ``duration``; ``gain`` in (0, 4], ``tint`` the light's
colour (default white). Changes of one list are in time order and must not overlap.

Patterns: ``solid``, ``hstripes``, ``vstripes``, ``checks`` (period ``scale`` m), ``logo`` (a
square of ``color2`` on the chest / front). Gestures: ``follow`` (closed hand), ``wait`` (open
hand), ``other`` (pointer), shown for ``duration`` s (default 1.5) from ``t``, or -- with
``after`` -- ``delay`` s (default 0) after a condition of the closed loop, and not before ``t``
when both are given: ``calibrated``, ``calibration_failed``, ``kill_perception``,
``perception_restarted`` (the scenario director's announcements) or ``state:<S>`` (the follower
entered Steady, Follow, Search or Wait); see :mod:`followme.sim.conditions`. Use ``after`` where a
fixed time would race the pipeline (a calibration that takes longer on a busy machine). Person k
of the list (1-based) has instance id k in the simulator.
"""
import dataclasses
import math
from dataclasses import dataclass, field
from typing import Optional, Tuple

import yaml

from followme.sim.conditions import check_condition
from followme.sim.laser_spec import LaserSpec, parse_laser

PATTERNS = ("solid", "hstripes", "vstripes", "checks", "logo")
GESTURES = ("follow", "wait", "other")


@dataclass(frozen=True)
class Material:
    """A surface colour with an optional second colour drawn in a pattern of period ``scale``."""

    color: Tuple[int, int, int]
    pattern: str = "solid"
    color2: Tuple[int, int, int] = (255, 255, 255)
    scale: float = 0.1


@dataclass(frozen=True)
class Clothing:
    """What a person wears: shirt and pants materials, skin and hair colours."""

    shirt: Material
    pants: Material
    skin: Tuple[int, int, int] = (224, 172, 135)
    hair: Tuple[int, int, int] = (50, 30, 20)


@dataclass(frozen=True)
class AppearanceChange:
    """From ``t`` the person's clothing blends into ``clothing`` (complete) over ``duration`` s."""

    t: float
    duration: float
    clothing: Clothing


@dataclass(frozen=True)
class GestureEvent:
    """The person shows ``gesture`` for ``duration`` seconds from time ``t`` or, with ``after``,
    from ``delay`` s after that condition (:mod:`followme.sim.conditions`), whichever is later."""

    t: float
    gesture: str
    duration: float
    after: Optional[str] = None
    delay: float = 0.0


@dataclass(frozen=True)
class Wall:
    """A straight wall from ``start`` to ``end`` (x, y), ``thickness`` thick."""

    start: Tuple[float, float]
    end: Tuple[float, float]
    thickness: float
    height: float
    material: Material


@dataclass(frozen=True)
class Box:
    """A box standing on the floor: centre (x, y), size (x, y) before rotation by ``yaw``."""

    center: Tuple[float, float]
    size: Tuple[float, float]
    yaw: float
    height: float
    material: Material


@dataclass(frozen=True)
class MapSpec:
    """The static world: its extent, grid resolution, walls and boxes."""

    size: Tuple[float, float]
    origin: Tuple[float, float]
    resolution: float
    walls: Tuple[Wall, ...]
    boxes: Tuple[Box, ...]


@dataclass(frozen=True)
class RobotSpec:
    """The robot's start pose (x, y, yaw), footprint radius, unicycle limits
    and 2D laser scanner."""

    pose: Tuple[float, float, float]
    radius: float
    v_max: float
    w_max: float
    laser: LaserSpec = LaserSpec()


@dataclass(frozen=True)
class PersonSpec:
    """One person: body height, clothing, scripted path and gestures."""

    name: str
    target: bool
    height: float
    yaw: Optional[float]
    start_time: float
    speeds: Tuple[float, ...]          # one per path segment
    path: Tuple[Tuple[float, float], ...]
    waits: Tuple[float, ...]           # one per waypoint
    clothing: Clothing
    gestures: Tuple[GestureEvent, ...] = field(default_factory=tuple)
    appearance_changes: Tuple[AppearanceChange, ...] = field(default_factory=tuple)


@dataclass(frozen=True)
class LightingChange:
    """From ``t`` the light blends into per-channel factor ``gain * tint / 255`` over
    ``duration`` s."""

    t: float
    duration: float
    gain: float
    tint: Tuple[int, int, int] = (255, 255, 255)


@dataclass(frozen=True)
class Scenario:
    """A whole scenario file; ``people[target_index]`` is the target."""

    name: str
    duration: float
    map: MapSpec
    robot: RobotSpec
    people: Tuple[PersonSpec, ...]
    lighting: Tuple[LightingChange, ...] = field(default_factory=tuple)

    @property
    def target_index(self):
        return next(i for i, p in enumerate(self.people) if p.target)


# -- field readers: each names the field it rejects ------------------------------------------------

def _number(value, where, low=-math.inf, high=math.inf, low_open=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{where}: expected a number, got {value!r}")
    if value < low or value > high or (low_open and value == low):
        bound = (f"> {low:g}") if low_open else (f">= {low:g}")
        upper = "" if high == math.inf else f" and <= {high:g}"
        raise ValueError(f"{where}: must be {bound}{upper}, got {value!r}")
    return float(value)


def _vector(value, where, n):
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ValueError(f"{where}: expected a list of {n} numbers, got {value!r}")
    return tuple(_number(v, f"{where}[{i}]") for i, v in enumerate(value))


def _color(value, where):
    rgb = _vector(value, where, 3)
    if any(c < 0 or c > 255 for c in rgb):
        raise ValueError(f"{where}: colour values must be 0..255, got {value!r}")
    return tuple(int(round(c)) for c in rgb)


def _mapping(value, where, allowed, required=()):
    if not isinstance(value, dict):
        raise ValueError(f"{where}: expected a mapping, got {value!r}")
    unknown = sorted(set(value) - set(allowed))
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {unknown} (allowed: {sorted(allowed)})")
    missing = [k for k in required if k not in value]
    if missing:
        raise ValueError(f"{where}: missing field(s) {missing}")
    return value


def _list(value, where):
    if not isinstance(value, list):
        raise ValueError(f"{where}: expected a list, got {value!r}")
    return value


def _material(value, where, default_color=(200, 200, 200)):
    if value is None:
        return Material(default_color)
    spec = _mapping(value, where, ("color", "pattern", "color2", "scale"), ("color",))
    pattern = spec.get("pattern", "solid")
    if pattern not in PATTERNS:
        raise ValueError(f"{where}.pattern: must be one of {list(PATTERNS)}, got {pattern!r}")
    return Material(_color(spec["color"], where + ".color"), pattern,
                    _color(spec.get("color2", [255, 255, 255]), where + ".color2"),
                    _number(spec.get("scale", 0.1), where + ".scale", 0.01))


def _clothing(value, where, base=None):
    """Full clothing, or with ``base`` the changes to it (at least one of its fields)."""
    if base is not None:
        spec = _mapping(value, where, ("shirt", "pants", "skin", "hair"))
        if not spec:
            raise ValueError(f"{where}: names nothing to change (give shirt, pants, skin or hair)")
        changed = {k: _material(spec[k], f"{where}.{k}") for k in ("shirt", "pants") if k in spec}
        changed.update({k: _color(spec[k], f"{where}.{k}") for k in ("skin", "hair") if k in spec})
        return dataclasses.replace(base, **changed)
    spec = _mapping(value, where, ("shirt", "pants", "skin", "hair"), ("shirt", "pants"))
    return Clothing(_material(spec["shirt"], where + ".shirt"),
                    _material(spec["pants"], where + ".pants"),
                    _color(spec.get("skin", [224, 172, 135]), where + ".skin"),
                    _color(spec.get("hair", [50, 30, 20]), where + ".hair"))


def _wall(value, where, default_height):
    spec = _mapping(value, where, ("from", "to", "thickness", "height", "color"), ("from", "to"))
    start, end = _vector(spec["from"], where + ".from", 2), _vector(spec["to"], where + ".to", 2)
    if start == end:
        raise ValueError(f"{where}: from and to are the same point {start}")
    color = spec.get("color")
    return Wall(start, end,
                _number(spec.get("thickness", 0.1), where + ".thickness", 0.0, low_open=True),
                _number(spec.get("height", default_height), where + ".height", 0.0, low_open=True),
                Material(_color(color, where + ".color")) if color is not None
                else Material((205, 200, 190)))


def _box(value, where):
    spec = _mapping(value, where, ("center", "size", "yaw", "height", "color", "pattern", "color2",
                                   "scale"),
                    ("center", "size"))
    size = _vector(spec["size"], where + ".size", 2)
    for i, s in enumerate(size):
        _number(s, f"{where}.size[{i}]", 0.0, low_open=True)
    material = _material({k: spec[k] for k in ("color", "pattern", "color2", "scale") if k in spec}
                         or {"color": [140, 100, 60]}, where)
    return Box(_vector(spec["center"], where + ".center", 2), size,
               _number(spec.get("yaw", 0.0), where + ".yaw"),
               _number(spec.get("height", 0.8), where + ".height", 0.0, low_open=True), material)


def _border_walls(size, origin, height):
    x0, y0 = origin
    x1, y1 = x0 + size[0], y0 + size[1]
    corners = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    material = Material((205, 200, 190))
    return tuple(Wall(corners[i], corners[(i + 1) % 4], 0.1, height, material) for i in range(4))


def _map(value, where):
    spec = _mapping(value, where, ("size", "origin", "resolution", "border", "wall_height", "walls",
                                   "boxes"),
                    ("size", "origin"))
    size = _vector(spec["size"], where + ".size", 2)
    for i, s in enumerate(size):
        _number(s, f"{where}.size[{i}]", 0.5)
    origin = _vector(spec["origin"], where + ".origin", 2)
    resolution = _number(spec.get("resolution", 0.05), where + ".resolution", 0.01, 0.5)
    height = _number(spec.get("wall_height", 2.5), where + ".wall_height", 0.0, low_open=True)
    border = spec.get("border", True)
    if not isinstance(border, bool):
        raise ValueError(f"{where}.border: expected true or false, got {border!r}")
    walls = tuple(_wall(w, f"{where}.walls[{i}]", height)
                  for i, w in enumerate(_list(spec.get("walls", []), where + ".walls")))
    boxes = tuple(_box(b, f"{where}.boxes[{i}]")
                  for i, b in enumerate(_list(spec.get("boxes", []), where + ".boxes")))
    return MapSpec(size, origin, resolution,
                   (_border_walls(size, origin, height) if border else ()) + walls, boxes)


def _robot(value, where):
    spec = _mapping(value, where, ("pose", "radius", "v_max", "w_max", "laser"), ("pose",))
    return RobotSpec(_vector(spec["pose"], where + ".pose", 3),
                     _number(spec.get("radius", 0.25), where + ".radius", 0.05, 1.0),
                     _number(spec.get("v_max", 0.5), where + ".v_max", 0.0, low_open=True),
                     _number(spec.get("w_max", 1.5), where + ".w_max", 0.0, low_open=True),
                     parse_laser(spec.get("laser"), where + ".laser"))


def _gesture(value, where):
    spec = _mapping(value, where, ("t", "gesture", "duration", "after", "delay"), ("gesture",))
    if spec["gesture"] not in GESTURES:
        raise ValueError("{}.gesture: must be one of {}, got {!r}".format(where, list(GESTURES),
                                                                         spec["gesture"]))
    after = spec.get("after")
    if after is None and "t" not in spec:
        raise ValueError(f"{where}: needs a time t, a condition after, or both")
    if after is None and "delay" in spec:
        raise ValueError(f"{where}.delay: only with after (the delay counts from that condition)")
    if after is not None:
        check_condition(after, where + ".after")
    return GestureEvent(_number(spec.get("t", 0.0), where + ".t", 0.0), spec["gesture"],
                        _number(spec.get("duration", 1.5), where + ".duration", 0.0, low_open=True),
                        after, _number(spec.get("delay", 0.0), where + ".delay", 0.0))


def _gestures(items, where):
    """The gestures of one person, in list order; timed ones must not overlap
    the timed one before."""
    out, end = [], -math.inf
    for i, item in enumerate(_list(items, where)):
        w = f"{where}[{i}]"
        gesture = _gesture(item, w)
        if gesture.after is None and gesture.t < end:
            raise ValueError(f"{w}.t: {gesture.t:.3g} s starts before the previous gesture ends "
                             f"({end:.3g} s)")
        end = max(end, gesture.t + gesture.duration)
        out.append(gesture)
    return tuple(out)


def _timed(items, where, make):
    """``make(item, where[i], previous)`` of every item; each starts after the previous ended."""
    out, end = [], -math.inf
    for i, item in enumerate(_list(items, where)):
        w = f"{where}[{i}]"
        change = make(item, w, out[-1] if out else None)
        if change.t < end:
            raise ValueError(f"{w}.t: {change.t:.3g} s starts before the previous change ends "
                             f"({end:.3g} s)")
        end = change.t + change.duration
        out.append(change)
    return tuple(out)


def _appearance_change(clothing):
    def make(value, where, previous):
        spec = _mapping(value, where, ("t", "duration", "clothing"), ("t", "clothing"))
        base = previous.clothing if previous else clothing
        return AppearanceChange(_number(spec["t"], where + ".t", 0.0),
                                _number(spec.get("duration", 0.0), where + ".duration", 0.0),
                                _clothing(spec["clothing"], where + ".clothing", base))
    return make


def _lighting_change(value, where, _previous):
    spec = _mapping(value, where, ("t", "duration", "gain", "tint"), ("t",))
    return LightingChange(_number(spec["t"], where + ".t", 0.0),
                          _number(spec.get("duration", 0.0), where + ".duration", 0.0),
                          _number(spec.get("gain", 1.0), where + ".gain", 0.0, 4.0, low_open=True),
                          _color(spec.get("tint", [255, 255, 255]), where + ".tint"))


def _person(value, where):
    spec = _mapping(value, where, ("name", "target", "height", "yaw", "start_time", "speed", "path",
                                   "clothing", "gestures", "appearance_changes"),
                    ("name", "path", "clothing"))
    name = spec["name"]
    if not isinstance(name, str) or not name:
        raise ValueError(f"{where}.name: expected a non-empty string, got {name!r}")
    target = spec.get("target", False)
    if not isinstance(target, bool):
        raise ValueError(f"{where}.target: expected true or false, got {target!r}")
    points, waits = [], []
    for i, waypoint in enumerate(_list(spec["path"], where + ".path")):
        w = f"{where}.path[{i}]"
        if not isinstance(waypoint, list) or len(waypoint) not in (2, 3):
            raise ValueError(f"{w}: expected [x, y] or [x, y, wait_s], got {waypoint!r}")
        points.append(_vector(waypoint[:2], w, 2))
        waits.append(_number(waypoint[2], w + "[2]", 0.0) if len(waypoint) == 3 else 0.0)
    if not points:
        raise ValueError(f"{where}.path: needs at least one waypoint")
    speed = spec.get("speed", 0.5)
    n_segments = len(points) - 1
    if isinstance(speed, list):
        if len(speed) != n_segments:
            raise ValueError(f"{where}.speed: {len(speed)} speeds given for {n_segments} "
                             "path segments")
        speeds = tuple(_number(s, f"{where}.speed[{i}]", 0.0, low_open=True)
                       for i, s in enumerate(speed))
    else:
        speeds = (_number(speed, where + ".speed", 0.0, low_open=True),) * n_segments
    yaw = spec.get("yaw")
    gestures = _gestures(spec.get("gestures", []), where + ".gestures")
    clothing = _clothing(spec["clothing"], where + ".clothing")
    changes = _timed(spec.get("appearance_changes", []), where + ".appearance_changes",
                     _appearance_change(clothing))
    return PersonSpec(name, target, _number(spec.get("height", 1.75), where + ".height", 1.0, 2.2),
                      None if yaw is None else _number(yaw, where + ".yaw"),
                      _number(spec.get("start_time", 0.0), where + ".start_time", 0.0),
                      speeds, tuple(points), tuple(waits), clothing, gestures, changes)


def parse_scenario(data, source="scenario"):
    """A :class:`Scenario` from parsed YAML ``data``; ValueError naming the bad field otherwise."""
    spec = _mapping(data, source, ("name", "duration", "map", "robot", "people", "lighting"),
                    ("map", "robot", "people"))
    people = tuple(_person(p, f"people[{i}]")
                   for i, p in enumerate(_list(spec["people"], "people")))
    names = [p.name for p in people]
    duplicates = sorted({n for n in names if names.count(n) > 1})
    if duplicates:
        raise ValueError(f"people: names must be unique, repeated: {duplicates}")
    targets = [p.name for p in people if p.target]
    if len(targets) != 1:
        raise ValueError(f"people: exactly one person must have target: true, "
                         f"got {len(targets)} ({targets})")
    return Scenario(str(spec.get("name", source)),
                    _number(spec.get("duration", 60.0), "duration", 0.0, low_open=True),
                    _map(spec["map"], "map"), _robot(spec["robot"], "robot"), people,
                    _timed(spec.get("lighting", []), "lighting", _lighting_change))


def load_scenario(path):
    """Read and validate the scenario YAML at ``path``."""
    try:
        with open(path) as handle:
            data = yaml.safe_load(handle)
    except OSError as exc:
        raise ValueError(f"path: cannot read scenario {path} ({exc.strerror})") from exc
    except yaml.YAMLError as exc:
        raise ValueError(f"path: {path} is not valid YAML ({exc})") from exc
    return parse_scenario(data, source=str(path))
