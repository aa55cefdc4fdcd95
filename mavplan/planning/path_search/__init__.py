"""§3.7 of the paper: path search, the complete 3D path from p through the ordered sweeps to q.

Input: the problem, the sweeps in visiting order (each from its entry to its exit), the free
space at survey altitude and the stage's :class:`~mavplan.planning.waypoint_graph.Connections`;
output: the path's legs (:func:`build_path`), then the :class:`~mavplan.model.Plan`
(:func:`assemble_plan`, checked against the clearance rule as flown). One implementation,
shared by every planner, so no Protocol of its own: the variants are in the connections.

=====================  ====================================================  ================
:func:`build_path`     connections, turned spot sweeps, fixed-wing lead-ins,  :mod:`.build`
                       waypoints spaced
:func:`merged_corners`  a detour's rounded bends merged into single corners    :mod:`.corners`
:func:`with_roof_pockets`  visits to courtyards imaged from above the roofs   :mod:`.from_above`
:func:`assemble_plan`  the plan, checked as flown; :func:`stage_clock`        :mod:`.assemble`
=====================  ====================================================  ================
"""

from .assemble import assemble_plan, clearance_obstacles, edge_reach, stage_clock
from .build import build_path, spaced_legs, stretch_test
from .corners import CORNER_MERGE_FRACTION, merge_corners, merged_corners, merged_routes
from .from_above import with_roof_pockets

__all__ = [
    "CORNER_MERGE_FRACTION",
    "assemble_plan",
    "build_path",
    "clearance_obstacles",
    "edge_reach",
    "merge_corners",
    "merged_corners",
    "merged_routes",
    "spaced_legs",
    "stage_clock",
    "stretch_test",
    "with_roof_pockets",
]
