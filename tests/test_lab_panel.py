"""Lab 02's tuning panel, headless: a slider change re-runs the closed loop and redraws it."""

import numpy as np
import pytest

from turtlelab.scenarios import MOVE_TO, move_to_panel, simulate_move_to


@pytest.fixture
def panel():
    return move_to_panel(seed=0)


def path_line(panel):
    ax_path = panel.figure.axes[0]
    (truth,) = [line for line in ax_path.lines if line.get_label() == "ground truth"]
    return np.asarray(truth.get_xydata())


def speed_lines(panel):
    ax_v, ax_w = panel.figure.axes[1:3]  # v and w each on their own axes
    v, w = ax_v.lines[0], ax_w.lines[0]
    return np.asarray(v.get_ydata()), np.asarray(w.get_ydata())


def test_panel_has_the_four_sliders_and_starts_with_a_successful_run(panel):
    assert set(panel.sliders) == {"k_x", "k_theta", "max_linear_mps", "max_angular_radps"}
    assert panel.runs == 1
    trace = panel.result
    assert trace.events_of("arrived") and not trace.collided
    assert np.hypot(*(trace.truth[-1, :2] - MOVE_TO.goal_W)) < 0.03
    assert path_line(panel) == pytest.approx(trace.truth[:, :2])


def test_k_x_slider_reruns_the_simulation_and_changes_the_plotted_path(panel):
    before_path, before_trace = path_line(panel), panel.result
    panel.sliders["k_x"].value = 0.2
    assert panel.runs == 2 and panel.result is not before_trace
    after_path = path_line(panel)
    assert after_path == pytest.approx(panel.result.truth[:, :2])
    assert after_path.shape != before_path.shape or not np.allclose(after_path, before_path)
    # a small K_x means a slow approach: the run takes longer
    assert panel.result.duration_s > before_trace.duration_s + 5.0
    # the same values give the same run as simulating directly (the seed is fixed)
    direct = simulate_move_to(0.2, 2.5, seed=0)
    assert direct.truth == pytest.approx(panel.result.truth)


def test_limit_sliders_saturate_the_plotted_speeds(panel):
    panel.sliders["max_linear_mps"].value = 0.08
    v, w = speed_lines(panel)
    assert v.max() == pytest.approx(0.08)
    panel.sliders["max_angular_radps"].value = 1.0
    v, w = speed_lines(panel)
    assert np.abs(w).max() == pytest.approx(1.0)
    assert panel.runs == 3


def test_k_theta_zero_never_turns_and_never_arrives(panel):
    panel.sliders["k_theta"].value = 0.0
    v, w = speed_lines(panel)
    assert np.all(w == 0.0)
    assert not panel.result.events_of("arrived") and panel.result.events_of("timeout")


def test_refresh_moves_the_lines_without_rebuilding_the_figure(panel):
    axes_before = list(panel.figure.axes)
    n_patches = len(panel.figure.axes[0].patches)
    panel.sliders["k_theta"].value = 5.0
    assert panel.figure.axes == axes_before  # the same axes, moved lines
    assert len(panel.figure.axes[0].patches) == n_patches  # the old end pose was replaced, not added to
    assert path_line(panel) == pytest.approx(panel.result.truth[:, :2])
    v, _ = speed_lines(panel)
    assert v == pytest.approx(panel.result.sent[:, 0])
    # the dashed limit lines follow the limit sliders, each on its own axes
    panel.sliders["max_angular_radps"].value = 1.5
    w_limits = panel.figure.axes[2].lines[1].get_ydata()
    assert np.nanmax(w_limits) == pytest.approx(1.5) and np.nanmin(w_limits) == pytest.approx(-1.5)
    panel.sliders["max_linear_mps"].value = 0.1
    assert np.nanmax(panel.figure.axes[1].lines[1].get_ydata()) == pytest.approx(0.1)
    # each axes holds its own limit: v's 0.1 m/s is not a flat line near zero on a +-2.5 scale
    assert 0.1 < panel.figure.axes[1].get_ylim()[1] < 0.2 and panel.figure.axes[2].get_ylim()[1] > 1.5
    assert panel.png().startswith(b"\x89PNG")
