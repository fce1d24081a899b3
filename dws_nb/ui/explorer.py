"""DWS Explorer: the app's top level, one tab per mode, each mode built when first opened.

A mode is anything with a ``widget`` attribute, made by a factory ``f(width, height)``.
The shipped modes are the paper model, the hardpoints and the axle; another plugs in
with :meth:`Explorer.add_mode`::

    app = Explorer()
    app.add_mode("My view", lambda width, height: MyView(width, height))
"""

from __future__ import annotations

from typing import Callable

import ipywidgets as w

from .layout import stylesheet
from .paper_mode import PaperExplorer

#: What a tab shows until its mode is built (the first time it is opened).
LOADING = "Loading {title}..."


def _hardpoint_mode(width: int, height: int):
    from .hardpoint_mode import HardpointExplorer  # noqa: PLC0415  (built on demand: faster page load)

    return HardpointExplorer(width=width, height=height)


def _axle_mode(width: int, height: int):
    from .axle_mode import AxleExplorer  # noqa: PLC0415  (built on demand)

    return AxleExplorer(width=width, height=height)


class Explorer:
    """The app: paper mode, built now; hardpoints and axle built when their tab is opened."""

    def __init__(self, width: int = 720, height: int = 540):
        self._size = (width, height)
        self.paper = PaperExplorer(width, height)
        self.paper.widget.add_class("dws-mode-paper")
        self.modes: list = [self.paper]
        self._factories: list[Callable | None] = [None]
        self.tabs = w.Tab(children=[self.paper.widget], titles=("Paper model",))
        self.tabs.add_class("dws-tabs")
        self.tabs.observe(self._on_tab, names="selected_index")
        self.add_mode("Hardpoints (mm)", _hardpoint_mode)
        self.add_mode("Axle", _axle_mode)
        self.widget = w.VBox([stylesheet(), self.tabs], layout=w.Layout(width="100%"))

    @property
    def hardpoint(self):
        """The hardpoint mode, or None until its tab was opened."""
        return self.modes[1]

    @property
    def axle(self):
        """The axle mode, or None until its tab was opened."""
        return self.modes[2]

    def add_mode(self, title: str, factory: Callable[[int, int], object]) -> int:
        """Add a tab whose mode ``factory(width, height)`` builds when the tab is first opened
        (it must return an object with a ``widget``); returns the tab's index."""
        self.modes.append(None)
        self._factories.append(factory)
        self.tabs.children = (*self.tabs.children, w.HTML(LOADING.format(title=title)))
        self.tabs.set_title(len(self.modes) - 1, title)
        return len(self.modes) - 1

    def _on_tab(self, change) -> None:
        k = change["new"]
        if k is None or self.modes[k] is not None:
            return
        self.modes[k] = self._factories[k](*self._size)
        children = list(self.tabs.children)
        children[k] = self.modes[k].widget
        self.tabs.children = children


def build_explorer(width: int = 720, height: int = 540) -> w.Widget:
    """The whole app as one widget (what the notebook displays)."""
    return Explorer(width, height).widget
