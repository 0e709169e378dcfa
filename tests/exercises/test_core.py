"""The exercise checker itself, on a toy exercise: words on a pass, a not-done, a wrong answer and a known mistake."""

import math

import pytest

from turtlelab.exercises import Case, Exercise, ExerciseFailed, ExerciseNotDone, Mistake


def _hypot(x, y):
    return math.hypot(x, y)


TOY = Exercise(
    "0.1",
    "length of a vector",
    reference=_hypot,
    cases=[Case((3.0, 4.0), "a 3-4-5 triangle"), Case((-1.0, 0.0), "pointing backward"), Case((0.0, 0.0), "zero")],
    arg_names=("x", "y"),
    mistakes=[
        Mistake("squared", "you returned x^2 + y^2: take the square root.", lambda x, y: x * x + y * y),
        Mistake("signed", "a length is never negative: square before you add.", lambda x, y: x + y),
    ],
)


def test_a_right_answer_prints_one_line(capsys):
    report = TOY.check(lambda x, y: (x * x + y * y) ** 0.5)
    out = capsys.readouterr().out
    assert report.passed and out.count("\n") == 1 and "right on all 3 cases" in out


def test_an_unfinished_answer_is_not_done_yet():
    def blank(x, y):
        raise NotImplementedError

    with pytest.raises(ExerciseNotDone, match=r"Exercise 0.1 \(length of a vector\): not done yet"):
        TOY.check(blank)


@pytest.mark.parametrize("mistake", TOY.mistakes, ids=lambda m: m.name)
def test_each_listed_mistake_gets_its_own_hint(mistake):
    report = TOY.evaluate(mistake.answer)
    assert not report.passed and report.done and report.mistake == mistake.name
    assert mistake.hint in report.text and "input:" in report.text and "expected:" in report.text


def test_an_unknown_wrong_answer_names_the_case_and_what_came_back():
    with pytest.raises(ExerciseFailed) as raised:
        TOY.check(lambda x, y: 2.0)
    text = str(raised.value)
    assert "x=3, y=4   (a 3-4-5 triangle)" in text and "expected: 5" in text and "got:      2" in text
    assert raised.value._render_traceback_() == text.splitlines()  # Jupyter shows the words, no traceback


def test_an_answer_that_raises_is_reported_not_propagated():
    report = TOY.evaluate(lambda x, y: 1 / 0)
    assert not report.passed and "ZeroDivisionError" in report.text


# ----- a function checked once and unchanged since is not run again -------------------------------
SCALE = 1.0
calls = []


def _helper(x, y):
    calls.append((x, y))
    return SCALE * math.hypot(x, y)


def _student(x, y):
    return _helper(x, y)


def _fresh_toy():
    return Exercise("0.2", "length of a vector", reference=_hypot, cases=TOY.cases, arg_names=("x", "y"), mistakes=TOY.mistakes)


def test_an_unchanged_function_gets_its_report_again_without_running():
    toy = _fresh_toy()
    calls.clear()
    first = toy.evaluate(_student)
    assert first.passed and len(calls) == len(toy.cases)
    assert toy.evaluate(_student) is first and len(calls) == len(toy.cases)  # the use cell after the check


def test_a_global_rebound_even_in_a_function_called_is_checked_afresh():
    global SCALE
    toy = _fresh_toy()
    assert toy.evaluate(_student).passed
    SCALE = 2.0  # a gain rebound in another cell: _student itself is the same object
    try:
        report = toy.evaluate(_student)
        assert not report.passed and "expected: 5" in report.text and "got:      10" in report.text
    finally:
        SCALE = 1.0
    assert toy.evaluate(_student).passed


def test_a_function_defined_again_is_checked_afresh_and_the_reference_runs_once_per_process():
    toy = _fresh_toy()
    reference_calls = []
    counted = Exercise("0.3", "length", reference=lambda x, y: reference_calls.append(1) or math.hypot(x, y), cases=TOY.cases, arg_names=("x", "y"))
    for _ in range(3):
        assert not counted.evaluate(lambda x, y: x + y).passed  # a new function object each time: evaluated each time
    assert len(reference_calls) == len(TOY.cases)
    assert toy.evaluate(lambda x, y: math.hypot(x, y)).passed and not toy.evaluate(lambda x, y: x * x + y * y).passed
