"""The checking machinery behind every lab's exercises.

An exercise is a function the student writes. Its check runs that function against the
package's reference on many cases, edge cases included, and reports in words:

* a pass is one line;
* a function that still raises ``NotImplementedError`` (what nbgrader leaves in a student
  version) is "not done yet", in one line;
* a wrong answer names the first case it got wrong (the input, what was expected, what came
  back) and, when the answers match a known mistake, the hint for that mistake.

The check raises :class:`ExerciseFailed` (an ``AssertionError``) when the answer is not
right, so an nbgrader check cell scores zero; in Jupyter the error shows as the report's
lines, not as a traceback (``_render_traceback_``, the hook IPython asks of an exception).
"""

from __future__ import annotations

import math
import types
from collections.abc import Callable, MutableMapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Case", "Mistake", "Exercise", "Report", "ExerciseFailed", "ExerciseNotDone", "same_answer"]

PASS_MARK = "✔"
FAIL_MARK = "✘"


@dataclass(frozen=True)
class Case:
    """One input to try: positional ``args`` (and ``kwargs``), with a few words on what it is."""

    args: tuple
    label: str = ""
    kwargs: dict = field(default_factory=dict)

    def describe(self, arg_names: Sequence[str]) -> str:
        named = [f"{name}={_show(value)}" for name, value in zip(arg_names, self.args)]
        named += [f"{name}={_show(value)}" for name, value in self.kwargs.items()]
        text = ", ".join(named)
        return f"{text}   ({self.label})" if self.label else text


@dataclass(frozen=True)
class Mistake:
    """A common wrong answer, written as code, and the hint a student who made it needs."""

    name: str
    hint: str
    answer: Callable[..., Any]


class ExerciseFailed(AssertionError):
    """An exercise's answer is not right yet; its message is the report, in words."""

    def __init__(self, report: Report):
        super().__init__(report.text)
        self.report = report

    def _render_traceback_(self) -> list[str]:  # IPython shows these lines instead of a traceback
        return self.report.text.splitlines()


class ExerciseNotDone(ExerciseFailed):
    """The student's function still raises NotImplementedError (or is missing)."""


@dataclass(frozen=True)
class Report:
    """What a check found: ``passed``, ``done`` (False: still NotImplementedError), the words, the mistake matched."""

    exercise_id: str
    passed: bool
    done: bool
    text: str
    mistake: str | None = None

    def _ipython_display_(self) -> None:
        """Show nothing: a check cell ends in ``check(...)``, whose line is already printed, and
        nbgrader would read a displayed value as the cell's score."""


def same_answer(expected: Any, got: Any, atol: float = 1e-6) -> bool:
    """True when ``got`` equals ``expected``: numbers and arrays to ``atol`` (NaN equals NaN), the rest by ==."""
    if isinstance(expected, (bool, np.bool_)) or isinstance(got, (bool, np.bool_)):
        return isinstance(got, (bool, np.bool_)) and bool(got) == bool(expected)
    if expected is None or got is None:
        return expected is None and got is None
    try:
        e = np.asarray(expected, dtype=float)
        g = np.asarray(got, dtype=float)
    except (TypeError, ValueError):
        return bool(expected == got)
    if e.shape != g.shape:
        return False
    return bool(np.allclose(g, e, rtol=0.0, atol=atol, equal_nan=True))


