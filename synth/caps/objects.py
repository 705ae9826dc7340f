"""The objects of CAPS: what is asked for (:class:`PlaceRequest`), what came of it, and the layout's record of each.

Frames: floor frame, metres, z up; yaw counter-clockwise, 0 = front faces +y;
``pos_m`` is the centre of the footprint at the object's base.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import shapely

from synth.caps.minkowski import lowest_first
from synth.caps.planning import footprint_local_xy, rotate_xy
from synth.caps.semantics import ClassInfo, Row

if TYPE_CHECKING:
    from synth.caps.placement import CapsLayout

__all__ = ["PlaceRequest", "PlacedObject", "Unplaced", "CapsResult"]


@dataclass(frozen=True)
class PlaceRequest:
    """Put ``count`` objects of class ``cls`` somewhere (section 3.4.1).

    Parameters
    ----------
    cls : str
    count : int
    on : str, tuple of str, or None
        A supporting object's id (any of its surfaces), a surface id
        (``"bookshelf/shelf2"``), ``"floor"``, a tuple of these (any of their
        surfaces, chosen by area), or None: anywhere its class may rest, by
        the scenario weights.
    ids : tuple of str, optional
        Ids of the new objects (default ``"<cls>_<k>"``).
    size_m : (width, depth, height), optional
        Default: the class's ``size_m``.
    overrides : dict
        Instance overrides of the class defaults (``can_support``,
        ``can_be_supported``, ``orientation``, ``footprint``).
    exact_xy_m : (x, y), optional
        Exact placement (the surface constraint's exact flag).
    yaw_rad : float, optional
        Fixed yaw (default from the orientation constraint).
    container_m, forbidden_m : tuple of shapely Polygon
        Extra container polygons (their union restricts the surface) and
        forbidden polygons (non-convex ones are split), floor frame.
    near, away : tuple of Near / Away
        Proximity constraints.
    secondary : dict of str to float
        Secondary distribution: supporting object id -> weight within its class.
    """

    cls: str
    count: int = 1
    on: str | tuple[str, ...] | None = None
    ids: tuple[str, ...] | None = None
    size_m: tuple | None = None
    overrides: dict = field(default_factory=dict)
    exact_xy_m: tuple | None = None
    yaw_rad: float | None = None
    container_m: tuple = ()
    forbidden_m: tuple = ()
    near: tuple = ()
    away: tuple = ()
    secondary: dict = field(default_factory=dict)


@dataclass(frozen=True)
class PlacedObject:
    """One object placed by CAPS.

    ``support`` is the id of what its base rests on (a placed object, a
    supporting object, or ``"floor"``); ``supported_by`` lists every object
    its base touches; ``supports`` what rests on it. ``axes`` is None for an object as
    modelled, or ``(front_axis, up_axis)``: the object's own axes (its class's
    ``size_m`` order) that face this placement's front and point up, for an
    object turned to stand in a row (a book on a shelf: ``("-x", "+y")``);
    ``size_m`` is then the turned size.
    """

    id: str
    cls: str
    size_m: tuple[float, float, float]
    pos_m: tuple[float, float, float]
    yaw_rad: float
    support: str
    surface_id: str
    supported_by: tuple[str, ...] = ()
    supports: tuple[str, ...] = ()
    footprint: str = "rect"
    color_rgb: tuple[float, float, float] | None = None
    axes: tuple[str, str] | None = None

    def footprint_m(self) -> shapely.Polygon:
        """The oriented footprint CAPS planned with (a 16-gon for ``footprint == "circle"``)."""
        xy = rotate_xy(footprint_local_xy(self.size_m, self.footprint), self.yaw_rad) + self.pos_m[:2]
        return shapely.Polygon(xy)

    def placement_fields(self) -> dict:
        """Keyword arguments for ``pipeline.scene.Placement`` (id, cls, size_m, pos_m, yaw_rad, color_rgb, support)."""
        return {"id": self.id, "cls": self.cls, "size_m": self.size_m, "pos_m": self.pos_m, "yaw_rad": self.yaw_rad,
                "color_rgb": self.color_rgb, "support": self.support}


@dataclass(frozen=True)
class Unplaced:
    """An object that could not be placed, and why."""

    id: str
    cls: str
    reason: str


@dataclass(frozen=True)
class CapsResult:
    """What one CAPS call placed (or moved), what it could not, and the live layout."""

    placements: tuple[PlacedObject, ...]
    unplaced: tuple[Unplaced, ...]
    layout: "CapsLayout"


class _Obj:
    __slots__ = ("id", "cls", "info", "size", "local", "xy", "z", "yaw", "surface", "support", "under", "over",
                 "req", "auto", "_fp", "_wxy", "model_size", "axes")

    def __init__(self, oid, info: ClassInfo, size, req: PlaceRequest):
        self.id = oid
        self.cls = info.name
        self.info = info
        self.size = np.asarray(size, dtype=np.float64)
        self.model_size = self.size
        self.axes: tuple[str, str] | None = None
        self.local = footprint_local_xy(self.size, info.footprint)
        self.xy = np.zeros(2)
        self.z = 0.0
        self.yaw = 0.0
        self.surface: str | None = None
        self.support: str | None = None
        self.under: set = set()
        self.over: set = set()
        self.req = req
        self.auto = req.on is None and req.exact_xy_m is None
        self._fp = None
        self._wxy = None

    @property
    def top(self) -> float:
        return self.z + float(self.size[2])

    def world_xy(self) -> np.ndarray:
        """Footprint vertices in the floor frame, counter-clockwise from the lowest one (n, 2)."""
        if self._wxy is None:
            self._wxy = lowest_first(rotate_xy(self.local, self.yaw) + self.xy)
        return self._wxy

    def footprint(self) -> shapely.Polygon:
        if self._fp is None:
            self._fp = shapely.Polygon(self.world_xy())
        return self._fp

    def set_turn(self, row: Row | None):
        """Stand the object as ``row`` turns it, or (None) as modelled; its size and footprint follow."""
        if row is None:
            self.size, self.axes = self.model_size, None
            self.local = footprint_local_xy(self.size, self.info.footprint)
        else:
            self.size = np.array(row.turned_size(self.model_size))
            self.axes = (row.front_axis, row.up_axis)
            self.local = footprint_local_xy(self.size, "rect")
        self._fp = None
        self._wxy = None

    def set_pose(self, xy, z, yaw):
        self.xy = np.asarray(xy, dtype=np.float64).copy()
        self.z = float(z)
        self.yaw = float(yaw)
        self._fp = None
        self._wxy = None
