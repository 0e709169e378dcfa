"""docs/real_robot.md stays true to the code: its watchdog compiles, its names and defaults exist."""

from __future__ import annotations

import inspect
import re
from pathlib import Path

from turtlelab.robot import HOST_ENV, PORT_ENV, PROFILE_ENV, PROFILES, connect_ros

DOC = (Path(__file__).resolve().parents[2] / "docs" / "real_robot.md").read_text(encoding="utf-8")
PROSE = " ".join(DOC.split())  # line breaks of the prose as single spaces


def test_the_watchdog_node_is_valid_python():
    blocks = re.findall(r"```python\n(.*?)```", DOC, flags=re.S)
    watchdog = [b for b in blocks if "CmdVelWatchdog" in b]
    assert len(watchdog) == 1
    compile(watchdog[0], "cmd_vel_watchdog.py", "exec")


def test_documented_environment_variables_and_defaults_match_the_code():
    for name in (HOST_ENV, PORT_ENV, PROFILE_ENV):
        assert f"export {name}=" in DOC
    defaults = {k: p.default for k, p in inspect.signature(connect_ros).parameters.items()}
    assert defaults["deadman_s"] == 0.5 and "expires 0.5 s (`deadman_s`)" in PROSE
    assert defaults["odom_timeout_s"] == 0.5 and defaults["scan_timeout_s"] == 1.0
    assert "No `/odom` for 0.5 s or no `/scan` for 1 s" in PROSE
    assert defaults["connect_timeout_s"] == 5.0 and "`connect_timeout_s` (5 s)" in PROSE
    for profile in PROFILES:
        assert profile in DOC


def test_the_stop_signals_and_what_cannot_be_caught_are_documented():
    from turtlelab.robot import exit_stops
    from turtlelab.spec import SPEC_MAX_ANGULAR_RADPS, SPEC_MAX_LINEAR_MPS

    for signum in exit_stops.STOP_SIGNALS:
        assert signum.name in PROSE
    assert "**SIGKILL** (`kill -9`" in PROSE and "lose power" in PROSE and "watchdog of section 5 covers all of these" in PROSE
    assert f"Limits above the Burger's spec ({SPEC_MAX_LINEAR_MPS:g} m/s, {SPEC_MAX_ANGULAR_RADPS:g} rad/s) need `beyond_spec=True`" in PROSE
