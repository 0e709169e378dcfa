"""Every lab run in JupyterLab and in Notebook 7 shows every figure as a picture.

The oracle is the lab executed by nbclient in a fresh kernel (``tests/test_lab_outputs.py``'s
``execute``): the number of ``image/png`` outputs of each code cell. In the browser the same
lab is opened, run with Run → Run All Cells, and each code cell must show as many decoded
``<img>`` elements, no text of a bare figure (``<Figure size ...>``) and no error or stderr
output. The panels' pictures sit inside their widgets' output, so this also checks that the
widgets render in each front end, and a key press (JupyterLab) or a click (Notebook 7) on each panel's first
slider must bring a new picture (the time it takes is recorded with ``TURTLELAB_BROWSER_TIMES=<file>``).

``TURTLELAB_BROWSER_SHOTS=<folder>`` saves a screenshot of every cell that shows a figure.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from jupyter_pages import (
    CODE_CELLS, cells_with_sliders, error_outputs, figures_per_cell, open_notebook, output_texts, run_all_cells, slider_change_s, wait_until_idle,
)
from test_lab_outputs import _BARE_REPR, execute, pngs

pytestmark = pytest.mark.browser

LABS = sorted((Path(__file__).resolve().parents[2] / "labs").glob("*.ipynb"))
_oracle: dict[str, list[int]] = {}


def pictures_by_nbclient(path: Path) -> list[int]:
    """The ``image/png`` outputs of each code cell, the lab executed by nbclient (once a session)."""
    if path.name not in _oracle:
        cells, _ = execute(path)
        _oracle[path.name] = [sum(pngs(o) for o in cell.outputs) for cell in cells]
    return _oracle[path.name]


def save_screenshots(page, prefix: str, shown: list[int]) -> None:
    """With ``TURTLELAB_BROWSER_SHOTS=<folder>``: a screenshot of each code cell that shows a figure."""
    folder = os.environ.get("TURTLELAB_BROWSER_SHOTS")
    if not folder:
        return
    Path(folder).mkdir(parents=True, exist_ok=True)
    cells = page.locator(CODE_CELLS)
    for index, count in enumerate(shown):
        if count:
            cells.nth(index).scroll_into_view_if_needed()
            cells.nth(index).screenshot(path=str(Path(folder) / f"{prefix}_cell{index:02d}.png"))


def record_times(line: str) -> None:
    """With ``TURTLELAB_BROWSER_TIMES=<file>``: the panels' timings appended there (not asserted: a benchmark's job)."""
    if os.environ.get("TURTLELAB_BROWSER_TIMES"):
        with open(os.environ["TURTLELAB_BROWSER_TIMES"], "a") as out:
            out.write(line + "\n")


@pytest.mark.parametrize("path", LABS, ids=[p.stem for p in LABS])
def test_every_figure_is_drawn_in_the_browser(path, server, page):
    expected = pictures_by_nbclient(path)
    open_notebook(page, server, path.name)
    run_all_cells(page)
    wait_until_idle(page, server, path.name)
    shown = figures_per_cell(page)
    texts = output_texts(page)
    save_screenshots(page, f"{server.app}_{path.stem[:2]}", shown)
    assert sum(expected) > 0, f"nbclient saw no figure in {path.name}"
    assert shown == expected, f"{server.app}: pictures per code cell in the page {shown}, nbclient's outputs {expected}"
    assert not [t for t in texts if _BARE_REPR.search(t)], [t[:200] for t in texts if _BARE_REPR.search(t)]
    assert not error_outputs(page), error_outputs(page)
    for cell in cells_with_sliders(page):  # a panel: a key press on its first slider draws a new picture
        before = page.locator(CODE_CELLS).nth(cell).locator(".widget-readout").first.inner_text()
        # three settings the panel has not seen, then two steps back to ones it has (its cache)
        if server.app == "lab":  # keys (Notebook 7 keeps the arrow keys for itself: the mouse there)
            times_s = [slider_change_s(page, cell, 0, key) for key in ("ArrowRight",) * 3 + ("ArrowLeft",) * 2]
        else:
            times_s = [slider_change_s(page, cell, 0, click_dx_px=dx) for dx in (30, 30, 30, -30, -30)]
        after = page.locator(CODE_CELLS).nth(cell).locator(".widget-readout").first.inner_text()
        assert after != before, f"the slider's readout stayed at {before} after a key press"
        record_times(f"{server.app} {path.stem} cell {cell}: {'key press' if server.app == 'lab' else 'click'} to new picture [s] " + " ".join(f"{t:.3f}" for t in times_s))
