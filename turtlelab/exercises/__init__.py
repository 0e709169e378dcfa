"""The labs' exercises: a student writes the piece a lab teaches, and the package checks it.

In a lab::

    def rot_z(theta_rad):
        ### BEGIN SOLUTION
        ...
        ### END SOLUTION

    from turtlelab.exercises import check
    check("1.1", rot_z)              # one line on a pass; on a mistake, the case and a hint

and a later cell that should run the student's code, done or not::

    from turtlelab.exercises import use
    move_to_fn = use("2.1", p_control)   # the student's function if it passes, else the package's

Exercise ids are "<lab>.<n>"; each lab's exercises live in ``turtlelab.exercises.labNN``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from ..errors import unknown_name_error
from ._core import Case, Exercise, ExerciseFailed, ExerciseNotDone, Mistake, Report, same_answer

__all__ = ["check", "use", "exercise", "all_exercises", "Exercise", "Case", "Mistake", "Report", "ExerciseFailed", "ExerciseNotDone", "same_answer"]

LAB_MODULES = ("lab01", "lab02", "lab03", "lab04", "lab05", "lab06", "lab07")


def _lab_exercises(name: str) -> dict[str, Exercise]:
    """The exercises of one lab module ("lab06"), by id; none for a lab without exercises yet."""
    try:
        module = importlib.import_module(f".{name}", __name__)
    except ModuleNotFoundError as error:
        if error.name != f"{__name__}.{name}":
            raise
        return {}
    return {item.exercise_id: item for item in module.EXERCISES}


def all_exercises() -> dict[str, Exercise]:
    """Every exercise of every lab, by id ("1.1", "1.2", ...), in teaching order."""
    found: dict[str, Exercise] = {}
    for name in LAB_MODULES:
        found.update(_lab_exercises(name))
    return found


def exercise(exercise_id: str) -> Exercise:
    """The exercise with this id, e.g. ``exercise("2.1")``; only its own lab's module is imported."""
    lab, _, _ = str(exercise_id).partition(".")
    module = f"lab{lab.zfill(2)}" if lab.isdigit() else ""
    exercises = _lab_exercises(module) if module in LAB_MODULES else {}
    if exercise_id not in exercises:
        raise unknown_name_error("exercise", exercise_id, all_exercises())
    return exercises[exercise_id]


def check(exercise_id: str, answer: Callable[..., Any] | None) -> None:
    """Check the student's ``answer`` to exercise ``exercise_id``: one line on a pass, else :class:`ExerciseFailed`.

    Returns nothing, so a check cell shows only that line: nbgrader reads a graded cell's
    value as its partial credit. ``exercise(exercise_id).evaluate(answer)`` gives the report.
    """
    exercise(exercise_id).check(answer)


def use(exercise_id: str, answer: Callable[..., Any] | None) -> Callable[..., Any]:
    """The student's ``answer`` when it passes its check, else the package's reference; says which in one line.

    So a lab whose exercise is unfinished still runs to the end, on the package's code.
    """
    item = exercise(exercise_id)
    report = item.evaluate(answer)
    if report.passed:
        print(f"Using your answer to exercise {exercise_id} ({item.title}).")
        return answer
    why = "is not done yet" if not report.done else "does not pass its check yet"
    print(f"Exercise {exercise_id} ({item.title}) {why}: these cells use the package's own version.")
    return item.reference
