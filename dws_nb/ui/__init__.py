"""The app: the only package that imports ipywidgets, pythreejs or bqplot."""

from .explorer import Explorer, PaperExplorer, build_explorer

__all__ = ["Explorer", "PaperExplorer", "build_explorer"]
