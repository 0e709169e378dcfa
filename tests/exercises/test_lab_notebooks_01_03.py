"""The exercise cells of labs 01-03 as nbgrader sees them: a task, a solution, a graded check.

The instructor's solution passes its check; with its solution region replaced the way
nbgrader's student version does it (``raise NotImplementedError()``), the function is still
defined and its check says "not done yet"; the check cell's points are the exercise's.
"""

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from turtlelab.exercises import exercise

LABS = Path(__file__).resolve().parents[2] / "labs"
NOTEBOOKS = ["01_frames.ipynb", "02_move_to.ipynb", "03_square.ipynb"]
REGION = re.compile(r"^( *)### BEGIN SOLUTION\n.*?^ *### END SOLUTION\n?", re.MULTILINE | re.DOTALL)


def exercise_cells(notebook):
    cells = json.loads((LABS / notebook).read_text(encoding="utf-8"))["cells"]
    found = []
    for i, cell in enumerate(cells):
        meta = cell["metadata"].get("nbgrader", {})
        if meta.get("grade"):
            task, answer = cells[i - 2], cells[i - 1]
            found.append((task, answer, cell))
    return found


CELLS = [(nb, *cells) for nb in NOTEBOOKS for cells in exercise_cells(nb)]


def _ids(row):
    return re.search(r'check\("([\d.]+)"', "".join(row[3]["source"])).group(1)


def _function_of(source):
    namespace = {"math": math, "np": np}
    exec(source, namespace)
    (name,) = re.findall(r"^def (\w+)\(", source, re.MULTILINE)
    return namespace[name]


def test_each_lab_has_two_to_four_exercises_numbered_in_order():
    for notebook in NOTEBOOKS:
        lab = int(notebook[:2])
        ids = [_ids((None, None, None, check)) for _, _, check in exercise_cells(notebook)]
        assert 2 <= len(ids) <= 4 and ids == [f"{lab}.{n}" for n in range(1, len(ids) + 1)], (notebook, ids)


@pytest.mark.parametrize("row", CELLS, ids=[_ids(row) for row in CELLS])
def test_task_solution_and_check_cells(row):
    notebook, task, answer, check_cell = row
    exercise_id = _ids(row)
    item = exercise(exercise_id)
    slug = exercise_id.replace(".", "-")
    answer_meta, check_meta = answer["metadata"]["nbgrader"], check_cell["metadata"]["nbgrader"]
    assert task["cell_type"] == "markdown" and f"Exercise {exercise_id}" in "".join(task["source"])
    assert f"({item.points} point" in "".join(task["source"]), "the task states the points"
    assert answer_meta == {"grade": False, "grade_id": f"ex-{slug}-answer", "locked": False, "schema_version": 3, "solution": True}
    assert check_meta == {"grade": True, "grade_id": f"ex-{slug}-check", "locked": True, "points": item.points, "schema_version": 3, "solution": False}

    solution = "".join(answer["source"])
    assert item.evaluate(_function_of(solution)).passed, item.evaluate(_function_of(solution)).text
    # the student's version: the region inside the function becomes raise NotImplementedError()
    student = REGION.sub(lambda m: f"{m.group(1)}raise NotImplementedError()\n", solution)
    assert "SOLUTION" not in student and "raise NotImplementedError()" in student
    report = item.evaluate(_function_of(student))
    assert not report.done and "not done yet" in report.text


def test_the_solutions_are_written_by_hand_not_the_package_reference():
    for _, _, answer, check_cell in CELLS:
        solution = "".join(answer["source"])
        assert "turtlelab" not in solution, solution


def test_a_passing_check_cell_shows_one_line_and_no_value(capsys):
    # nbgrader takes a graded cell's value as partial credit: the cell must end without one
    from turtlelab.exercises import check
    from turtlelab.frames import rotation

    assert check("1.1", rotation) is None
    assert capsys.readouterr().out == "✔ Exercise 1.1 (the rotation matrix R_z(θ)): right on all 10 cases.\n"
