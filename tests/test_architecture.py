"""The layers of docs/architecture.md hold: import-linter checks the contracts in pyproject.toml,
and every module of the package has a declared place, so a new module cannot slip past them;
the tests keep to the package's public API."""

import pkgutil
import sys
import tomllib
from pathlib import Path

import turtlelab

ROOT = Path(__file__).resolve().parent.parent
CONTRACTS = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["importlinter"]["contracts"]

# The top: code that knows both backends (it chooses, serves or drives a scenario on one).
FRONT = {"turtlelab.backends", "turtlelab.scenarios", "turtlelab.demo", "turtlelab.cli", "turtlelab.exercises", "turtlelab.teaching"}
BACKENDS = {"turtlelab.sim", "turtlelab.robot"}


def _neutral() -> set[str]:
    (forbidden,) = [c for c in CONTRACTS if c["type"] == "forbidden" and set(c["forbidden_modules"]) == BACKENDS]
    return set(forbidden["source_modules"])


def test_the_import_contracts_hold(capsys):
    from importlinter.cli import lint_imports

    exit_code = lint_imports(config_filename=str(ROOT / "pyproject.toml"))
    report = capsys.readouterr().out
    assert exit_code == 0, report
    assert "0 broken" in report and f"{len(CONTRACTS)} kept" in report


def test_every_module_has_a_declared_place():
    top_level = {f"turtlelab.{m.name}" for m in pkgutil.iter_modules(turtlelab.__path__)}
    placed = _neutral() | FRONT | BACKENDS
    assert top_level - placed == set(), "declare each new module's layer in pyproject.toml (neutral) or here (front)"
    assert placed - top_level == set(), "a declared module no longer exists"


def test_import_turtlelab_stays_light():
    import subprocess

    heavy = ("roslibpy", "websockets", "ipywidgets", "filterpy", "matplotlib", "turtlelab.sim", "turtlelab.robot")
    code = f"import sys, turtlelab; print(sorted(m for m in sys.modules if m.startswith({heavy!r})))"
    loaded = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout.strip()
    assert loaded == "[]", f"import turtlelab loaded {loaded}"


# Tests use the package's public API. Still reaching past it, each with its reason (fix, then delete the line):
PRIVATE_ACCESS_LEFT = {
    ("tests/robot/test_ros_safety.py", "robot._keeper"): "that the keep-alive thread ended after close()",
    ("tests/robot/test_ros_signals.py", "exit_stops._on_signal"): "which handler is installed for each signal",
    ("tests/robot/test_ros_virtual.py", "robot._link"): "waits for the link's reconnection",
    ("tests/robot/test_ros_virtual.py", "fresh._on_cmd_vel"): "records the commands a restarted robot receives",
    ("tests/sim/test_framing.py", "Framer._parse_whole"): "the framer's own whole-text parse as the oracle of a cut",
    ("tests/sim/test_server_protocol.py", "bot._lock"): "freezes the server's clock, as a starved CPU would",
    # the teleop panel's page, played by the test: what the front end would send over the comm
    ("tests/live/test_teleop.py", "panel._on_front_end_message"): "sends the page's drive and stop messages",
    ("tests/robot/test_ros_live.py", "panel._on_front_end_message"): "sends the page's drive and stop messages",
    ("tests/live/test_teleop.py", "panel._beat_at"): "the moment of the page's last heartbeat, to time the panel's deadman",
    ("tests/live/test_teleop.py", "robot._record_event"): "a safety event raised by the robot itself, as its deadman would",
    ("tests/live/test_view.py", "view._read"): "one frame read without a front end to send it to",
}


def _private_accesses(path: Path) -> set[str]:
    """``x._name`` in a test file: a leading-underscore attribute of anything but the test's own ``self``/``cls``.

    Dunders are Python's and ``_name_`` names are IPython's and Jupyter's display protocols
    (``_repr_png_``, ``_render_traceback_``): public by convention, so neither counts.
    """
    import ast

    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if not (isinstance(node, ast.Attribute) and node.attr.startswith("_")):
            continue
        if node.attr.endswith("_"):  # __dunder__ or _protocol_
            continue
        if isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"):
            continue
        found.add(ast.unparse(node))
    return found


def test_tests_keep_to_the_public_api():
    found = {(path.relative_to(ROOT).as_posix(), access) for path in sorted((ROOT / "tests").rglob("*.py")) for access in _private_accesses(path)}
    new = sorted(found - PRIVATE_ACCESS_LEFT.keys())
    assert not new, f"tests reach into private state: {new}; test through the public API (or the behaviour) instead"
    gone = sorted(PRIVATE_ACCESS_LEFT.keys() - found)
    assert not gone, f"no longer used, delete from PRIVATE_ACCESS_LEFT: {gone}"
