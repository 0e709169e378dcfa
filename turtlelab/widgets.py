"""Slider panels that re-run a closed loop and redraw it on every change.

One mechanism for every lab::

    panel = TuningPanel(
        simulate=lambda k_x, k_theta: run_move_to(Gains(k_x, k_theta)),   # -> any result
        draw=lambda trace, figure: plot_trace(trace, figure.add_subplot()),
        sliders={"k_x": slider(0.8, 0.0, 3.0), "k_theta": slider(2.5, 0.0, 8.0)},
    )
    panel            # shows the sliders above the figure in Jupyter

Changing a slider calls ``simulate(**values)`` then redraws. If ``draw`` returns a function
``refresh(result)``, later changes call that instead, to move the existing lines rather than
build the figure again. If ``refresh`` also returns the artists it changed, the panel draws
only those over a cached picture of everything else (blitting): most of a full redraw is
laying out ticks and text, which a slider change then skips.
It works headless too: ``panel.sliders["k_x"].value = 1.5`` re-runs at once and ``panel.result``
holds the new result, which is how the tests drive it. A check that moves the sliders through
many settings does it inside ``with panel.without_drawing():``: each change still re-runs, and
the figure is drawn once, when the block ends, for the values the sliders then hold.

``cache_size=N`` keeps the results of the last N distinct slider settings: when ``simulate``
depends on the sliders alone (a seeded run), going back to a setting is only a redraw.
"""

from __future__ import annotations

import base64
import contextlib
import math
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ._validate import finite_float, positive_float
from .errors import ConfigError, unknown_name_error
from .plotting.png import encode_png

__all__ = ["TuningPanel", "slider", "log_slider"]

SHORT_LABEL = 20  # characters: sliders with labels this short share a row, two by two


def _ipywidgets():
    import ipywidgets

    return ipywidgets


def slider(value: float, min: float, max: float, step: float | None = None, description: str = ""):
    """A float slider that reports only when released (each change re-runs a simulation).

    Needs finite min < max, min <= value <= max and 0 < step <= max - min (default: a
    hundredth of the range).
    """
    low, high = finite_float("slider min", min), finite_float("slider max", max)
    if not low < high:
        raise ConfigError(f"slider min must be less than max, got min={min!r}, max={max!r}")
    number = finite_float("slider value", value)
    if not low <= number <= high:
        raise ConfigError(f"slider value must lie in [{min}, {max}], got {value!r}")
    increment = (high - low) / 100.0 if step is None else positive_float("slider step", step)
    if increment > high - low:
        raise ConfigError(f"slider step must be at most max - min = {high - low:g}, got {step!r}")
    return _ipywidgets().FloatSlider(
        value=number,
        min=low,
        max=high,
        step=increment,
        description=description,
        continuous_update=False,
        readout_format=".3g",
        style={"description_width": "initial"},
    )


def log_slider(value: float, min: float, max: float, description: str = "", *, steps: int = 80):
    """A slider over [min, max] in equal ratios, for a quantity that spans decades (a noise level).

    Each of its ``steps`` steps multiplies the value by (max / min) ** (1 / steps), so the
    default sits where its ratio to the ends puts it, not squeezed against one end. Reports
    only when released. Needs finite 0 < min < max and min <= value <= max.
    """
    low, high = positive_float("log_slider min", min), positive_float("log_slider max", max)
    if not low < high:
        raise ConfigError(f"log_slider min must be less than max, got min={min!r}, max={max!r}")
    number = finite_float("log_slider value", value)
    if not low <= number <= high:
        raise ConfigError(f"log_slider value must lie in [{min}, {max}], got {value!r}")
    if not isinstance(steps, int) or steps < 2:
        raise ConfigError(f"log_slider steps must be an integer >= 2, got {steps!r}")
    return _ipywidgets().FloatLogSlider(
        value=number,
        base=10.0,
        min=math.log10(low),
        max=math.log10(high),
        step=(math.log10(high) - math.log10(low)) / steps,
        description=description,
        continuous_update=False,
        readout_format=".3g",
        style={"description_width": "initial"},
    )


