"""Exercises graded by outcome: the student's controller runs on N scenarios, the grade is how many succeed.

A case-by-case check (``Exercise``) compares a function with the reference on each input.
A controller has no single right answer: many control laws park a robot. What counts is
what it achieves, so an :class:`OutcomeExercise` runs the student's function on ``n_runs``
scenarios (the same ones every time: each run's scenario and noise come from its index),
counts the successes and passes at ``required`` or more. Its report says in words how many
runs succeeded and how each other run failed ("collision with the bay's left wall at ...",
"timed out", "outside the bay by 9.6 cm"), and a known wrong controller is recognised by
the failure it produces most often (each :class:`OutcomeMistake` names the failure kinds it
causes), with its hint.

It has the interface of ``Exercise`` that the labs and the tests use: ``exercise_id``,
``title``, ``reference``, ``mistakes``, ``points``, ``evaluate(fn) -> Report``, ``check(fn)``.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from ._core import FAIL_MARK, PASS_MARK, Exercise, Report, remembered

__all__ = ["RunResult", "OutcomeMistake", "OutcomeExercise", "StudentError"]

SHOWN_FAILURES = 5  # failed runs told one by one; the rest are counted by kind


@dataclass(frozen=True)
class RunResult:
    """How one run ended: ``success``, a failure ``kind`` (a short key, "" on success) and the words."""

    success: bool
    kind: str
    words: str


@dataclass(frozen=True)
class OutcomeMistake:
    """A common wrong controller (``answer``), the failure ``kinds`` it produces, and the hint its author needs."""

    name: str
    hint: str
    answer: Callable[..., Any]
    kinds: tuple[str, ...]


class StudentError(Exception):
    """The student's function raised (other than NotImplementedError) on ``given``: what it was called with."""

    def __init__(self, error: Exception, given: str):
        super().__init__(f"{type(error).__name__}: {error}")
        self.error, self.given = error, given


@dataclass(frozen=True)
class OutcomeExercise:
    """A controller to write, graded by its success over ``n_runs`` scenarios.

    ``run_scenario(answer, index) -> RunResult`` runs the student's function on scenario
    ``index`` (0 .. n_runs - 1); it lets NotImplementedError through and wraps any other
    error of the student's function in :class:`StudentError`. The check passes when at
    least ``required`` runs succeed.
    """

    exercise_id: str
    title: str
    reference: Callable[..., Any]
    run_scenario: Callable[[Callable[..., Any], int], RunResult]
    n_runs: int
    required: int
    mistakes: Sequence[OutcomeMistake] = ()
    points: int = 1
    default_hint: str = "watch one run (the cells below draw it) and compare what the robot does with the task above."
    _memo: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        if not 0 < self.required <= self.n_runs:
            raise ValueError(f"required must be in 1..n_runs={self.n_runs}, got {self.required!r}")

    def evaluate(self, answer: Callable[..., Any] | None) -> Report:
        """Run ``answer`` on every scenario and say what was found (never raises for a wrong answer).

        The scenarios repeat exactly, so a function already checked and unchanged since gets
        the report it had (``remembered``): the lab's ``use`` cell after the check is free.
        """
        if answer is None or not callable(answer):
            return self._not_done(f"no function to check (got {answer!r})")
        return remembered(self._memo, answer, lambda: self._evaluate(answer))

    def _evaluate(self, answer: Callable[..., Any]) -> Report:
        results: list[RunResult] = []
        for index in range(self.n_runs):
            try:
                results.append(self.run_scenario(answer, index))
            except NotImplementedError:
                return self._not_done("your function still raises NotImplementedError")
            except StudentError as raised:
                text = "\n".join(
                    [
                        f"{FAIL_MARK} Exercise {self.exercise_id} ({self.title}): not right yet: your function raised an error in run {index + 1}.",
                        f"  input:    {raised.given}",
                        f"  got:      {raised}",
                        "  hint:     call your function on the input above to see where.",
                    ]
                )
                return Report(self.exercise_id, False, True, text)
        successes = sum(r.success for r in results)
        failures = [(i, r) for i, r in enumerate(results) if not r.success]
        head = f"Exercise {self.exercise_id} ({self.title}): succeeded in {successes} of {self.n_runs} runs ({self.required} needed for the points)"
        if successes >= self.required:
            others = "" if not failures else "; " + "; ".join(f"run {i + 1}: {r.words}" for i, r in failures)
            return Report(self.exercise_id, True, True, f"{PASS_MARK} {head}{others}.")
        mistake = self.explain(results)
        lines = [f"{FAIL_MARK} {head}: not right yet."]
        lines += [f"  run {i + 1}: {r.words}" for i, r in failures[:SHOWN_FAILURES]]
        if len(failures) > SHOWN_FAILURES:
            more = Counter(r.kind for _, r in failures[SHOWN_FAILURES:])
            lines.append(f"  and {len(failures) - SHOWN_FAILURES} more runs: " + ", ".join(f"{n} × {k}" for k, n in more.items()))
        lines.append(f"  hint:     {mistake.hint if mistake else self.default_hint}")
        return Report(self.exercise_id, False, True, "\n".join(lines), mistake.name if mistake else None)

    check = Exercise.check  # one line on a pass, ExerciseFailed with the report otherwise

    def explain(self, results: Sequence[RunResult]) -> OutcomeMistake | None:
        """The listed mistake whose failure kinds cover most of the failed runs (the first listed on a tie), or None."""
        kinds = Counter(r.kind for r in results if not r.success)
        best, best_count = None, 0
        for mistake in self.mistakes:
            count = sum(kinds[k] for k in mistake.kinds)
            if count > best_count:
                best, best_count = mistake, count
        # a mistake explains the failures only if it accounts for at least half of them
        return best if best is not None and 2 * best_count >= sum(kinds.values()) else None

    def _not_done(self, why: str) -> Report:
        text = f"{FAIL_MARK} Exercise {self.exercise_id} ({self.title}): not done yet: {why}. Write it in the cell above, then run this cell again."
        return Report(self.exercise_id, False, False, text)
