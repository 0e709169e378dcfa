"""turtlelab.plotting: figures that show themselves in any front end, and what they draw."""

import base64
import subprocess
import sys

import numpy as np
import pytest

from turtlelab.plotting import LabFigure, new_figure, plot_world

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


class _Shell:
    """Just what IPython's figure-format set-up needs of a shell: its display formatter."""

    def __init__(self):
        from IPython.core.formatters import DisplayFormatter

        self.display_formatter = DisplayFormatter()


def png_size(data: bytes | str) -> tuple[int, int]:
    """Width and height of a PNG, as bytes or as the base64 text IPython's printers may give."""
    data = base64.b64decode(data) if isinstance(data, str) else data
    assert data[:8] == PNG_MAGIC
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def a_figure() -> LabFigure:
    from turtlelab import load_world

    figure = new_figure((4.0, 3.0), dpi=50)
    plot_world(load_world("square"), figure.add_subplot())
    return figure


def test_a_figure_is_an_image_without_any_backend_set_up():
    # IPython's formatter as a kernel has it before pyplot is ever imported: no figure printer
    formats, _ = _Shell().display_formatter.format(a_figure())
    assert png_size(formats["image/png"]) == (200, 150)  # the figure's own size: 4 x 3 in at 50 dpi
    assert formats["text/plain"].startswith("<LabFigure size")  # the text fallback beside it


def test_a_figure_is_an_image_with_the_inline_backends_printer():
    # what matplotlib-inline installs (JupyterLab, Notebook 7): a printer for every Figure, which comes first
    from IPython.core.pylabtools import select_figure_formats

    shell = _Shell()
    select_figure_formats(shell, {"png"})
    formats, _ = shell.display_formatter.format(a_figure())
    width, height = png_size(formats["image/png"])
    assert width > 100 and height > 100 and (width, height) != (200, 150)  # its printer drew it, to a tight box


