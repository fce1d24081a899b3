"""The app: the only package that imports ipywidgets, pythreejs or bqplot."""

from .explorer import Explorer, build_explorer
from .paper_mode import PaperExplorer

__all__ = ["Explorer", "PaperExplorer", "build_explorer"]
