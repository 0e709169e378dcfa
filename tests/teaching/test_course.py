"""The course plumbing without running nbgrader: reading a lab's graded cells, laying out a
course, bad input, and the instructor's guide naming every exercise the labs hold."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

import practice_lab
from turtlelab import ConfigError, teaching
from turtlelab.cli import main

ROOT = Path(__file__).resolve().parents[2]
LABS_DIR = ROOT / "labs"


@pytest.fixture
def practice():
    return practice_lab.build(LABS_DIR / "01_frames.ipynb")


def _practice_cell(notebook):
    """The practice exercise's graded cell (lab 01's own exercises come before it)."""
    (graded,) = [g for g in teaching.graded_cells(notebook) if g.grade_id == practice_lab.GRADE_ID]
    return graded


def test_graded_cells_find_the_check_its_points_and_the_answer_cell(practice):
    graded = _practice_cell(practice)
    assert graded.grade_id == practice_lab.GRADE_ID and graded.points == practice_lab.POINTS
    assert practice["cells"][graded.cell]["metadata"]["nbgrader"]["grade"] is True
    assert "def heading_error" in practice["cells"][graded.answer_cell]["source"]
    assert (graded.exercise_id, graded.function) == (None, None)  # an inline Exercise, not check("id", fn)


def test_a_check_call_names_the_exercise_and_the_function_defined_above(practice):
    cells = practice["cells"]
    cells.insert(-1, {"cell_type": "code", "metadata": {"nbgrader": {"solution": True, "grade": False, "grade_id": "other"}}, "source": "def other():\n    pass\n", "outputs": [], "execution_count": None})
    cells[-1]["source"] = 'from turtlelab.exercises import check\ncheck("1.3", heading_error)\n'
    graded = _practice_cell(practice)
    assert (graded.exercise_id, graded.function) == ("1.3", "heading_error")
    assert "def heading_error" in cells[graded.answer_cell]["source"]  # the cell defining it, not the nearest
    source = teaching.mistake_source(graded, 2)
    assert 'heading_error = _exercise("1.3").mistakes[2].answer' in source.replace("'", '"')


def test_with_answer_appends_to_a_copy_and_the_new_definition_wins(practice):
    graded = _practice_cell(practice)
    changed = teaching.with_answer(practice, graded, practice_lab.WRONG_ANSWER)
    text = changed["cells"][graded.answer_cell]["source"]
    assert text.startswith(practice["cells"][graded.answer_cell]["source"].rstrip("\n")) and text.endswith(practice_lab.WRONG_ANSWER)
    assert practice["cells"][graded.answer_cell]["source"] == practice_lab.ANSWER  # the original is untouched
    namespace = {"math": __import__("math"), "world_to_robot": __import__("turtlelab").world_to_robot}
    exec(text, namespace)
    assert namespace["heading_error"]((0.0, 1.0), (0.0, 0.0, 0.0)) == pytest.approx(90.0)  # the wrong one, in degrees


def test_make_course_lays_out_sources_and_a_config_it_keeps(tmp_path):
    names = teaching.make_course(tmp_path, LABS_DIR, ["02_move_to"], course_id="robotics101")
    assert names == ["02_move_to"]
    copied = tmp_path / "source" / "02_move_to" / "02_move_to.ipynb"
    assert copied.read_bytes() == (LABS_DIR / "02_move_to.ipynb").read_bytes()
    config = (tmp_path / "nbgrader_config.py").read_text()
    assert "c.CourseDirectory.course_id = 'robotics101'" in config and f"c.CourseDirectory.root = {str(tmp_path.resolve())!r}" in config
    (tmp_path / "nbgrader_config.py").write_text(config + "c.Execute.timeout = 5\n")
    teaching.make_course(tmp_path, LABS_DIR)  # again, every lab: the instructor's edit stays
    assert (tmp_path / "nbgrader_config.py").read_text().endswith("c.Execute.timeout = 5\n")
    assert sorted(p.name for p in (tmp_path / "source").iterdir()) == teaching.lab_names(LABS_DIR)


def test_the_default_labs_are_the_checkouts():
    assert teaching.default_labs_dir() == LABS_DIR
    assert teaching.lab_names() == sorted(p.stem for p in LABS_DIR.glob("*.ipynb")) and len(teaching.lab_names()) >= 7


def test_bad_labs_are_named(tmp_path):
    with pytest.raises(ConfigError, match=r"unknown lab '02_moveto'.*Did you mean '02_move_to'"):
        teaching.make_course(tmp_path, LABS_DIR, ["02_moveto"])
    with pytest.raises(ConfigError, match=r"labs_dir=.*holds no \.ipynb notebooks"):
        teaching.lab_names(tmp_path)
    with pytest.raises(ConfigError, match=r"labs_dir=.*nowhere.*is not a folder"):
        teaching.lab_names(tmp_path / "nowhere")


def test_a_failing_nbgrader_command_says_what_failed(tmp_path):
    with pytest.raises(teaching.NbgraderError, match=r"`nbgrader generate_assignment no_such_lab` failed"):
        teaching.nbgrader(tmp_path, "generate_assignment", "no_such_lab")


def test_assignments_list_prints_every_graded_cell(tmp_path, capsys):
    (tmp_path / "00_practice.ipynb").write_text(json.dumps(practice_lab.build(LABS_DIR / "01_frames.ipynb")))
    assert main(["assignments", "list", "--labs", str(tmp_path)]) == 0
    rows = capsys.readouterr().out.splitlines()[2:]
    lab01 = teaching.graded_cells(LABS_DIR / "01_frames.ipynb")
    assert len(rows) == len(lab01) + 1 and rows[-1] == f"| `00_practice` | — | `{practice_lab.GRADE_ID}` | 2 |"
    assert rows[0] == f"| `00_practice` | {lab01[0].exercise_id} | `{lab01[0].grade_id}` | {lab01[0].points:g} |"


def test_the_guide_names_every_lab_and_every_exercise_with_its_points():
    guide = (ROOT / "docs" / "teaching.md").read_text(encoding="utf-8")
    for lab in teaching.lab_names(LABS_DIR):
        assert f"`{lab}`" in guide, f"docs/teaching.md does not name the lab {lab}"
        for graded in teaching.graded_cells(LABS_DIR / f"{lab}.ipynb"):
            row = re.search(rf"^\|[^\n]*\b{re.escape(graded.exercise_id or graded.grade_id)}\b[^\n]*$", guide, re.M)
            assert row, f"docs/teaching.md has no table row for exercise {graded.exercise_id} ({lab}, `{graded.grade_id}`)"
            assert f"| {graded.points:g} |" in row.group(0), f"docs/teaching.md: exercise {graded.exercise_id} is worth {graded.points:g} points in {lab}"
    assert "TODO" not in guide and "TBD" not in guide


def test_replies_are_polled_in_slices_until_they_come_or_the_timeout_passes(monkeypatch):
    import asyncio
    from queue import Empty

    from jupyter_client.channels import AsyncZMQSocketChannel

    waits, ready_after = [], 3

    async def one_wait(self, timeout=None):  # a reply that is there only on the third look
        waits.append(timeout)
        if len(waits) < ready_after:
            await asyncio.sleep(timeout)
            raise Empty
        return {"msg_type": "execute_reply"}

    monkeypatch.setattr(AsyncZMQSocketChannel, "get_msg", one_wait)
    teaching.poll_replies_every_second(slice_s=0.01)
    teaching.poll_replies_every_second(slice_s=0.01)  # once only
    channel = object.__new__(AsyncZMQSocketChannel)
    assert asyncio.run(channel.get_msg(timeout=None)) == {"msg_type": "execute_reply"}
    assert waits == [0.01, 0.01, 0.01]  # an endless wait, in slices
    waits.clear()
    ready_after = 100
    with pytest.raises(Empty):
        asyncio.run(channel.get_msg(timeout=0.025))
    assert len(waits) >= 2 and all(w <= 0.01 for w in waits) and sum(waits) <= 0.025 + 1e-9  # the timeout still holds