def test_new_figure_leaves_pyplot_alone():
    code = (
        "import sys, turtlelab.plotting as p; p.new_figure().add_subplot(); "
        "print(*(m in sys.modules for m in ('matplotlib.pyplot', 'turtlelab.localisation', 'turtlelab.sim', 'turtlelab.robot')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    # no pyplot (nothing shows a figure twice); the EKF figures load on use; no backend
    assert out == ["False"] * 4


def test_ekf_figures_load_on_first_use():
    import turtlelab.plotting as plotting

    assert plotting.plot_nees.__module__ == "turtlelab.plotting.ekf"
    with pytest.raises(AttributeError, match="no attribute 'plot_nothing'"):
        plotting.plot_nothing  # noqa: B018


def test_every_public_name_is_there():
    import turtlelab.plotting as plotting

    assert all(callable(getattr(plotting, name)) for name in plotting.__all__)


def test_maps_have_a_key_for_their_grey_levels():
    from turtlelab import load_world
    from turtlelab.mapping import OccupancyGrid
    from turtlelab.plotting import plot_maps

    room = load_world("parking")
    grid = OccupancyGrid.covering(room.bounds)
    figure = plot_maps({"empty": (grid, np.zeros((2, 3)))}, room=room)
    map_ax, key_ax = figure.axes
    assert [t.get_text() for t in key_ax.get_yticklabels()] == ["free", "unknown", "occupied"]
    (image,) = map_ax.images
    assert np.allclose(image.get_array(), 0.5) and image.get_cmap().name == "gray_r"  # unknown is mid-grey
    assert png_size(figure.png())[0] > 0


def test_offset_cases_share_one_legend_below_the_panels():
    from turtlelab import Circle, SearchBox, Wall, World, scan_offset
    from turtlelab.plotting import plot_offset_cases
    from turtlelab.sim import SimRobot

    box = SearchBox(0.3, 0.2)
    cases = {}
    for name, post in {"left": (0.2, 0.08), "behind": (-0.2, 0.05)}.items():
        world = World(name, walls=(Wall((-1.0, -0.45), (1.5, -0.45)),), circles=(Circle(post, 0.02),))
        scan = SimRobot(world, start=(0, 0, 0), noise=False, seed=0).scan()
        cases[name] = (scan, scan_offset(scan, box))
    figure = plot_offset_cases(cases, box)
    assert len(figure.axes) == 2 and all(ax.get_legend() is None for ax in figure.axes)
    (legend,) = figure.legends
    labels = [t.get_text() for t in legend.get_texts()]
    assert "closest point (in box)" in labels and "closest point (outside box)" in labels
    figure.canvas.draw()
    legend_box = legend.get_window_extent()
    assert all(legend_box.y1 <= ax.get_window_extent().y0 for ax in figure.axes)  # below the panels, hiding none
    assert [ax.get_title() for ax in figure.axes] == ["left\noffset -0.15 m", "behind\noffset +0.00 m"]


def test_format_table_is_one_line_per_field():
    from turtlelab.notebook import format_table

    text = format_table([{"method": "report", "cases": 4, "rate": 0.5}, {"method": "bay", "cases": 4, "rate": 1.0}])
    assert text.splitlines() == ["       report   bay", "cases       4     4", "rate     0.50  1.00"]
    assert format_table([]) == "(no rows)"


def _offset_result(th_x, th_y=0.2):
    from turtlelab import Circle, SearchBox, World, scan_offset
    from turtlelab.sim import SimRobot

    if "scan" not in _offset_result.__dict__:
        world = World("posts", circles=(Circle((0.25, 0.12), 0.02), Circle((0.40, -0.10), 0.02)))
        _offset_result.scan = SimRobot(world, start=(0, 0, 0), noise=False, seed=0).scan()
    box = SearchBox(th_x, th_y)
    return {"scan": _offset_result.scan, "box": box, "offset": scan_offset(_offset_result.scan, box)}


def test_offset_panel_moves_only_the_box_and_its_marks():
    from turtlelab.plotting import draw_offset

    figure = new_figure((5, 5))
    refresh = draw_offset(_offset_result(0.15), figure)  # too shallow: no offset
    (ax,) = figure.axes
    assert ax.get_title() == "closest point outside the box: offset +0.00 m"
    scene = list(ax.lines[:2])  # the scan and the LiDAR: never redrawn
    changed = refresh(_offset_result(0.35))
    assert ax.get_title() == "closest point in the box: offset -0.15 m" and ax.title in changed
    assert ax.lines[:2] == scene and not any(artist in changed for artist in scene)
    (box,) = [p for p in ax.patches if p.get_label().startswith("search box")]  # replaced, not added to
    assert np.allclose(box.get_xy().max(axis=0), [0.35, 0.2])


def test_panel_lays_sliders_two_to_a_row_and_carries_a_picture():
    from turtlelab.plotting import draw_offset
    from turtlelab.widgets import TuningPanel, log_slider, slider

    panel = TuningPanel(
        lambda th_x, th_y, spare: _offset_result(th_x, th_y),
        draw_offset,
        sliders={"th_x": slider(0.3, 0.05, 0.6, 0.01), "th_y": slider(0.2, 0.05, 0.4, 0.01), "spare": log_slider(0.01, 0.001, 1.0)},
        figsize=(5, 5),
    )
    grid = panel.widget.children[0]
    assert grid.layout.grid_template_columns == "repeat(2, minmax(0, 1fr))" and len(grid.children) == 3
    panel.sliders["spare"].description = "Q: heading σ per metre driven [rad/m]"  # a long label: one slider a row
    assert panel.widget.children[0].layout.grid_template_columns == "repeat(1, minmax(0, 1fr))"
    bundle = panel._repr_mimebundle_()
    assert "application/vnd.jupyter.widget-view+json" in bundle
    assert png_size(bundle["image/png"]) == (500, 500)  # a picture for front ends without widgets


def test_a_panels_png_is_its_picture_pixel_for_pixel():
    import io

    from PIL import Image

    from turtlelab import ConfigError
    from turtlelab.plotting.png import encode_png

    rng = np.random.default_rng(0)
    opaque = rng.integers(0, 256, (7, 5, 4), dtype=np.uint8)
    opaque[..., 3] = 255
    back = Image.open(io.BytesIO(encode_png(opaque)))  # the oracle: Pillow's decoder
    assert back.mode == "RGB" and back.size == (5, 7)  # opaque: the alpha channel is left out
    np.testing.assert_array_equal(np.asarray(back), opaque[..., :3])
    seethrough = opaque.copy()
    seethrough[3, 2, 3] = 40
    back = Image.open(io.BytesIO(encode_png(seethrough)))
    assert back.mode == "RGBA"
    np.testing.assert_array_equal(np.asarray(back), seethrough)
    with pytest.raises(ConfigError, match=r"rgba must be a \(height, width, 4\) uint8 array"):
        encode_png(opaque[..., :3])


def test_log_slider_spreads_decades_evenly_and_refuses_bad_ranges():
    from turtlelab import ConfigError
    from turtlelab.widgets import log_slider

    s = log_slider(0.015, 0.002, 0.2, "R: range σ [m]")
    assert (s.min, s.max) == pytest.approx((np.log10(0.002), np.log10(0.2)))
    assert 0.4 < (np.log10(0.015) - s.min) / (s.max - s.min) < 0.5  # mid-track, not squeezed to the left
    with pytest.raises(ConfigError, match="log_slider min must be > 0"):
        log_slider(0.1, 0.0, 1.0)
    with pytest.raises(ConfigError, match=r"log_slider value must lie in \[0.01, 1.0\], got 2"):
        log_slider(2, 0.01, 1.0)


def test_panel_cache_takes_a_setting_seen_before_without_simulating_again():
    from turtlelab import ConfigError
    from turtlelab.plotting import draw_offset
    from turtlelab.widgets import TuningPanel, slider

    calls = []

    def simulate(th_x, th_y):
        calls.append((th_x, th_y))
        return _offset_result(th_x, th_y)

    panel = TuningPanel(simulate, draw_offset, sliders={"th_x": slider(0.3, 0.05, 0.6, 0.01), "th_y": slider(0.2, 0.05, 0.4, 0.01)}, figsize=(5, 5), cache_size=2)
    first = panel.result
    panel.sliders["th_x"].value = 0.4
    panel.sliders["th_x"].value = 0.3  # back: the first result, drawn again
    assert panel.result is first and calls == [(0.3, 0.2), (0.4, 0.2)]
    assert (panel.runs, panel.simulations) == (3, 2)
    panel.sliders["th_x"].value = 0.1 + 0.2  # 0.30000000000000004, as a browser's step may send it: the same setting
    assert panel.result is first and panel.simulations == 2
    panel.sliders["th_x"].value = 0.3
    panel.sliders["th_x"].value = 0.5  # a third setting pushes out the oldest used, 0.4
    panel.sliders["th_x"].value = 0.4
    assert calls[-2:] == [(0.5, 0.2), (0.4, 0.2)] and panel.simulations == 4
    uncached = TuningPanel(simulate, draw_offset, sliders={"th_x": slider(0.3, 0.05, 0.6, 0.01)} | {"th_y": slider(0.2, 0.05, 0.4, 0.01)})
    uncached.sliders["th_x"].value = 0.4
    uncached.sliders["th_x"].value = 0.3
    assert uncached.simulations == 3 and uncached.result is not first  # no cache by default: simulate may not be pure
    with pytest.raises(ConfigError, match=r"cache_size must be an integer >= 0 \(0: no cache\), got -1"):
        TuningPanel(simulate, draw_offset, sliders={"th_x": slider(0.3, 0.05, 0.6, 0.01)}, cache_size=-1)


def test_panel_set_moves_several_sliders_with_one_run():
    from turtlelab import ConfigError
    from turtlelab.plotting import draw_offset
    from turtlelab.widgets import TuningPanel, slider

    calls = []

    def simulate(th_x, th_y):
        calls.append((th_x, th_y))
        return _offset_result(th_x, th_y)

    panel = TuningPanel(simulate, draw_offset, sliders={"th_x": slider(0.3, 0.05, 0.6, 0.01), "th_y": slider(0.2, 0.05, 0.4, 0.01)}, figsize=(5, 5))
    panel.set(th_x=0.4, th_y=0.25)
    assert calls == [(0.3, 0.2), (0.4, 0.25)] and panel.runs == 2  # one run for both, none in between
    assert panel.values() == {"th_x": 0.4, "th_y": 0.25}
    panel.sliders["th_x"].value = 0.5  # a slider on its own still re-runs at once
    assert calls[-1] == (0.5, 0.25) and panel.runs == 3
    with pytest.raises(ConfigError, match="unknown slider 'th_z'"):
        panel.set(th_z=0.1)
    assert panel.runs == 3


def test_panel_without_drawing_reruns_every_change_and_draws_once_at_the_end():
    from turtlelab.plotting import draw_offset
    from turtlelab.widgets import TuningPanel, slider

    panel = TuningPanel(lambda th_x, th_y: _offset_result(th_x, th_y), draw_offset, sliders={"th_x": slider(0.3, 0.05, 0.6, 0.01), "th_y": slider(0.2, 0.05, 0.4, 0.01)}, figsize=(5, 5))
    first_png = panel.png()
    with panel.without_drawing():
        panel.sliders["th_x"].value = 0.15
        assert panel.result["offset"].offset_m == 0.0  # the result follows each change ...
        panel.sliders["th_x"].value = 0.35
        assert panel.result["offset"].side == "left"
        assert panel.png() == first_png  # ... the figure does not
    assert panel.runs == 3
    drawn_png = panel.png()
    assert drawn_png != first_png  # drawn when the block ended
    with panel.without_drawing():
        pass  # nothing changed: nothing drawn
    assert panel.png() == drawn_png
    panel.sliders["th_x"].value = 0.15  # outside the block: drawn at once again
    assert panel.png() != drawn_png
