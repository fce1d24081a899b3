"""DWS Explorer: the paper's Manipulate rebuilt with ipywidgets, pythreejs and bqplot.

One controller, :meth:`PaperExplorer.update`, runs on every change: parameters from the
sliders -> :func:`dws_nb.solve_paper` (continuity with what is on screen) -> scene,
readouts, status line and curves.  The UI holds no physics.
"""

from __future__ import annotations

import math
import time
import traceback

import bqplot as bq
import ipywidgets as w
import numpy as np

from .. import paper
from ..corner.from_paper import steering_axis_from_paper
from .controls import grouped, paper_sliders, slider_value, status_html
from .scene import PAPER, SuspensionScene

#: beta values of the live curves (rad): the whole slider range.
CURVE_BETA = np.linspace(-np.pi, np.pi, 181)
CURVE_COLORS = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#111111", "#ff7f0e"]
def _readout_html(result: paper.PaperSolution, shown: dict, solve_ms: float) -> str:
    rows = "".join(
        f"<tr><td>{n}</td><td style='text-align:right'>{shown['unknowns'][n]:.6f}</td>"
        f"<td style='text-align:right'>{math.degrees(shown['unknowns'][n]):.3f}</td></tr>"
        if math.isfinite(shown["unknowns"][n]) else f"<tr><td>{n}</td><td>—</td><td>—</td></tr>"
        for n in paper.UNKNOWNS)
    pts = "".join(
        f"<tr><td>{n}</td>" + "".join(f"<td style='text-align:right'>{c:.4f}</td>" for c in shown["points"][n])
        + "</tr>" for n in paper.POINTS)
    axis = steering_axis_from_paper(result) if result.n_solutions else {}
    axis_txt = ", ".join(f"{k} {float(v) + 0.0:.3f}" for k, v in axis.items()) or "—"
    res = shown["residual"]
    res_txt = f"{res:.2e} units" if math.isfinite(res) else "— (no solution)"
    return (
        "<div style='font-family:monospace;font-size:12px'>"
        f"<div class='dws-count'>solutions in the domain: <b>{int(result.n_solutions)}</b></div>"
        f"<div>residual of the six equations: <b class='dws-residual'>{res_txt}</b></div>"
        f"<div>solve time: <b class='dws-time'>{solve_ms:.2f} ms</b></div>"
        f"<div title='caster: side-view angle of LCAout->UCAout to the vertical, + = top rearward; KPI: front-view, "
        f"+ = top inboard (ISO 8855 after the axis map of CONVENTIONS.md)'>steering axis: {axis_txt}</div>"
        "<table class='dws-unknowns'><tr><th>unknown</th><th>rad</th><th>deg</th></tr>" + rows + "</table>"
        "<table class='dws-points'><tr><th>point</th><th>x</th><th>y</th><th>z</th></tr>" + pts + "</table>"
        "</div>")


