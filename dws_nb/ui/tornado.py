"""Tornado charts: which coordinate (or Table 2 parameter) moves an output most.

:class:`TornadoPanel` (hardpoint tab): for the chosen output at the current pose, the ten
hardpoint coordinates with the largest effect of a 1 mm move, as a horizontal signed
bar chart (:func:`dws_nb.sensitivity`); clicking a bar calls ``on_pick(point, axis)`` so
the app can select that coordinate for nudging.  :class:`PaperTornadoPanel` (paper tab):
the same over the Table 2 parameters for a chosen unknown or the upright's camber
(:func:`dws_nb.paper_sensitivity`); a click calls ``on_pick(parameter)``.

The panels take what they need as callables, so they plug into any layout:
``get_design() -> Design``, ``get_pose() -> (travel_mm, rack_mm)``, ``get_params() ->
dict``.  Call :meth:`refresh` after the design, pose or parameters change.
"""

from __future__ import annotations

import html
import math
from typing import Callable, Sequence

import bqplot as bq
import ipywidgets as w
import numpy as np

from ..corner import metrics as M
from ..corner.design import Design
from ..corner.sensitivity import sensitivity
from ..paper import UNKNOWNS, PARAMETER_BY_NAME
from ..paper.sensitivity import CAMBER, paper_sensitivity

__all__ = ["TornadoChart", "TornadoPanel", "PaperTornadoPanel", "BARS"]

#: How many bars a tornado shows.
BARS = 10
#: Bar colours: a move that raises the output, one that lowers it.
RAISES, LOWERS = "#2e86c1", "#c0392b"
#: The output shown first, when the design has it.
DEFAULT_OUTPUT = "bump_steer_deg_per_mm"


class TornadoChart:
    """A horizontal signed bar chart; clicking bar ``i`` calls ``on_click(i)``.

    ``figure`` is the bqplot Figure; :meth:`show` sets the labels (largest first, drawn at
    the top) and the signed values.
    """

    def __init__(self, on_click: Callable[[int], None], value_label: str = ""):
        self._on_click = on_click
        self.labels: list[str] = []
        self.values = np.zeros(0)
        cat, val = bq.OrdinalScale(reverse=True), bq.LinearScale()
        col = bq.ColorScale(colors=[LOWERS, RAISES], min=-1.0, max=1.0)
        self.bars = bq.Bars(x=[], y=[], color=[], orientation="horizontal", padding=0.25,
                            scales={"x": cat, "y": val, "color": col}, tooltip=bq.Tooltip(fields=["x", "y"], formats=["", ".4g"], labels=["", "per +1"]))
        self.bars.on_element_click(self._click)
        self.value_axis = bq.Axis(scale=val, label=value_label, grid_lines="dashed")
        self.figure = bq.Figure(marks=[self.bars], axes=[bq.Axis(scale=cat, side="left"), self.value_axis],
                                fig_margin={"top": 10, "bottom": 45, "left": 150, "right": 20},
                                layout=w.Layout(width="520px", height="330px"))
        self.figure.add_class("dws-tornado")

    def show(self, labels: Sequence[str], values: Sequence[float], value_label: str) -> None:
        self.labels = list(labels)
        self.values = np.asarray(values, dtype=np.float64)
        shown = np.where(np.isfinite(self.values), self.values, 0.0)
        with self.bars.hold_sync():
            self.bars.x = self.labels
            self.bars.y = shown
            self.bars.color = np.sign(shown)
        self.value_axis.label = value_label

    def _click(self, _mark, event: dict) -> None:
        """bqplot's front end sends ``{"event": "element_click", "data": {"index": i, "x": ..., ...}}``."""
        i = (event.get("data") or {}).get("index")
        if isinstance(i, int) and 0 <= i < len(self.labels):
            self._on_click(i)


def _note(text: str, kind: str = "") -> str:
    style = "color:#8a1111" if kind == "error" else "color:#444"
    return f"<div style='{style};font-size:13px'>{html.escape(text)}</div>"


