"""§3.2 of the paper: the AOI and the free space, as one stage.

Input the (modelled) :class:`~mavplan.planning.problem.Problem`, output :class:`FreeSpaceModel`
(keep-out footprints, enlarged clusters, flight boundary and flight space, ground to image),
contract :class:`FreeSpaceExtractor`. Parts:

=========================  ===================================================  ==============
:class:`ClusteredFreeSpace`  keep-out zones enlarged, clustered, passages closed;  :mod:`.clustered`
                           the flight space connected to home
:func:`inflate`            D_safe enlargement, conservative for chord error     :mod:`.inflation`
:func:`flight_boundary`    the AOI grown by the flight margin (the geofence)     :mod:`.boundary`
=========================  ===================================================  ==============
"""

from .base import FreeSpaceExtractor, FreeSpaceModel, PocketGate, RoofPocket, require_survey
from .boundary import (
    MIN_FIXED_WING_RUN_M,
    MULTIROTOR_END_MARGIN_M,
    fixed_wing_run,
    flight_boundary,
    flight_margin,
)
from .clustered import (
    MIN_PASSAGE_M,
    MIN_YARD_CONVEXITY,
    MIN_YARD_DARK_M2,
    ClusteredFreeSpace,
    extract_free_space,
)
from .inflation import inflate

__all__ = [
    "MIN_FIXED_WING_RUN_M",
    "MIN_PASSAGE_M",
    "MIN_YARD_CONVEXITY",
    "MIN_YARD_DARK_M2",
    "MULTIROTOR_END_MARGIN_M",
    "PocketGate",
    "ClusteredFreeSpace",
    "FreeSpaceExtractor",
    "FreeSpaceModel",
    "RoofPocket",
    "extract_free_space",
    "fixed_wing_run",
    "flight_boundary",
    "flight_margin",
    "inflate",
    "require_survey",
]
