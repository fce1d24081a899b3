"""The hardpoint corner (ISO 8855, mm): one suspension corner as engineers draw it.

- :mod:`.design`: the frozen design values, their validation, JSON files, presets, mirroring;
- :mod:`.model`: a design prepared for solving (circles, branch signs, the cache of reaches);
- :mod:`.reach`: the lower-arm interval each rack reaches from the design position, exactly;
- :mod:`.kinematics`: the closed-form pose at a lower-arm angle, with its velocities;
- :mod:`.solve`: the exact pose at (travel, rack), and at a lower-arm angle;
- :mod:`.result`: :class:`~.result.CornerPose`, with a message per point;
- :mod:`.metrics`: every output of CONVENTIONS.md from solved poses;
- :mod:`.sweep`: sweeps into a table, CSV/JSON export;
- :mod:`.from_paper`: a paper-model pose as a design.
"""
