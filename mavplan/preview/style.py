"""One palette and one scale-bar rule for the PNG and the HTML map, so both read the same."""

from __future__ import annotations

import math

COLORS = {
    "aoi": "#2e7d32",
    "aoi_fill": "#e8f5e9",
    "building_low": "#e0e0e0",
    "building_high": "#424242",
    "exclusion": "#c62828",
    "inclusion": "#00838f",
    "sweep": "#1565c0",
    "connection": "#8e24aa",
    "climb": "#ef6c00",
    "photo": "#0d47a1",
    "home": "#000000",
    "start": "#2e7d32",
    "end": "#c62828",
    "track": "#d81b60",
    "shot": "#ff8f00",
    # Dark ground (no photo covers it), one colour per reason (mavplan.metrics.DARK_REASONS).
    "dark_beside_walls": "#fbc02d",
    "dark_unreachable_pockets": "#9e9d24",
    "dark_slivers": "#00acc1",
}

# The sweeps of each vehicle's sorties (``mavplan plan --vehicles``): vehicle 1 in the usual sweep
# blue, the others in colours no other layer uses; cycled beyond six vehicles.
VEHICLE_COLORS = ("#1565c0", "#00897b", "#6d4c41", "#c0ca33", "#546e7a", "#f06292")


def palette(vehicle: int | None = None) -> dict[str, str]:
    """:data:`COLORS`, with the sweeps in vehicle ``vehicle``'s colour (1-based) when given.

    Examples
    --------
    >>> palette(2)["sweep"], palette()["sweep"]
    ('#00897b', '#1565c0')
    """
    if vehicle is None:
        return COLORS
    return {**COLORS, "sweep": VEHICLE_COLORS[(vehicle - 1) % len(VEHICLE_COLORS)]}


def nice_length(span: float) -> float:
    """A round scale-bar length (1, 2 or 5 × 10^k) of at most a fifth of ``span`` metres."""
    target = max(span, 1e-3) / 5
    power = 10 ** math.floor(math.log10(target))
    return next((m * power for m in (5, 2, 1) if m * power <= target), power)
