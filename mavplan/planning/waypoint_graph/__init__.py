"""Connections between consecutive sweeps (paper §3.6, Algorithm 1, Eq. 7–8), in 3D.

Algorithm 1 joins the end of each sweep to the start of the next. When the straight connection
C_i meets an obstacle, three avoidance options are costed and the cheapest is flown (Eq. 7)::

    AOA = min{d_left, d_right, d_top},    d = |a c| + |c d| + |d b|   (Eq. 8)

where c and d are the two intermediate points of each option. Here, for one obstacle *cluster*
(a connected component of the D_safe-enlarged keep-out union, :mod:`.free_space`):

* **left / right**: the taut path from a to b around the cluster's convex hull on that side of the
  directed line a→b — the two tangent points and the hull chain between them (Eq. 8's two
  intermediate points, generalised to polygons). Flown at survey altitude.
* **top**: climb over it. c and d are where the straight segment enters and leaves the enlarged
  cluster; over them the vehicle flies at the cluster's top + D_safe + :data:`CLIMB_MARGIN_M`,
  which must not exceed H_max. The climb a → (c, h) and the descent (d, h) → b are slanted 3D
  legs no steeper than the vehicle climbs and sinks at cruise speed (climb rate / speed), and
  their length (vertical part included) counts in d_top. The climb is complete by c, i.e.
  before the D_safe zone, and the descent begins after d; where that does not fit (or a slanted
  leg still breaks the clearance rule), the climb ends sooner at the full slope, and a
  multirotor climbs (descends) in place, partly or all the way; a fixed wing has no way over.
  The route is checked as flown (:func:`.flown.flown_profile`).

**Pockets** (courtyards walled in by buildings too tall to overfly, flown into over the roofs:
``FreeSpaceModel.over_roofs``) make the flight space several parts; between two of them
(:func:`apart`) no way round is searched, only the top option; where a pocket's end cannot
reach the walls in its free space along the straight line, a multirotor climbs (descends) in
place there, the whole way. ``Vehicle.roof_crossing=False`` offers no top option at all.

An option is valid only if its path stays in the 2D free space where it flies at survey altitude,
inside the flight boundary everywhere, and breaks the clearance rule
(:mod:`.clearance`) nowhere. When no side option exists or is valid (an endpoint inside the hull,
or the detour hits another cluster or the boundary), the visibility shortest path
(:func:`.visibility.connect`) stands in for left and right. When several clusters block the segment,
the candidates are that visibility path and "top over everything": the straight line at
max(:func:`.clearance.altitude_clear`, tallest blocking cluster + D_safe) + margin.

A climbing connection is still a ``"connection"`` :class:`~mavplan.model.Leg`: its points simply
have varying z. :class:`Connection` records which option was taken so metrics and previews can
count and show climbs (:func:`option_counts`).

The stage (§3.6, waypoint graph and connections): the input value is a :class:`GraphContext`
(built once per plan by :func:`graph_context`) and the pairs a path will connect, the output a
:class:`Connection` per pair; the contract the path stage asks is :class:`Connections`
(``prepare(pairs) -> Connector``). Modules:

=====================  =======================================================  ===============
:class:`WaypointGraph`  the paper's connections (Algorithm 1, Eq. 7–8)            :mod:`.graph`
:class:`PlanarConnections`  the baselines': visibility path at survey altitude   :mod:`.planar`
:class:`DubinsConnections`  a fixed wing's: Dubins curves between sweep poses,   :mod:`.dubins`
                       checked as flown (polyline where none is clear)
:func:`plan_connection`  straight, else the cheapest of left / right / top        :mod:`.options`
(visibility fallback)  round one cluster alone, or the whole free space           :mod:`.around`
:func:`graph_context`  the plan's context, :class:`StraightTests`, the           :mod:`.context`
                       on-demand :class:`SearchCache`
:func:`connect`        shortest path in the free space (A* over reflex corners)   :mod:`.visibility`
=====================  =======================================================  ===============
"""

from .base import OPTIONS, Connection, Connections, Connector, Option, option_counts
from .context import (
    GraphContext,
    SearchCache,
    StraightTests,
    apart,
    graph_context,
    prepare_straight,
)
from .dubins import DubinsConnections, clear_curve, curve_waypoints, dubins_words
from .graph import WaypointGraph, connection, waypoint_graph
from .options import CLIMB_MARGIN_M, plan_connection
from .planar import PlanarConnections
from .visibility import (
    GRAPH_MAX_VERTICES,
    FreeSpace,
    TangentGraph,
    connect,
    free_space,
    is_free,
    reusable_graph,
    segments_free,
    tangent_graph,
    tolerant_region,
)

__all__ = [
    "CLIMB_MARGIN_M",
    "GRAPH_MAX_VERTICES",
    "OPTIONS",
    "Connection",
    "Connections",
    "Connector",
    "DubinsConnections",
    "FreeSpace",
    "GraphContext",
    "Option",
    "PlanarConnections",
    "SearchCache",
    "StraightTests",
    "TangentGraph",
    "WaypointGraph",
    "apart",
    "clear_curve",
    "connect",
    "connection",
    "curve_waypoints",
    "dubins_words",
    "free_space",
    "graph_context",
    "is_free",
    "option_counts",
    "plan_connection",
    "prepare_straight",
    "reusable_graph",
    "segments_free",
    "tangent_graph",
    "tolerant_region",
    "waypoint_graph",
]
