"""Every exercise of every lab: its reference passes, a blank answer is "not done yet", and each
listed wrong answer gets its own hint. A lab's checks together stay fast."""

import time

import pytest

from turtlelab.exercises import Exercise, all_exercises

EXERCISES = all_exercises()
MISTAKES = [(ex, m) for ex in EXERCISES.values() for m in ex.mistakes]


def _blank(*args, **kwargs):
    raise NotImplementedError


@pytest.mark.parametrize("exercise", EXERCISES.values(), ids=list(EXERCISES))
def test_the_reference_passes_and_a_blank_is_not_done(exercise):
    assert exercise.evaluate(exercise.reference).passed, exercise.evaluate(exercise.reference).text
    blank = exercise.evaluate(_blank)
    assert not blank.passed and not blank.done and "not done yet" in blank.text


@pytest.mark.parametrize(("exercise", "mistake"), MISTAKES, ids=[f"{ex.exercise_id}-{m.name}" for ex, m in MISTAKES])
def test_each_listed_mistake_gets_its_own_hint(exercise, mistake):
    report = exercise.evaluate(mistake.answer)
    assert not report.passed and report.done, f"{exercise.exercise_id}: the mistake {mistake.name!r} passes the check"
    assert report.mistake == mistake.name and mistake.hint in report.text, report.text


def test_mistakes_have_distinct_names_and_hints():
    for exercise in EXERCISES.values():
        names = [m.name for m in exercise.mistakes]
        hints = [m.hint for m in exercise.mistakes]
        assert len(set(names)) == len(names) and len(set(hints)) == len(hints), exercise.exercise_id


@pytest.mark.parametrize("lab", sorted({ex.exercise_id.split(".")[0] for ex in EXERCISES.values()}))
def test_a_labs_checks_together_take_under_two_seconds(lab):
    # case-by-case checks only: an exercise graded by outcome runs whole simulations and has its own budget below
    start = time.perf_counter()
    for exercise in EXERCISES.values():
        if exercise.exercise_id.split(".")[0] == lab and isinstance(exercise, Exercise):
            exercise.evaluate(exercise.reference)
    assert time.perf_counter() - start < 2.0


OUTCOME_EXERCISES = [ex for ex in EXERCISES.values() if not isinstance(ex, Exercise)]


@pytest.mark.parametrize("exercise", OUTCOME_EXERCISES, ids=[ex.exercise_id for ex in OUTCOME_EXERCISES])
def test_an_outcome_check_takes_under_fifteen_seconds(exercise):
    start = time.perf_counter()
    exercise.evaluate(exercise.reference)
    assert time.perf_counter() - start < 15.0
