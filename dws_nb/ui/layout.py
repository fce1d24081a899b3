"""The page layout shared by every mode: a status row, then controls | view | readout that
reflow (CSS flex with wrapping and minimum widths), then the analysis below.

From 1024 px wide up, controls and the 3D view sit side by side and the readout joins
them when there is room (about 1500 px) or wraps under them; nothing overlaps and no
control is ever narrower than its minimum (a slider track >= 200 px).  A long status
message has its own full-width row and wraps, so it never takes width from the controls.
"""

from __future__ import annotations

import html

import ipywidgets as w

from .controls import SLIDER_MIN_PX

#: Minimum widths (px) of the three columns; the controls' holds a slider row.
CONTROLS_MIN_PX = SLIDER_MIN_PX + 46
VIEW_MIN_PX = 360
READOUT_MIN_PX = 300

CSS = f"""
.dws-app {{ width: 100%; box-sizing: border-box; overflow: visible !important; }}
.dws-row {{ display: flex !important; flex-flow: row wrap !important; gap: 12px; align-items: flex-start;
  width: 100%; overflow: visible !important; }}
.dws-controls {{ flex: 1 1 430px !important; min-width: {CONTROLS_MIN_PX}px !important; max-width: 560px;
  overflow: visible !important; }}
.dws-view {{ flex: 1 1 460px !important; min-width: {VIEW_MIN_PX}px !important; max-width: 820px;
  overflow: visible !important; }}
.dws-readout {{ flex: 1 1 300px !important; min-width: {READOUT_MIN_PX}px !important; max-width: 470px;
  overflow-x: auto !important; }}
.dws-bottom {{ flex: 1 1 100% !important; width: 100%; min-width: 0; overflow: visible !important; }}
.dws-scene {{ width: 100% !important; height: auto !important; }}
.dws-scene canvas {{ width: 100% !important; height: auto !important; display: block; }}
.dws-status {{ width: 100% !important; }}
.dws-status .widget-html-content, .dws-readout .widget-html-content {{ white-space: normal; line-height: 1.35; }}
.dws-section-header button, button.dws-section-header {{ text-align: left; font-weight: bold; }}
.dws-figures {{ display: flex !important; flex-flow: row wrap !important; gap: 8px; width: 100%; }}
.dws-figures > .bqplot {{ flex: 1 1 420px !important; min-width: 360px; }}
.dws-readout table {{ border-collapse: collapse; }}
.dws-readout td, .dws-readout th {{ padding: 1px 6px; }}
.dws-readout th {{ text-align: left; border-bottom: 1px solid #bbb; }}
.dws-focus {{ box-shadow: 0 0 0 3px #f39c12 !important; background: #fff4dc !important; border-radius: 4px; }}
.dws-nudge-selected input {{ box-shadow: 0 0 0 3px #f39c12 !important; background: #fff4dc !important; }}
"""


def stylesheet(extra: str = "") -> w.HTML:
    """The app's CSS as an (invisible) HTML widget; ``extra`` is appended (e.g. slider ticks)."""
    return w.HTML(f"<style>{CSS}{extra}</style>", layout=w.Layout(height="0px", margin="0"))


def tagged(widget: w.Widget, *classes: str) -> w.Widget:
    for c in classes:
        widget.add_class(c)
    return widget


def mode_layout(title: str, status: w.Widget, controls: list[w.Widget], view: list[w.Widget],
                readout: w.Widget, bottom: list[w.Widget]) -> w.VBox:
    """One mode's page: title, status row, [controls | view | readout], bottom row."""
    row = tagged(w.Box([tagged(w.VBox(controls), "dws-controls"), tagged(w.VBox(view), "dws-view"), readout,
                        tagged(w.VBox(bottom), "dws-bottom")]), "dws-row")
    return tagged(w.VBox([w.HTML(f"<h3 style='margin:4px 0'>{html.escape(title)}</h3>"), status, row]), "dws-app")


class WhenShown:
    """Run ``refresh`` now if tab ``index`` of ``tabs`` is on screen, else when it is next
    opened: an analysis panel costs nothing while it is hidden.  Call the object after each
    change of what the panel shows."""

    def __init__(self, tabs: w.Tab, index: int, refresh):
        self.tabs, self.index, self.refresh, self.stale = tabs, index, refresh, False
        tabs.observe(self._on_tab, names="selected_index")

    def __call__(self) -> None:
        self.stale = True
        if self.tabs.selected_index == self.index:
            self._run()

    def _on_tab(self, change) -> None:
        if change["new"] == self.index and self.stale:
            self._run()

    def _run(self) -> None:
        self.stale = False
        self.refresh()


def legend_html(labels, colors, dashed_note: bool = False) -> str:
    """A colour key above a chart (a legend inside the chart would cover the curves)."""
    keys = "".join(f"<span style='color:{c};margin-right:12px;white-space:nowrap'>&#9644; {html.escape(k)}</span>"
                   for k, c in zip(labels, colors))
    note = "<span style='color:#666;white-space:nowrap'>- - - pinned reference</span>" if dashed_note else ""
    return f"<div style='font-size:12px;line-height:1.4'>{keys}{note}</div>"
