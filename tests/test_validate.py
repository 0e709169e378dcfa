"""The shared argument checks: what each accepts, what it returns, and the exact error otherwise."""

import math
from fractions import Fraction

import numpy as np
import pytest

from turtlelab import ConfigError
from turtlelab._validate import finite_float, integer_at_least, points_array, probability_float


@pytest.mark.parametrize("value, expected", [(0.5, 0.5), (Fraction(1, 4), 0.25), (np.float32(0.75), 0.75), (np.array(0.5), 0.5), (1e-12, 1e-12)])
def test_probability_float_accepts_the_open_unit_interval(value, expected):
    result = probability_float("p", value)
    assert type(result) is float and result == pytest.approx(expected, rel=1e-7)


@pytest.mark.parametrize(
    "value, message",
    [
        (0.0, r"p must lie in \(0, 1\), got 0.0"),
        (1.0, r"p must lie in \(0, 1\), got 1.0"),
        (-0.1, r"p must lie in \(0, 1\), got -0.1"),
        (math.nan, "p must be a finite number, got nan"),
        ("often", "p must be a finite number, got 'often'"),
        ("0.25", r"p must be a finite number, got '0.25' \(str; an int or a float is needed\)"),
        (None, "p must be a finite number, got None"),
    ],
)
def test_probability_float_rejects(value, message):
    with pytest.raises(ConfigError, match=message):
        probability_float("p", value)


class FloatFails(float):
    """A float subclass whose float() raises: a Real that cannot be read."""

    def __float__(self):
        raise RuntimeError("no float today")


@pytest.mark.parametrize(
    "value, message",
    [
        ("0.1", r"x must be a finite number, got '0.1' \(str; an int or a float is needed\)"),
        (b"0.1", r"x must be a finite number, got b'0.1' \(bytes; "),
        (bytearray(b"1"), r"x must be a finite number, got bytearray\(b'1'\) \(bytearray; "),
        (True, r"x must be a finite number, got True \(bool; "),
        (np.bool_(False), r"x must be a finite number, got np.False_ \(bool; "),
        (1j, r"x must be a finite number, got 1j \(complex; "),
        (np.array([0.5]), r"x must be a finite number, got array\(\[0.5\]\) \(ndarray; "),
        (10**400, r"x must be a finite number, got 1000.*000: too large for a float"),
        (Fraction(10**400, 3), r"x must be a finite number, got Fraction\(.*\): too large for a float"),
        (FloatFails(1.0), r"x must be a finite number, got 1.0 \(FloatFails\), whose float\(\) fails: RuntimeError\('no float today'\)"),
        (-math.inf, r"x must be a finite number, got -inf"),
    ],
)
def test_finite_float_takes_real_numbers_only(value, message):
    with pytest.raises(ConfigError, match=message):
        finite_float("x", value)


@pytest.mark.parametrize("value", [3, np.int64(3), 10])
def test_integer_at_least_accepts_python_and_numpy_integers(value):
    result = integer_at_least("k", value, 3)
    assert type(result) is int and result == int(value)


@pytest.mark.parametrize("value", [2, 3.0, True, "3", None])
def test_integer_at_least_rejects_small_non_integer_and_bool(value):
    with pytest.raises(ConfigError, match=rf"k must be an integer >= 3, got {value!r}"):
        integer_at_least("k", value, 3)


def test_points_array_returns_a_new_float_array():
    source = [(0, 1), (2, 3)]
    points = points_array("points_W", source)
    assert points.dtype == float and points.shape == (2, 2)
    assert points.tolist() == [[0.0, 1.0], [2.0, 3.0]]
    original = np.zeros((3, 2))
    copy = points_array("points_W", original)
    copy[0, 0] = 1.0
    assert original[0, 0] == 0.0  # a copy: the caller's array is never changed or frozen
    assert points_array("points_W", np.zeros((0, 2))).shape == (0, 2)  # empty is allowed by default


@pytest.mark.parametrize(
    "value, kwargs, message",
    [
        ("abc", {}, r"points_W must be an \(n, 2\) array of finite \[x, y\] points, got 'abc'"),
        (np.zeros((3, 3)), {}, r"got shape \(3, 3\)"),
        (np.zeros(2), {}, r"got shape \(2,\)"),
        ([(0.0, 1.0), (math.inf, 0.0), (math.nan, math.nan)], {}, "points_W must hold finite .* got 2 row"),
        (np.zeros((0, 2)), {"min_points": 1}, r"points_W must hold at least 1 point\(s\), got 0"),
    ],
)
def test_points_array_rejects(value, kwargs, message):
    with pytest.raises(ConfigError, match=message):
        points_array("points_W", value, **kwargs)
