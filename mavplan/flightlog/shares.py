"""A survey cut into sorties: which files make up the survey, and what each was meant to image.

``mavplan plan --endurance / --max-items / --vehicles`` writes one file per sortie, each with
the survey's ``mavplan`` block (area, camera, vehicle) and its label: ``sortie`` [k, of n] and,
for a fleet, ``vehicle`` [v, of K]. A sortie's **share** is the part of the survey's ground to
image (the coverage target, :func:`mavplan.flightlog.check.coverage_target`) under the photos
its items plan (along each sweep: start line, every trigger distance, end line, as the
autopilot takes them): the ground that battery was meant to image. Neighbouring shares overlap
by the photos' side and front overlap where they meet; all shares together are the ground the
whole survey's photos were to cover.

Examples
--------
>>> labels, complete = sortie_set([("h-1.plan", m1), ("h-2.plan", m2)])   # doctest: +SKIP
>>> labels[1].text(), complete                                           # doctest: +SKIP
('sortie 2 of 2', True)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from shapely.geometry import Polygon

from ..errors import InputError
from ..geodesy import LocalFrame
from ..mission.flown import flight_pieces, photo_centres
from ..mission.items import Mission
from .analysis import photo_footprints
from .survey import SurveySettings

# The keys of a sortie's block that say which sortie it is; the rest is the survey's.
LABEL_KEYS = ("sortie", "vehicle")


@dataclass(frozen=True)
class SortieLabel:
    """Sortie ``sortie`` of ``of`` (of vehicle ``vehicle`` of ``vehicles`` in a fleet)."""

    sortie: int
    of: int
    vehicle: int | None = None
    vehicles: int | None = None

    def text(self) -> str:
        """``sortie 2 of 4`` or ``vehicle 1, sortie 2 of 3``."""
        own = f"sortie {self.sortie} of {self.of}"
        return own if self.vehicle is None else f"vehicle {self.vehicle}, {own}"


def sortie_label(mission: Mission) -> SortieLabel | None:
    """The sortie ``mission`` is, from its ``mavplan`` block; None for a whole survey.

    Parameters
    ----------
    mission
        A mission read from a ``.plan`` mavplan wrote.

    Returns
    -------
    SortieLabel or None
        None when the block has no label, or says sortie 1 of 1 of a single vehicle.

    Examples
    --------
    >>> from mavplan.mission.items import Mission
    >>> sortie_label(Mission((), (0.0, 0.0, 0.0), metadata={"sortie": [2, 4]})).text()
    'sortie 2 of 4'
    """
    meta = mission.metadata or {}
    sortie, vehicle = _pair(meta.get("sortie")), _pair(meta.get("vehicle"))
    if sortie is None or (sortie[1] == 1 and (vehicle is None or vehicle[1] == 1)):
        return None
    if vehicle is None or vehicle[1] == 1:
        return SortieLabel(*sortie)
    return SortieLabel(*sortie, *vehicle)


def _pair(value) -> tuple[int, int] | None:
    ok = (isinstance(value, list) and len(value) == 2
          and all(isinstance(v, int) and not isinstance(v, bool) for v in value)
          and 1 <= value[0] <= value[1])  # fmt: skip
    return (value[0], value[1]) if ok else None


def sortie_set(plans: Sequence[tuple[str, Mission]]) -> tuple[list[SortieLabel] | None, bool]:
    """The labels of ``plans`` (file name, mission), checked to be sorties of one survey.

    Parameters
    ----------
    plans
        One plan (a whole survey or one sortie), or several sortie files of one survey.

    Returns
    -------
    (labels, complete)
        ``labels``: one per plan, None for one plan that is a whole survey; ``complete``: the
        plans are every sortie of the survey (or the whole survey).

    Raises
    ------
    InputError
        Several plans of which one is no sortie file, or of different surveys or cuts, or a
        sortie given twice.

    Examples
    --------
    >>> labels, complete = sortie_set([("h-1.plan", m1), ("h-3.plan", m3)])   # doctest: +SKIP
    >>> [lab.text() for lab in labels], complete                             # doctest: +SKIP
    (['sortie 1 of 3', 'sortie 3 of 3'], False)
    """
    labels = [sortie_label(mission) for _, mission in plans]
    if len(plans) == 1:
        return (None, True) if labels[0] is None else (labels, False)
    first_name, first = plans[0]
    survey = _survey_block(first)
    seen: dict[SortieLabel, str] = {}
    for (name, mission), label in zip(plans, labels):
        if label is None:
            raise InputError(f"{name} is not a sortie file (no 'sortie' of several in its "
                             f"'mavplan' block); check a whole plan on its own: --plan "
                             f"{name}")  # fmt: skip
        if _survey_block(mission) != survey or mission.home != first.home:
            raise InputError(f"{name} is not a sortie of the survey {first_name} is a sortie of "
                             "(their 'mavplan' blocks differ); check each survey's sorties "
                             "on their own")  # fmt: skip
        if label in seen:
            raise InputError(f"{seen[label]} and {name} are both {label.text()}; give each "
                             "sortie file once")  # fmt: skip
        seen[label] = name
    _one_cut(plans, labels)
    return labels, _complete(labels)


def _one_cut(plans: Sequence[tuple[str, Mission]], labels: list[SortieLabel]) -> None:
    """Raise :class:`InputError` for sortie files of two cuts of one survey (sortie 1 of 3 and
    sortie 2 of 5; one vehicle's and a fleet's): their shares are not one survey's."""
    seen: dict[int | None, tuple[str, SortieLabel]] = {}
    for (name, _), label in zip(plans, labels):
        other, was = seen.setdefault(label.vehicle, (name, label))
        if label.vehicles != labels[0].vehicles or label.of != was.of:
            if label.vehicles != labels[0].vehicles:
                other, was = plans[0][0], labels[0]
            raise InputError(f"{other} is {was.text()} and {name} is {label.text()}: the "
                             "survey cut two ways; give the sortie files of one `mavplan plan` "
                             "run")  # fmt: skip


