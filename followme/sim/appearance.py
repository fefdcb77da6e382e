"""Appearance over time: a person's clothing changes and the scene's lighting (ROS-free).

Both come from the scenario file (:mod:`followme.sim.scenario`, ``appearance_changes`` per person,
``lighting`` for the scene) as time-ordered, non-overlapping changes that ramp linearly over their
``duration`` from the state before them. :func:`clothing_at` gives what a person wears at time t:
colours blend; a pattern (and its scale) that differs switches halfway, since stripes cannot be
half there; the same pattern's scale blends. :func:`light_at` gives the per-channel factor that
:func:`apply_lighting` multiplies every rendered colour by (1, 1, 1 = the scenario's own colours).
"""
import dataclasses

import numpy as np

from followme.sim.scenario import Clothing, Material

WHITE = np.ones(3)


def _mix(a, b, f):
    return tuple(int(round((1.0 - f) * x + f * y)) for x, y in zip(a, b))


def blend_material(a: Material, b: Material, f: float) -> Material:
    """``a`` at f = 0, ``b`` at f = 1: colours linear; pattern and scale of ``b`` from f >= 0.5
    (the scale blends when the pattern is the same)."""
    f = min(max(float(f), 0.0), 1.0)
    same = a.pattern == b.pattern
    late = f >= 0.5
    return Material(_mix(a.color, b.color, f), b.pattern if late else a.pattern,
                    _mix(a.color2, b.color2, f),
                    (1.0 - f) * a.scale + f * b.scale if same else (b.scale if late else a.scale))


def blend_clothing(a: Clothing, b: Clothing, f: float) -> Clothing:
    """Clothing ``f`` (0..1) of the way from ``a`` to ``b`` (:func:`blend_material` per garment)."""
    f = min(max(float(f), 0.0), 1.0)
    return Clothing(blend_material(a.shirt, b.shirt, f), blend_material(a.pants, b.pants, f),
                    _mix(a.skin, b.skin, f), _mix(a.hair, b.hair, f))


def _progress(change, t):
    """0 before ``change`` starts, 1 once it is complete, linear in between."""
    if t < change.t:
        return 0.0
    if change.duration <= 0.0 or t >= change.t + change.duration:
        return 1.0
    return (t - change.t) / change.duration


def clothing_at(spec, t) -> Clothing:
    """What person ``spec`` (a :class:`~followme.sim.scenario.PersonSpec`) wears at time ``t``."""
    current = spec.clothing
    for change in spec.appearance_changes:
        f = _progress(change, t)
        if f < 1.0:
            return blend_clothing(current, change.clothing, f) if f > 0.0 else current
        current = change.clothing
    return current


def dressed(spec, t):
    """``spec`` with the clothing of time ``t`` (itself when it never changes)."""
    if not spec.appearance_changes:
        return spec
    return dataclasses.replace(spec, clothing=clothing_at(spec, t))


def light_at(lighting, t) -> np.ndarray:
    """Per-channel colour factor (3,) at time ``t`` of a scenario's ``lighting`` changes."""
    current = WHITE
    for change in lighting:
        target = change.gain * np.asarray(change.tint, np.float64) / 255.0
        f = _progress(change, t)
        if f < 1.0:
            return (1.0 - f) * current + f * target
        current = target
    return np.array(current, np.float64)


def apply_lighting(rgb: np.ndarray, factor) -> np.ndarray:
    """``rgb`` (H, W, 3 uint8) with every channel scaled by ``factor`` (3,), clipped to 0..255."""
    factor = np.asarray(factor, np.float64).reshape(3)
    if not np.all(np.isfinite(factor)) or np.any(factor < 0):
        raise ValueError(f"factor must be three finite values >= 0, got {factor!r}")
    if np.allclose(factor, 1.0):
        return rgb
    return np.clip(rgb.astype(np.float32) * factor.astype(np.float32), 0, 255).astype(np.uint8)


def first_change(scenario):
    """When the target's look first changes (its first appearance or the scene's first lighting
    change, s), or None for a scenario without either."""
    starts = [c.t for c in scenario.people[scenario.target_index].appearance_changes]
    starts += [c.t for c in scenario.lighting]
    return min(starts) if starts else None
