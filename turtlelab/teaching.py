"""The labs as an nbgrader course: student versions, submissions and grades, from one source.

The committed notebooks in ``labs/`` are the instructor's source. Each exercise in them is
marked in nbgrader's format: a solution cell (the answer between ``### BEGIN SOLUTION`` and
``### END SOLUTION``) and a locked, graded check cell with its points (``check("2.1", p_control)``).
nbgrader does the rest; this module only lays the labs out the way nbgrader expects and
calls its own commands::

    course/
      nbgrader_config.py            course id, the gradebook, how long a cell may run
      source/02_move_to/02_move_to.ipynb
      release/02_move_to/02_move_to.ipynb        <- nbgrader generate_assignment (the student version)
      submitted/<student>/02_move_to/02_move_to.ipynb
      autograded/<student>/02_move_to/...        <- nbgrader autograde
      gradebook.db

From the command line: ``turtlelab assignments make COURSE_DIR`` (lay out and generate) and
``turtlelab assignments list`` (every lab's exercises and points).
"""

from __future__ import annotations

import ast
import json
import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from .errors import ConfigError, MissingExtraError, TurtlelabError, unknown_name_error

__all__ = [
    "GradedCell",
    "cell_source",
    "NbgraderError",
    "default_labs_dir",
    "lab_names",
    "graded_cells",
    "make_course",
    "nbgrader",
    "generate_assignments",
    "submit",
    "autograde",
    "scores",
    "with_answer",
    "mistake_source",
    "poll_replies_every_second",
]

#: a check cell runs a lab's checks in well under a second; a long cell (the parking sweep
#: in class) gets minutes, so autograding a whole lab never times out on a slow laptop
CELL_TIMEOUT_S = 600

CONFIG_TEMPLATE = '''\
"""nbgrader configuration of the turtlelab course (written by `turtlelab assignments make`)."""

c = get_config()  # noqa: F821 - provided by nbgrader when it reads this file

c.CourseDirectory.course_id = {course_id!r}
c.CourseDirectory.root = {root!r}
# a cell may run this long when nbgrader executes a notebook (autograde, validate)
c.Execute.timeout = {timeout}

# the notebook client can miss a kernel's reply until the cell's timeout (after cells with
# widgets, now and then); poll for replies every second instead (see turtlelab.teaching)
from turtlelab.teaching import poll_replies_every_second  # noqa: E402

poll_replies_every_second()
'''


class NbgraderError(TurtlelabError, RuntimeError):
    """An nbgrader command failed; the message holds the command and its log."""


@dataclass(frozen=True)
class GradedCell:
    """An autograded check cell of a lab: its nbgrader ``grade_id``, ``points``, and what it checks.

    ``exercise_id`` ("2.1") and ``function`` ("p_control") come from the cell's
    ``check("2.1", p_control)`` call; ``answer_cell`` is the index of the solution cell that
    defines ``function`` (the nearest solution cell above the check, if none defines it).
    """

    grade_id: str
    points: float
    cell: int
    exercise_id: str | None
    function: str | None
    answer_cell: int | None


# ----- the labs -------------------------------------------------------------------------------
def default_labs_dir() -> Path:
    """The checkout's ``labs/`` folder (next to the package in an editable install)."""
    labs = Path(__file__).resolve().parent.parent / "labs"
    if not labs.is_dir():
        raise ConfigError(
            f"no labs folder at {labs} (turtlelab is installed from a wheel, not a checkout); "
            "pass the folder of the lab notebooks explicitly (--labs PATH)"
        )
    return labs


def lab_names(labs_dir: str | os.PathLike | None = None) -> list[str]:
    """The labs in teaching order: the notebooks' names without ``.ipynb`` ("01_frames", ...)."""
    labs = Path(labs_dir) if labs_dir is not None else default_labs_dir()
    if not labs.is_dir():
        raise ConfigError(f"labs_dir={str(labs)!r} is not a folder; pass the folder that holds the lab notebooks")
    names = sorted(path.stem for path in labs.glob("*.ipynb"))
    if not names:
        raise ConfigError(f"labs_dir={str(labs)!r} holds no .ipynb notebooks")
    return names


