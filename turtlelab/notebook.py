"""Notebook helpers: one flag that shrinks long loops under test, and a progress bar.

``running_as_notebook()`` is True in an interactive Jupyter kernel and False under pytest
(nbval starts its kernels with pytest's environment, which carries PYTEST_CURRENT_TEST)
or when TURTLELAB_QUICK=1 is set. Labs use it to run a long sweep in class and a short one
in the test suite, without patching anything.
"""

from __future__ import annotations

import os
import sys

__all__ = ["running_as_notebook", "progress_bar"]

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

    bar = ipywidgets.IntProgress(value=0, min=0, max=total, description=description)
    display(bar)

    def progress(done: int, total_: int) -> None:
        bar.value = done
        bar.description = f"{description} {done}/{total_}".strip()

    return progress
