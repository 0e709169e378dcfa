import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from turtlelab.errors import ConfigError
from turtlelab.spec import LAB_LIMITS, LDS01, SPEC_LIMITS, Limits

any_speed = st.floats(-1e6, 1e6, allow_nan=False)


def test_lab_defaults_are_the_reports_derated_limits():
    assert (LAB_LIMITS.max_linear_mps, LAB_LIMITS.max_angular_radps) == (0.16, 2.5)
    assert (SPEC_LIMITS.max_linear_mps, SPEC_LIMITS.max_angular_radps) == (0.22, 2.84)


@given(any_speed, any_speed)
def test_clamp_never_exceeds_the_limits(v, w):
    cv, cw = LAB_LIMITS.clamp(v, w)
    assert LAB_LIMITS.allows(cv, cw)
    # each wheel too: |v| + L |w| is the faster wheel's speed
    assert abs(cv) + LAB_LIMITS.half_track_m * abs(cw) <= LAB_LIMITS.max_wheel_mps + 1e-12


@given(st.floats(-0.16, 0.16), st.floats(-2.5, 2.5))
def test_clamp_keeps_curvature_and_direction(v, w):
    cv, cw = LAB_LIMITS.clamp(v, w)
    assert math.copysign(1, cv) == math.copysign(1, v) or cv == 0
    # scaled together: v * cw == w * cv  (same arc)
    assert v * cw == pytest.approx(w * cv, abs=1e-12)


def test_commands_inside_are_untouched():
    assert LAB_LIMITS.clamp(0.05, 0.5) == (0.05, 0.5)


def test_fast_arc_is_scaled_down_together():
    # 0.16 m/s with 2.5 rad/s needs a wheel at 0.36 m/s; the wheel limit is max(0.16, 2.5 * 0.08) = 0.2
    v, w = LAB_LIMITS.clamp(0.16, 2.5)
    assert LAB_LIMITS.max_wheel_mps == pytest.approx(0.2)
    assert v + 0.08 * w == pytest.approx(0.2)
    assert w / v == pytest.approx(2.5 / 0.16)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"max_linear_mps": -1.0}, "max_linear_mps must be > 0, got -1.0"),
        ({"max_angular_radps": float("nan")}, "max_angular_radps must be a finite number, got nan"),
        ({"max_wheel_mps": 0.0}, "max_wheel_mps must be > 0, got 0.0"),
        ({"max_linear_mps": 1e300, "max_angular_radps": 1e300}, "max_linear_mps must be at most 100 times the Burger's 0.22 m/s, got 1e[+]300"),
        ({"max_linear_mps": 1e300, "beyond_spec": True}, "max_linear_mps must be at most 100 times the Burger's 0.22 m/s, got 1e[+]300"),
        ({"max_linear_mps": True}, r"max_linear_mps must be a finite number, got True \(bool; "),
        ({"max_linear_mps": "0.5"}, r"max_linear_mps must be a finite number, got '0.5' \(str; "),
        ({"max_linear_mps": 0.3}, r"max_linear_mps must be at most the Burger's spec-sheet 0.22 m/s, got 0.3; for a faster simulated robot pass beyond_spec=True"),
        ({"max_angular_radps": 3.0}, r"max_angular_radps must be at most the Burger's spec-sheet 2.84 rad/s, got 3.0; .*beyond_spec=True"),
        ({"max_linear_mps": 100.0, "beyond_spec": True}, r"max_linear_mps must be at most 100 times the Burger's 0.22 m/s, got 100.0"),
        ({"max_angular_radps": 285.0, "beyond_spec": True}, r"max_angular_radps must be at most 100 times the Burger's 2.84 rad/s"),
        ({"beyond_spec": 1}, r"beyond_spec must be True or False, got 1"),
    ],
)
def test_bad_limits(kwargs, message):
    with pytest.raises(ConfigError, match=message):
        Limits(**kwargs)


def test_lds01():
    assert LDS01.n_beams == 360 and LDS01.angle_increment_rad == pytest.approx(math.radians(1))
    assert (LDS01.range_min_m, LDS01.range_max_m, LDS01.rate_hz) == (0.12, 3.5, 5.0)
    # half the datasheet band: +-15 mm below 0.5 m, +-5 % beyond
    assert LDS01.range_sigma_m([0.3, 2.0]).tolist() == pytest.approx([0.0075, 0.05])


def test_the_spec_itself_is_allowed_and_beyond_it_only_when_asked():
    assert Limits(0.22, 2.84) == SPEC_LIMITS
    fast = Limits(20.0, 2.5, beyond_spec=True)
    assert (fast.max_linear_mps, fast.beyond_spec) == (20.0, True)
    assert Limits(0.1, 2).max_angular_radps == 2.0 and type(Limits(0.1, 2).max_angular_radps) is float
