"""The layers of docs/architecture.md hold: import-linter checks the contracts in pyproject.toml,
and every module of the package has a declared place, so a new module cannot slip past them."""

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