@dataclass(frozen=True)
class Exercise:
    """A function to write, checked case by case against ``reference``.

    ``compare(expected, got) -> bool`` decides a match (:func:`same_answer` by default);
    ``mistakes`` are tried in order to explain a wrong answer. ``arg_names`` name the
    inputs in a report.
    """

    exercise_id: str
    title: str
    reference: Callable[..., Any]
    cases: Sequence[Case]
    arg_names: Sequence[str]
    mistakes: Sequence[Mistake] = ()
    compare: Callable[[Any, Any], bool] = same_answer
    points: int = 1
    default_hint: str = "compare your function with the equation in the task above, one term at a time."
    _memo: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    # ----- the check --------------------------------------------------------------------------
    def evaluate(self, answer: Callable[..., Any] | None) -> Report:
        """Run ``answer`` on every case and say what was found (never raises for a wrong answer).

        The reference's answers are computed once per process, and so is the report on a
        function already checked and unchanged since (see :func:`remembered`): a lab's
        ``use`` cell after its ``check`` cell costs nothing.
        """
        if answer is None or not callable(answer):
            return self._not_done(f"no function to check (got {answer!r})")
        return remembered(self._memo, answer, lambda: self._evaluate(answer))

    def _expected(self) -> list[Any]:
        """The reference's answer on each case, computed on the first check of the process."""
        if "expected" not in self._memo:
            self._memo["expected"] = [self.reference(*case.args, **case.kwargs) for case in self.cases]
        return self._memo["expected"]

    def _evaluate(self, answer: Callable[..., Any]) -> Report:
        answers = []
        first_wrong = None
        for case, expected in zip(self.cases, self._expected()):
            try:
                got = answer(*case.args, **case.kwargs)
            except NotImplementedError:
                return self._not_done("your function still raises NotImplementedError")
            except Exception as error:  # noqa: BLE001 - a student's bug, reported in words
                return self._report(case, expected, error=error, mistake=self._explain_error(case, error))
            answers.append(got)
            if first_wrong is None and not self.compare(expected, got):
                first_wrong = (case, expected, got)
        if first_wrong is None:
            text = f"{PASS_MARK} Exercise {self.exercise_id} ({self.title}): right on all {len(self.cases)} cases."
            return Report(self.exercise_id, True, True, text)
        case, expected, got = first_wrong
        return self._report(case, expected, got=got, mistake=self.explain(answers, case))

    def check(self, answer: Callable[..., Any] | None) -> Report:
        """Print one line on a pass; raise :class:`ExerciseFailed` with the report otherwise."""
        report = self.evaluate(answer)
        if not report.passed:
            raise (ExerciseFailed if report.done else ExerciseNotDone)(report)
        print(report.text)
        return report

    def explain(self, answers: Sequence[Any], failing: Case) -> Mistake | None:
        """The listed mistake that best explains ``answers`` (one per case), or None.

        A mistake explains the answers when it gives the same answer on the failing case; of
        those, the one that agrees with the student on the most cases wins (the first listed
        on a tie), so two mistakes that differ somewhere each get their own hint.
        """
        index = next(i for i, case in enumerate(self.cases) if case is failing)  # by identity: a case's args may be arrays
        best, best_agreement = None, -1
        for mistake in self.mistakes:
            outputs = [_call_quietly(mistake.answer, case) for case in self.cases]
            if outputs[index] is _FAILED or not self.compare(outputs[index], answers[index]):
                continue
            agreement = sum(out is not _FAILED and self.compare(out, got) for out, got in zip(outputs, answers))
            if agreement > best_agreement:
                best, best_agreement = mistake, agreement
        return best

    def _explain_error(self, case: Case, error: Exception) -> Mistake | None:
        """The first listed mistake that raises the same kind of error on ``case`` (a 0/0 when driving straight, say)."""
        for mistake in self.mistakes:
            try:
                mistake.answer(*case.args, **case.kwargs)
            except type(error):
                return mistake
            except Exception:  # noqa: BLE001 - another kind of error explains nothing here
                continue
        return None

    # ----- the words --------------------------------------------------------------------------
    def _not_done(self, why: str) -> Report:
        text = f"{FAIL_MARK} Exercise {self.exercise_id} ({self.title}): not done yet: {why}. Write it in the cell above, then run this cell again."
        return Report(self.exercise_id, False, False, text)

    def _report(self, case: Case, expected: Any, got: Any = None, error: Exception | None = None, mistake: Mistake | None = None) -> Report:
        lines = [
            f"{FAIL_MARK} Exercise {self.exercise_id} ({self.title}): not right yet.",
            f"  input:    {case.describe(self.arg_names)}",
            f"  expected: {_show(expected)}",
        ]
        if error is not None:
            lines.append(f"  got:      {type(error).__name__}: {error}")
            hint = mistake.hint if mistake else "your function raised an error on this input; call it on the input above to see where."
        else:
            lines.append(f"  got:      {_show(got)}")
            hint = mistake.hint if mistake else self.default_hint
        lines.append(f"  hint:     {hint}")
        return Report(self.exercise_id, False, True, "\n".join(lines), mistake.name if mistake else None)


