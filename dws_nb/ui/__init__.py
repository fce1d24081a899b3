"""The app: the only package that imports ipywidgets, pythreejs or bqplot."""

from .explorer import PaperExplorer, build_explorer

__all__ = ["PaperExplorer", "build_explorer"]
