"""The simulated laser scanner's description: :class:`LaserSpec`, a scenario's ``robot.laser``.

Every field has the issue's default (a 270 deg, 0.33 deg, 10 m, 15 Hz scanner 0.3 m above the
floor at the front of the base, 1 cm range noise); :func:`parse_laser` reads the optional mapping
of a scenario (:mod:`followme.sim.scenario`) and names a bad field. The scans themselves are cast by
:mod:`followme.sim.laser`. Example::

    robot: {pose: [0, 0, 0],
            laser: {fov: 270, resolution: 0.33, max_range: 10, rate: 15, noise: 0.01}}
"""
import math
from dataclasses import dataclass, fields

LASER_KEYS = ("x", "y", "z", "yaw", "fov", "resolution", "min_range", "max_range", "rate", "noise",
              "seed")


@dataclass(frozen=True)
class LaserSpec:
    """The simulated scanner (see the module doc; degrees for ``fov`` and ``resolution``)."""

    x: float = 0.15
    y: float = 0.0
    z: float = 0.3
    yaw: float = 0.0
    fov: float = 270.0
    resolution: float = 0.33
    min_range: float = 0.05
    max_range: float = 10.0
    rate: float = 15.0
    noise: float = 0.01
    seed: int = 0

    @property
    def beams(self) -> int:
        """The number of beams: ``fov / resolution`` + 1."""
        return int(math.floor(self.fov / self.resolution + 1e-9)) + 1

    @property
    def angle_min(self) -> float:
        """rad, the first beam's angle in the laser frame."""
        return -math.radians(self.fov) / 2.0

    @property
    def angle_increment(self) -> float:
        """rad between beams."""
        return math.radians(self.resolution)


def _field(value, where, low=-math.inf, high=math.inf, low_open=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{where}: must be a finite number, got {value!r}")
    if value < low or value > high or (low_open and value <= low):
        raise ValueError(f"{where}: must be in {'(' if low_open else '['}{low}, {high}], "
                         f"got {value!r}")
    return value


def parse_laser(value, where="robot.laser") -> LaserSpec:
    """A :class:`LaserSpec` from a scenario's ``robot.laser`` mapping (None: the defaults);
    ValueError naming the bad field otherwise."""
    if value is None:
        return LaserSpec()
    if not isinstance(value, dict):
        raise ValueError(f"{where}: must be a mapping, got {type(value).__name__}")
    unknown = sorted(set(value) - set(LASER_KEYS))
    if unknown:
        raise ValueError(f"{where}: unknown keys {unknown} (allowed: {list(LASER_KEYS)})")
    limits = {"z": (0.0, 3.0, True), "fov": (0.0, 360.0, True), "resolution": (0.0, 10.0, True),
              "min_range": (0.0, 100.0, False), "max_range": (0.0, 100.0, True),
              "rate": (0.0, 100.0, True),
              "noise": (0.0, 1.0, False), "seed": (0, 2 ** 31 - 1, False)}
    spec = {}
    for f in fields(LaserSpec):
        if f.name in value:
            low, high, low_open = limits.get(f.name, (-math.inf, math.inf, False))
            spec[f.name] = _field(value[f.name], f"{where}.{f.name}", low, high, low_open)
    if "seed" in spec and spec["seed"] != int(spec["seed"]):
        raise ValueError(f"{where}.seed: must be an integer, got {spec['seed']!r}")
    laser = LaserSpec(**{k: (int(v) if k == "seed" else float(v)) for k, v in spec.items()})
    if laser.max_range <= laser.min_range:
        raise ValueError(f"{where}.max_range: must be > min_range ({laser.min_range}), "
                         f"got {laser.max_range!r}")
    return laser