def _survey_block(mission: Mission) -> dict:
    return {k: v for k, v in (mission.metadata or {}).items() if k not in LABEL_KEYS}


def _complete(labels: list[SortieLabel]) -> bool:
    """Whether ``labels`` are every sortie of every vehicle of the survey."""
    vehicles = {lab.vehicles for lab in labels}
    if len(vehicles) != 1:
        return False
    count = vehicles.pop()
    groups = range(1, count + 1) if count is not None else [None]
    for v in groups:
        own = [lab for lab in labels if lab.vehicle == v]
        counts = {lab.of for lab in own}
        if len(counts) != 1 or {lab.sortie for lab in own} != set(range(1, counts.pop() + 1)):
            return False
    return True


def planned_footprints(
    mission: Mission, frame: LocalFrame, settings: SurveySettings
) -> list[Polygon]:
    """The ground rectangles (ENU in ``frame``) of the photos ``mission``'s items plan.

    Parameters
    ----------
    mission
        A mission mavplan wrote (its sweeps: the camera on at a trigger distance).
    frame
        The ENU frame to give them in.
    settings
        The survey's settings (camera footprint at its altitude).

    Returns
    -------
    list of Polygon
        One per planned photo, its along side on the sweep's direction there, scaled by the
        photo's planned height over the survey altitude as a real photo's is
        (:func:`mavplan.flightlog.analysis.photo_footprints`).

    Examples
    --------
    >>> mission = read_mission("h-2.plan")                                   # doctest: +SKIP
    >>> len(planned_footprints(mission, frame, survey_settings(mission)))    # doctest: +SKIP
    226
    """
    img = settings.imaging
    shapes: list[Polygon] = []
    for piece in flight_pieces(mission):
        if piece.kind != "sweep":
            continue
        pts = np.asarray(piece.points, float)
        e, n, _ = frame.to_enu(pts[:, 1], pts[:, 0], 0.0)
        enu = np.column_stack([e, n, pts[:, 2]])
        centres = photo_centres(enu, piece.trigger_distance)
        heading = _headings_at(enu, centres)
        size = (img.footprint_across, img.footprint_along)
        fps = photo_footprints(centres[:, 0], centres[:, 1], centres[:, 2], heading, size,
                               img.altitude)  # fmt: skip
        shapes += [f for f in fps if f is not None]
    return shapes


def _headings_at(points: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The direction (degrees from north) of the polyline ``points`` at each of ``at`` (points
    on it): that of the segment each lies on."""
    d = np.diff(points[:, :2], axis=0)
    keep = np.hypot(d[:, 0], d[:, 1]) > 0
    if not keep.any():
        return np.zeros(len(at))
    starts, d = points[:-1][keep, :2], d[keep]
    # The nearest segment of each photo (a photo on a vertex: the segment after it, or before).
    rel = at[:, None, :2] - starts[None, :, :]
    t = np.clip((rel * d[None]).sum(-1) / (d * d).sum(-1)[None], 0.0, 1.0)
    gap = np.linalg.norm(rel - t[..., None] * d[None], axis=-1)
    seg = np.argmin(gap + 1e-9 * (t >= 1.0), axis=1)
    return np.degrees(np.arctan2(d[seg, 0], d[seg, 1])) % 360.0


__all__ = ["LABEL_KEYS", "SortieLabel", "planned_footprints", "sortie_label", "sortie_set"]