class PaperExplorer:
    """Paper mode: sliders for Table 2, the 3D linkage, readouts, status and curves."""

    def __init__(self, width: int = 640, height: int = 480):
        self.sliders = paper_sliders()
        self.reset_button = w.Button(description="Reset to Table 2", icon="undo",
                                     tooltip="Put every slider back to the paper's Table 2 baseline")
        self.reset_button.add_class("dws-reset")
        self.view_buttons = w.ToggleButtons(options=list(PAPER.views), value="3D", description="View",
                                            style={"button_width": "60px"})
        self.view_buttons.add_class("dws-views")
        self.solution_picker = w.Dropdown(options=[("—", 0)], value=0, description="Assembly",
                                          tooltip="Which in-domain solution to show")
        self.solution_picker.add_class("dws-solution")
        self.status = w.HTML()
        self.status.add_class("dws-status")
        self.readout = w.HTML()
        self.readout.add_class("dws-readout")

        first = paper.solve_paper()
        self.scene = SuspensionScene(first.points, PAPER, width, height)
        self._build_curves()
        self.result: paper.PaperSolution = first
        self.shown_unknowns: dict | None = None
        self._curve_key: tuple | None = None
        self._picking = False

        for s in self.sliders.values():
            s.observe(self._on_slider, names="value")
        self.reset_button.on_click(lambda _: self.reset())
        self.view_buttons.observe(lambda ch: self.scene.view(ch["new"]), names="value")
        self.solution_picker.observe(self._on_pick, names="value")
        self.update()

        left = w.VBox([self.reset_button, grouped(self.sliders)], layout=w.Layout(width="360px"))
        right = w.VBox([self.status, w.HBox([self.view_buttons, self.solution_picker]),
                        self.scene.renderer, self.figure])
        self.widget = w.VBox([
            w.HTML("<h2 style='margin:4px 0'>DWS Explorer — the paper's double wishbone model</h2>"),
            w.HBox([left, right, self.readout])])

    # ---- curves ---------------------------------------------------------------------
    def _build_curves(self) -> None:
        xs = bq.LinearScale(min=-math.pi, max=math.pi)
        ys = bq.LinearScale(min=-math.pi, max=math.pi)
        shade_scale = bq.LinearScale(min=0.0, max=1.0)
        self.shade = bq.Bars(x=CURVE_BETA, y=np.zeros_like(CURVE_BETA), scales={"x": xs, "y": shade_scale},
                             colors=["#f3c4c4"], opacities=[0.6], padding=0.0, stroke_width=0)
        self.curves = bq.Lines(x=CURVE_BETA, y=np.full((6, CURVE_BETA.size), np.nan), scales={"x": xs, "y": ys},
                               colors=CURVE_COLORS, labels=list(paper.UNKNOWNS), display_legend=True)
        self.marker = bq.Lines(x=[-0.4, -0.4], y=[-math.pi, math.pi], scales={"x": xs, "y": ys},
                               colors=["#555555"], line_style="dashed")
        self.figure = bq.Figure(
            marks=[self.shade, self.curves, self.marker],
            axes=[bq.Axis(scale=xs, label="beta (rad)"), bq.Axis(scale=ys, side="left", label="rad")],
            title="Unknowns over beta (shaded: no assembly)", legend_location="top-right",
            fig_margin={"top": 40, "bottom": 40, "left": 50, "right": 10},
            layout=w.Layout(width="640px", height="300px"))
        self.figure.add_class("dws-curves")

    def _update_curves(self, params: dict) -> None:
        key = tuple(v for n, v in params.items() if n != "beta")
        if key != self._curve_key:  # the curves depend on everything but beta
            tracked, counts = paper.track_paper(CURVE_BETA, params)
            with self.curves.hold_sync(), self.shade.hold_sync():
                self.curves.visible = bool(counts.any())  # an all-NaN line is an invalid SVG path
                self.curves.y = tracked.T if counts.any() else np.zeros((6, CURVE_BETA.size))
                self.shade.y = (counts == 0).astype(float)
            self._curve_key = key
        self.marker.x = [params["beta"], params["beta"]]

    # ---- controller -----------------------------------------------------------------
    def params(self) -> dict[str, float]:
        return {p.name: slider_value(p, self.sliders[p.name].value) for p in paper.PARAMETERS}

    def _on_slider(self, change) -> None:
        self.update()

    def _on_pick(self, change) -> None:
        if not self._picking:
            self._draw(int(change["new"]))

    def reset(self) -> None:
        """Every slider back to Table 2 (one update), solution chosen by the neutral rule."""
        self.shown_unknowns = None
        for s in self.sliders.values():
            s.unobserve(self._on_slider, names="value")
        try:
            for p in paper.PARAMETERS:
                self.sliders[p.name].value = p.baseline
        finally:
            for s in self.sliders.values():
                s.observe(self._on_slider, names="value")
        self.update()

    def update(self) -> None:
        """Solve for the sliders' values and refresh everything; never raises."""
        try:
            params = self.params()
            t0 = time.perf_counter()
            self.result = paper.solve_paper(params, previous=self.shown_unknowns)
            self.solve_ms = (time.perf_counter() - t0) * 1e3
            n = int(self.result.n_solutions)
            self._picking = True
            try:
                options = [(f"{k + 1} of {n}", k) for k in range(n)] or [("none", 0)]
                self.solution_picker.options = options
                self.solution_picker.value = self.result.chosen_index or 0
                self.solution_picker.disabled = n < 2
            finally:
                self._picking = False
            self._draw(self.result.chosen_index or 0)
            self._update_curves(params)
        except Exception:  # the UI boundary: keep the app alive and say what happened
            self.status.value = status_html("error", "internal error, the app keeps running: "
                                             + traceback.format_exc(limit=1).strip().splitlines()[-1])

    def _draw(self, k: int) -> None:
        r = self.result
        if r.n_solutions:
            a = r.solutions[k]
            shown = {"unknowns": a.unknowns, "points": a.points, "residual": a.residual}
            self.scene.show(a.points)
            self.shown_unknowns = a.unknowns
            text = r.message if k == r.chosen_index else (
                f"Showing assembly {k + 1} of {int(r.n_solutions)} (picked by hand). " + r.message)
        else:
            d = r.display()
            shown = {"unknowns": r.unknowns, "points": d.points, "residual": math.nan}
            self.scene.show(d.points, d.broken)
            text = r.message + (" The open joint is drawn orange." if d.broken else
                                " Drawn: an assembly outside the domain.")
        self.status.value = status_html(r.status, text)
        self.readout.value = _readout_html(r, shown, self.solve_ms)


class Explorer:
    """The app: paper mode, and hardpoint mode built when its tab is first opened."""

    def __init__(self, width: int = 640, height: int = 480):
        self.paper = PaperExplorer(width, height)
        self.paper.widget.add_class("dws-mode-paper")
        self.hardpoint = None
        self._size = (width, height)
        self.tabs = w.Tab(children=[self.paper.widget, w.HTML("Loading the hardpoint model...")],
                          titles=("Paper model", "Hardpoints (mm)"))
        self.tabs.add_class("dws-tabs")
        self.tabs.observe(self._on_tab, names="selected_index")
        self.widget = self.tabs

    def _on_tab(self, change) -> None:
        if change["new"] == 1 and self.hardpoint is None:
            from .hardpoint_mode import HardpointExplorer  # noqa: PLC0415  (built on demand: faster page load)

            self.hardpoint = HardpointExplorer(width=self._size[0], height=self._size[1])
            self.tabs.children = [self.paper.widget, self.hardpoint.widget]


def build_explorer(width: int = 640, height: int = 480) -> w.Widget:
    """The whole app as one widget (what the notebook displays)."""
    return Explorer(width, height).widget
