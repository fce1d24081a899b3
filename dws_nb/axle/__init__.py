"""An axle (ISO 8855, mm): a left and a right corner, heave, body roll and rack.

- :mod:`.model`: the :class:`~.model.Axle` value, the axle file format, presets;
- :mod:`.solve`: the axle motions solved exactly (:func:`~.solve.solve_axle`);
- :mod:`.metrics`: the axle outputs of CONVENTIONS.md (steer angles, Ackermann, turning
  radius, the axle's kinematic roll centre, roll camber and roll steer, track change);
- :mod:`.sweep`: :func:`~.sweep.axle_sweep`, one table of every output per side and per axle.

The package is also callable: ``dws_nb.axle(left, right=None, ...)`` is
:func:`dws_nb.axle.model.axle` (so that ``dws_nb.axle`` is both the function the API
promises and this package, and ``import dws_nb.axle.solve`` keeps working).
"""

import sys
import types

from .model import axle as _axle


class _CallableModule(types.ModuleType):
    """This package, callable as :func:`dws_nb.axle.model.axle`."""

    def __call__(self, *args, **kwargs):
        return _axle(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