_FAILED = object()
MEMO_SIZE = 8  # reports kept per exercise


def remembered(memo: MutableMapping, answer: Callable[..., Any], evaluate: Callable[[], Report]) -> Report:
    """``evaluate()``, or the report it gave before for this very function, unchanged since.

    Unchanged means: the same function object, with the same code, defaults, closure and the
    same objects bound to the global names it uses (and to those of the functions it calls).
    A student who edits a cell and runs it defines a new function; one who rebinds a gain
    (``K_Y = 4``) changes a global it uses: both are checked afresh. A global changed in place
    (an array's element) is not seen. Callables other than plain functions are always checked.
    """
    if not isinstance(answer, types.FunctionType):
        return evaluate()
    depends_on = _dependencies(answer)
    entry = memo.get(id(answer))
    if entry is not None and entry[0] is answer and len(entry[1]) == len(depends_on) and all(a is b for a, b in zip(entry[1], depends_on)):
        return entry[2]
    report = evaluate()
    memo[id(answer)] = (answer, depends_on, report)  # holding the objects keeps their ids from being reused
    reports = [key for key in memo if isinstance(key, int)]
    for key in reports[: max(0, len(reports) - MEMO_SIZE)]:
        del memo[key]
    return report


def _dependencies(function: types.FunctionType, depth: int = 3, seen: set | None = None) -> list[Any]:
    """The objects a plain function's answers depend on: its code, defaults, closure, the globals it names; those of the functions it calls, ``depth`` deep."""
    seen = set() if seen is None else seen
    if id(function) in seen:
        return []
    seen.add(id(function))
    code = function.__code__
    found: list[Any] = [function, code, function.__defaults__, function.__kwdefaults__]
    for cell in function.__closure__ or ():
        try:
            found.append(cell.cell_contents)
        except ValueError:  # an empty cell
            found.append(None)
    names, codes = set(), [code]
    while codes:  # the names of nested code too: comprehensions, lambdas
        current = codes.pop()
        names.update(current.co_names)
        codes += [c for c in current.co_consts if isinstance(c, types.CodeType)]
    for name in sorted(names):
        if name in function.__globals__:
            value = function.__globals__[name]
            found.append(value)
            if depth and isinstance(value, types.FunctionType):
                found += _dependencies(value, depth - 1, seen)
    return found


def _call_quietly(function: Callable[..., Any], case: Case) -> Any:
    try:
        return function(*case.args, **case.kwargs)
    except Exception:  # noqa: BLE001 - a mistake that cannot answer this case explains nothing here
        return _FAILED


def _show(value: Any) -> str:
    """A short, readable rendering of an input or answer: arrays rounded, long ones cut."""
    if isinstance(value, float) or isinstance(value, np.floating):
        return _number(float(value))
    if isinstance(value, np.ndarray):
        if value.ndim == 2 and value.size <= 9:  # a small matrix (a rotation, a Jacobian, a 3 x 3 covariance), row by row on one line
            return "[" + ", ".join(_show(row) for row in value) + "]"
        if value.size > 8 or value.ndim > 2:
            return f"array of shape {value.shape}"
        return "[" + ", ".join(_number(float(v)) for v in value.ravel()) + "]"
    if isinstance(value, tuple) and hasattr(value, "_fields"):  # a named tuple
        return f"{type(value).__name__}(" + ", ".join(f"{k}={_show(v)}" for k, v in zip(value._fields, value)) + ")"
    if isinstance(value, (tuple, list)) and len(value) <= 8:
        inner = ", ".join(_show(v) for v in value)
        return f"({inner})" if isinstance(value, tuple) else f"[{inner}]"
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def _number(x: float) -> str:
    if math.isnan(x) or math.isinf(x):
        return str(x)
    if abs(x) < 1e-12:  # rounding noise (cos(pi/2) = 6e-17) reads as 0
        return "0"
    return f"{x:.4g}" if abs(x) >= 1e-4 or x == 0.0 else f"{x:.2e}"
