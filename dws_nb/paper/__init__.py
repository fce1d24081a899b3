"""The seed paper's double wishbone model, under the paper's own names, and its exact solver.

- :mod:`.model`: Table 2 (``PARAMETERS``, ``BASELINE``), the frames (``ACUCA`` ...), the
  local and global points (``pUCAinF`` ... ``pRodoutGlobal``), the constraint equations
  (``equationsU``, ``equationsS``, ``deqs``) and the domain ``cons`` (``DOMAIN``,
  ``in_domain``);
- :mod:`.kernel`: the closed-form enumeration of every assembly;
- :mod:`.result`: :class:`PaperSolution`, :class:`Assembly`, :class:`Display`, messages;
- :mod:`.solve`: :func:`solve_paper`, :func:`track_paper`, :func:`sweep_paper`.

Every public name of those modules is available here, so ``dws_nb.paper.ACUCA`` is the
paper's ``ACUCA`` (see the README's table of the paper's names).
"""

from .model import (
    BASELINE, CLOSE_TOL, DOMAIN, DOMAIN_TOL, GIMBAL_TOL, LENGTH_TOL, PARAMETER_BY_NAME, PARAMETER_NAMES,
    PARAMETERS, PI, POINTS, TOGGLE_TOL, TWO_PI, UNKNOWNS,
    ACLCA, ACRod, ACUCA, ACUpright, ALCUpright, AUCUpright, Parameter,
    deqs, equationsS, equationsU, global_points, in_domain, resolve_params,
    pLCAinF, pLCAinFglobal, pLCAinR, pLCAinRglobal, pLCAout, pLCAoutglobal, pRodin, pRodinGlobal, pRodout,
    pRodoutGlobal, pUCAinF, pUCAinFglobal, pUCAinR, pUCAinRglobal, pUCAout, pUCAoutglobal, pUprightL,
    pUprightLglobal, pUprightS, pUprightSglobal, pUprightU, pUprightUglobal,
)
from .result import CHOICE_RULES, RULE_CONTINUITY, RULE_NEUTRAL, Assembly, Display, PaperSolution
from .solve import solve_paper, sweep_paper, track_paper

__all__ = [
    "BASELINE", "CLOSE_TOL", "DOMAIN", "DOMAIN_TOL", "GIMBAL_TOL", "LENGTH_TOL", "PARAMETER_BY_NAME",
    "PARAMETER_NAMES", "PARAMETERS", "PI", "POINTS", "TOGGLE_TOL", "TWO_PI", "UNKNOWNS",
    "ACLCA", "ACRod", "ACUCA", "ACUpright", "ALCUpright", "AUCUpright", "Parameter",
    "deqs", "equationsS", "equationsU", "global_points", "in_domain", "resolve_params",
    "pLCAinF", "pLCAinFglobal", "pLCAinR", "pLCAinRglobal", "pLCAout", "pLCAoutglobal", "pRodin", "pRodinGlobal",
    "pRodout", "pRodoutGlobal", "pUCAinF", "pUCAinFglobal", "pUCAinR", "pUCAinRglobal", "pUCAout",
    "pUCAoutglobal", "pUprightL", "pUprightLglobal", "pUprightS", "pUprightSglobal", "pUprightU",
    "pUprightUglobal",
    "CHOICE_RULES", "RULE_CONTINUITY", "RULE_NEUTRAL", "Assembly", "Display", "PaperSolution",
    "solve_paper", "sweep_paper", "track_paper",
]
