"""Paper mode: the paper's Manipulate rebuilt with ipywidgets, pythreejs and bqplot.

One controller, :meth:`PaperExplorer.update`, runs on every change: parameters from the
sliders -> :func:`dws_nb.solve_paper` (continuity with what is on screen) -> scene,
readouts, status line and curves.  Under the view, a tab strip holds the curves and the
sensitivity tornado over Table 2 (:class:`~dws_nb.ui.tornado.PaperTornadoPanel`, recomputed
only while its tab is shown; a click on a bar opens that parameter's section and
highlights its slider).  The UI holds no physics.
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
from .controls import (Looks, PlayControl, baseline_ticks_css, grouped, paper_sliders, slider_row, slider_value,
                       status_html, status_widget)
from .layout import WhenShown, legend_html, mode_layout, stylesheet, tagged
from .numfmt import fmt
from .scene import PAPER, SuspensionScene
from .tornado import PaperTornadoPanel

#: beta values of the live curves (rad): the whole slider range.
CURVE_BETA = np.linspace(-np.pi, np.pi, 181)
CURVE_COLORS = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#111111", "#ff7f0e"]
#: The class of the slider row a tornado click picked (an orange outline, layout.CSS).
FOCUS = "dws-focus"
#: Help of the steering-axis readout (the hover text).
AXIS_HELP = ("caster: side-view angle of LCAout->UCAout to the vertical, + = top rearward; KPI: front-view, "
             "+ = top inboard (ISO 8855 after the axis map of CONVENTIONS.md)")


def readout_html(result: paper.PaperSolution, shown: dict, solve_ms: float) -> str:
    """The readout panel: solution count, residual, solve time, steering axis, unknowns, points."""
    rows = "".join(
        f"<tr><td>{n}</td><td style='text-align:right'>{fmt(shown['unknowns'][n], 'rad')}</td>"
        f"<td style='text-align:right'>{fmt(math.degrees(shown['unknowns'][n]), 'deg')}</td></tr>"
        for n in paper.UNKNOWNS)
    pts = "".join(
        f"<tr><td>{n}</td>" + "".join(f"<td style='text-align:right'>{fmt(c, 'units')}</td>"
                                      for c in shown["points"][n]) + "</tr>" for n in paper.POINTS)
    axis = steering_axis_from_paper(result) if result.n_solutions else {}
    axis_txt = ", ".join(f"{k} {fmt(v, 'deg')}" for k, v in axis.items()) or "—"
    res = shown["residual"]
    res_txt = f"{res:.1e} units" if math.isfinite(res) else "— (no solution)"
    return (
        "<div style='font-family:monospace;font-size:12px'>"
        f"<div class='dws-count'>solutions in the domain: <b>{int(result.n_solutions)}</b></div>"
        f"<div title='largest violation of the six loop equations'>residual of the six equations: "
        f"<b class='dws-residual'>{res_txt}</b></div>"
        f"<div>solve time: <b class='dws-time'>{solve_ms:.2f} ms</b></div>"
        f"<div title='{AXIS_HELP}'>steering axis: {axis_txt}</div>"
        "<table class='dws-unknowns'><tr><th>unknown</th><th>rad</th><th>deg</th></tr>" + rows + "</table>"
        "<table class='dws-points'><tr><th>point</th><th>x (units)</th><th>y (units)</th><th>z (units)</th></tr>"
        + pts + "</table></div>")


class PaperExplorer:
    """Paper mode: sliders for Table 2, the 3D linkage, readouts, status and curves."""

    def __init__(self, width: int = 720, height: int = 540):
        looks = Looks()
        self.sliders = paper_sliders(looks)
        self.rows = {p.name: slider_row(self.sliders[p.name], p.baseline, "Table 2", looks)
                     for p in paper.PARAMETERS}
        self.sections = grouped(self.rows, looks)
        self.reset_button = tagged(w.Button(description="Reset all to Table 2",
                                            tooltip="Put every slider back to the paper's Table 2 baseline",
                                            layout=w.Layout(width="auto")), "dws-reset")
        self.view_buttons = tagged(w.ToggleButtons(options=list(PAPER.views), value="3D", tooltip="Camera: front, "
                                                   "side, top or 3D", style={"button_width": "56px"}), "dws-views")
        self.solution_picker = tagged(w.Dropdown(options=[("—", 0)], value=0, description="Assembly",
                                                 tooltip="Which in-domain solution to show",
                                                 style={"description_width": "64px"},
                                                 layout=w.Layout(width="170px")), "dws-solution")
        self.show_axis = tagged(w.Checkbox(value=False, description="steering axis", indent=False,
                                           tooltip="The line LCAout -> UCAout, extended to the floor",
                                           layout=w.Layout(width="auto")), "dws-show-axis")
        self.pin_button = tagged(w.ToggleButton(value=False, description="Pin as reference",
                                                tooltip="Keep this pose drawn as a ghost and its curves dashed",
                                                layout=w.Layout(width="auto")), "dws-pin")
        self.status = status_widget()
        self.readout = tagged(w.HTML(), "dws-readout")

        first = paper.solve_paper()
        self.scene = SuspensionScene(first.points, PAPER, width, height)
        self._build_curves()
        self.result: paper.PaperSolution = first
        self.shown_unknowns: dict | None = None
        self._solved: dict | None = None  # the parameters on screen
        self._curve_key: tuple | None = None
        self._picking = False
        self.tornado: PaperTornadoPanel | None = None  # built when its tab is first opened (a lighter page load)
        self.analysis = tagged(w.Tab(children=[w.VBox([w.HTML(legend_html(paper.UNKNOWNS, CURVE_COLORS,
                                                                          dashed_note=True)), self.figure]),
                                               w.HTML("Computing...")], titles=("Curves", "Sensitivity")),
                               "dws-panels")
        self._sensitivity = WhenShown(self.analysis, 1, self._show_tornado)

        for s in self.sliders.values():
            s.observe(self._on_slider, names="value")
        # the play head follows the slider after the controller ran: its message goes after the
        # readout and the scene (the front-end handles messages in order)
        self.play = PlayControl(self.sliders["beta"], "beta")
        self.sections[0].body.children = (*self.sections[0].body.children, self.play.widget)
        self.reset_button.on_click(lambda _: self.reset())
        self.view_buttons.observe(lambda ch: self.scene.view(ch["new"]), names="value")
        self.solution_picker.observe(self._on_pick, names="value")
        self.show_axis.observe(lambda ch: self.scene.show_overlay("axis", ch["new"]), names="value")
        self.pin_button.observe(lambda ch: self.pin(ch["new"]), names="value")
        self.update()

        bar = w.HBox([self.view_buttons, self.solution_picker, self.show_axis, self.pin_button],
                     layout=w.Layout(flex_flow="row wrap", align_items="center"))
        self.widget = mode_layout(
            "DWS Explorer — the paper's double wishbone model", self.status,
            controls=[self.reset_button, *(s.widget for s in self.sections)],
            view=[bar, self.scene.renderer], readout=self.readout,
            bottom=[self.analysis])
        self.widget.children = (stylesheet(baseline_ticks_css(self.sliders, dict(paper.BASELINE))),
                                *self.widget.children)

    # ---- curves ---------------------------------------------------------------------
    def _build_curves(self) -> None:
        xs = bq.LinearScale(min=-math.pi, max=math.pi)
        ys = bq.LinearScale(min=-math.pi, max=math.pi)
        shade_scale = bq.LinearScale(min=0.0, max=1.0)
        # one filled step line (one SVG path, not a bar per sample): a sample's value holds up to the next one
        self.shade = bq.Lines(x=CURVE_BETA, y=np.zeros_like(CURVE_BETA), scales={"x": xs, "y": shade_scale},
                              colors=["#f3c4c4"], fill="bottom", fill_colors=["#f3c4c4"], fill_opacities=[0.6],
                              stroke_width=0, interpolation="step-after")
        self.curves = bq.Lines(x=CURVE_BETA, y=np.full((6, CURVE_BETA.size), np.nan), scales={"x": xs, "y": ys},
                               colors=CURVE_COLORS, labels=list(paper.UNKNOWNS))
        self.reference = None  # the pinned curves, dashed: made when first pinned (a hidden mark costs at page load)
        self.marker = bq.Lines(x=[-0.4, -0.4], y=[-math.pi, math.pi], scales={"x": xs, "y": ys},
                               colors=["#555555"], line_style="dashed")
        self.figure = tagged(bq.Figure(
            marks=[self.shade, self.curves, self.marker],
            axes=[bq.Axis(scale=xs, label="beta (rad)"), bq.Axis(scale=ys, side="left", label="unknown (rad)")],
            title="Unknowns over beta (shaded: no assembly)",
            fig_margin={"top": 40, "bottom": 40, "left": 55, "right": 10},
            layout=w.Layout(width="100%", height="300px", min_width="0")), "dws-curves")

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

    def pin(self, on: bool) -> None:
        """Pin (or unpin) the pose and curves on screen as the reference to compare with."""
        self.scene.pin(on)
        if on and self.reference is None:
            self.reference = bq.Lines(x=CURVE_BETA, y=self.curves.y, scales=self.curves.scales, colors=CURVE_COLORS,
                                      line_style="dashed", opacities=[0.7] * 6, visible=self.curves.visible)
            self.figure.marks = [self.shade, self.reference, self.curves, self.marker]  # under the live curves
        elif self.reference is not None:
            with self.reference.hold_sync():
                if on:
                    self.reference.y = self.curves.y
                self.reference.visible = bool(on and self.curves.visible)

    def _show_tornado(self) -> None:
        if self.tornado is None:
            self.tornado = PaperTornadoPanel(self.params, self.focus_parameter)  # computed as it is built
            self.analysis.children = (self.analysis.children[0], self.tornado.widget)
        else:
            self.tornado.refresh()

    def focus_parameter(self, name: str) -> None:
        """Open ``name``'s section and outline its slider row (a tornado bar's click)."""
        group = paper.PARAMETER_BY_NAME[name].group
        for sec in self.sections:
            if sec.title == group:
                sec.header.value = True
        for n, row in self.rows.items():
            (row.add_class if n == name else row.remove_class)(FOCUS)

    # ---- controller -----------------------------------------------------------------
    def params(self) -> dict[str, float]:
        return {p.name: slider_value(p, self.sliders[p.name].value) for p in paper.PARAMETERS}

    def _on_slider(self, change) -> None:
        if self.params() != self._solved:  # a page echoing a value back with float noise is no change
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
            self._solved = params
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
            self._sensitivity()
        except Exception:  # the UI boundary: keep the app alive and say what happened
            self.status.value = status_html("error", "internal error, the app keeps running: "
                                             + traceback.format_exc(limit=1).strip().splitlines()[-1])

    def _draw(self, k: int) -> None:
        r = self.result
        if r.n_solutions:
            a = r.solutions[k]
            shown = {"unknowns": a.unknowns, "points": a.points, "residual": a.residual}
            broken = ()
            self.shown_unknowns = a.unknowns
            text = r.message if k == r.chosen_index else (
                f"Showing assembly {k + 1} of {int(r.n_solutions)} (picked by hand). " + r.message)
        else:
            d = r.display()
            shown = {"unknowns": r.unknowns, "points": d.points, "residual": math.nan}
            broken = d.broken
            text = r.message + (" The open joint is drawn orange." if d.broken else
                                " Drawn: an assembly outside the domain.")
        # the numbers first (the front-end handles messages in order), then the drawing
        self.readout.value = readout_html(r, shown, self.solve_ms)
        self.status.value = status_html(r.status, text)
        self.scene.show(shown["points"], broken)
