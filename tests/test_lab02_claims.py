"""Lab 02's claims hold for every seed a student may try: its own cells, run with SEED = 0 .. 19.

The tuning panel's drawing is skipped (the self-check cell asserts on the panel's results, not
on its pixels; tests/test_lab_panel.py checks the drawing).
"""

import pytest

from notebook_code import code_cells, run_lab

pytestmark = pytest.mark.slow  # a lab's cells over many seeds: the suite runs them, the other interpreters skip them

SEEDS = range(20)


@pytest.fixture
def panel_without_drawing(monkeypatch):
    import turtlelab.plotting
    from turtlelab.widgets import TuningPanel

    monkeypatch.setattr(turtlelab.plotting, "draw_move_to", lambda trace, figure: None)
    monkeypatch.setattr(TuningPanel, "_render", lambda self, changed: None)
    monkeypatch.setattr(TuningPanel, "_show", lambda self: None)


@pytest.mark.parametrize("seed", SEEDS)
def test_every_claim_of_lab_02_holds_for_the_seed(seed, panel_without_drawing):
    lab = run_lab("02_move_to.ipynb", SEED=seed)
    # the self-check cell ran to its end: every slider back where the student left it
    assert lab["panel"].values() == lab["yours"] == lab["DEFAULTS"]
    assert lab["trace"].events_of("arrived")


def test_the_self_check_puts_moved_sliders_back(panel_without_drawing):
    from turtlelab.scenarios import move_to_panel

    # a student who moved two sliders before running the self-check cell gets them back
    (self_check,) = [c for c in code_cells("02_move_to.ipynb") if "yours = panel.values()" in c and "def set_sliders" in c]
    panel = move_to_panel(seed=0)
    panel.sliders["k_x"].value = 1.5
    panel.sliders["max_linear_mps"].value = 0.12
    before = panel.values()
    namespace = {"panel": panel}
    exec("import math\nimport numpy as np\nfrom turtlelab import LAB_LIMITS, Gains\n" + self_check, namespace)
    assert panel.values() == before and panel.result.events_of("arrived")
