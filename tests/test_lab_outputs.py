"""What a student sees: every lab, executed top to bottom in a fresh kernel, shows its figures.

nbval checks the labs' claims; this checks their outputs. Each lab runs once under nbclient
with the kernel's matplotlib backend set to Agg, the hardest case: there pyplot shows
nothing and IPython knows no figure type, so a figure appears only if it carries its own
picture, as the package's figures do (``turtlelab.plotting.new_figure``). What shows under
Agg shows under the inline backend of JupyterLab and Notebook 7, in VS Code and under
``nbconvert --execute`` too (``tests/test_plotting.py`` checks the inline formatter).

For every cell: each figure it makes (counted in the kernel, as ``matplotlib.figure.Figure``
instances created while the cell ran) is one ``image/png`` output; no output is a figure's
or an artist's bare text (``<Figure size ...>``, ``<Axes: ...>``); no error, nothing on
stderr (warnings go there); printed text stays short.

To look at the pictures: ``TURTLELAB_LAB_FIGURES=/tmp/figs pytest tests/test_lab_outputs.py``
writes each one there as ``<lab>_<cell id>_<k>.png``.
"""

from __future__ import annotations

import base64
import json
import os
import re
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

from turtlelab.teaching import poll_replies_every_second  # noqa: E402

pytestmark = pytest.mark.slow  # executes every lab in a fresh kernel: the suite runs it, the other interpreters skip it

LABS = sorted((Path(__file__).resolve().parents[1] / "labs").glob("*.ipynb"))

MAX_TEXT_LINES = 30  # per cell
MAX_LINE_CHARS = 120  # a wider line wraps in a notebook's output area

# run in the kernel before the lab: count the figures each cell makes
_COUNT_FIGURES = """
import matplotlib.figure as _mpl_figure

_figures_made, _figures_now = {}, [0]
_figure_init = _mpl_figure.Figure.__init__

def _counting_init(self, *args, **kwargs):
    _figures_now[0] += 1
    _figure_init(self, *args, **kwargs)

def _after_cell(result):
    _figures_made[result.execution_count] = _figures_now[0]
    _figures_now[0] = 0

_mpl_figure.Figure.__init__ = _counting_init
get_ipython().events.register("post_run_cell", _after_cell)
"""
_REPORT_FIGURES = "import json; print(json.dumps(_figures_made))"

# the text IPython prints for an object without a picture: a figure, axes, a list of artists
_BARE_REPR = re.compile(r"Figure size|<Axes[: ]|<matplotlib\.|\[<matplotlib\.| object at 0x")


def execute(path: Path):
    """The lab executed in a fresh kernel, and {execution_count: figures made} per cell."""
    nb = nbformat.read(path, as_version=4)
    nb.cells.insert(0, nbformat.v4.new_code_cell(_COUNT_FIGURES))
    nb.cells.append(nbformat.v4.new_code_cell(_REPORT_FIGURES))
    poll_replies_every_second()  # nbclient can miss a reply after a cell full of widget messages and wait out its timeout
    client = nbclient.NotebookClient(nb, timeout=180, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}})
    client.execute()
    setup, *cells, report = nb.cells
    assert not setup.outputs, setup.outputs
    printed = "".join(o.text for o in report.outputs if o.get("name") == "stdout")
    figures = {int(k): n for k, n in json.loads(printed.strip().splitlines()[-1]).items()}
    return [c for c in cells if c.cell_type == "code"], figures


def pngs(output) -> int:
    return int(output.get("output_type") in ("display_data", "execute_result") and "image/png" in output.get("data", {}))


def problems_of(cell, figures_made: int) -> list[str]:
    """What is wrong with one executed cell's outputs (empty when nothing is)."""
    problems = []
    shown = sum(pngs(o) for o in cell.outputs)
    if shown != figures_made:
        problems.append(f"makes {figures_made} figure(s) but shows {shown} image/png output(s)")
    text_lines = []
    for o in cell.outputs:
        if o.output_type == "error":
            problems.append(f"error {o.ename}: {o.evalue}")
        elif o.output_type == "stream":
            if o.name == "stderr":
                problems.append(f"stderr: {o.text.strip()[:300]}")
            text_lines += o.text.splitlines()
        else:
            data = o.get("data", {})
            plain = data.get("text/plain", "")
            if set(data) == {"text/plain"} and _BARE_REPR.search(plain):
                problems.append(f"shows the bare text {plain[:80]!r} instead of a picture")
            if set(data) == {"text/plain"}:
                text_lines += plain.splitlines()
    if len(text_lines) > MAX_TEXT_LINES:
        problems.append(f"prints {len(text_lines)} lines (at most {MAX_TEXT_LINES})")
    problems += [f"prints a line of {len(line)} characters (at most {MAX_LINE_CHARS}): {line[:60]!r}..." for line in text_lines if len(line) > MAX_LINE_CHARS]
    return problems


def save_pictures(path: Path, cells) -> None:
    folder = os.environ.get("TURTLELAB_LAB_FIGURES")
    if not folder:
        return
    Path(folder).mkdir(parents=True, exist_ok=True)
    for cell in cells:
        images = [o["data"]["image/png"] for o in cell.outputs if pngs(o)]
        for k, image in enumerate(images):
            (Path(folder) / f"{path.stem[:2]}_{cell.get('id')}_{k}.png").write_bytes(base64.b64decode(image))


@pytest.mark.parametrize("path", LABS, ids=[p.stem for p in LABS])
def test_lab_shows_every_figure_and_nothing_broken(path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "agg")  # the kernel inherits it
    cells, figures = execute(path)
    report = {}
    for cell in cells:
        problems = problems_of(cell, figures.get(cell.execution_count, 0))
        if problems:
            first_line = "".join(cell.source).splitlines()[0] if cell.source else ""
            report[f"cell {cell.get('id')} ({first_line[:50]!r})"] = problems
    save_pictures(path, cells)
    assert not report, json.dumps(report, indent=1, ensure_ascii=False)
    assert sum(figures.values()) > 0, f"{path.name} drew no figure at all"
    print(f"{path.stem}: {sum(figures.values())} figures in {sum(1 for n in figures.values() if n)} cells, all shown")