def _nbgrader_meta(cell: dict) -> dict:
    return cell.get("metadata", {}).get("nbgrader", {})


def cell_source(cell: dict) -> str:
    """A cell's source as one string (nbformat allows a list of lines too)."""
    source = cell.get("source", "")
    return "".join(source) if isinstance(source, list) else source


def _check_call(source: str) -> tuple[str | None, str | None]:
    """("2.1", "p_control") from a cell calling ``check("2.1", p_control)``; (None, None) if none."""
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return None, None
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call) or len(node.args) < 2:
            continue
        name = node.func.id if isinstance(node.func, ast.Name) else getattr(node.func, "attr", None)
        first, second = node.args[:2]
        if name == "check" and isinstance(first, ast.Constant) and isinstance(first.value, str):
            return first.value, second.id if isinstance(second, ast.Name) else None
    return None, None


def _defines(source: str, function: str) -> bool:
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return False
    return any(isinstance(node, ast.FunctionDef) and node.name == function for node in tree.body)


def graded_cells(notebook: str | os.PathLike | dict) -> list[GradedCell]:
    """The autograded cells of a lab notebook (a path or its JSON), in order."""
    nb = notebook if isinstance(notebook, dict) else json.loads(Path(notebook).read_text(encoding="utf-8"))
    cells = nb["cells"]
    found = []
    for index, cell in enumerate(cells):
        meta = _nbgrader_meta(cell)
        if not (meta.get("grade") and cell["cell_type"] == "code"):
            continue
        exercise_id, function = _check_call(cell_source(cell))
        solutions = [i for i in range(index) if _nbgrader_meta(cells[i]).get("solution") and cells[i]["cell_type"] == "code"]
        defining = [i for i in solutions if function and _defines(cell_source(cells[i]), function)]
        answer = defining[-1] if defining else (solutions[-1] if solutions else None)
        found.append(GradedCell(meta["grade_id"], float(meta.get("points", 0)), index, exercise_id, function, answer))
    return found


# ----- the course directory and nbgrader's commands ----------------------------------------------
def make_course(course_dir: str | os.PathLike, labs_dir: str | os.PathLike | None = None, labs: list[str] | None = None, course_id: str = "turtlelab") -> list[str]:
    """Lay out an nbgrader course: ``source/<lab>/<lab>.ipynb`` for each lab, and ``nbgrader_config.py``.

    The sources are copied afresh from ``labs_dir`` (the checkout's ``labs/`` by default);
    an existing ``nbgrader_config.py`` is kept (it may hold the instructor's edits).
    Returns the assignment names (one per lab).
    """
    labs_dir = Path(labs_dir) if labs_dir is not None else default_labs_dir()
    available = lab_names(labs_dir)
    chosen = available if labs is None else list(labs)
    for name in chosen:
        if name not in available:
            raise unknown_name_error("lab", name, available)
    root = Path(course_dir).resolve()
    root.mkdir(parents=True, exist_ok=True)
    config = root / "nbgrader_config.py"
    if not config.exists():
        config.write_text(CONFIG_TEMPLATE.format(course_id=course_id, root=str(root), timeout=CELL_TIMEOUT_S), encoding="utf-8")
    for name in chosen:
        target = root / "source" / name
        target.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(labs_dir / f"{name}.ipynb", target / f"{name}.ipynb")
    return chosen


def nbgrader(course_dir: str | os.PathLike, *args: str) -> str:
    """Run ``nbgrader ARGS...`` in ``course_dir``; its log on success, :class:`NbgraderError` otherwise.

    nbgrader runs its ``alembic`` executable for the gradebook, so the folder of this
    Python's scripts goes first on PATH (the venv's ``bin/`` even when it is not activated).
    """
    try:
        import nbgrader as _  # noqa: F401
    except ImportError:
        raise MissingExtraError("nbgrader", "teach", "Making student versions and grading") from None
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    command = [sys.executable, "-m", "nbgrader", *args]
    done = subprocess.run(command, cwd=course_dir, env=env, capture_output=True, text=True)
    if done.returncode != 0:
        raise NbgraderError(f"`nbgrader {' '.join(args)}` failed in {course_dir} (exit {done.returncode}):\n{done.stdout}{done.stderr}")
    return done.stdout + done.stderr


