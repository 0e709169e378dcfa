"""Bad input fails at once with a ConfigError that names the argument, the value and what is allowed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from turtlelab import Gains, SearchBox
from turtlelab.errors import ConfigError, TurtlelabError
from turtlelab.gridplan import ClearanceGrid, NoPathError, plan_path
from turtlelab.parking import BayParker, ReportParker
from turtlelab.ros.messages import MessageError, scan_from_message
from turtlelab import Scan
from turtlelab.spec import LAB_LIMITS
from turtlelab.widgets import slider

PATH = [[0.0, 0.0], [1.0, 0.0]]
BAY_SIZE = (0.3, 0.3)


# ----- parking ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "args, options, message",
    [
        (((1, 2), BAY_SIZE), {}, r"bay_guess_W must be a pose \[x, y, theta\] of 3 finite numbers, got \(1, 2\)"),
        (((1.0, 2.0, math.nan), BAY_SIZE), {}, r"bay_guess_W must be a pose \[x, y, theta\] of 3 finite numbers, got \(1.0, 2.0, nan\)"),
        ((("a", "b", "c"), BAY_SIZE), {}, r"bay_guess_W must be a pose \[x, y, theta\] of 3 finite numbers, got \('a', 'b', 'c'\)"),
        (((1.0, 2.0, 0.0), BAY_SIZE), {"limits": (0.16, 2.5)}, r"limits must be a turtlelab.Limits, got \(0.16, 2.5\) \(tuple\)"),
        (((1.0, 2.0, 0.0), BAY_SIZE), {"spec": "burger"}, r"spec must be a turtlelab.RobotSpec, got 'burger' \(str\)"),
        (((1.0, 2.0, 0.0), BAY_SIZE), {"lidar": "lds02"}, r"lidar must be a turtlelab.LidarSpec, got 'lds02' \(str\)"),
    ],
)
def test_bay_parker_rejects(args, options, message):
    with pytest.raises(ConfigError, match=f"^{message}$"):
        BayParker(*args, **options)


@pytest.mark.parametrize(
    "options, message",
    [
        ({"gains": "fast"}, r"gains must be a turtlelab.Gains, got 'fast' \(str\)"),
        ({"gains": {"k_x": 0.8}}, r"gains must be a turtlelab.Gains, got \{'k_x': 0.8\} \(dict\)"),
        ({"box": 0.3}, r"box must be a turtlelab.SearchBox, got 0.3 \(float\)"),
        ({"box": (0.3, 0.2)}, r"box must be a turtlelab.SearchBox, got \(0.3, 0.2\) \(tuple\)"),
        ({"limits": (0.16, 2.5)}, r"limits must be a turtlelab.Limits, got \(0.16, 2.5\) \(tuple\)"),
        ({"lookahead_m": 0.0}, r"lookahead_m must be > 0, got 0.0"),
    ],
)
def test_report_parker_rejects_at_construction(options, message):
    with pytest.raises(ConfigError, match=f"^{message}$"):
        ReportParker(PATH, **options)


def test_good_parker_arguments_are_kept():
    box, gains = SearchBox(0.25, 0.15), Gains(k_x=0.5)
    parker = ReportParker(PATH, box=box, gains=gains, limits=LAB_LIMITS)
    assert (parker.box, parker.gains, parker.limits) == (box, gains, LAB_LIMITS)
    bay = BayParker([1, 2, 0.5], BAY_SIZE)
    assert bay.bay_guess.dtype == float and bay.bay_guess.tolist() == [1.0, 2.0, 0.5]


# ----- scans ------------------------------------------------------------------------------------
def make_scan(**changes):
    fields = {"ranges_m": np.ones(4), "angle_min_rad": 0.0, "angle_increment_rad": 0.5, "range_min_m": 0.12, "range_max_m": 3.5, "stamp_s": 0.0}
    fields.update(changes)
    return Scan(**fields)


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"range_min_m": math.nan}, r"range_min_m must be a finite number, got nan"),
        ({"range_min_m": -0.1}, r"range_min_m must be >= 0, got -0.1"),
        ({"range_max_m": math.nan}, r"range_max_m must be a finite number, got nan"),
        ({"range_max_m": math.inf}, r"range_max_m must be a finite number, got inf"),
        ({"range_min_m": 0.5, "range_max_m": 0.5}, r"range_max_m must exceed range_min_m = 0.5, got 0.5"),
        ({"range_min_m": 3.5, "range_max_m": 0.12}, r"range_max_m must exceed range_min_m = 3.5, got 0.12"),
        ({"angle_min_rad": math.inf}, r"angle_min_rad must be a finite number, got inf"),
        ({"angle_min_rad": "zero"}, r"angle_min_rad must be a finite number, got 'zero' \(str; an int or a float is needed\)"),
        ({"angle_increment_rad": 0.0}, r"angle_increment_rad must be finite and non-zero, got 0.0"),
        ({"angle_increment_rad": "1 deg"}, r"angle_increment_rad must be finite and non-zero, got '1 deg'"),
        ({"stamp_s": math.nan}, r"stamp_s must be a finite number, got nan"),
        ({"lidar_offset_R": (0.0, 1.0, 2.0)}, r"lidar_offset_R must be a point \[x, y\] of 2 finite numbers, got \(0.0, 1.0, 2.0\)"),
    ],
)
def test_scan_rejects(changes, message):
    with pytest.raises(ConfigError, match=f"^{message}$"):
        make_scan(**changes)


def test_a_good_scan_keeps_its_numbers_as_floats():
    scan = make_scan(range_min_m=0, range_max_m=4, lidar_offset_R=np.array([-0.032, 0.0]))
    assert (scan.range_min_m, scan.range_max_m, scan.lidar_offset_R) == (0.0, 4.0, (-0.032, 0.0))
    assert scan.valid.all()


@pytest.mark.parametrize(
    "patch, problem",
    [
        ({"range_min": None}, "LaserScan geometry must be finite"),
        ({"range_max": None}, "LaserScan geometry must be finite"),
        ({"angle_min": None}, "LaserScan geometry must be finite"),
        ({"range_min": -0.5}, "LaserScan range window must satisfy 0 <= range_min < range_max"),
        ({"range_min": 3.5}, "LaserScan range window must satisfy 0 <= range_min < range_max"),
    ],
)
def test_the_ros_backend_still_reports_bad_scan_messages_as_message_errors(patch, problem):
    msg = {"angle_min": 0.0, "angle_increment": 0.01, "range_min": 0.12, "range_max": 3.5, "ranges": [1.0, 2.0]}
    msg.update(patch)
    with pytest.raises(MessageError, match=f"^{problem}"):
        scan_from_message(msg, 0.0)


# ----- sliders ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "args, message",
    [
        ((0.5, 0.0, 1.0, 0.0), r"slider step must be > 0, got 0.0"),
        ((0.5, 0.0, 1.0, -0.1), r"slider step must be > 0, got -0.1"),
        ((0.5, 0.0, 1.0, math.nan), r"slider step must be a finite number, got nan"),
        ((0.5, 0.0, 1.0, 2.0), r"slider step must be at most max - min = 1, got 2.0"),
        ((0.5, 1.0, 0.0), r"slider min must be less than max, got min=1.0, max=0.0"),
        ((0.5, 0.5, 0.5), r"slider min must be less than max, got min=0.5, max=0.5"),
        ((0.5, math.nan, 1.0), r"slider min must be a finite number, got nan"),
        ((0.5, 0.0, math.inf), r"slider max must be a finite number, got inf"),
        ((math.nan, 0.0, 1.0), r"slider value must be a finite number, got nan"),
        ((1.5, 0.0, 1.0), r"slider value must lie in \[0.0, 1.0\], got 1.5"),
    ],
)
def test_slider_rejects(args, message):
    with pytest.raises(ConfigError, match=f"^{message}$"):
        slider(*args)


def test_a_good_slider_keeps_its_numbers():
    widget = slider(2.5, 0.0, 8.0, 0.1, "K_θ [1/s]")
    assert (widget.value, widget.min, widget.max, widget.step, widget.description) == (2.5, 0.0, 8.0, 0.1, "K_θ [1/s]")
    assert slider(1, 0, 2).step == pytest.approx(0.02)  # a hundredth of the range by default


# ----- no path is not a bad argument ------------------------------------------------------------
def test_no_path_is_a_runtime_error_not_a_config_error():
    assert issubclass(NoPathError, RuntimeError) and issubclass(NoPathError, TurtlelabError)
    assert not issubclass(NoPathError, ValueError)
    # a wall of obstacle points across the grid at x = 1: nothing gets from left to right
    wall = np.column_stack([np.full(41, 1.0), np.linspace(0.0, 2.0, 41)])
    grid = ClearanceGrid.from_points(wall, (0.0, 0.0, 2.0, 2.0), 0.05)
    with pytest.raises(NoPathError, match=r"^no path from \[0.3, 1.0\] to \[1.7, 1.0\] keeps 0.100 m of clearance$"):
        try:
            plan_path(grid, (0.3, 1.0), (1.7, 1.0), 0.1)
        except ConfigError:  # pragma: no cover - what the old class hierarchy let happen
            pytest.fail("a missing path was caught as a bad argument")
    # a bad argument is still a ConfigError, and not a NoPathError
    with pytest.raises(ConfigError, match=r"^required_m must be > 0, got -0.1$") as caught:
        plan_path(grid, (0.3, 1.0), (1.7, 1.0), -0.1)
    assert not isinstance(caught.value, NoPathError)