class TuningPanel:
    """Sliders, a figure and a result kept in step: every slider change re-simulates and redraws."""

    def __init__(
        self,
        simulate: Callable[..., Any],
        draw: Callable[[Any, Figure], None],
        sliders: dict[str, Any],
        *,
        figsize: tuple[float, float] = (9.0, 4.5),
        cache_size: int = 0,
    ):
        if not sliders:
            raise ConfigError("sliders must name at least one slider, got an empty dict")
        if not isinstance(cache_size, int) or isinstance(cache_size, bool) or cache_size < 0:
            raise ConfigError(f"cache_size must be an integer >= 0 (0: no cache), got {cache_size!r}")
        widgets = _ipywidgets()
        self.simulate = simulate
        self.draw = draw
        self.sliders = dict(sliders)
        for name, widget in self.sliders.items():
            if not widget.description:
                widget.description = name
            widget.observe(self._on_change, names="value")
        from .plotting.figure import new_figure

        self.figure = new_figure(figsize)
        self.output = widgets.Output()
        self.result: Any = None
        self.runs = 0  # updates, each a simulation or a result taken from the cache
        self.simulations = 0
        self.cache_size = cache_size
        self._cache: OrderedDict[tuple, Any] = OrderedDict()  # slider values -> result, oldest first
        self._refresh: Callable[[Any], Any] | None = None
        self._canvas = self.figure.canvas  # Agg
        self._background = None  # the figure without its changing artists, for blitting
        self._changing: list = []
        self._holding = False  # set() moves several sliders, then updates once
        self._drawing = True  # False inside without_drawing()
        self._stale = False  # a result not drawn yet
        self.update()

    def set(self, **values) -> None:
        """Move several sliders at once, as ``panel.set(k_x=1.5, k_theta=4.0)``: one re-run and
        one redraw for all of them, where setting each ``.value`` in turn re-runs once per slider."""
        for name in values:
            if name not in self.sliders:
                raise unknown_name_error("slider", name, tuple(self.sliders))
        self._holding = True
        try:
            for name, value in values.items():
                self.sliders[name].value = value
        finally:
            self._holding = False
        self.update()

    def values(self) -> dict[str, Any]:
        """The sliders' current values by name."""
        return {name: widget.value for name, widget in self.sliders.items()}

    @contextlib.contextmanager
    def without_drawing(self):
        """Move the sliders inside this block without drawing each setting: every change still
        re-runs (``panel.result`` follows the sliders), and leaving the block draws the figure
        once, for the values the sliders then hold."""
        drawing, self._drawing = self._drawing, False
        try:
            yield self
        finally:
            self._drawing = drawing
            if drawing and self._stale:
                self._draw()

    def update(self) -> None:
        """Re-run the simulation with the current values (or take its cached result) and redraw."""
        self.result = self._result_of(self.values())
        self.runs += 1
        if self._drawing:
            self._draw()
        else:
            self._stale = True

    def _draw(self) -> None:
        self._stale = False
        changed = None
        if self._refresh is not None:
            changed = self._refresh(self.result)
        else:
            self.figure.clear()
            refresh = self.draw(self.result, self.figure)
            self._refresh = refresh if callable(refresh) else None
            if self._refresh is not None:  # the artists a change moves: the background is drawn without them now, once
                changed = self._refresh(self.result)
        self._render(changed)
        self._show()

    def _result_of(self, values: dict[str, Any]) -> Any:
        # to 12 significant digits: a browser's slider step and Python's land a few ulps apart
        key = tuple((name, float(f"{value:.12g}") if isinstance(value, float) else value) for name, value in values.items())
        if key in self._cache:
            self._cache.move_to_end(key)
            return self._cache[key]
        result = self.simulate(**values)
        self.simulations += 1
        if self.cache_size:
            self._cache[key] = result
            while len(self._cache) > self.cache_size:
                self._cache.popitem(last=False)
        return result

    def _render(self, changed) -> None:
        """Draw the figure: whole, or only the ``changed`` artists over the cached background."""
        if not changed or len(changed) != len(self._changing):
            self._background = None
        if changed and self._background is None:
            for artist in changed:
                artist.set_visible(False)
            self._canvas.draw()
            self._background = self._canvas.copy_from_bbox(self.figure.bbox)
            for artist in changed:
                artist.set_visible(True)
        if self._background is None:
            self._canvas.draw()
        else:
            self._canvas.restore_region(self._background)
            for artist in changed:
                self.figure.draw_artist(artist)
        self._changing = list(changed or [])

    def png(self) -> bytes:
        """The figure as last drawn, as PNG (what the panel shows)."""
        return encode_png(np.asarray(self._canvas.buffer_rgba()))

    def _show(self) -> None:
        from IPython.display import Image, clear_output, display

        # render once, at the figure's own size: the inline backend's tight bounding box would render twice
        with self.output:
            clear_output(wait=True)
            display(Image(data=self.png(), format="png"))

    def _on_change(self, change) -> None:
        if not self._holding:
            self.update()

    @property
    def widget(self):
        """The whole panel as one ipywidgets box: the sliders above the figure.

        Sliders with short labels sit two to a row, each on half the page's width; when a label
        is long (over ``SHORT_LABEL`` characters) every slider gets a row of its own, so the
        label never squeezes a track too short to set with a mouse.
        """
        widgets = _ipywidgets()
        for widget in self.sliders.values():
            widget.layout.width = "98%"
        short = all(len(widget.description) <= SHORT_LABEL for widget in self.sliders.values())
        columns = min(2, len(self.sliders)) if short else 1
        grid = widgets.GridBox(
            list(self.sliders.values()),
            layout=widgets.Layout(grid_template_columns=f"repeat({columns}, minmax(0, 1fr))", width="100%"),
        )
        return widgets.VBox([grid, self.output])

    def _repr_mimebundle_(self, **kwargs):
        # the live panel for front ends with widgets; its figure as a picture for the others
        # (a notebook viewer, a page exported without widget state)
        bundle = self.widget._repr_mimebundle_(**kwargs)
        bundle["image/png"] = base64.b64encode(self.png()).decode("ascii")
        return bundle
