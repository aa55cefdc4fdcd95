"""mavplan: complete-coverage, collision-free camera survey missions over cities.

Data flows one way: :mod:`mavplan.inputs` (geodetic files) → :mod:`mavplan.geodesy` (local ENU)
→ :mod:`mavplan.planning` (the sweep pipeline, a 3D :class:`~mavplan.model.Plan`) →
:mod:`mavplan.mission` (MAVLink items) → :mod:`mavplan.formats` (files) / :mod:`mavplan.vehicle`.
"""

__version__ = "0.1.0"
