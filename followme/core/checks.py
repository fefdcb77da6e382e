"""Shared argument checks and angle maths: the one source for range checks and angle wrapping.

Every core module validates its arguments with these, so the messages read the same everywhere
(``"<name> must be ..., got <value>"``, ValueError naming the argument). Pure Python + numpy.
"""
import hashlib
import inspect
import math
from typing import Any, Callable, Dict, Mapping, Optional, Sequence, TypeVar, Union

import numpy as np

FULL_TURN = 2.0 * math.pi

Angle = TypeVar("Angle", float, np.ndarray)


def wrap_angle(angle: Angle) -> Angle:
    """``angle`` (radians; a float or a numpy array) wrapped into [-pi, pi)."""
    if isinstance(angle, np.ndarray):
        return (angle + np.pi) % FULL_TURN - np.pi
    return (angle + math.pi) % FULL_TURN - math.pi


def angle_difference(a: Angle, b: Union[float, np.ndarray]) -> Angle:
    """The signed angle from ``b`` to ``a``, wrapped into [-pi, pi)."""
    return wrap_angle(a - b)


def _is_number(value) -> bool:
    return (isinstance(value, (int, float, np.integer, np.floating))
            and not isinstance(value, (bool, np.bool_)))


def check_number(name: str, value: float, low: Optional[float] = None, high: Optional[float] = None,
                 positive: bool = False) -> float:
    """``value`` as a finite float within [low, high] (and > 0 with ``positive``),
    else ValueError."""
    if not _is_number(value) or not math.isfinite(float(value)):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    value = float(value)
    if positive and not value > 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    if low is not None and value < low or high is not None and value > high:
        raise ValueError(f"{name} must be a number in [{'-inf' if low is None else low}, "
                         f"{'inf' if high is None else high}], got {value!r}")
    return value


def check_positive(name: str, value: float) -> float:
    """``value`` as a finite float > 0, else ValueError naming ``name``."""
    return check_number(name, value, positive=True)


def check_int(name: str, value: int, low: Optional[int] = None, high: Optional[int] = None) -> int:
    """``value`` as an int within [low, high] (a float with an integral value is accepted)."""
    if not _is_number(value) or not math.isfinite(float(value)) or int(value) != value:
        raise ValueError(f"{name} must be an integer, got {value!r}")
    value = int(value)
    if low is not None and value < low or high is not None and value > high:
        raise ValueError(f"{name} must be an integer in [{'-inf' if low is None else low}, "
                         f"{'inf' if high is None else high}], got {value!r}")
    return value


def check_point(name: str, point: Sequence[float], size: int) -> np.ndarray:
    """``point`` as a float array of ``size`` finite numbers, else ValueError naming ``name``.

    Strings and booleans are not numbers here (numpy would turn ``"1"`` into 1.0 and True into 1.0).
    """
    try:
        array = np.asarray(point)
    except (TypeError, ValueError):  # ragged nesting
        raise ValueError(f"{name} must be {size} finite numbers, got {point!r}") from None
    has_bool = not isinstance(point, np.ndarray) and any(
        isinstance(v, (bool, np.bool_)) for v in np.asarray(point, dtype=object).ravel())
    if (array.dtype.kind not in "iuf" or has_bool or array.size != size
            or not np.isfinite(array).all()):
        raise ValueError(f"{name} must be {size} finite numbers, got {point!r}")
    return array.astype(float).reshape(-1)


def check_keywords(name: str, factory: Callable[..., Any],
                   params: Mapping[str, Any]) -> Dict[str, Any]:
    """``params`` as a dict when ``factory(**params)`` would bind; ValueError naming ``name`` and
    the unknown or missing keyword otherwise (a backend's ``*_params`` from a YAML file, say), so
    that a typo is a configuration error rather than a TypeError from deep inside a constructor."""
    if not isinstance(params, Mapping) or not all(isinstance(key, str) for key in params):
        raise ValueError(f"{name} must be a dict of keyword arguments, got {params!r}")
    signature = inspect.signature(factory)
    accepted = [p.name for p in signature.parameters.values()
                if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
    try:
        signature.bind(**params)
    except TypeError as exc:
        unknown = sorted(set(params) - set(accepted))
        if unknown and not any(p.kind == p.VAR_KEYWORD for p in signature.parameters.values()):
            raise ValueError(f"{name}: unknown parameter {', '.join(map(repr, unknown))}; valid: "
                             f"{', '.join(accepted)}") from None
        raise ValueError(f"{name}: {exc}") from None
    return dict(params)


#: how the messages name a digest (Open Model Zoo's manifests say SHA-384)
DIGEST_NAMES = {"sha384": "SHA-384"}


def check_file_digest(path: str, expected: str, algorithm: str = "sha256",
                      restore: str = "restore it from the package") -> str:
    """``path`` when its ``algorithm`` digest (a :mod:`hashlib` name) is ``expected``; else a
    ValueError naming the file, both digests and what to do (``restore``)."""
    digest = hashlib.new(algorithm)
    with open(path, "rb") as stream:
        for chunk in iter(lambda: stream.read(1 << 20), b""):
            digest.update(chunk)
    actual = digest.hexdigest()
    if actual != expected:
        name = DIGEST_NAMES.get(algorithm, algorithm)
        raise ValueError(f"{path} is corrupt or changed: its {name} {actual[:16]}... differs from "
                         f"the expected {expected[:16]}...; {restore}")
    return path
