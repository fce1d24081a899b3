"""An axle (ISO 8855, mm): a left and a right corner, heave, body roll and rack.

- :mod:`.model`: the :class:`~.model.Axle` value, the axle file format, presets;
- :mod:`.solve`: the axle motions solved exactly (:func:`~.solve.solve_axle`);
- :mod:`.metrics`: the axle outputs of CONVENTIONS.md (steer angles, Ackermann, turning
  radius, the axle's kinematic roll centre, roll camber and roll steer, track change);
- :mod:`.sweep`: :func:`~.sweep.axle_sweep`, one table of every output per side and per axle.
"""
