"""The labs as an nbgrader course, with nbgrader's own commands in a temporary course folder.

One course is made for the whole module (``turtlelab assignments make``): every committed lab
plus a practice lab that always has one exercise. Its student versions must hold no solution
code and, run top to bottom in a fresh kernel, fail only in their check cells, each "not done
yet". A small class is then autograded: the instructor's source as submitted (full marks), the
student version handed in blank (zero on every exercise), and the source with one exercise's
answer replaced by a listed wrong answer (that exercise's points lost, the others kept).
Every exercise the labs gain is covered without changing this file.
"""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import nbformat
import pytest

import practice_lab
from turtlelab import teaching
from turtlelab.cli import main
from turtlelab.exercises import exercise

pytestmark = pytest.mark.slow  # nbgrader runs every lab (minutes): the suite runs it, the other interpreters skip it

LABS_DIR = Path(__file__).resolve().parents[2] / "labs"
LABS = teaching.lab_names(LABS_DIR) + [practice_lab.NAME]
SOLUTION_REGION = re.compile(r"^[ \t]*### BEGIN SOLUTION.*?^[ \t]*### END SOLUTION[^\n]*\n?", re.M | re.S)


def _read(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def _wrong_answer(lab: str, notebook: dict) -> tuple[str, dict] | None:
    """(the grade id answered wrong, the submission): the source with one exercise's answer replaced
    by the first listed mistake, or None when no exercise of the lab lists one."""
    for graded in teaching.graded_cells(notebook):
        if lab == practice_lab.NAME and graded.grade_id == practice_lab.GRADE_ID:
            return graded.grade_id, teaching.with_answer(notebook, graded, practice_lab.WRONG_ANSWER)
        if graded.exercise_id is not None and exercise(graded.exercise_id).mistakes:
            return graded.grade_id, teaching.with_answer(notebook, graded, teaching.mistake_source(graded, 0))
    return None


@pytest.fixture(scope="module")
def course(tmp_path_factory):
    """A graded course: student versions of every lab, a class of three submissions per lab, autograded."""
    labs = tmp_path_factory.mktemp("labs")
    for path in LABS_DIR.glob("*.ipynb"):
        shutil.copyfile(path, labs / path.name)
    (labs / f"{practice_lab.NAME}.ipynb").write_text(json.dumps(practice_lab.build(LABS_DIR / "01_frames.ipynb")), encoding="utf-8")
    root = tmp_path_factory.mktemp("course")
    assert main(["assignments", "make", str(root), "--labs", str(labs)]) == 0
    wrong = {}
    for lab in LABS:
        source = _read(root / "source" / lab / f"{lab}.ipynb")
        teaching.submit(root, lab, "source", source)
        teaching.submit(root, lab, "blank", _read(root / "release" / lab / f"{lab}.ipynb"))
        made = _wrong_answer(lab, source)
        if made is not None:
            wrong[lab] = made[0]
            teaching.submit(root, lab, "wrong", made[1])
    teaching.autograde(root)
    return root, wrong


def _pair(root: Path, lab: str) -> tuple[dict, dict]:
    return _read(root / "source" / lab / f"{lab}.ipynb"), _read(root / "release" / lab / f"{lab}.ipynb")


def _lines(text: str) -> set[str]:
    return {line.strip() for line in text.splitlines() if line.strip()}


@pytest.mark.parametrize("lab", LABS)
def test_the_student_version_holds_no_solution_and_keeps_the_checks_locked(course, lab):
    root, _ = course
    source, release = _pair(root, lab)
    sources = [teaching.cell_source(cell) for cell in source["cells"]]
    solution_lines = set().union(*(_lines("".join(SOLUTION_REGION.findall(text))) for text in sources))
    elsewhere = set().union(*(_lines(SOLUTION_REGION.sub("", text)) for text in sources))
    released = "\n".join(teaching.cell_source(cell) for cell in release["cells"])
    assert "BEGIN SOLUTION" not in released and "END SOLUTION" not in released
    leaked = (solution_lines - elsewhere) & _lines(released)
    assert not leaked, f"{lab}: solution lines in the student version: {sorted(leaked)}"
    by_id = {cell["metadata"]["nbgrader"]["grade_id"]: cell for cell in release["cells"] if "nbgrader" in cell["metadata"]}
    for graded in teaching.graded_cells(source):
        kept = by_id.get(graded.grade_id)
        assert kept is not None, f"{lab}: check cell {graded.grade_id} missing from the student version"
        meta = kept["metadata"]["nbgrader"]
        assert meta["locked"] and meta["grade"] and float(meta["points"]) == graded.points
        original = sources[graded.cell]
        if "BEGIN HIDDEN TESTS" not in original:
            assert teaching.cell_source(kept) == original
    if lab == practice_lab.NAME:  # the practice lab's answer became nbgrader's stub
        stub = teaching.cell_source(release["cells"][teaching.graded_cells(source)[0].answer_cell])
        assert "raise NotImplementedError()" in stub and "math.atan2" not in stub


@pytest.mark.parametrize("lab", LABS)
def test_the_student_version_runs_and_fails_only_in_its_checks_not_done_yet(course, lab):
    # the blank submission is the student version as released; nbgrader autograde ran it top to
    # bottom in a fresh kernel, errors allowed (nbclient), and kept its outputs
    root, _ = course
    notebook = nbformat.read(root / "autograded" / "blank" / lab / f"{lab}.ipynb", as_version=4)
    _, release = _pair(root, lab)
    checks = {graded.cell for graded in teaching.graded_cells(notebook)}
    assert len(notebook.cells) == len(release["cells"])  # the student version, its checks restored from the source
    assert all(cell.source == teaching.cell_source(ours) for i, (cell, ours) in enumerate(zip(notebook.cells, release["cells"])) if i not in checks)
    for index, cell in enumerate(notebook.cells):
        if cell.cell_type != "code":
            continue
        assert cell.execution_count is not None, f"{lab} cell {index} did not run"
        errors = [out for out in cell.outputs if out.output_type == "error"]
        if index in checks:
            assert len(errors) == 1, f"{lab} cell {index}: a check cell of a blank exercise must fail, got {cell.outputs}"
            assert errors[0].ename == "ExerciseNotDone" and "not done yet" in errors[0].evalue, f"{lab} cell {index}: {errors[0].ename}: {errors[0].evalue}"
        else:
            assert not errors, f"{lab} cell {index} failed in the student version: {errors[0].ename}: {errors[0].evalue}\n{cell.source}"


@pytest.mark.parametrize("lab", LABS)
def test_autograding_gives_full_marks_zero_and_partial_marks(course, lab):
    root, wrong = course
    source, _ = _pair(root, lab)
    points = {graded.grade_id: graded.points for graded in teaching.graded_cells(source)}
    got = teaching.scores(root, lab)
    assert got["source"] == points, f"{lab}: the instructor's source must get full marks"
    assert got["blank"] == {grade_id: 0.0 for grade_id in points}, f"{lab}: a blank student version must get zero"
    if lab in wrong:
        expected = dict(points, **{wrong[lab]: 0.0})
        assert got["wrong"] == expected, f"{lab}: a wrong answer to {wrong[lab]} must lose exactly its points"
    else:
        unlisted = [cell.exercise_id for cell in teaching.graded_cells(source) if cell.exercise_id]
        assert "wrong" not in got and not unlisted, f"{lab}: exercises {unlisted} list no wrong answer to grade"
    if lab == practice_lab.NAME:  # the practice lab always grades something
        assert points[practice_lab.GRADE_ID] == practice_lab.POINTS and wrong[lab] in points


@pytest.mark.parametrize("lab", LABS)
def test_a_passing_check_cell_shows_nothing_nbgrader_would_read_as_a_score(course, lab):
    # nbgrader reads a check cell's displayed value as its score and stderr as a failure
    root, _ = course
    graded_notebook = nbformat.read(root / "autograded" / "source" / lab / f"{lab}.ipynb", as_version=4)
    for graded in teaching.graded_cells(graded_notebook):
        outputs = graded_notebook.cells[graded.cell].outputs
        kinds = [(out.output_type, out.get("name")) for out in outputs]
        assert ("stream", "stdout") in kinds, f"{lab} {graded.grade_id}: a pass prints one line"
        assert all(kind == ("stream", "stdout") for kind in kinds), f"{lab} {graded.grade_id}: {outputs}"