def generate_assignments(course_dir: str | os.PathLike, assignment: str = "*") -> None:
    """``nbgrader generate_assignment``: the student versions in ``release/`` (``*``: every lab, in one run)."""
    nbgrader(course_dir, "generate_assignment", assignment, "--force")


def submit(course_dir: str | os.PathLike, assignment: str, student: str, notebook: dict) -> Path:
    """Place a student's notebook where ``nbgrader collect`` would: ``submitted/<student>/<assignment>/``."""
    folder = Path(course_dir) / "submitted" / student / assignment
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{assignment}.ipynb"
    path.write_text(json.dumps(notebook, indent=1), encoding="utf-8")
    return path


def autograde(course_dir: str | os.PathLike, assignment: str = "*") -> None:
    """``nbgrader autograde`` every submission of ``assignment`` (``*``: of every lab), again if graded before."""
    nbgrader(course_dir, "autograde", assignment, "--force")


def scores(course_dir: str | os.PathLike, assignment: str) -> dict[str, dict[str, float]]:
    """The gradebook's autograded scores: ``{student: {grade_id: score}}`` for ``assignment``."""
    from nbgrader.api import Gradebook

    found: dict[str, dict[str, float]] = {}
    with Gradebook(f"sqlite:///{Path(course_dir).resolve() / 'gradebook.db'}") as gradebook:
        for submission in gradebook.assignment_submissions(assignment):
            for notebook in submission.notebooks:
                found[submission.student.id] = {grade.name: grade.score for grade in notebook.grades}
    return found


def poll_replies_every_second(slice_s: float = 1.0) -> None:
    """Make the kernel client wait for a message in slices of ``slice_s``, not in one long wait.

    Executing a lab, the notebook client (nbclient, under nbgrader) now and then misses the
    wake-up for a reply that has arrived, typically after a cell full of widget messages, and
    sits until the cell's timeout: measured, 600 s lost after one of lab 04's panel cells, the
    cell then completing normally. A wait that ends every ``slice_s`` looks again and finds the
    reply. nbgrader_config.py calls this in nbgrader's process; nothing else changes.
    """
    import queue
    import time

    from jupyter_client.channels import AsyncZMQSocketChannel

    if getattr(AsyncZMQSocketChannel.get_msg, "_sliced", False):
        return
    whole_wait = AsyncZMQSocketChannel.get_msg

    async def get_msg(self, timeout: float | None = None):
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            left_s = None if deadline is None else max(0.0, deadline - time.monotonic())
            try:
                return await whole_wait(self, timeout=slice_s if left_s is None else min(slice_s, left_s))
            except queue.Empty:
                if left_s is not None and left_s <= slice_s:
                    raise

    get_msg._sliced = True
    AsyncZMQSocketChannel.get_msg = get_msg


# ----- submissions, for a rehearsal of the grading before the class does it ------------------------
def with_answer(notebook: dict, graded: GradedCell, source: str) -> dict:
    """A copy of a lab notebook whose answer to ``graded`` is ``source``, run after the cell's own code.

    Appending keeps whatever else the answer cell defines; the new definition wins.
    """
    if graded.answer_cell is None:
        raise ConfigError(f"graded cell {graded.grade_id!r} has no solution cell above it to answer in")
    copy = json.loads(json.dumps(notebook))
    cell = copy["cells"][graded.answer_cell]
    cell["source"] = cell_source(cell).rstrip("\n") + "\n\n" + source
    return copy


def mistake_source(graded: GradedCell, mistake: int) -> str:
    """Code that replaces the student's function by listed mistake number ``mistake`` of its exercise."""
    if graded.exercise_id is None or graded.function is None:
        raise ConfigError(f"graded cell {graded.grade_id!r} does not call check(exercise_id, function)")
    return f"from turtlelab.exercises import exercise as _exercise\n{graded.function} = _exercise({graded.exercise_id!r}).mistakes[{mistake}].answer\n"
