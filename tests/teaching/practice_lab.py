"""A practice lab for the grading tests: lab 01 with one exercise of its own, marked for nbgrader.

The committed labs gain their exercises over time; this one always has one, so the grading
pipeline (student version, blank, right and wrong submissions) is tested whatever the labs
hold. Its check cell builds the exercise inline (the package lists no exercise "0.1"), and
its wrong answer is written out here, as a student would write it.
"""

from __future__ import annotations

import json
from pathlib import Path

NAME = "00_practice"
GRADE_ID = "ex-0-1-check"
POINTS = 2.0

TASK = """\
## Exercise 0.1 (2 points): the heading error

Write `heading_error(p_W, pose_WR)`: the angle of the goal `p_W` seen from the robot at
`pose_WR`, $\\theta_e = \\operatorname{atan2}(y_R, x_R)$ with
${}^R\\mathbf p = R_z(\\theta)^\\top({}^I\\mathbf p - {}^I\\mathbf Q)$, in radians, in $(-\\pi, \\pi]$.
"""

ANSWER = """\
def heading_error(p_W, pose_WR):
    ### BEGIN SOLUTION
    x_R, y_R = world_to_robot(p_W, pose_WR)
    return math.atan2(y_R, x_R)
    ### END SOLUTION
"""

CHECK = """\
from turtlelab.exercises import Case, Exercise, Mistake

practice = Exercise(
    "0.1",
    "the heading error",
    reference=lambda p_W, pose_WR: math.atan2(*world_to_robot(p_W, pose_WR)[::-1]),
    cases=[
        Case(((1.0, 3.0), np.array([1.0, 2.0, math.pi / 2])), "straight ahead"),
        Case(((0.0, 2.0), np.array([1.0, 2.0, math.pi / 2])), "to the left"),
        Case(((1.8, 1.4), np.array([1.0, 2.0, math.pi / 2])), "behind, to the right"),
    ],
    arg_names=("p_W", "pose_WR"),
    mistakes=[Mistake("degrees", "atan2 gives radians; keep them.", lambda p_W, pose_WR: math.degrees(math.atan2(*world_to_robot(p_W, pose_WR)[::-1])))],
)
practice.check(heading_error)
"""

#: the wrong answer of a student who converted to degrees
WRONG_ANSWER = """\
def heading_error(p_W, pose_WR):
    x_R, y_R = world_to_robot(p_W, pose_WR)
    return math.degrees(math.atan2(y_R, x_R))
"""


def _cell(cell_type: str, source: str, nbgrader: dict | None = None) -> dict:
    cell = {"cell_type": cell_type, "metadata": {}, "source": source}
    if cell_type == "code":
        cell.update(execution_count=None, outputs=[])
    if nbgrader is not None:
        cell["metadata"]["nbgrader"] = {"schema_version": 3, **nbgrader}
    return cell


def build(lab01: Path) -> dict:
    """Lab 01's notebook with the practice exercise appended (task, answer cell, locked check cell)."""
    notebook = json.loads(lab01.read_text(encoding="utf-8"))
    notebook["cells"] += [
        _cell("markdown", TASK),
        _cell("code", ANSWER, {"grade": False, "solution": True, "locked": False, "grade_id": "ex-0-1-answer"}),
        _cell("code", CHECK, {"grade": True, "solution": False, "locked": True, "points": POINTS, "grade_id": GRADE_ID}),
    ]
    return notebook
