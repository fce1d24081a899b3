"""Slider groups generated from the Table 2 parameter metadata."""

from __future__ import annotations

import html
import math

import ipywidgets as w

from .. import paper

#: The order in which a student meets the groups.
GROUPS = ("motion", "upper arm", "lower arm", "upright", "tie rod", "chassis mounts")
#: Slider steps (units, rad): fine enough to explore, coarse enough to drag.
STEP = {"units": 0.01, "rad": 0.005}


def slider_limits(p: paper.Parameter) -> tuple[float, float]:
    """Table 2's range rounded inwards to the step grid (so -pi..pi becomes -3.14..3.14).

    A slider snaps its value to ``min + k * step``; with ``min`` on the grid of 0, the
    Table 2 baselines (-0.4, 0, 1.8, ...) are exact slider positions.
    """
    step = STEP[p.unit]
    return math.ceil(p.low / step - 1e-9) * step, math.floor(p.high / step + 1e-9) * step


def slider_value(p: paper.Parameter, value: float) -> float:
    """A slider's value on the step grid of 0, without the browser's float noise."""
    step = STEP[p.unit]
    return round(round(value / step) * step, 10)


def parameter_slider(p: paper.Parameter) -> w.FloatSlider:
    low, high = slider_limits(p)
    s = w.FloatSlider(
        value=p.baseline, min=low, max=high, step=STEP[p.unit],
        description=p.symbol, description_allow_html=False, readout_format=".3f",
        continuous_update=True, tooltip=f"{p.name}: {p.help} Table 2: {p.baseline:g} {p.unit}, "
                                        f"range [{p.low:.3g}, {p.high:.3g}].",
        style={"description_width": "72px"}, layout=w.Layout(width="310px"))
    s.add_class(f"dws-slider-{p.name}")
    return s


def paper_sliders() -> dict[str, w.FloatSlider]:
    """One slider per Table 2 parameter, keyed by the paper's name."""
    return {p.name: parameter_slider(p) for p in paper.PARAMETERS}


def grouped(sliders: dict[str, w.FloatSlider]) -> w.Accordion:
    """The sliders in one accordion section per group, motion and upper arm open first."""
    sections = []
    for g in GROUPS:
        items = [sliders[p.name] for p in paper.PARAMETERS if p.group == g]
        sections.append(w.VBox(items))
    acc = w.Accordion(children=sections, titles=tuple(g.capitalize() for g in GROUPS), selected_index=0)
    return acc


STATUS_STYLE = {
    "ok": "background:#e6f4ea;color:#0b5d1e",
    "singular": "background:#fff4e0;color:#7a4b00",
    "infeasible": "background:#fde8e8;color:#8a1111",
    "error": "background:#fde8e8;color:#8a1111",
}


def status_html(kind: str, text: str) -> str:
    """The status line: the kind in capitals on its colour, then the sentence."""
    return (f"<div style='{STATUS_STYLE[kind]};padding:6px 10px;border-radius:4px;font-size:14px'>"
            f"<b>{html.escape(kind.upper())}</b> — {html.escape(text)}</div>")
