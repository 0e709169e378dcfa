"""Run a lab's own code cells in this process, with its parameters changed, as a student would.

The claims tests vary what a lab invites the student to vary (the seed, the direction, the
pause) and run exactly the lab's cells, asserts included. Figure-only cells are skipped: they
assert nothing and cost time.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
from pathlib import Path

LABS = Path(__file__).resolve().parents[1] / "labs"


def code_cells(notebook: str) -> list[str]:
    cells = json.loads((LABS / notebook).read_text(encoding="utf-8"))["cells"]
    return ["".join(cell["source"]) for cell in cells if cell["cell_type"] == "code"]


def run_lab(notebook: str, **parameters) -> dict:
    """Run the lab's code cells with each ``NAME = value`` line of ``parameters`` replaced; the namespace after.

    Each parameter must be set by exactly one line of the lab (so a renamed parameter fails here,
    not silently). Output is swallowed; an AssertionError names the cell it came from.
    """
    cells = code_cells(notebook)
    for name, value in parameters.items():
        pattern = re.compile(rf"^{name} = .*?(  #.*)?$", re.MULTILINE)
        hits = [i for i, cell in enumerate(cells) if pattern.search(cell)]
        assert len(hits) == 1, f"{notebook}: expected one cell setting {name}, found {len(hits)}"
        cells[hits[0]] = pattern.sub(lambda m: f"{name} = {value!r}{m.group(1) or ''}", cells[hits[0]])
    namespace: dict = {"display": lambda *args, **kwargs: None}
    for index, source in enumerate(cells):
        if "Figure(" in source and "assert" not in source:
            continue  # a figure only
        with contextlib.redirect_stdout(io.StringIO()):
            try:
                exec(compile(source, f"{notebook} code cell {index}", "exec"), namespace)
            except AssertionError as error:
                raise AssertionError(f"{notebook} with {parameters}, code cell {index}: {error}") from error
    return namespace
