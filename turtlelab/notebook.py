"""Notebook helpers: one flag that shrinks long loops under test, a progress bar, a text table.

``running_as_notebook()`` is True in an interactive Jupyter kernel and False under pytest
(nbval starts its kernels with pytest's environment, which carries PYTEST_CURRENT_TEST)
or when TURTLELAB_QUICK=1 is set. Labs use it to run a long sweep in class and a short one
in the test suite, without patching anything.
"""

from __future__ import annotations

import os
import sys

__all__ = ["running_as_notebook", "progress_bar", "format_table"]

QUICK_ENV = "TURTLELAB_QUICK"


def running_as_notebook() -> bool:
    """True inside an interactive Jupyter kernel, False under test or with TURTLELAB_QUICK=1."""
    if os.environ.get(QUICK_ENV, "").strip() not in ("", "0") or "PYTEST_CURRENT_TEST" in os.environ:
        return False
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None else None
    return shell is not None and type(shell).__name__ == "ZMQInteractiveShell"


def progress_bar(total: int, description: str = ""):
    """A ``progress(done, total)`` callback showing an ipywidgets bar (shown when created)."""
    import ipywidgets
    from IPython.display import display

    bar = ipywidgets.IntProgress(
        value=0,
        min=0,
        max=total,
        description=f"{description} 0/{total}".strip(),
        style={"description_width": "initial"},  # the label keeps its whole text, "sweep 12/50"
        layout=ipywidgets.Layout(width="60%"),
    )
    display(bar)

    def progress(done: int, total_: int) -> None:
        bar.value = done
        bar.description = f"{description} {done}/{total_}".strip()

    return progress


def format_table(rows: list[dict], *, key: str = "method", digits: int = 2) -> str:
    """Rows of dicts as a narrow text table: one line per field, one column per row.

    The column headings are each row's ``key``; numbers get ``digits`` decimals. A table
    of many fields and few rows stays narrow enough not to wrap in a notebook.
    """
    if not rows:
        return "(no rows)"

    def text(value) -> str:
        if isinstance(value, float):
            return f"{value:.{digits}f}"
        return str(value)

    fields = [name for name in rows[0] if name != key]
    headings = [text(row.get(key, i)) for i, row in enumerate(rows)]
    cells = [[text(row.get(name, "")) for row in rows] for name in fields]
    width0 = max(len(name) for name in fields)
    widths = [max(len(headings[j]), *(len(line[j]) for line in cells)) for j in range(len(rows))]
    lines = [" " * width0 + "".join(f"  {h:>{w}}" for h, w in zip(headings, widths))]
    lines += [f"{name:<{width0}}" + "".join(f"  {c:>{w}}" for c, w in zip(line, widths)) for name, line in zip(fields, cells)]
    return "\n".join(lines)
