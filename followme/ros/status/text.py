"""status_node's ROS-free parts: the status text, the target's track history and prediction, the
camera FOV.

Plain functions and one small class on numbers and strings (no rospy), unit-tested in
test/unit/test_status_text.py; status_node does the subscribing and publishing.
"""
import collections
import math
import re
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

#: perception_node's calibration progress lines on rosout ("calibration  40%: ...")
CALIBRATION_PERCENT = re.compile(r"calibration\s+(\d+)%")
LEVELS = {0: "OK", 1: "WARN", 2: "ERROR", 3: "STALE"}
LINE_MAX = 72           # characters of one "missing" line in the text (rviz draws it large)


def _finite(value) -> bool:
    return value is not None and isinstance(value, (int, float)) and math.isfinite(value)


def identity_line(status) -> str:
    """One line from a followme/TargetStatus (None: none received): seen / d / lambda,
    track identity."""
    if status is None:
        return "identity: no target_status yet (no frame processed)"
    if not status.calibrated:
        return f"identity: NOT CALIBRATED (call calibrate)  persons {status.persons}"
    seen = "SEEN" if status.seen else "not seen"
    d = f"d={status.distance:.2f}" if _finite(status.distance) else "d=?"
    line = f"identity: {seen} {d} lambda={status.threshold:.2f}"
    if status.state and status.state != "paper":
        track = f" T{status.track_id}" if status.track_id >= 0 else ""
        confidence = f" conf {status.confidence:.2f}" if _finite(status.confidence) else ""
        line += f"  {status.state}{track}{confidence}"
    elif _finite(status.distance) and _finite(status.threshold) and status.threshold > 0:
        line += f"  margin {(status.threshold - status.distance) / status.threshold:+.0%}"
    line += f"  persons {status.persons}" + ("" if status.tracking else "  (filter expired)")
    return line


class CalibrationWatch:
    """Calibration progress from perception_node's rosout lines: started, NN%, done or failed."""

    def __init__(self):
        self.text = ""        # "" when no calibration ran yet
        self.running = False

    def on_log(self, message: str) -> bool:
        """Take one rosout line of perception_node; True when it changed the progress."""
        before = self.text
        if "perception_node: calibrating" in message:
            self.running, self.text = True, "calibration: running 0% (the person alone in view)"
        elif "calibration failed" in message or "calibration cancelled" in message:
            self.running, self.text = False, ("calibration: "
                                              + message.split("perception_node: ", 1)[-1][:80])
        elif "perception_node: calibrated on" in message:
            self.running = False
            self.text = "calibration: done, " + message.split("; ", 1)[-1].split(";")[0][:60]
        else:
            match = CALIBRATION_PERCENT.search(message)
            if match and "perception_node" in message:
                self.running, self.text = True, f"calibration: running {int(match.group(1))}%"
        return self.text != before


def problems_from_diagnostics(statuses: Dict[str, Tuple[int, str]], prefix: str = "") -> List[str]:
    """``name: message`` of every status at WARN or worse whose name starts with
    ``prefix``, sorted."""
    out = []
    for name, (level, message) in sorted(statuses.items()):
        if name.startswith(prefix) and level >= 1:
            short = name[len(prefix):] if prefix else name
            out.append(f"{short}: {message} ({LEVELS.get(level, level)})")
    return out


def compose(state: Optional[str], status, gesture: Optional[Tuple[str, float]], calibration: str,
            missing: Sequence[str]) -> str:
    """The multi-line status: follower state, identity, calibration, last gesture, what is missing.

    ``gesture``: (command, seconds ago) or None; ``missing``: one line per missing input or problem.
    """
    lines = [f"FSM: {state}" if state else "FSM: no follower state (follower not running?)",
             identity_line(status)]
    if calibration:
        lines.append(calibration)
    lines.append("gesture: none yet" if gesture is None
                 else f"gesture: {gesture[0]} ({gesture[1]:.0f} s ago)")
    if missing:
        lines.append("MISSING / PROBLEMS:")
        lines.extend("  " + (m if len(m) <= LINE_MAX else m[:LINE_MAX - 3] + "...")
                     for m in missing)
    else:
        lines.append("inputs: all OK")
    return "\n".join(lines)


class TrackHistory:
    """The target's recent map positions (``keep_s`` seconds) and a constant-velocity prediction."""

    def __init__(self, keep_s: float = 20.0, velocity_window_s: float = 1.0):
        self.keep_s, self.velocity_window_s = float(keep_s), float(velocity_window_s)
        self.points = collections.deque()   # (t, x, y)

    def add(self, t: float, x: float, y: float) -> None:
        if self.points and t < self.points[-1][0]:
            self.points.clear()              # the clock went back
        self.points.append((float(t), float(x), float(y)))
        while self.points and self.points[0][0] < t - self.keep_s:
            self.points.popleft()

    def positions(self) -> List[Tuple[float, float]]:
        return [(x, y) for _t, x, y in self.points]

    def velocity(self) -> Optional[Tuple[float, float]]:
        """Least-squares (vx, vy) over the last ``velocity_window_s``, None with too few points."""
        if not self.points:
            return None
        t_end = self.points[-1][0]
        recent = np.array([p for p in self.points if p[0] >= t_end - self.velocity_window_s])
        if len(recent) < 3 or recent[-1, 0] - recent[0, 0] < 0.2:
            return None
        t = recent[:, 0] - recent[:, 0].mean()
        denominator = float(np.dot(t, t))
        return (float(np.dot(t, recent[:, 1]) / denominator),
                float(np.dot(t, recent[:, 2]) / denominator))

    def prediction(self, horizon_s: float) -> List[Tuple[float, float]]:
        """[last position, position ``horizon_s`` later at the estimated velocity];
        [] without one."""
        v = self.velocity()
        if v is None:
            return []
        _t, x, y = self.points[-1]
        return [(x, y), (x + v[0] * horizon_s, y + v[1] * horizon_s)]


def fov_on_floor(base_from_optical: np.ndarray, fx: float, cx: float, width: int,
                 range_m: float) -> List[Tuple[float, float, float]]:
    """The camera's horizontal field of view on the floor of the base frame: a closed wedge
    [apex, left edge end, ..., right edge end, apex] (x, y, 0.02) of ``range_m``, from the pinhole
    ``fx``, ``cx`` and image ``width`` and the 4x4 pose of the optical frame in the base frame."""
    if not (fx > 0 and width > 0 and range_m > 0):
        raise ValueError(f"fov_on_floor needs fx > 0, width > 0, range_m > 0, got {fx!r}, "
                         f"{width!r}, {range_m!r}")
    rotation, origin = base_from_optical[:3, :3], base_from_optical[:3, 3]
    wedge = [(float(origin[0]), float(origin[1]), 0.02)]
    for u in np.linspace(0.0, float(width), 9):
        ray = rotation @ np.array([(u - cx) / fx, 0.0, 1.0])
        planar = ray[:2]
        norm = float(np.hypot(*planar))
        if norm < 1e-6:
            continue                          # looking straight down: no horizontal extent
        end = origin[:2] + planar / norm * range_m
        wedge.append((float(end[0]), float(end[1]), 0.02))
    wedge.append(wedge[0])
    return wedge
