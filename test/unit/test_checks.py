"""followme.core.checks: the shared range checks and angle wrapping."""
import math

import numpy as np
import pytest

from followme.core.checks import (
    FULL_TURN,
    angle_difference,
    check_file_digest,
    check_int,
    check_number,
    check_point,
    check_positive,
    wrap_angle,
)


@pytest.mark.parametrize("angle, wrapped", [
    (0.0, 0.0), (math.pi / 2, math.pi / 2), (3 * math.pi / 2, -math.pi / 2),
    (-3 * math.pi / 2, math.pi / 2), (math.pi, -math.pi), (-math.pi, -math.pi),
    (7 * math.pi, -math.pi), (10.0, 10.0 - 2 * FULL_TURN),
])
def test_wrap_angle_maps_into_minus_pi_to_pi(angle, wrapped):
    assert wrap_angle(angle) == pytest.approx(wrapped)
    assert -math.pi <= wrap_angle(angle) < math.pi


def test_wrap_angle_works_elementwise_on_arrays():
    angles = np.linspace(-20.0, 20.0, 401)
    wrapped = wrap_angle(angles)
    assert isinstance(wrapped, np.ndarray) and wrapped.shape == angles.shape
    assert np.all(wrapped >= -np.pi) and np.all(wrapped < np.pi)
    # same direction: sin and cos unchanged
    assert (np.allclose(np.sin(wrapped), np.sin(angles))
            and np.allclose(np.cos(wrapped), np.cos(angles)))


def test_angle_difference_is_the_short_signed_way_round():
    assert angle_difference(math.radians(10), math.radians(350)) == pytest.approx(math.radians(20))
    assert angle_difference(math.radians(350), math.radians(10)) == pytest.approx(math.radians(-20))
    assert angle_difference(np.array([3.0]), -3.0)[0] == pytest.approx(6.0 - FULL_TURN)


def test_check_number_returns_a_float_within_the_bounds():
    assert check_number("x", 3) == 3.0 and type(check_number("x", 3)) is float
    assert type(check_number("x", np.float32(0.5))) is float
    assert check_number("x", 0.0, low=0.0, high=1.0) == 0.0
    assert check_number("x", 1.0, low=0.0, high=1.0) == 1.0
    assert check_number("x", -5.0, high=0.0) == -5.0


@pytest.mark.parametrize("value", [True, np.bool_(False), "1.0", None, float("nan"),
                                   float("inf"), [1.0]])
def test_check_number_rejects_non_numbers_by_name(value):
    with pytest.raises(ValueError, match=r"^speed must be a finite number, got "):
        check_number("speed", value)


def test_check_number_names_the_violated_range():
    with pytest.raises(ValueError, match=r"score must be a number in \[0.0, 1.0\], got 1.5"):
        check_number("score", 1.5, low=0.0, high=1.0)
    with pytest.raises(ValueError, match=r"depth must be a number in \[0.3, inf\], got 0.1"):
        check_number("depth", 0.1, low=0.3)
    with pytest.raises(ValueError, match=r"t must be a number in \[-inf, 2.0\]"):
        check_number("t", 3, high=2.0)


@pytest.mark.parametrize("value", [0, 0.0, -1e-9, -3])
def test_check_positive_rejects_zero_and_negatives(value):
    with pytest.raises(ValueError, match=r"v_max must be a finite number > 0"):
        check_positive("v_max", value)


def test_check_positive_accepts_positive_numbers():
    assert check_positive("v_max", 1e-9) == 1e-9
    assert check_positive("v_max", np.int64(2)) == 2.0


def test_check_int_accepts_integral_values_only():
    assert check_int("n", 3) == 3 and type(check_int("n", np.int32(3))) is int
    assert check_int("n", 4.0) == 4
    for bad in (3.5, True, "3", float("nan"), None):
        with pytest.raises(ValueError, match="n must be an integer, got"):
            check_int("n", bad)
    assert check_int("n", 1, low=1) == 1
    with pytest.raises(ValueError, match=r"n must be an integer in \[1, 8\], got 9"):
        check_int("n", 9, low=1, high=8)
    with pytest.raises(ValueError, match=r"n must be an integer in \[1, inf\], got 0"):
        check_int("n", 0, low=1)


def test_check_point_returns_a_flat_float_array():
    point = check_point("pose", (1, 2.5, np.float32(3)), 3)
    assert point.dtype == float and point.tolist() == [1.0, 2.5, 3.0]
    assert check_point("p", np.array([[1, 2]]), 2).shape == (2,)


@pytest.mark.parametrize("point", [
    (1.0, 2.0, 3.0), (1.0,), (1.0, float("nan")), (float("-inf"), 0.0), ("1", "2"), (True, 1),
    None, 3.0, [[1.0], [2.0, 3.0]],
])
def test_check_point_rejects_wrong_sizes_and_non_numbers(point):
    with pytest.raises(ValueError, match=r"^target must be 2 finite numbers, got "):
        check_point("target", point, 2)


def test_a_file_digest_is_checked_and_a_mismatch_names_both_digests(tmp_path):
    import hashlib

    path = tmp_path / "model.bin"
    path.write_bytes(b"weights")
    good = hashlib.sha384(b"weights").hexdigest()
    assert check_file_digest(str(path), good, "sha384") == str(path)
    path.write_bytes(b"weights, changed")
    said = (r"model.bin is corrupt or changed: its SHA-384 \w{16}\.\.\. "
            rf"differs from the expected {good[:16]}\.\.\.; restore")
    with pytest.raises(ValueError, match=said):
        check_file_digest(str(path), good, "sha384")
