"""Controls like Mathematica's Manipulate: value box, baseline tick, reset, animation.

Every slider row is ``[slider with its editable value box][reset]``; the Table 2 sliders
sit in sections that can be open together, so a student can move the tie rod while the
upper arm's sliders stay on screen.  :class:`PlayControl` animates any slider (play,
pause, stop, loop, speed) like Manipulate's animation controls.
"""

from __future__ import annotations

import html
import math

import ipywidgets as w
from ipywidgets.widgets.widget_bool import ToggleButtonStyle

from .. import paper

#: The order in which a student meets the groups; the first two start open.
GROUPS = ("motion", "upper arm", "lower arm", "upright", "tie rod", "chassis mounts")
OPEN_GROUPS = ("motion", "upper arm")
#: Slider steps (units, rad): fine enough to explore, coarse enough to drag.
STEP = {"units": 0.01, "rad": 0.005}
#: The slider's own value box shows this many decimals (the step's).
SLIDER_FORMAT = {"units": ".2f", "rad": ".3f", "mm": ".1f"}
#: Width of a slider's label (px); with :data:`MIN_TRACK_PX` and the value box it gives
#: the row's minimum width, so the track never shrinks below 200 px.
LABEL_PX = 76
MIN_TRACK_PX = 210
VALUE_BOX_PX = 64
SLIDER_MIN_PX = LABEL_PX + MIN_TRACK_PX + VALUE_BOX_PX + 24
#: Frames a play control steps through over a slider's whole range, and the time
#: between frames at speed 1 (ms).
PLAY_FRAMES = 200
PLAY_INTERVAL_MS = 50
PLAY_SPEEDS = (("0.5x", 0.5), ("1x", 1.0), ("2x", 2.0), ("4x", 4.0))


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


class Looks:
    """Layout and style models shared by every slider row of a panel: one model each
    instead of one per widget, so a page has fewer widget models to create at load."""

    def __init__(self):
        self.slider = w.Layout(width="auto", flex="1 1 auto", min_width=f"{SLIDER_MIN_PX}px")
        self.slider_style = w.SliderStyle(description_width=f"{LABEL_PX}px")
        self.button = w.Layout(width="32px", min_width="32px", padding="0")
        self.button_style = w.ButtonStyle()
        self.row = w.Layout(width="100%", align_items="center")
        self.full = w.Layout(width="100%")
        self.header_style = ToggleButtonStyle()


def slider(name: str, label: str, value: float, low: float, high: float, step: float, fmt: str,
           tooltip: str, looks: Looks | None = None) -> w.FloatSlider:
    """A slider that fills its row (track >= :data:`MIN_TRACK_PX`), tagged ``dws-slider-<name>``."""
    looks = looks or Looks()
    s = w.FloatSlider(value=value, min=low, max=high, step=step, description=label, description_allow_html=False,
                      readout_format=fmt, continuous_update=True, tooltip=tooltip, style=looks.slider_style,
                      layout=looks.slider)
    s.add_class(f"dws-slider-{name}")
    s.add_class("dws-slider")
    return s


def parameter_slider(p: paper.Parameter, looks: Looks | None = None) -> w.FloatSlider:
    low, high = slider_limits(p)
    return slider(p.name, p.symbol, p.baseline, low, high, STEP[p.unit], SLIDER_FORMAT[p.unit],
                  f"{p.name}: {p.help} Table 2: {p.baseline:g} {p.unit} (the tick on the track), "
                  f"range [{p.low:.3g}, {p.high:.3g}].", looks)


def paper_sliders(looks: Looks | None = None) -> dict[str, w.FloatSlider]:
    """One slider per Table 2 parameter, keyed by the paper's name."""
    looks = looks or Looks()
    return {p.name: parameter_slider(p, looks) for p in paper.PARAMETERS}


def reset_button(s: w.FloatSlider, baseline: float, what: str, looks: Looks | None = None) -> w.Button:
    """A small button that puts ``s`` back to ``baseline``."""
    looks = looks or Looks()
    b = w.Button(description="↺", tooltip=f"Back to {what}: {baseline:g}", layout=looks.button,
                 style=looks.button_style)
    b.add_class("dws-reset-one")
    b.on_click(lambda _: setattr(s, "value", baseline))
    return b


def slider_row(s: w.FloatSlider, baseline: float, what: str = "the baseline", looks: Looks | None = None) -> w.HBox:
    looks = looks or Looks()
    row = w.HBox([s, reset_button(s, baseline, what, looks)], layout=looks.row)
    row.add_class("dws-slider-row")
    return row


def baseline_ticks_css(sliders: dict[str, w.FloatSlider], baselines: dict[str, float]) -> str:
    """CSS drawing each slider's baseline as a tick across its track (a pseudo-element, no
    widget); the handle covers it while the slider sits at the baseline."""
    rules = [".dws-slider .noUi-target::after{content:'';position:absolute;top:-5px;width:2px;height:14px;"
             "background:#7a7a7a;pointer-events:none}"]
    for name, s in sliders.items():
        pct = 100.0 * (baselines[name] - s.min) / (s.max - s.min)
        rules.append(f".dws-slider-{name} .noUi-target::after{{left:calc({pct:.2f}% - 1px)}}")
    return "".join(rules)