class TornadoPanel:
    """The hardpoint tornado: an output chooser, the chart and a one-line note.

    Parameters
    ----------
    get_design : callable returning the current :class:`Design`.
    get_pose : callable returning ``(travel_mm, rack_mm)`` of the current pose.
    on_pick : callable ``(point, axis)``, called when a bar is clicked (axis ``"x"``, ``"y"`` or ``"z"``).
    """

    def __init__(self, get_design: Callable[[], Design], get_pose: Callable[[], tuple[float, float]],
                 on_pick: Callable[[str, str], None], n: int = BARS):
        self._get_design, self._get_pose, self._on_pick, self.n = get_design, get_pose, on_pick, n
        self.rows: list[tuple[str, str, float]] = []
        self.output = w.Dropdown(description="output", options=[], style={"description_width": "60px"},
                                 layout=w.Layout(width="330px"))
        self.output.add_class("dws-tornado-output")
        self.chart = TornadoChart(self._picked)
        self.note = w.HTML()
        self.note.add_class("dws-tornado-note")
        self.widget = w.VBox([self.output, self.chart.figure, self.note])
        self._busy = False
        self.refresh()
        self.output.observe(lambda _: None if self._busy else self.refresh(), names="value")

    def refresh(self) -> None:
        """Recompute the chart for the current design, pose and output."""
        d = self._get_design()
        keys = M.output_keys(d)
        if tuple(self.output.options) != keys:
            keep = self.output.value if self.output.value in keys else \
                (DEFAULT_OUTPUT if DEFAULT_OUTPUT in keys else keys[0])
            self._busy = True  # no redraw per step of the switch
            try:
                self.output.options = keys
                self.output.value = keep
            finally:
                self._busy = False
        key = self.output.value
        travel, rack = self._get_pose()
        S = sensitivity(d, float(travel), float(rack))
        unit = f"{M.UNITS[key]} per mm of the coordinate"
        if S.status == "infeasible":
            self.rows = []
            self.chart.show([], [], unit)
            self.note.value = _note(S.message, "error")
            return
        self.rows = S.ranked(key, (), self.n)
        self.chart.show([f"{p} {a}" for p, a, _ in self.rows], [v for _, _, v in self.rows], unit)
        value = S.metrics[key]
        if not math.isfinite(value):
            self.note.value = _note(f"{key} is undefined here: {S.reasons.get(key, S.message)}", "error")
        else:
            self.note.value = _note(f"{key} = {value:.5g} {M.UNITS[key]} at travel {travel:g} mm, rack {rack:g} mm; "
                                    f"blue bars: moving the coordinate +1 mm raises it, red: lowers it. "
                                    "Click a bar to select that coordinate.")

    def _picked(self, i: int) -> None:
        point, axis, _ = self.rows[i]
        self._on_pick(point, axis)


class PaperTornadoPanel:
    """The paper-tab tornado: over the Table 2 parameters, for an unknown or the camber.

    Parameters
    ----------
    get_params : callable returning the current Table 2 parameters (a mapping).
    on_pick : callable ``(parameter)``, called when a bar is clicked.
    """

    def __init__(self, get_params: Callable[[], dict], on_pick: Callable[[str], None], n: int = BARS):
        self._get_params, self._on_pick, self.n = get_params, on_pick, n
        self.rows: list[tuple[str, float]] = []
        self.quantity = w.Dropdown(description="of", options=[CAMBER, *UNKNOWNS], value=CAMBER,
                                   style={"description_width": "30px"}, layout=w.Layout(width="220px"))
        self.quantity.add_class("dws-tornado-quantity")
        self.chart = TornadoChart(self._picked)
        self.note = w.HTML()
        self.widget = w.VBox([self.quantity, self.chart.figure, self.note])
        self.refresh()
        self.quantity.observe(lambda _: self.refresh(), names="value")

    def refresh(self) -> None:
        q = self.quantity.value
        S = paper_sensitivity(self._get_params())
        label = "rad per unit (lengths) or per rad (angles) of the parameter"
        if S.reason:
            self.rows = []
            self.chart.show([], [], label)
            self.note.value = _note(S.reason, "error")
            return
        self.rows = S.ranked(q, self.n)
        self.chart.show([f"{p} ({PARAMETER_BY_NAME[p].unit})" for p, _ in self.rows], [v for _, v in self.rows],
                        label)
        what = "the upright's camber (front-view inclination, + = top outboard)" if q == CAMBER else q
        self.note.value = _note(f"Effect on {what} of raising each parameter. Click a bar to select its slider.")

    def _picked(self, i: int) -> None:
        self._on_pick(self.rows[i][0])
