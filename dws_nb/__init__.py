"""dws_nb: 3D kinematics of double wishbone suspensions, after the seed paper and beyond."""

from ._version import __version__
from .paper import solve_paper, sweep_paper

__all__ = ["solve_paper", "sweep_paper", "__version__"]