class Section:
    """A titled group of rows that opens and closes on its own (several can be open)."""

    def __init__(self, title: str, rows: list[w.Widget], opened: bool, looks: Looks | None = None):
        looks = looks or Looks()
        self.title = title
        self.header = w.ToggleButton(value=opened, tooltip=f"Show or hide the {title} sliders",
                                     layout=looks.full, style=looks.header_style)
        self.header.add_class("dws-section-header")
        self.header.add_class(f"dws-section-{title.replace(' ', '-')}")
        self.body = w.VBox(rows, layout=w.Layout(width="100%"))
        self.widget = w.VBox([self.header, self.body], layout=looks.full)
        self.widget.add_class("dws-section")
        self.header.observe(lambda _: self._show(), names="value")
        self._show()

    def _show(self) -> None:
        self.header.description = ("▾ " if self.header.value else "▸ ") + self.title.capitalize()
        self.body.layout.display = "flex" if self.header.value else "none"


def grouped(rows: dict[str, w.Widget], looks: Looks | None = None) -> list[Section]:
    """The paper's slider rows in one :class:`Section` per group, motion and upper arm open."""
    looks = looks or Looks()
    return [Section(g, [rows[p.name] for p in paper.PARAMETERS if p.group == g], g in OPEN_GROUPS, looks)
            for g in GROUPS]


class PlayControl:
    """Play / pause / stop / loop and speed for one slider, tagged ``dws-play-<name>``.

    The play widget counts frames ``0..PLAY_FRAMES`` over the slider's range; each frame
    sets the slider (so the app's one controller runs as if a student moved it), and a
    student's own move puts the play head there.
    """

    def __init__(self, s: w.FloatSlider, name: str):
        self.slider = s
        self.play = w.Play(value=self._frame(s.value), min=0, max=PLAY_FRAMES, step=1,
                           interval=PLAY_INTERVAL_MS, show_repeat=True, repeat=False,
                           tooltip=f"Animate {s.description} over its range (loop: the arrows button)",
                           layout=w.Layout(width="auto"))
        self.speed = w.Dropdown(options=PLAY_SPEEDS, value=1.0, description="speed",
                                style={"description_width": "42px"}, layout=w.Layout(width="118px"))
        self.widget = w.HBox([self.play, self.speed], layout=w.Layout(align_items="center", flex_flow="row wrap"))
        self.widget.add_class(f"dws-play-{name}")
        self.widget.add_class("dws-play")
        self._moving = False
        self.play.observe(self._on_frame, names="value")
        self.speed.observe(lambda ch: setattr(self.play, "interval", round(PLAY_INTERVAL_MS / ch["new"])),
                           names="value")
        s.observe(self._on_slider, names="value")

    def _frame(self, value: float) -> int:
        s = self.slider
        return int(round((value - s.min) / (s.max - s.min) * PLAY_FRAMES))

    def _on_frame(self, change) -> None:
        if self._moving:
            return
        s = self.slider
        value = s.min + (s.max - s.min) * change["new"] / PLAY_FRAMES
        self._moving = True
        try:
            s.value = round(round(value / s.step) * s.step, 10)
        finally:
            self._moving = False

    def _on_slider(self, change) -> None:
        if self._moving:
            return
        self._moving = True
        try:
            self.play.value = self._frame(change["new"])
        finally:
            self._moving = False


STATUS_STYLE = {
    "ok": "background:#e6f4ea;color:#0b5d1e",
    "singular": "background:#fff4e0;color:#7a4b00",
    "infeasible": "background:#fde8e8;color:#8a1111",
    "error": "background:#fde8e8;color:#8a1111",
}


def status_html(kind: str, text: str, details: list[str] | tuple[str, ...] = ()) -> str:
    """The status line: the kind in capitals on its colour, then the sentence (it wraps).

    ``details``, when given, are listed under a "show all" toggle, closed at first.  A sentence
    that starts with the kind itself ("Infeasible: ...", as the solvers word their reasons) is
    shown without it, so the badge does not say it twice.
    """
    if text[:len(kind) + 2].lower() == f"{kind.lower()}: ":
        text = text[len(kind) + 2:]
    more = ""
    if details:
        items = "".join(f"<li>{html.escape(d)}</li>" for d in details)
        more = (f"<details class='dws-details'><summary>show all {len(details)}</summary>"
                f"<ul style='margin:4px 0 0 0'>{items}</ul></details>")
    return (f"<div style='{STATUS_STYLE[kind]};padding:6px 10px;border-radius:4px;font-size:14px;"
            f"white-space:normal;overflow-wrap:anywhere'><b>{html.escape(kind.upper())}</b> — "
            f"{html.escape(text)}{more}</div>")


def status_widget() -> w.HTML:
    """The status line's widget: a full-width row of its own that wraps."""
    s = w.HTML(layout=w.Layout(width="100%"))
    s.add_class("dws-status")
    return s
