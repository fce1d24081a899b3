"""dws_nb: 3D kinematics of double wishbone suspensions, after the seed paper and beyond."""

from ._version import __version__
from .paper import solve_paper, sweep_paper, track_paper
from .design import Design, Vehicle, design_from_paper, load_design, load_preset, mirror, save_design
from .solver import solve as solve_corner
from .metrics import design_metrics
from .sweep import sweep  # note: dws_nb.sweep is this function; the module is dws_nb.sweep in sys.modules

__all__ = ["solve_paper", "sweep_paper", "track_paper", "__version__",
           "Design", "Vehicle", "load_design", "save_design", "load_preset", "mirror", "design_from_paper",
           "solve_corner", "design_metrics", "sweep"]
