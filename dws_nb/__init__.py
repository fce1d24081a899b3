"""dws_nb: 3D kinematics of double wishbone suspensions, after the seed paper and beyond.

Subpackages, one per model: :mod:`dws_nb.paper` (the seed paper's model and its exact
solver), :mod:`dws_nb.corner` (a hardpoint corner in mm) and :mod:`dws_nb.axle` (two
corners: heave, roll, steering).  Shared numerics below
them: :mod:`dws_nb.geometry`, ``_ops``, ``_status``.  On top: :mod:`dws_nb.cli` and the
app in :mod:`dws_nb.ui` (the only package that imports the widget libraries).
"""

from ._version import __version__
from .paper import solve_paper, sweep_paper, track_paper
from .paper.sensitivity import paper_sensitivity
from .corner.design import Design, Vehicle, load_design, load_preset, mirror, save_design
from .corner.from_paper import design_from_paper
from .corner.solve import solve as solve_corner
from .corner.metrics import design_metrics
from .corner.sweep import sweep
from .corner.sensitivity import sensitivity
from .corner.optimize import optimize

from .axle.model import Axle, load_axle, load_axle_preset
from .axle.sweep import axle_sweep
from . import axle  # the subpackage, callable: dws_nb.axle(left, right=None, ...) makes an Axle

__all__ = ["solve_paper", "sweep_paper", "track_paper", "__version__",
           "Design", "Vehicle", "load_design", "save_design", "load_preset", "mirror", "design_from_paper",
           "solve_corner", "design_metrics", "sweep", "sensitivity", "optimize", "paper_sensitivity",
           "Axle", "axle", "load_axle", "load_axle_preset", "axle_sweep"]
