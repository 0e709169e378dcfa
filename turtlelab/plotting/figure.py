"""Figures that show themselves: one factory for every figure the package and the labs make.

A plain ``matplotlib.figure.Figure`` left as a cell's value has no picture of its own: IPython
shows it as the text ``<Figure size 640x480 with 1 Axes>`` unless pyplot's inline backend
has been loaded and has taught IPython's PNG formatter about figures. Which backend a kernel
starts with depends on the front end and its settings (JupyterLab and Notebook 7 start
ipykernel with the inline backend, VS Code and a set ``MPLBACKEND`` may pick another, and
a script under ``nbconvert --execute`` may never import pyplot), so the labs cannot rely on it.

:class:`LabFigure` carries its own ``_repr_png_``: any IPython front end, whatever the
backend, asks the object for a PNG and gets one, rendered by Agg at the figure's own size
and resolution. When the inline backend is active its formatter comes first and draws the
same figure (with a tight bounding box); both give an image. The figures are not managed by
pyplot, so nothing shows them a second time at the end of a cell and nothing has to be
closed: a figure is freed with the last reference to it.
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .png import encode_png

__all__ = ["LabFigure", "new_figure"]


class LabFigure(Figure):
    """A matplotlib ``Figure`` that Jupyter shows as a PNG: make it the last line of a cell."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        FigureCanvasAgg(self)  # the figure's canvas: drawing and savefig work without pyplot

    def png(self) -> bytes:
        """The figure as PNG bytes, at its size and dpi."""
        self.canvas.draw()
        return encode_png(np.asarray(self.canvas.buffer_rgba()))

    def _repr_png_(self) -> bytes:
        return self.png()


def new_figure(figsize: tuple[float, float] = (6.0, 5.0), *, layout: str | None = "constrained", **options) -> LabFigure:
    """A new :class:`LabFigure` of ``figsize`` inches (width, height), laid out by ``layout``.

    ``options`` go to ``matplotlib.figure.Figure`` (``dpi``, ``facecolor``, ...).
    """
    return LabFigure(figsize=figsize, layout=layout, **options)
