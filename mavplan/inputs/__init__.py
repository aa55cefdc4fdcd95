"""Reading geodetic inputs: the survey area, buildings and no-fly zones.

Everything is validated on the way in (see :mod:`mavplan.inputs.validate`), so the rest of the
planner can trust its polygons; problems surface as one-line
:class:`~mavplan.errors.InputError` messages that name the file, the problem and the fix.
"""

from mavplan.inputs.area import read_area
from mavplan.inputs.obstacles import read_no_fly_zones, read_obstacles

__all__ = ["read_area", "read_no_fly_zones", "read_obstacles"]
