"""Furniture layout on a floor polygon: :func:`solve_layout`.

The solver is position-based dynamics (Weiss et al., "Fast and Scalable
Position-Based Layout Synthesis", Algorithm 1): random initial poses, then
iterated constraint projections, keeping the best state by the energy of
eq. (1). Hard: collision of oriented footprints (SAT), containment in the
floor (holes and forbidden zones are outside). Soft, per item: back against
a wall, parallel to a wall, clearance on any face (accessibility); between
items, through ``constraints=``: :class:`Distance`, :class:`Facing`,
:class:`FocalPoint`, :class:`VisualBalance`. The hard constraints are then
checked exactly with shapely; objects that cannot all fit are dropped one
at a time and the rest re-solved, so a returned layout never has a silent
overlap.

Each request is solved from ``starts`` random initial layouts; the valid
result of lowest energy wins. Drop policy (documented, deterministic):
after a failed exact check the solve is first retried ``restarts`` times
from fresh random poses; if it still fails, one object is dropped among
those with a violation: the one of lowest ``priority``, then with the most
violations, then the one latest in ``items`` (the list order is read as
the user's order of importance); the others are re-solved from where they
were. Before any solve, if the footprints' total area exceeds the free
floor area, objects are dropped in the order (lowest priority, latest in
list) until it does not.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import shapely
import shapely.geometry
import shapely.ops

from .constraints import (
    CONSTRAINT_TYPES,
    ENERGY_WEIGHTS,
    STIFFNESS,
    T_BALANCE,
    T_COLLISION,
    T_HEAT,
    T_SYMMETRY,
    schedule_arrays,
)
from .geometry import convex_overlap_areas, merge_walls, region_arrays, wall_normals
from .sa import run_sa, sa_units
from .pbd import (COLLIDE_OBB, COLLIDE_OFF, COLLIDE_SPHERE, Problem, bounding_radius, evaluate, row_values, run_pbd,
                  worst_residual)
from .pbd import distance_chains as find_distance_chains

__all__ = [
    "LayoutInputError",
    "LayoutItem",
    "LayoutResult",
    "Distance",
    "Facing",
    "FocalPoint",
    "VisualBalance",
    "TrafficLane",
    "HeatPoint",
    "Symmetry",
    "Stack",
    "RigidGroup",
    "SegmentGroup",
    "ArcGroup",
    "solve_layout",
    "solve_variants",
    "solve_layout_sa",
    "check_layout",
    "footprints",
    "navigability",
]

#: Overlap / outside area (m^2) above which the exact check counts a violation.
AREA_TOL_M2 = 1e-6


class LayoutInputError(ValueError):
    """A layout request that cannot be solved as given (bad sizes, ids, polygons, walls)."""


@dataclass(frozen=True)
class LayoutItem:
    """One object to place.

    Parameters
    ----------
    id : str
        Unique name in the request.
    cls : str
        Furniture class (``"sofa"``, ``"plant"``, ...); the solver does not read it.
    size_m : (float, float, float)
        (width, depth, height) in metres, all positive; width along the
        object's x, depth along its front axis (+y at yaw 0).
    against_wall : bool
        Put the back (the -y face) against the nearest wall, facing away from it.
    pinned : (x, y, yaw_rad) or None
        Fixed pose: the object does not move (inverse mass 0).
    clearance_front_m : float
        Depth of the free area kept in front of the object (accessibility;
        soft, reported as ``accessibility`` residual).
    priority : float
        Higher is kept longer when not everything fits.
    clearance_m : (back, left, front, right) or None
        Clearance depths on all four faces (Sec. 3.3.8); the front one is
        the larger of this and ``clearance_front_m``.
    facing : str or None
        Id of another item this one turns its front towards (shorthand for
        ``Facing(id, facing)``).
    parallel_to_wall : bool
        Turn the footprint's edges parallel to the nearest wall (eq. 17), its
        back or a side towards it, never its front; for items not ``against_wall``.
    wall_gap_m : (lo, hi) or None
        For ``against_wall`` items: the range of the gap between the back
        and the wall (eq. 13 as an inequality); None: equality at the
        solver's ``margin_m``.
    """

    id: str
    cls: str
    size_m: tuple[float, float, float]
    against_wall: bool = False
    pinned: tuple[float, float, float] | None = None
    clearance_front_m: float = 0.0
    priority: float = 0.0
    clearance_m: tuple[float, float, float, float] | None = None
    facing: str | None = None
    parallel_to_wall: bool = False
    wall_gap_m: tuple[float, float] | None = None

    def __post_init__(self):
        try:
            size = tuple(float(v) for v in self.size_m)
        except (TypeError, ValueError):
            size = ()
        if len(size) != 3 or not all(math.isfinite(v) and v > 0 for v in size):
            raise LayoutInputError(
                f"item {self.id!r}: `size_m` must be three positive numbers (width, depth, height) in metres, "
                f"got {self.size_m!r}"
            )
        object.__setattr__(self, "size_m", size)
        if self.pinned is not None:
            try:
                pin = tuple(float(v) for v in self.pinned)
            except (TypeError, ValueError):
                pin = ()
            if len(pin) != 3 or not all(math.isfinite(v) for v in pin):
                raise LayoutInputError(
                    f"item {self.id!r}: `pinned` must be (x_m, y_m, yaw_rad) with finite values or None, "
                    f"got {self.pinned!r}"
                )
            object.__setattr__(self, "pinned", pin)
        c = float(self.clearance_front_m)
        if not (math.isfinite(c) and c >= 0):
            raise LayoutInputError(
                f"item {self.id!r}: `clearance_front_m` must be a finite number >= 0, got {self.clearance_front_m!r}"
            )
        object.__setattr__(self, "clearance_front_m", c)
        object.__setattr__(self, "priority", float(self.priority))
        if self.clearance_m is not None:
            try:
                cl = tuple(float(v) for v in self.clearance_m)
            except (TypeError, ValueError):
                cl = ()
            if len(cl) != 4 or not all(math.isfinite(v) and v >= 0 for v in cl):
                raise LayoutInputError(
                    f"item {self.id!r}: `clearance_m` must be four numbers >= 0 (back, left, front, right) "
                    f"in metres or None, got {self.clearance_m!r}"
                )
            object.__setattr__(self, "clearance_m", cl)
        if self.wall_gap_m is not None:
            try:
                g = tuple(float(v) for v in self.wall_gap_m)
            except (TypeError, ValueError):
                g = ()
            if len(g) != 2 or not all(math.isfinite(v) for v in g) or not 0 <= g[0] <= g[1]:
                raise LayoutInputError(
                    f"item {self.id!r}: `wall_gap_m` must be (lo, hi) with 0 <= lo <= hi metres or None, "
                    f"got {self.wall_gap_m!r}"
                )
            object.__setattr__(self, "wall_gap_m", g)
        if self.facing is not None and self.facing == self.id:
            raise LayoutInputError(f"item {self.id!r}: `facing` must name another item, not itself")

    def clearances(self) -> tuple[float, float, float, float]:
        """Clearance depths (back, left, front, right) in metres."""
        b, l, f, r = self.clearance_m if self.clearance_m is not None else (0.0, 0.0, 0.0, 0.0)
        return (b, l, max(f, self.clearance_front_m), r)


_BETWEEN = ("centres", "footprints")


def _check_weight(c, owner):
    try:
        w = float(c.weight)
    except (TypeError, ValueError):
        w = math.nan
    if not (math.isfinite(w) and w > 0):
        raise LayoutInputError(f"{owner}: `weight` must be a positive number, got {c.weight!r}")
    object.__setattr__(c, "weight", w)


@dataclass(frozen=True)
class Distance:
    """Keep items ``a`` and ``b`` between ``min_m`` and ``max_m`` apart (eq. 4-6).

    Equal bounds make it an equality constraint. With ``anchor_b``, ``b`` is
    a focal point for this constraint and only ``a`` moves (Sec. 3.3.2).
    ``between="centres"`` (the paper's) measures between the centres;
    ``between="footprints"`` measures the gap between the oriented
    footprints (closest points when apart, minus the overlap depth), which
    is what a furniture list's "0.5 m apart" means.
    """

    a: str
    b: str
    min_m: float = 0.0
    max_m: float = math.inf
    anchor_b: bool = False
    between: str = "centres"
    weight: float = 1.0  # multiplies its share of the energy and strengthens its projection (k -> 1 - (1 - k)^w)
    label: str = field(default="", compare=False)  # shown with its residual in the report (e.g. where it was written)

    def __post_init__(self):
        lo, hi = float(self.min_m), float(self.max_m)
        if not (math.isfinite(lo) and lo >= 0 and hi >= lo):
            raise LayoutInputError(
                f"Distance({self.a!r}, {self.b!r}): need 0 <= min_m <= max_m, "
                f"got min_m={self.min_m}, max_m={self.max_m}"
            )
        if self.a == self.b:
            raise LayoutInputError(f"Distance({self.a!r}, {self.b!r}): `a` and `b` must be different items")
        if self.between not in _BETWEEN:
            raise LayoutInputError(
                f"Distance({self.a!r}, {self.b!r}): `between` must be one of {_BETWEEN}, got {self.between!r}"
            )
        object.__setattr__(self, "min_m", lo)
        object.__setattr__(self, "max_m", hi)
        _check_weight(self, f"Distance({self.a!r}, {self.b!r})")


@dataclass(frozen=True)
class Facing:
    """Item ``a`` turns its front (+y) towards the centre of item ``b`` (eq. 16)."""

    a: str
    b: str
    weight: float = 1.0  # multiplies its share of the energy and strengthens its projection (k -> 1 - (1 - k)^w)
    tolerance_rad: float = 0.0  # turned this far from facing b still counts as facing it
    label: str = field(default="", compare=False)  # shown with its residual in the report (e.g. where it was written)

    def __post_init__(self):
        if self.a == self.b:
            raise LayoutInputError(f"Facing({self.a!r}, {self.b!r}): an item cannot face itself")
        _check_weight(self, f"Facing({self.a!r}, {self.b!r})")
        t = float(self.tolerance_rad)
        if not (math.isfinite(t) and 0.0 <= t < math.pi):
            raise LayoutInputError(f"Facing({self.a!r}, {self.b!r}): `tolerance_rad` must be in [0, pi), "
                                   f"got {self.tolerance_rad!r}")
        object.__setattr__(self, "tolerance_rad", t)


_DEFAULTS: dict = {}


def _unchecked(cls, **values):
    """An instance of the frozen dataclass ``cls`` (plain defaults only) from values already checked, without
    ``__post_init__``."""
    if cls not in _DEFAULTS:
        _DEFAULTS[cls] = {f.name: f.default for f in dataclasses.fields(cls)}
    obj = object.__new__(cls)
    obj.__dict__.update(_DEFAULTS[cls])
    obj.__dict__.update(values)
    return obj


@dataclass(frozen=True)
class FocalPoint:
    """``members`` gather at ``distance_m`` (+- ``tolerance_m``) around ``focus`` and face it (Sec. 3.3.2).

    Expands to ``Distance(member, focus, d - tol, d + tol, anchor_b=True)``
    plus, with ``face``, ``Facing(member, focus)`` for every member.
    """

    focus: str
    members: tuple[str, ...]
    distance_m: float
    tolerance_m: float = 0.1
    face: bool = True
    weight: float = 1.0  # multiplies its share of the energy and strengthens its projection (k -> 1 - (1 - k)^w)
    label: str = field(default="", compare=False)  # shown with its residual in the report (e.g. where it was written)

    def __post_init__(self):
        object.__setattr__(self, "members", tuple(self.members))
        d, t = float(self.distance_m), float(self.tolerance_m)
        if not (math.isfinite(d) and math.isfinite(t) and d > 0 and 0 <= t <= d):
            raise LayoutInputError(
                f"FocalPoint({self.focus!r}): need distance_m > 0 and 0 <= tolerance_m <= distance_m, "
                f"got {self.distance_m}, {self.tolerance_m}"
            )
        _check_weight(self, f"FocalPoint({self.focus!r})")
        if self.focus in self.members:
            raise LayoutInputError(f"FocalPoint({self.focus!r}): the focus cannot be one of its own members")

    def expand(self) -> list:
        """The Distance and Facing constraints this stands for (with its weight)."""
        lo = float(self.distance_m) - float(self.tolerance_m)
        hi = float(self.distance_m) + float(self.tolerance_m)
        out: list = []
        for m in self.members:  # checked by __post_init__, built unchecked (a Theater's 200 chairs: 0.3 ms, not 2)
            out.append(_unchecked(Distance, a=m, b=self.focus, min_m=lo, max_m=hi, anchor_b=True,
                                  weight=self.weight))
            if self.face:
                out.append(_unchecked(Facing, a=m, b=self.focus, weight=self.weight))
        return out


@dataclass(frozen=True)
class VisualBalance:
    """Area-weighted mean of the placed footprints near ``centre_m`` (eq. 12).

    ``centre_m`` defaults to the centroid of the free floor.
    """

    centre_m: tuple[float, float] | None = None
    weight: float = 1.0  # multiplies its share of the energy and strengthens its projection (k -> 1 - (1 - k)^w)
    label: str = field(default="", compare=False)  # shown with its residual in the report (e.g. where it was written)

    def __post_init__(self):
        _check_weight(self, "VisualBalance")


def _pair(v, what, owner):
    try:
        t = tuple(float(x) for x in v)
    except (TypeError, ValueError):
        t = ()
    if len(t) != 2 or not all(math.isfinite(x) for x in t):
        raise LayoutInputError(f"{owner}: `{what}` must be two finite numbers (x, y) in metres, got {v!r}")
    return t


def _members(v, owner, least=1):
    if isinstance(v, str):
        v = (v,)
    t = tuple(v)
    if len(t) < least or not all(isinstance(x, str) for x in t):
        raise LayoutInputError(f"{owner}: `members` must be at least {least} item or group id(s), got {v!r}")
    if len(set(t)) != len(t):
        raise LayoutInputError(f"{owner}: `members` repeats an id: {list(t)}")
    return t


@dataclass(frozen=True)
class TrafficLane:
    """Keep ``members`` out of a lane along ``vector_m`` from particle ``origin`` (eq. 7-8).

    ``vector_m`` is in ``origin``'s frame (x right, y front; it turns with
    it) and the lane is the segment from ``origin``'s centre to its tip;
    ``half_width_m`` is the half width of the free lane. With ``anchor``
    (default) the origin does not move for this constraint. ``sides``
    (one per member, or empty) says by which side each member leaves the
    lane: +1 its left (looking along ``vector_m`` from the origin), -1 its
    right, 0 the nearer side (the paper's rule, and the default for all).
    A member inside the lane nearer its other side is pushed on across it,
    not back: the lane does not keep a chair from reaching its place in a
    row the lane cuts.
    """

    members: tuple[str, ...]
    origin: str
    vector_m: tuple[float, float]
    half_width_m: float = 0.5
    anchor: bool = True
    sides: tuple[int, ...] = ()
    weight: float = 1.0  # multiplies its share of the energy and strengthens its projection (k -> 1 - (1 - k)^w)
    label: str = field(default="", compare=False)  # shown with its residual in the report (e.g. where it was written)

    def __post_init__(self):
        owner = f"TrafficLane(origin={self.origin!r})"
        object.__setattr__(self, "members", _members(self.members, owner))
        object.__setattr__(self, "vector_m", _pair(self.vector_m, "vector_m", owner))
        w = float(self.half_width_m)
        if not (math.isfinite(w) and w >= 0) or math.hypot(*self.vector_m) == 0:
            raise LayoutInputError(f"{owner}: need `half_width_m` >= 0 and a non-zero `vector_m`, "
                                   f"got {self.half_width_m}, {self.vector_m}")
        object.__setattr__(self, "half_width_m", w)
        sides = tuple(self.sides)
        if sides and (len(sides) != len(self.members) or any(x not in (-1, 0, 1) for x in sides)):
            raise LayoutInputError(f"{owner}: `sides` must be empty or give -1, 0 or +1 for each of the "
                                   f"{len(self.members)} members, got {self.sides!r}")
        object.__setattr__(self, "sides", tuple(int(x) for x in sides))
        _check_weight(self, owner)


@dataclass(frozen=True)
class HeatPoint:
    """The centre of mass of ``members`` at ``target_m`` (eq. 9-10).

    ``target_m`` is in the floor frame, or with ``relative_to`` an offset in
    that item's (or group's) frame, e.g. "the front middle of the desk".
    """

    members: tuple[str, ...]
    target_m: tuple[float, float]
    relative_to: str | None = None
    weight: float = 1.0  # multiplies its share of the energy and strengthens its projection (k -> 1 - (1 - k)^w)
    label: str = field(default="", compare=False)  # shown with its residual in the report (e.g. where it was written)

    def __post_init__(self):
        owner = "HeatPoint"
        object.__setattr__(self, "members", _members(self.members, owner))
        object.__setattr__(self, "target_m", _pair(self.target_m, "target_m", owner))
        _check_weight(self, owner)


@dataclass(frozen=True)
class Symmetry:
    """``members``' centre of mass on the ray from ``focus`` along ``direction`` (its frame; eq. 11).

    Two armchairs either side of the axis in front of a TV: ``Symmetry(("a1",
    "a2"), "tv")`` (``direction`` defaults to the focus's front, +y).
    """

    members: tuple[str, ...]
    focus: str
    direction: tuple[float, float] = (0.0, 1.0)
    weight: float = 1.0  # multiplies its share of the energy and strengthens its projection (k -> 1 - (1 - k)^w)
    label: str = field(default="", compare=False)  # shown with its residual in the report (e.g. where it was written)

    def __post_init__(self):
        owner = f"Symmetry(focus={self.focus!r})"
        object.__setattr__(self, "members", _members(self.members, owner))
        object.__setattr__(self, "direction", _pair(self.direction, "direction", owner))
        if math.hypot(*self.direction) == 0:
            raise LayoutInputError(f"{owner}: `direction` must be non-zero")
        _check_weight(self, owner)


@dataclass(frozen=True)
class Stack:
    """Item ``top`` stands on item ``bottom`` (eq. 18-19): same floor position, z on top of it."""

    top: str
    bottom: str
    label: str = field(default="", compare=False)  # shown with its residual in the report (e.g. where it was written)

    def __post_init__(self):
        if self.top == self.bottom:
            raise LayoutInputError(f"Stack({self.top!r}, {self.bottom!r}): an item cannot stand on itself")


@dataclass(frozen=True)
class RigidGroup:
    """A rigid group (Sec. 3.2): ``members`` keep the poses ``offsets`` (x, y, yaw) in the group's frame.

    The group is a particle of its own, ``id``, that constraints may name;
    members may be items or other groups (groups nest).
    """

    id: str
    members: tuple[str, ...]
    offsets: tuple[tuple[float, float, float], ...]

    def __post_init__(self):
        owner = f"RigidGroup({self.id!r})"
        object.__setattr__(self, "members", _members(self.members, owner))
        try:
            off = tuple(tuple(float(v) for v in o) for o in self.offsets)
        except (TypeError, ValueError):
            off = ()
        if len(off) != len(self.members) or any(len(o) != 3 or not all(map(math.isfinite, o)) for o in off):
            raise LayoutInputError(f"{owner}: `offsets` must hold one finite (x_m, y_m, yaw_rad) per member "
                                   f"({len(self.members)}), got {self.offsets!r}")
        object.__setattr__(self, "offsets", off)


@dataclass(frozen=True)
class SegmentGroup:
    """A non-rigid group along a line segment (Sec. 3.2, Fig. 4a).

    The segment runs along the group's x axis from ``-length_m / 2`` to
    ``+length_m / 2`` through the group particle (the medial axis of the
    group's bounding box). ``members`` stay within ``tolerance_m`` of it in
    their list order (the parametric order), consecutive ones at least
    ``spacing_m`` apart along it.
    """

    id: str
    members: tuple[str, ...]
    length_m: float
    spacing_m: float = 0.0
    tolerance_m: float = 0.02

    def __post_init__(self):
        owner = f"SegmentGroup({self.id!r})"
        object.__setattr__(self, "members", _members(self.members, owner))
        vals = (float(self.length_m), float(self.spacing_m), float(self.tolerance_m))
        if not (all(map(math.isfinite, vals)) and vals[0] > 0 and vals[1] >= 0 and vals[2] >= 0):
            raise LayoutInputError(f"{owner}: need length_m > 0, spacing_m >= 0, tolerance_m >= 0, got {vals}")
        if vals[1] * (len(self.members) - 1) > vals[0] + 1e-9:
            raise LayoutInputError(f"{owner}: {len(self.members)} members {vals[1]} m apart need "
                                   f"{vals[1] * (len(self.members) - 1):.2f} m, more than length_m={vals[0]}")


@dataclass(frozen=True)
class ArcGroup:
    """A non-rigid group along a circular arc (Sec. 3.2, Fig. 4b).

    The arc has radius ``radius_m`` about a centre ``radius_m`` in front of
    the group particle (local ``(0, radius_m)``), spans ``span_rad``
    symmetrically about the particle, which is its midpoint, and bulges
    away from the centre: seats on it face the centre when they face the
    group's front. Order, spacing and tolerance as :class:`SegmentGroup`.
    """

    id: str
    members: tuple[str, ...]
    radius_m: float
    span_rad: float
    spacing_m: float = 0.0
    tolerance_m: float = 0.02

    def __post_init__(self):
        owner = f"ArcGroup({self.id!r})"
        object.__setattr__(self, "members", _members(self.members, owner))
        vals = (float(self.radius_m), float(self.span_rad), float(self.spacing_m), float(self.tolerance_m))
        if not (all(map(math.isfinite, vals)) and vals[0] > 0 and 0 < vals[1] <= 2 * math.pi
                and vals[2] >= 0 and vals[3] >= 0):
            raise LayoutInputError(f"{owner}: need radius_m > 0, 0 < span_rad <= 2 pi, spacing_m >= 0, "
                                   f"tolerance_m >= 0, got {vals}")

    def curve(self) -> tuple[float, float, float, float, float]:
        """The arc as ``(cx, cy, R, a0, a1)`` in the group frame (see :func:`synth.constraints.curve_point`)."""
        r = self.radius_m
        return (0.0, r, r, -0.5 * math.pi - 0.5 * self.span_rad, -0.5 * math.pi + 0.5 * self.span_rad)

    @property
    def length_m(self) -> float:
        return self.radius_m * self.span_rad


GROUP_TYPES = (RigidGroup, SegmentGroup, ArcGroup)


@dataclass(frozen=True, eq=False)
class LayoutResult:
    """What :func:`solve_layout` found.

    Attributes
    ----------
    pos_m : ndarray of shape (n, 2), float64
        Footprint centres in the floor frame; NaN for unplaced items.
    yaw_rad : ndarray of shape (n,), float64
        Yaws; NaN for unplaced items.
    placed : ndarray of shape (n,), bool
    energy : float
        Energy (eq. 1) of the placed objects' final layout.
    iterations : int
        PBD iterations summed over all solves (restarts and re-solves after drops).
    report : dict
        ``collisions`` (overlapping pairs among placed, by the exact check),
        ``out_of_floor`` (placed objects not wholly on the container),
        ``in_forbidden`` (placed objects touching forbidden zones),
        ``unplaced`` (ids), ``energy``, ``iterations``, ``solves``,
        ``unplaced_reasons`` (id -> why), ``residuals`` (per constraint
        type of :data:`synth.constraints.CONSTRAINT_TYPES`: ``count`` of
        constraints, ``rms`` and ``max`` of their values in metres or
        radians, number ``violated`` by more than 1e-6) and ``warnings``
        (list of str), ``navigability`` (share of the free floor, eroded by
        ``navigability_erode_m``, in its largest connected piece; 1.0 when
        it is all one piece, 0.0 when nothing is left), ``unsatisfied``
        (constraint type -> number of its constraints violated by more than
        1e-6), ``collision_mode`` and ``constraints``: one entry per soft
        constraint passed in, in that order, with ``index``, ``type`` (its
        class name), its ``label``, the ``items`` it names, its largest
        residual ``max_m`` (distances, lanes, heat points, symmetry,
        balance, stacks) and ``max_rad`` (facing), None where it has none,
        and ``met`` (no residual above :data:`MET_TOL_M` /
        :data:`MET_TOL_RAD`; None when none of its items was placed).
    ids : tuple of str
        Item ids, in the order of ``items``.
    z_m : ndarray of shape (n,), float64
        Height of each item's base (0 on the floor, the top of what it
        stands on when stacked); NaN for unplaced items.
    groups : dict
        Group id -> ``(x_m, y_m, yaw_rad)`` of the group particle.
    seconds : dict
        Wall-clock time of the call, by part: ``setup`` (checking the
        input, building the problem arrays, drawing the starts), ``solve``
        (the solver: :func:`synth.pbd.run_pbd`, or :func:`synth.sa.run_sa`
        with its units and start energy; every solve summed), ``check`` (the exact
        checks of the hard constraints that decide restarts and drops),
        ``report`` (the final energy, residuals and navigability) and
        ``total``. Kept apart from ``report``, which is deterministic.
    """

    pos_m: np.ndarray
    yaw_rad: np.ndarray
    placed: np.ndarray
    energy: float
    iterations: int
    report: dict = field(default_factory=dict)
    ids: tuple[str, ...] = ()
    z_m: np.ndarray | None = None
    groups: dict = field(default_factory=dict)
    seconds: dict = field(default_factory=dict)


def footprints(pos_m: np.ndarray, yaw_rad: np.ndarray, size_m: np.ndarray) -> list[shapely.geometry.Polygon]:
    """Oriented footprint polygons, one per row of ``pos_m (n, 2)``, ``yaw_rad (n,)``, ``size_m (n, 2 or 3)``."""
    corners = footprint_corners(pos_m, yaw_rad, size_m)
    return list(shapely.polygons(corners)) if len(corners) else []


def footprint_corners(pos_m: np.ndarray, yaw_rad: np.ndarray, size_m: np.ndarray) -> np.ndarray:
    """Corners (n, 4, 2) of the footprints of :func:`footprints`, counter-clockwise."""
    pos = np.asarray(pos_m, dtype=np.float64).reshape(-1, 2)
    yaw = np.asarray(yaw_rad, dtype=np.float64).reshape(-1)
    if len(pos) == 0:
        return np.zeros((0, 4, 2))
    half = 0.5 * np.asarray(size_m, dtype=np.float64).reshape(len(pos), -1)[:, :2]
    # rect_corners for all rows at once (same operations, same floats), one vectorised shapely call
    c = np.array([math.cos(float(a)) for a in yaw])[:, None]
    s = np.array([math.sin(float(a)) for a in yaw])[:, None]
    lx = np.array([-1.0, 1.0, 1.0, -1.0])[None, :] * half[:, :1]
    ly = np.array([-1.0, -1.0, 1.0, 1.0])[None, :] * half[:, 1:2]
    corners = np.empty((len(pos), 4, 2))
    corners[:, :, 0] = pos[:, :1] + c * lx - s * ly
    corners[:, :, 1] = pos[:, 1:2] + s * lx + c * ly
    return corners


def check_layout(pos_m, yaw_rad, size_m, container, forbidden=(), z_m=None) -> dict:
    """Exact check of the hard constraints (shapely, and convex clipping for footprint overlaps).

    Parameters
    ----------
    pos_m : ndarray of shape (n, 2)
    yaw_rad : ndarray of shape (n,)
    size_m : ndarray of shape (n, 3) or (n, 2)
    container : shapely Polygon or MultiPolygon (holes are obstacles)
    forbidden : sequence of shapely Polygon
    z_m : ndarray of shape (n,), optional
        Base heights; footprints overlap only where the objects' vertical
        extents ``[z, z + height]`` overlap too (stacks). Default: all 0.

    Returns
    -------
    dict
        ``overlaps``: list of ``(i, j, area_m2)`` with ``i < j`` and area >
        ``AREA_TOL_M2``; ``outside_m2 (n,)``: footprint area off the
        container; ``forbidden_m2 (n,)``: footprint area on forbidden zones;
        ``violations (n,)`` int: how many of these each object takes part in.

    Examples
    --------
    >>> import numpy as np, shapely.geometry
    >>> r = check_layout(np.array([[1.0, 1.0], [1.5, 1.0]]), np.zeros(2), np.ones((2, 3)),
    ...                  shapely.geometry.box(0, 0, 4, 4))
    >>> [(i, j, round(a, 3)) for i, j, a in r["overlaps"]], r["violations"].tolist()
    ([(0, 1, 0.5)], [1, 1])
    """
    corners = footprint_corners(pos_m, yaw_rad, size_m)
    arr = shapely.polygons(corners) if len(corners) else np.empty(0, dtype=object)
    polys = list(arr)
    n = len(polys)
    size_arr = np.asarray(size_m, dtype=np.float64).reshape(n, -1) if n else np.zeros((0, 3))
    if z_m is not None and size_arr.shape[1] < 3:
        raise LayoutInputError("`check_layout` with `z_m` needs sizes of shape (n, 3) (with heights)")
    overlaps = []
    if n > 1:
        tree = shapely.STRtree(polys)
        a, b = tree.query(polys, predicate="intersects")
        keep = a < b
        ij = np.unique(np.stack([a[keep], b[keep]], axis=1), axis=0).reshape(-1, 2).astype(np.int64)  # sorted pairs
        if z_m is not None and len(ij):
            z = np.asarray(z_m, dtype=np.float64)
            top = z + size_arr[:, 2]
            ij = ij[np.minimum(top[ij[:, 0]], top[ij[:, 1]]) - np.maximum(z[ij[:, 0]], z[ij[:, 1]]) > 1e-6]
        if len(ij):
            # overlap areas of the quadrilaterals by convex clipping (rounding-exact, as GEOS's); GEOS
            # decides the few within rounding of the tolerance
            area = convex_overlap_areas(np.ascontiguousarray(corners), ij)
            near = np.abs(area - AREA_TOL_M2) <= 1e-12
            if near.any():
                area[near] = shapely.area(shapely.intersection(arr[ij[near, 0]], arr[ij[near, 1]]))
            hit = area > AREA_TOL_M2
            overlaps = list(zip(ij[hit, 0].tolist(), ij[hit, 1].tolist(), area[hit].tolist()))
    outside = np.zeros(n)
    if n:
        # a footprint in the container's interior has nothing outside: overlay only the others
        # (a prepared copy: the caller's polygon is left as it is)
        inside = shapely.contains_properly(_prepared(container), arr)
        if not inside.all():
            outside[~inside] = shapely.area(shapely.difference(arr[~inside], container))
    fa = np.zeros(n)
    if n and len(forbidden):
        forb = shapely.ops.unary_union(list(forbidden))
        touch = shapely.intersects(_prepared(forb), arr)
        if touch.any():
            fa[touch] = shapely.area(shapely.intersection(arr[touch], forb))
    viol = np.zeros(n, dtype=np.int64)
    for i, j, _ in overlaps:
        viol[i] += 1
        viol[j] += 1
    viol += outside > AREA_TOL_M2
    viol += fa > AREA_TOL_M2
    return {"overlaps": overlaps, "outside_m2": outside, "forbidden_m2": fa, "violations": viol}


def _prepared(geom):
    """A prepared copy of ``geom`` (fast repeated predicates)."""
    g = shapely.from_wkb(shapely.to_wkb(geom))
    shapely.prepare(g)
    return g


def _as_region(container, forbidden):
    if not isinstance(container, (shapely.geometry.Polygon, shapely.geometry.MultiPolygon)):
        raise LayoutInputError(
            f"`container` must be a shapely Polygon in metres, got {type(container).__name__}"
        )
    if not container.is_valid:
        raise LayoutInputError(
            f"`container` is not a valid polygon ({shapely.is_valid_reason(container)}); "
            "repair it with shapely.make_valid or simplify it before solving"
        )
    if container.area <= 0:
        raise LayoutInputError("`container` has zero area; pass the floor polygon in metres")
    fpolys = []
    for k, f in enumerate(forbidden):
        if not isinstance(f, (shapely.geometry.Polygon, shapely.geometry.MultiPolygon)) or not f.is_valid:
            raise LayoutInputError(
                f"`forbidden[{k}]` must be a valid shapely Polygon, got "
                f"{type(f).__name__}{'' if not hasattr(f, 'is_valid') else ' (invalid)'}"
            )
        fpolys.append(f)
    region = container.difference(shapely.ops.unary_union(fpolys)) if fpolys else container
    region = shapely.make_valid(region)
    region = shapely.geometry.MultiPolygon(
        [g for g in getattr(region, "geoms", [region]) if g.geom_type == "Polygon" and g.area > 0]
    )
    return region, fpolys


def _as_walls(walls_m) -> np.ndarray:
    w = np.asarray(walls_m if walls_m is not None else np.zeros((0, 2, 2)), dtype=np.float64)
    if w.size == 0:
        return np.zeros((0, 2, 2))
    if w.ndim != 3 or w.shape[1:] != (2, 2) or not np.all(np.isfinite(w)):
        raise LayoutInputError(
            f"`walls_m` must be a finite array of shape (k, 2, 2) (segments [[x0, y0], [x1, y1]]), got shape {w.shape}"
        )
    length = np.hypot(*(w[:, 1] - w[:, 0]).T)
    return w[length > 1e-9]


def _sample_in(region, rng, k) -> np.ndarray:
    """``k`` points uniform in ``region`` by rejection from its bounds (deterministic for a given rng)."""
    x0, y0, x1, y1 = region.bounds
    out = np.zeros((0, 2))
    for _ in range(1000):
        if len(out) >= k:
            break
        cand = np.column_stack([rng.uniform(x0, x1, 4 * k + 8), rng.uniform(y0, y1, 4 * k + 8)])
        out = np.concatenate([out, cand[shapely.contains_xy(region, cand[:, 0], cand[:, 1])]])
    if len(out) < k:  # a region of nearly no area: fall back to its representative point
        rp = np.asarray(region.representative_point().coords[0])
        out = np.concatenate([out, np.tile(rp, (k - len(out), 1))])
    return out[:k]


_SOFT = (Distance, Facing, FocalPoint, VisualBalance, TrafficLane, HeatPoint, Symmetry, Stack)


def _expand_constraints(constraints, items, groups):
    """Sort ``constraints`` (plus ``LayoutItem.facing``) by kind, checking every id they name."""
    names = {it.id for it in items} | {g.id for g in groups}
    out = {"distance": [], "facing": [], "lane": [], "heat": [], "symmetry": [], "stack": [], "balance": None,
           "source": {}}  # source: id of each expanded constraint -> index of the constraint it came from
    flat: list = []
    for k, c in enumerate(constraints):
        if isinstance(c, FocalPoint):
            parts = c.expand()
            flat.extend(parts)
            out["source"].update((id(p), k) for p in parts)
        elif isinstance(c, _SOFT):
            flat.append(c)
            out["source"][id(c)] = k
        else:
            raise LayoutInputError(
                f"`constraints[{k}]` must be one of {', '.join(t.__name__ for t in _SOFT)}, got {type(c).__name__}"
            )
    flat.extend(Facing(it.id, it.facing) for it in items if it.facing is not None)
    item_ids = {it.id for it in items}
    for c in flat:
        if isinstance(c, VisualBalance):
            out["balance"] = c
            continue
        refs = _named(c)
        if isinstance(c, (Distance, Facing)):
            key = "distance" if isinstance(c, Distance) else "facing"
        elif isinstance(c, TrafficLane):
            key = "lane"
        elif isinstance(c, HeatPoint):
            key = "heat"
        elif isinstance(c, Symmetry):
            key = "symmetry"
        else:
            key = "stack"
            bad = [x for x in refs if x in names and x not in item_ids]
            if bad:
                raise LayoutInputError(f"{c!r}: only items can be stacked, {bad} are groups")
        missing = [x for x in refs if x not in names]
        if missing:
            raise LayoutInputError(f"{c!r} names unknown item or group id(s) {missing}; known ids: {sorted(names)}")
        out[key].append(c)
    return out


#: In the report, a soft constraint is met when no part of it is off by more than these (metres, radians).
MET_TOL_M = 0.01
MET_TOL_RAD = math.radians(1.0)


def _named(c) -> list[str]:
    """The ids a soft constraint names, in its own order."""
    if isinstance(c, (Distance, Facing)):
        return [c.a, c.b]
    if isinstance(c, FocalPoint):
        return [*c.members, c.focus]
    if isinstance(c, TrafficLane):
        return [*c.members, c.origin]
    if isinstance(c, HeatPoint):
        return [*c.members] + ([c.relative_to] if c.relative_to is not None else [])
    if isinstance(c, Symmetry):
        return [*c.members, c.focus]
    if isinstance(c, Stack):
        return [c.top, c.bottom]
    return []


def _constraint_report(constraints, source, rows, values) -> list[dict]:
    """One entry per soft constraint passed to :func:`solve_layout`: its largest residual and whether it is met.

    ``source`` maps the id of each expanded constraint to its index in
    ``constraints``; ``rows`` lists the constraint behind each row of the
    problem's distance, facing, lane, mass-centre and stack arrays, and
    ``values`` are :func:`synth.pbd.row_values` for those rows (the stack
    rows twice: offsets, then yaw). A constraint with no row (its items were
    not placed) has ``met`` None.
    """
    nc = len(constraints)
    worst = {"m": np.full(nc + 1, -1.0), "rad": np.full(nc + 1, -1.0)}  # -1: no row; index nc: rows of no source
    for key, vals, unit in zip(("distance", "facing", "lane", "mc", "stack", "stack"), values,
                               ("m", "rad", "m", "m", "m", "rad")):
        src = np.array([source.get(id(c), nc) for c in rows[key]], dtype=np.int64)
        if len(src):
            np.maximum.at(worst[unit], src, np.asarray(vals, dtype=np.float64))
    out = []
    for k, c in enumerate(constraints):
        m = float(worst["m"][k]) if worst["m"][k] >= 0.0 else None
        r = float(worst["rad"][k]) if worst["rad"][k] >= 0.0 else None
        met = None if m is None and r is None else bool((m or 0.0) <= MET_TOL_M and (r or 0.0) <= MET_TOL_RAD)
        out.append({"index": k, "type": type(c).__name__, "label": c.label, "items": _named(c), "max_m": m,
                    "max_rad": r, "met": met})
    return out


def _conflict_reason(chk, local, part, ids, n, solves) -> str:
    """Why object ``local`` (an index into the solved ``part``) is dropped: the pieces it overlapped, or the floor."""
    others = sorted({int(part[j if i == local else i]) for i, j, _ in chk["overlaps"] if local in (i, j)})
    names = [ids[k] if k < n else "a group" for k in others]
    what = []
    if names:
        what.append("overlapping " + ", ".join(names))
    if chk["outside_m2"][local] > AREA_TOL_M2:
        what.append("off the floor")
    if chk["forbidden_m2"][local] > AREA_TOL_M2:
        what.append("in a forbidden zone")
    head = "in conflict with the pieces kept before it" if names else "no place found on the free floor"
    return f"{head}: still {' and '.join(what) or 'in conflict'} after {solves} solve(s)"


def _union(polys):
    """Union of polygons; furniture footprints are mostly pairwise disjoint, which GEOS's
    disjoint-subset union (shapely >= 2.1) exploits: 0.2 ms instead of 6 ms for 200 chairs."""
    polys = list(polys)
    if hasattr(shapely, "disjoint_subset_union_all"):
        return shapely.disjoint_subset_union_all(polys)
    return shapely.ops.unary_union(polys)


def navigability(region, polys, erode_m: float = 0.2) -> float:
    """Share of the free floor (region minus footprints), eroded by ``erode_m``, in its largest piece.

    Parameters
    ----------
    region : shapely (Multi)Polygon
        Where one may walk (floor minus holes and forbidden zones).
    polys : sequence of shapely Polygon
        Footprints of the objects standing on the floor.
    erode_m : float
        Half the width of a person: free floor narrower than ``2 erode_m``
        cannot be walked through.

    Returns
    -------
    float in [0, 1]: 1.0 when the walkable floor is one connected piece,
    0.0 when none is left.

    Examples
    --------
    >>> import shapely.geometry
    >>> room = shapely.geometry.box(0, 0, 4, 2)
    >>> round(navigability(room, [shapely.geometry.box(1.9, 0, 2.1, 2)]), 6)  # a wall across: two halves
    0.5
    """
    free = region.difference(_union(polys)) if len(polys) else region
    walk = free.buffer(-float(erode_m), join_style="mitre") if erode_m > 0 else free
    parts = [g for g in getattr(walk, "geoms", [walk]) if g.area > 0]
    tot = sum(g.area for g in parts)
    if tot <= 0:
        return 0.0
    return float(max(g.area for g in parts) / tot)


class _Groups:
    """Group bookkeeping: particles ``n .. n + G - 1``, parents, depths, members."""

    def __init__(self, groups, items):
        self.groups = list(groups)
        ids = [it.id for it in items]
        self.n = len(ids)
        for k, g in enumerate(self.groups):
            if not isinstance(g, GROUP_TYPES):
                raise LayoutInputError(
                    f"`groups[{k}]` must be a RigidGroup, SegmentGroup or ArcGroup, got {type(g).__name__}"
                )
        gids = [g.id for g in self.groups]
        clash = sorted({x for x in gids if gids.count(x) > 1} | (set(gids) & set(ids)))
        if clash:
            raise LayoutInputError(f"group ids must be unique and differ from item ids; repeated: {clash}")
        self.index = {x: k for k, x in enumerate(ids)}
        self.index.update({g.id: self.n + k for k, g in enumerate(self.groups)})
        self.parent = {}
        for g in self.groups:
            for m in g.members:
                if m not in self.index:
                    raise LayoutInputError(f"group {g.id!r} names unknown member {m!r}; known: {sorted(self.index)}")
                if m in self.parent:
                    raise LayoutInputError(f"{m!r} is a member of both {self.parent[m]!r} and {g.id!r}; "
                                           "an item or group belongs to one group at most")
                if m == g.id:
                    raise LayoutInputError(f"group {g.id!r} cannot contain itself")
                self.parent[m] = g.id
        self.depth = {}
        for g in self.groups:
            d, cur, seen = 0, g.id, {g.id}
            while cur in self.parent:
                cur = self.parent[cur]
                if cur in seen:
                    raise LayoutInputError(f"groups nest in a cycle through {g.id!r}; nesting must form a tree")
                seen.add(cur)
                d += 1
            self.depth[g.id] = d

    def leaves(self, gid, by_id):
        g = by_id[gid]
        out = []
        for m in g.members:
            out.extend(self.leaves(m, by_id) if m in by_id else [m])
        return out


def _ring_runs(ok) -> list[tuple[int, int]]:
    """The runs of True in a circular boolean array, as ``(first index, length)`` in circular order.

    The order starts after the first False (so a run that wraps round the
    end comes last); all True is one run from 0, all False none.
    """
    ok = np.asarray(ok, dtype=bool)
    n = len(ok)
    off = np.flatnonzero(~ok)
    if len(off) == 0:
        return [(0, n)]
    before = np.empty(n, dtype=bool)  # ok of the previous index, circularly
    before[0] = ok[-1]
    before[1:] = ok[:-1]
    # first index of each run and the index just past it, both in circular order from the first False
    starts = np.flatnonzero(ok & ~before)
    ends = np.flatnonzero(~ok & before)
    k0 = int(off[0]) + 1
    starts = starts[np.argsort((starts - k0) % n, kind="stable")]
    ends = ends[np.argsort((ends - k0) % n, kind="stable")]
    return [(int(a), int(b)) for a, b in zip(starts.tolist(), ((ends - starts) % n).tolist())]


def _spread(m: int, lengths) -> list[int]:
    """``m`` members over runs of these lengths, in proportion (largest remainder; ties to the earlier run)."""
    lengths = np.asarray(lengths, dtype=np.float64)
    share = m * lengths / lengths.sum()
    cnt = np.floor(share).astype(int)
    for j in sorted(range(len(share)), key=lambda j: (-(share[j] - cnt[j]), j))[: m - int(cnt.sum())]:
        cnt[j] += 1
    return [int(c) for c in cnt]


#: The ring of a focal point's warm start: 720 directions and their (cos, sin), computed once.
_RING_ANG = np.linspace(0.0, 2.0 * np.pi, 720, endpoint=False)
_RING_CS = np.column_stack([np.cos(_RING_ANG), np.sin(_RING_ANG)])
_RING_ANG.setflags(write=False)
_RING_CS.setflags(write=False)


def _warm_start(p, y, index, free, pinned, heats, focals, region, rng, half=None):
    """Initial poses that already meet the placement constraints roughly (in place).

    Free top-level particles (not pinned, grouped or stacked) named by a
    :class:`HeatPoint` with a floor target start near it (within 0.5 m);
    the members of each :class:`FocalPoint` whose focus is pinned or was
    just placed so start on the circle around the focus (the ring its
    distance constraint asks for), facing the focus, with a random phase:
    spread evenly, in their order, over the arcs of the ring that lie on
    the floor and where a member would stand clear of the focus's own
    footprint (``half``: half sizes of the items, indexed like ``p``),
    each arc taking members in proportion to its length. A particle is
    placed by the first constraint naming it; random starts stay for the
    rest.
    """
    done: set = set()
    for c in heats:
        ms = [m for m in c.members if m in free and m not in done]
        if not ms:
            continue
        # one draw of (len(ms), 2): the same numbers as one (2,) draw per member in turn
        q = np.asarray(c.target_m, dtype=np.float64) + rng.uniform(-0.5, 0.5, (len(ms), 2)) * (len(ms) > 1)
        inside = shapely.contains_xy(region, q[:, 0], q[:, 1])
        for m, qm, ok_m in zip(ms, q, inside.tolist()):
            if ok_m:
                p[index[m]] = qm
                done.add(m)
    n_ang = len(_RING_ANG)
    ang = _RING_ANG
    for c in focals:
        ms = [m for m in c.members if m in free and m not in done and m != c.focus]
        if not ms or c.focus not in done | pinned:
            continue
        fi = index[c.focus]
        f = p[fi]
        mi = np.array([index[m] for m in ms])
        ring = f + c.distance_m * _RING_CS
        ok = shapely.contains_xy(region, ring[:, 0], ring[:, 1])
        if half is not None and fi < len(half):
            # clear of the focus: outside its footprint grown by the members' largest half size
            items_in = mi[mi < len(half)]  # group members have no size of their own
            grow = float(half[items_in].max()) if len(items_in) else 0.0
            cf, sf = math.cos(y[fi]), math.sin(y[fi])
            d = ring - f
            u, v = cf * d[:, 0] + sf * d[:, 1], -sf * d[:, 0] + cf * d[:, 1]
            clear = (np.abs(u) >= half[fi, 0] + grow) | (np.abs(v) >= half[fi, 1] + grow)
            if (ok & clear).any():
                ok &= clear
        if not ok.any():
            continue
        runs = _ring_runs(ok)
        phase = rng.uniform(0.0, 1.0)
        slot = np.concatenate([(a0 + ((np.arange(k) + 0.5 * phase + 0.25) * (run / k)).astype(int)) % n_ang
                               for (a0, run), k in zip(runs, _spread(len(ms), [r for _, r in runs])) if k])
        a = ang[slot].tolist()
        q = f + c.distance_m * np.array([[math.cos(t), math.sin(t)] for t in a]).reshape(-1, 2)
        p[mi] = q
        # the front (+y turned by yaw) points at the focus
        y[mi] = [math.atan2(-(f[0] - qx), f[1] - qy) for qx, qy in q.tolist()]
        done.update(ms)


def _curve_of(g):
    if isinstance(g, SegmentGroup):
        return 0, (-0.5 * g.length_m, 0.0, 0.5 * g.length_m, 0.0, 0.0)
    return 1, g.curve()


def solve_layout(
    items: Sequence[LayoutItem],
    container,
    walls_m,
    *,
    forbidden=(),
    seed: int = 0,
    max_iters: int = 2000,
    patience: int = 50,
    margin_m: float = 0.005,
    restarts: int = 4,
    starts: int | None = None,
    weights: dict | None = None,
    stiffness: dict | None = None,
    constraints: Sequence = (),
    groups: Sequence = (),
    rel_tol: float = 1e-2,
    abs_tol: float = 1e-4,
    energy_every: int = 2,
    polish_iters: int = 0,
    wall_merge_m: float = 0.05,
    collision: str = "obb",
    batch: bool = False,
    simplify_m: float = 0.0,
    navigability_erode_m: float = 0.2,
    init=None,
    solver: str = "pbd",
    on_failure: str = "drop",
    sa_iters: int = 20000,
    sa_window: int = 1500,
    sa_tol: float = 1e-3,
    stop_residual: float = 1e-3,
    warm_start: bool = True,
    distance_chains: bool = True,
    chebyshev_rho: float = 0.95,
    chebyshev_delay: int = 10,
) -> LayoutResult:
    """Lay ``items`` out on ``container`` with position-based dynamics.

    Parameters
    ----------
    items : sequence of LayoutItem
        What to place; ids must be unique.
    container : shapely Polygon
        The floor in metres, floor frame; may be non-convex; holes are obstacles.
    walls_m : ndarray of shape (k, 2, 2)
        Wall segments. Only these count as walls (``against_wall`` items go to
        the nearest one); other parts of the container boundary are image
        borders: nothing is pushed against them, but objects stay inside.
    forbidden : sequence of shapely Polygon
        Zones no footprint may touch (hard).
    seed : int
        Seed of the numpy Generator drawing the initial poses; same inputs and
        seed give bit-identical results.
    max_iters, patience : int
        Iteration cap per solve; stop when the best energy has not improved
        for ``patience`` iterations (the paper's 50).
    rel_tol, abs_tol : float
        What counts as an improvement: the solve ends when the best energy
        has not dropped by more than ``rel_tol`` (1 %) of its value
        ``patience`` iterations earlier plus ``abs_tol`` (1e-4) within those
        ``patience`` iterations (a creep of under 1 % per 50 iterations is a
        plateau: the decreasing stiffnesses make the energy fall roughly as
        1/l late in a solve, never flat);
        0 and 0 count any decrease (the paper's rule as written).
    energy_every : int
        PBD evaluates the energy, and considers the state for the best
        layout, before every ``energy_every``-th iteration (2: every other
        one, which saves about a fifth of the time at the same energies; 1:
        every iteration, as Algorithm 1 is written).
    polish_iters : int
        When a PBD solve ends without a state that meets the hard
        constraints, up to this many more sweeps from its best state with
        the stiffness schedules at their limits (decreasing ones 0,
        increasing ones 1: only the hard constraints act) before the exact
        check, which often clears a violation of millimetres and saves a
        restart. 0 (default) keeps the restart, which usually ends at a
        lower energy: on tp-picnic 20 halves the time but raises the median
        energy from 0.0005 to 0.12.
    wall_merge_m : float
        Consecutive wall segments that lie within this distance of one
        straight line are joined into one wall (see
        :func:`synth.geometry.merge_walls`); 0 keeps them as given.
    margin_m : float
        Gap the projections aim for between footprints and from the floor's
        boundary; an ``against_wall`` back ends this far from its wall.
    restarts : int
        Fresh random starts tried after a failed exact check before dropping an object.
    starts : int or None
        Independent random starts whose valid results compete on energy
        (before any object is dropped); the lowest-energy valid one wins.
        A valid start that meets every constraint to ``stop_residual`` ends
        the search (later starts could win by less than that).
        None: 3 below 50 objects, 2 below 200, 1 from 200 on (each start is
        a whole solve, and large scenes gain least from more).
    weights : dict, optional
        Energy weights per constraint type (defaults: :data:`ENERGY_WEIGHTS`).
    stiffness : dict, optional
        Stiffness schedules ``{type: (k0, M, mode)}`` (defaults: :data:`STIFFNESS`).
    constraints : sequence
        Soft constraints: :class:`Distance`, :class:`Facing`, :class:`FocalPoint`,
        :class:`VisualBalance`, :class:`TrafficLane`, :class:`HeatPoint`,
        :class:`Symmetry`, :class:`Stack`; they may name items and groups;
        those naming an unplaced item are left out.
    groups : sequence of RigidGroup, SegmentGroup or ArcGroup
        Groups (Sec. 3.2); each is a particle of its own that constraints may
        name, and members may be groups (nesting).
    collision : {"obb", "sphere", "off"}
        Collision constraints between the oriented footprints (SAT), between
        their bounding circles (the paper's eq. 15), or none (the paper's
        Theater-2). The exact check and the report always use footprints.
    batch : bool
        Project collisions as a batch (Jacobi, averaged, x1.2) instead of
        sequentially (Gauss-Seidel).
    distance_chains : bool
        Project every chain of centre distances (a path such as chairs
        spaced one after another) as one linearised system per sweep
        (:func:`~synth.constraints.project_distance_chain`) instead of link
        by link; the energy and its constraints are the same either way.
    chebyshev_rho, chebyshev_delay : float, int
        Chebyshev semi-iterative acceleration of the PBD sweeps (Wang 2015,
        "A Chebyshev semi-iterative approach for accelerating projective and
        position-based dynamics"): from iteration ``chebyshev_delay`` on,
        each sweep's result is over-relaxed against the state two sweeps
        back with the weight of a Chebyshev recurrence for spectral radius
        ``chebyshev_rho`` (see :func:`synth.pbd.run_pbd`). The constraints,
        the energy and the choice of the best state are unchanged; only the
        path there is. 0 turns it off (plain Gauss-Seidel, Algorithm 1).
    simplify_m : float
        Simplify the free floor for the solver to this tolerance (after
        shrinking it by as much, so the simplified floor lies inside);
        the exact check still uses ``container``.
    navigability_erode_m : float
        Erosion for ``report["navigability"]``.
    init : (pos (n, 2), yaw (n,)) or None
        Initial item poses instead of random ones (pinned items keep theirs);
        a rigid group starts where its first member is given (its other
        members are put at their offsets from it).
    solver : {"pbd", "sa"}
        Position-based dynamics, or the simulated-annealing baseline
        (:mod:`synth.sa`) over the same energy and state.
    on_failure : {"drop", "report"}
        When the exact check still fails after ``restarts``: drop objects
        (see the module docstring), or keep the best layout as it is and
        report its collisions and out-of-floor objects (benchmarks).
    sa_iters, sa_window, sa_tol
        The baseline's step cap, and its early stop (less than ``sa_tol``
        relative improvement of the best energy over ``sa_window`` steps).
    warm_start : bool
        Random starts begin with heat-point objects near their targets and
        focal-point members spread on their rings (see :func:`_warm_start`);
        False samples every pose uniformly (the paper's initialisation).
    stop_residual : float
        PBD also stops as soon as the hard constraints hold (no overlap, all
        on the floor, clearances free) and no constraint's residual exceeds this many metres
        (or radians; for heat point, symmetry and balance the distance of the centre of mass
        from its target); 0 keeps only the paper's rule (no improvement for
        ``patience`` iterations). The default, 1 mm (1 mrad), is at least ten
        times tighter than what the report counts as met (``MET_TOL_M`` 1 cm,
        ``MET_TOL_RAD`` 1 degree).

    Returns
    -------
    LayoutResult

    Examples
    --------
    >>> import numpy as np, shapely.geometry
    >>> room = shapely.geometry.box(0, 0, 4, 3)
    >>> walls = np.array([[[0, 0], [4, 0]], [[4, 0], [4, 3]]], dtype=float)
    >>> res = solve_layout([LayoutItem("sofa", "sofa", (2.0, 0.9, 0.8), against_wall=True),
    ...                     LayoutItem("table", "table", (1.0, 0.6, 0.4))], room, walls)
    >>> res.report["collisions"], res.report["out_of_floor"], res.report["unplaced"]
    (0, 0, [])
    """
    t_start = time.perf_counter()
    t_solve = 0.0
    t_check = 0.0
    items = list(items)
    for k, it in enumerate(items):
        if not isinstance(it, LayoutItem):
            raise LayoutInputError(f"`items[{k}]` must be a LayoutItem, got {type(it).__name__}")
    ids = [it.id for it in items]
    seen_ids: set = set()
    dup = sorted({i for i in ids if i in seen_ids or seen_ids.add(i)})
    if dup:
        raise LayoutInputError(f"item ids must be unique; repeated: {dup}")
    if starts is None:
        starts = 3 if len(items) < 50 else (2 if len(items) < 200 else 1)
    if int(starts) < 1 or int(restarts) < 0:
        raise LayoutInputError(f"`starts` must be >= 1 and `restarts` >= 0, got {starts} and {restarts}")
    if int(max_iters) < 1 or int(patience) < 1:
        raise LayoutInputError(f"`max_iters` and `patience` must be >= 1, got {max_iters} and {patience}")
    if not (math.isfinite(stop_residual) and stop_residual >= 0):
        raise LayoutInputError(f"`stop_residual` must be a finite number >= 0 (metres), got {stop_residual}")
    if not (math.isfinite(rel_tol) and 0 <= rel_tol < 1):
        raise LayoutInputError(f"`rel_tol` must be in [0, 1), got {rel_tol}")
    if isinstance(energy_every, bool) or not isinstance(energy_every, (int, np.integer)) or energy_every < 1:
        raise LayoutInputError(f"`energy_every` must be an integer >= 1 (iterations), got {energy_every!r}")
    if isinstance(polish_iters, bool) or not isinstance(polish_iters, (int, np.integer)) or polish_iters < 0:
        raise LayoutInputError(f"`polish_iters` must be an integer >= 0 (iterations), got {polish_iters!r}")
    if isinstance(chebyshev_rho, bool) or not (isinstance(chebyshev_rho, (int, float, np.integer, np.floating))
                                               and 0 <= chebyshev_rho < 1):
        raise LayoutInputError(f"`chebyshev_rho` must be a number in [0, 1) (0: off), got {chebyshev_rho!r}")
    if isinstance(chebyshev_delay, bool) or not isinstance(chebyshev_delay, (int, np.integer)) or chebyshev_delay < 2:
        raise LayoutInputError(f"`chebyshev_delay` must be an integer >= 2 (iterations), got {chebyshev_delay!r}")
    if not (math.isfinite(abs_tol) and abs_tol >= 0):
        raise LayoutInputError(f"`abs_tol` must be a finite number >= 0 (energy units), got {abs_tol}")
    if not (math.isfinite(wall_merge_m) and wall_merge_m >= 0):
        raise LayoutInputError(f"`wall_merge_m` must be a finite number >= 0, got {wall_merge_m}")
    if not (math.isfinite(margin_m) and margin_m >= 0):
        raise LayoutInputError(f"`margin_m` must be a finite number >= 0, got {margin_m}")
    if not (math.isfinite(simplify_m) and simplify_m >= 0):
        raise LayoutInputError(f"`simplify_m` must be a finite number >= 0, got {simplify_m}")
    if solver not in ("pbd", "sa"):
        raise LayoutInputError(f"`solver` must be 'pbd' or 'sa', got {solver!r}")
    if on_failure not in ("drop", "report"):
        raise LayoutInputError(f"`on_failure` must be 'drop' or 'report', got {on_failure!r}")
    collide = {"obb": COLLIDE_OBB, "sphere": COLLIDE_SPHERE, "off": COLLIDE_OFF}.get(collision)
    if collide is None:
        raise LayoutInputError(f"`collision` must be 'obb', 'sphere' or 'off', got {collision!r}")
    gam = dict(ENERGY_WEIGHTS)
    gam.update(weights or {})
    sch = dict(STIFFNESS)
    sch.update(stiffness or {})
    unknown = sorted(set(gam) - set(CONSTRAINT_TYPES)) + sorted(set(sch) - set(CONSTRAINT_TYPES))
    if unknown:
        raise LayoutInputError(f"unknown constraint types {unknown}; known: {list(CONSTRAINT_TYPES)}")
    weights_arr = np.array([float(gam[t]) for t in CONSTRAINT_TYPES])
    if collide == COLLIDE_OFF:
        weights_arr[T_COLLISION] = 0.0
    k0, m_rate, mode = schedule_arrays(sch)

    region, fpolys = _as_region(container, forbidden)
    if region.area <= AREA_TOL_M2 and (len(items) or len(groups)):
        raise LayoutInputError(
            f"no floor is left to lay furniture out on: the {container.area:.2f} m2 of `container` lie wholly in "
            f"`forbidden` zones; shrink or remove them, or pass a larger container"
        )
    solver_region = region
    if simplify_m > 0:
        shrunk = region.buffer(-simplify_m, join_style="mitre").simplify(simplify_m)
        shrunk = shapely.make_valid(shrunk)
        parts = [g for g in getattr(shrunk, "geoms", [shrunk]) if g.geom_type == "Polygon" and g.area > 0]
        if parts:
            solver_region = shapely.geometry.MultiPolygon(parts)
    walls = _as_walls(walls_m)
    if wall_merge_m > 0:
        walls = merge_walls(walls, wall_merge_m)
    warnings: list[str] = []
    wall_n = wall_normals(walls, container)
    walls4 = np.ascontiguousarray(walls.reshape(-1, 4))
    segs, reflex = region_arrays(solver_region)

    gb = _Groups(groups, items)
    gby = {g.id: g for g in gb.groups}
    G = len(gb.groups)
    n = len(items)
    N = n + G
    size = np.array([it.size_m for it in items], dtype=np.float64).reshape(n, 3)
    pinned = np.array([it.pinned is not None for it in items], dtype=bool)
    vol = size.prod(axis=1)
    inv_mass_items = np.where(pinned, 0.0, 1.0 / np.maximum(vol, 1e-12))
    if (~pinned).any():
        inv_mass_items = inv_mass_items / inv_mass_items[~pinned].mean()
    clear = np.array([it.clearances() for it in items], dtype=np.float64).reshape(n, 4)
    against = np.array([it.against_wall for it in items], dtype=bool)
    parallel = np.array([it.parallel_to_wall and not it.against_wall for it in items], dtype=bool)
    wall_gap = np.array([it.wall_gap_m if it.wall_gap_m is not None else (margin_m, -1.0) for it in items],
                        dtype=np.float64).reshape(n, 2)
    if (against | parallel).any() and len(walls) == 0:
        warnings.append("no wall segments given: `against_wall` / `parallel_to_wall` are ignored for "
                        + ", ".join(it.id for it in items if it.against_wall or it.parallel_to_wall))
    priority = np.array([it.priority for it in items], dtype=np.float64)
    area = size[:, 0] * size[:, 1]

    constraints = tuple(constraints)
    cons = _expand_constraints(constraints, items, gb.groups)
    balance = cons["balance"]
    balance_c = np.zeros(2)
    if balance is not None:
        balance_c = np.asarray(balance.centre_m if balance.centre_m is not None else region.centroid.coords[0],
                               dtype=np.float64)
    # stacks: one support per item, no cycles; z of the centres from the floor up
    below: dict[str, str] = {}
    for c in cons["stack"]:
        if c.top in below and below[c.top] != c.bottom:
            raise LayoutInputError(f"{c.top!r} is stacked on both {below[c.top]!r} and {c.bottom!r}")
        below[c.top] = c.bottom
    stack_depth = {}
    for t in below:
        d, cur, seen = 0, t, {t}
        while cur in below:
            cur = below[cur]
            if cur in seen:
                raise LayoutInputError(f"stacks form a cycle through {t!r}")
            seen.add(cur)
            d += 1
        stack_depth[t] = d
    stacked = np.array([it.id in below for it in items], dtype=bool)
    height = size[:, 2]

    def leaf_items(gid):
        return [gb.index[x] for x in gb.leaves(gid, gby)]

    def build(active):
        """Problem for the active items: particles = active items, then groups with an active leaf."""
        idx = [int(i) for i in np.flatnonzero(active)]
        gl = [g for g in gb.groups if any(active[i] for i in leaf_items(g.id))]
        part = idx + [gb.index[g.id] for g in gl]
        local = {(ids[i] if i < n else gb.groups[i - n].id): k for k, i in enumerate(part)}
        m = len(part)
        half = np.zeros((m, 2))
        half[: len(idx)] = 0.5 * size[idx, :2]
        hgt = np.zeros(m)
        hgt[: len(idx)] = height[idx]
        inv = np.zeros(m)
        inv[: len(idx)] = inv_mass_items[idx]
        for k, g in enumerate(gl):
            lv = [i for i in leaf_items(g.id) if active[i]]
            inv[len(idx) + k] = 0.0 if pinned[lv].any() else 1.0 / np.sum(1.0 / inv_mass_items[lv])
        solid = np.zeros(m, dtype=bool)
        solid[: len(idx)] = True
        z_inv = np.zeros(m)
        z_inv[: len(idx)] = stacked[idx].astype(float)

        def pad(a, shape_tail, dtype=np.float64):
            out = np.zeros((m, *shape_tail), dtype=dtype)
            out[: len(idx)] = a[idx]
            return out

        dist = [c for c in cons["distance"] if c.a in local and c.b in local]
        face = [c for c in cons["facing"] if c.a in local and c.b in local]
        lane_rows = [(local[mm], local[c.origin], c.vector_m[0], c.vector_m[1], c.half_width_m,
                      float(c.sides[a]) if c.sides else 0.0, c.anchor)
                     for c in cons["lane"] if c.origin in local for a, mm in enumerate(c.members) if mm in local]
        lane_of = [c for c in cons["lane"] if c.origin in local for mm in c.members if mm in local]
        mc = []  # (members, weights, kind, par, ref, type)
        mc_of = []  # the constraint of each row of mc

        def masses(ms):
            return [1.0 / inv[local[x]] if inv[local[x]] > 0 else 1e6 for x in ms]

        for c in cons["heat"]:
            ms = [x for x in c.members if x in local]
            if ms and (c.relative_to is None or c.relative_to in local):
                mc.append(([local[x] for x in ms], masses(ms), 0, c.target_m,
                           -1 if c.relative_to is None else local[c.relative_to], T_HEAT))
                mc_of.append(c)
        for c in cons["symmetry"]:
            ms = [x for x in c.members if x in local]
            if ms and c.focus in local:
                mc.append(([local[x] for x in ms], masses(ms), 1, c.direction, local[c.focus], T_SYMMETRY))
                mc_of.append(c)
        if balance is not None and idx:
            mc.append((list(range(len(idx))), list(area[idx]), 0, tuple(balance_c), -1, T_BALANCE))
            mc_of.append(balance)
        mc_ptr = np.cumsum([0] + [len(r[0]) for r in mc]).astype(np.int64)
        st = sorted([c for c in cons["stack"] if c.top in local and c.bottom in local],
                    key=lambda c: stack_depth[c.top])
        rg = [g for g in gl if isinstance(g, RigidGroup)]
        rg = sorted(rg, key=lambda g: -gb.depth[g.id])  # inner groups first
        rg_rows = [[(local[mm], off) for mm, off in zip(g.members, g.offsets) if mm in local] for g in rg]
        cg = [g for g in gl if not isinstance(g, RigidGroup)]
        cg_rows = [[local[mm] for mm in g.members if mm in local] for g in cg]
        radius = bounding_radius(np.ascontiguousarray(half), pad(clear, (4,)), float(margin_m))
        radius[len(idx):] = 0.0
        dist_idx = np.array([(local[c.a], local[c.b]) for c in dist], dtype=np.int64).reshape(-1, 2)
        dist_lim = np.array([(c.min_m, c.max_m) for c in dist], dtype=np.float64).reshape(-1, 2)
        dist_anchor = np.array([c.anchor_b for c in dist], dtype=bool)
        dist_mode = np.array([int(c.between == "footprints") for c in dist], dtype=np.int64)
        dist_w = np.array([c.weight for c in dist], dtype=np.float64)
        # a chain is solved at one stiffness: rows of another weight are left out of chains (as gap rows are)
        chained, ch_ptr, ch_mem, ch_lim = find_distance_chains(dist_idx, dist_lim, dist_anchor,
                                                               np.where(dist_w == 1.0, dist_mode, 1),
                                                               enabled=distance_chains)
        P = Problem(
            half=half, height=hgt, inv_mass=inv, z_inv=z_inv, solid=solid, clear=pad(clear, (4,)),
            against=pad(against & (len(walls) > 0), (), bool), parallel=pad(parallel, (), bool),
            wall_gap=pad(wall_gap, (2,)), segs=segs, reflex=reflex, walls=walls4, wall_n=wall_n,
            dist_idx=dist_idx, dist_lim=dist_lim, dist_anchor=dist_anchor, dist_mode=dist_mode, dist_w=dist_w,
            dist_chained=chained, chain_ptr=ch_ptr, chain_mem=ch_mem, chain_lim=ch_lim,
            face_idx=np.array([(local[c.a], local[c.b]) for c in face], dtype=np.int64).reshape(-1, 2),
            face_w=np.array([c.weight for c in face], dtype=np.float64),
            face_tol=np.array([c.tolerance_rad for c in face], dtype=np.float64),
            lane_idx=np.array([r[:2] for r in lane_rows], dtype=np.int64).reshape(-1, 2),
            lane_par=np.array([r[2:6] for r in lane_rows], dtype=np.float64).reshape(-1, 4),
            lane_anchor=np.array([r[6] for r in lane_rows], dtype=bool),
            lane_w=np.array([c.weight for c in lane_of], dtype=np.float64),
            mc_ptr=mc_ptr,
            mc_mem=np.array([x for r in mc for x in r[0]], dtype=np.int64),
            mc_wt=np.array([x for r in mc for x in r[1]], dtype=np.float64),
            mc_kind=np.array([r[2] for r in mc], dtype=np.int64),
            mc_par=np.array([r[3] for r in mc], dtype=np.float64).reshape(-1, 2),
            mc_ref=np.array([r[4] for r in mc], dtype=np.int64),
            mc_type=np.array([r[5] for r in mc], dtype=np.int64),
            mc_w=np.array([c.weight for c in mc_of], dtype=np.float64),
            stack_idx=np.array([(local[c.bottom], local[c.top]) for c in st], dtype=np.int64).reshape(-1, 2),
            rg_ptr=np.cumsum([0] + [len(r) for r in rg_rows]).astype(np.int64),
            rg_mem=np.array([x for r in rg_rows for x, _ in r], dtype=np.int64),
            rg_local=np.array([o for r in rg_rows for _, o in r], dtype=np.float64).reshape(-1, 3),
            rg_group=np.array([local[g.id] for g in rg], dtype=np.int64),
            cg_ptr=np.cumsum([0] + [len(r) for r in cg_rows]).astype(np.int64),
            cg_mem=np.array([x for r in cg_rows for x in r], dtype=np.int64),
            cg_group=np.array([local[g.id] for g in cg], dtype=np.int64),
            cg_kind=np.array([_curve_of(g)[0] for g in cg], dtype=np.int64),
            cg_par=np.array([_curve_of(g)[1] for g in cg], dtype=np.float64).reshape(-1, 5),
            cg_tol=np.array([g.tolerance_m for g in cg], dtype=np.float64),
            cg_gap=np.array([g.spacing_m for g in cg], dtype=np.float64),
            weights=weights_arr, k0=k0, m_rate=m_rate, mode=mode, radius=radius,
            sphere_r=np.hypot(half[:, 0], half[:, 1]), collide=int(collide), jacobi=bool(batch),
            margin=float(margin_m),
        )
        counts = {
            "collision": len(idx) * (len(idx) - 1) // 2 if collide != COLLIDE_OFF else 0,
            "containment": len(idx),
            "wall_distance": 2 * int(P.against.sum()),
            "wall_orientation": int(P.against.sum()) + (int(P.parallel.sum()) if len(walls) else 0),
            "accessibility": int((P.clear > 0).sum()) * max(0, len(idx) - 1),
            "distance": len(dist),
            "orientation": len(face),
            "visual_balance": int(balance is not None and len(idx) > 0),
            "traffic_lane": len(lane_rows),
            "heat_point": int(sum(r[5] == T_HEAT for r in mc)),
            "symmetry": int(sum(r[5] == T_SYMMETRY for r in mc)),
            "stacking": 4 * len(st),
            "group": sum(len(r) for r in rg_rows) + sum(2 * len(r) - 1 for r in cg_rows if r),
        }
        rows = {"distance": dist, "facing": face, "lane": lane_of, "mc": mc_of, "stack": st}
        return P, np.array(part, dtype=np.int64), counts, rows

    rng = np.random.default_rng(seed)

    pinned_ids = {it.id for it in items if it.pinned is not None}
    free_top = {it.id for it in items if it.pinned is None and it.id not in gb.parent and it.id not in below}
    free_top |= {g.id for g in gb.groups if g.id not in gb.parent}
    heat_init = [c for c in constraints if isinstance(c, HeatPoint) and c.relative_to is None]
    focal_init = [c for c in constraints if isinstance(c, FocalPoint)]

    def fresh_poses():
        p = _sample_in(solver_region, rng, N)
        y = rng.uniform(0.0, 2.0 * np.pi, N)
        if init is not None:
            p[:n] = np.asarray(init[0], dtype=np.float64).reshape(n, 2)
            y[:n] = np.asarray(init[1], dtype=np.float64).reshape(n)
        elif warm_start:
            _warm_start(p, y, gb.index, free_top, pinned_ids, heat_init, focal_init, solver_region, rng,
                        0.5 * size[:, :2])
        for g in sorted(gb.groups, key=lambda g: gb.depth[g.id]):  # outer first: members from their group
            gi = gb.index[g.id]
            first = gb.index[g.members[0]]
            if init is not None and isinstance(g, RigidGroup) and first < n:
                # given poses: the group's pose is the one that puts its first member where it was given
                lx, ly, lyaw = g.offsets[0]
                y[gi] = y[first] - lyaw
                c, s = math.cos(y[gi]), math.sin(y[gi])
                p[gi] = p[first] - (c * lx - s * ly, s * lx + c * ly)
            c, s = math.cos(y[gi]), math.sin(y[gi])
            if isinstance(g, RigidGroup) and gb.depth[g.id] == 0 and init is None:
                # a top-level group starts with the centre of its members on the sampled point
                mx, my = np.mean([o[0] for o in g.offsets]), np.mean([o[1] for o in g.offsets])
                p[gi] = p[gi] - (c * mx - s * my, s * mx + c * my)
            if isinstance(g, RigidGroup):
                for mm, (lx, ly, lyaw) in zip(g.members, g.offsets):
                    q = gb.index[mm]
                    p[q] = p[gi] + (c * lx - s * ly, s * lx + c * ly)
                    y[q] = y[gi] + lyaw
            elif init is None:
                kind, par = _curve_of(g)
                k = len(g.members)
                for a, mm in enumerate(g.members):
                    f = (a + 0.5) / k
                    if kind == 0:
                        lx, ly = par[0] + f * (par[2] - par[0]), 0.0
                    else:
                        ang = par[3] + f * (par[4] - par[3])
                        lx, ly = par[0] + par[2] * math.cos(ang), par[1] + par[2] * math.sin(ang)
                    q = gb.index[mm]
                    p[q] = p[gi] + (c * lx - s * ly, s * lx + c * ly)
                    y[q] = y[gi]
        for i, it in enumerate(items):
            if it.pinned is not None:
                p[i] = it.pinned[:2]
                y[i] = it.pinned[2]
        zc = 0.5 * np.concatenate([height, np.zeros(G)])
        for t in sorted(below, key=lambda t: stack_depth[t]):
            i, b = gb.index[t], gb.index[below[t]]
            zc[i] = zc[b] + 0.5 * (height[b] + height[i])
            p[i] = p[b]
        return p, y, zc

    active = np.ones(n, dtype=bool)
    dropped_reason: dict[str, str] = {}
    # total footprint larger than the free floor: nothing can make that fit
    free_area = region.area
    order_pre = sorted(range(n), key=lambda i: (priority[i], -i))
    ground = ~stacked
    for i in order_pre:
        if area[active & ground].sum() <= free_area:
            break
        if not ground[i]:
            continue
        active[i] = False
        dropped_reason[ids[i]] = (f"total footprint {area[ground].sum():.2f} m^2 exceeds the free floor "
                                  f"area {free_area:.2f} m^2")

    # the final report re-checks and re-evaluates the layout the loop accepted: both are memoised
    # (same active set -> same problem; same poses -> same exact check)
    built: dict = {}
    checked: dict = {}

    def build_memo(act):
        key = act.tobytes()
        if key not in built:
            built.clear()  # the final report asks for the last active set
            built[key] = build(act)
        return built[key]

    def check_memo(item_idx, p, y, zb, keep=None):
        """check_layout, memoised; entries other than ``keep`` (a key) and this one are forgotten."""
        p, y, zb = np.ascontiguousarray(p), np.ascontiguousarray(y), np.ascontiguousarray(zb)
        key = (np.asarray(item_idx, dtype=np.int64).tobytes(), p.tobytes(), y.tobytes(), zb.tobytes())
        if key not in checked:
            for k in [k for k in checked if k != keep]:
                del checked[k]
            checked[key] = check_layout(p, y, size[item_idx], container, fpolys, z_m=zb)
        return checked[key], key

    pos0, yaw0, z0 = fresh_poses()
    total_iters = 0
    solves = 0
    tries_left = int(restarts)
    starts_left = int(starts) - 1
    best_ok = None
    pos = np.full((N, 2), np.nan)
    yaw = np.full(N, np.nan)
    zc = np.full(N, np.nan)
    while True:
        if not active.any():
            break
        P, part, _, _ = build_memo(active)
        t_loop = time.perf_counter()
        if solver == "pbd":
            bp, by, bz, e_run, it_count = run_pbd(
                np.ascontiguousarray(pos0[part]), np.ascontiguousarray(yaw0[part]), np.ascontiguousarray(z0[part]),
                P, int(max_iters), int(patience), float(rel_tol), float(stop_residual), float(abs_tol),
                int(energy_every), int(polish_iters), float(chebyshev_rho), int(chebyshev_delay),
            )
        else:
            units, sub_ptr, sub_mem = sa_units(P)
            x0, y0, x1, y1 = solver_region.bounds
            z_in = np.ascontiguousarray(z0[part])
            e0 = evaluate(np.ascontiguousarray(pos0[part]), np.ascontiguousarray(yaw0[part]), z_in, P)[0]
            bp, by, e_run, it_count, _ = run_sa(
                np.ascontiguousarray(pos0[part]), np.ascontiguousarray(yaw0[part]), z_in, P, units, sub_ptr,
                sub_mem, 0.1 * math.hypot(x1 - x0, y1 - y0), 0.05 * float(e0) + 1e-3, int(sa_iters),
                int(sa_window), float(sa_tol), int(rng.integers(2**31 - 1)),
            )
            bz = z_in
        t_check_start = time.perf_counter()
        t_solve += t_check_start - t_loop
        total_iters += int(it_count)
        solves += 1
        ni = int(P.solid.sum())
        chk, chk_key = check_memo(part[:ni], bp[:ni], by[:ni], bz[:ni] - 0.5 * height[part[:ni]],
                                  keep=None if best_ok is None else best_ok[5])
        t_check += time.perf_counter() - t_check_start
        viol = chk["violations"]
        if collide == COLLIDE_OFF:  # overlaps are allowed (the paper's Theater-2); only the floor counts
            viol = ((chk["outside_m2"] > AREA_TOL_M2) + (chk["forbidden_m2"] > AREA_TOL_M2)).astype(np.int64)
        if not viol.any() and (best_ok is None or e_run < best_ok[0]):
            best_ok = (e_run, bp, by, bz, part, chk_key)
            # a start that meets every constraint to stop_residual leaves later ones nothing to win
            settled = stop_residual > 0.0 and starts_left > 0 and worst_residual(
                evaluate(np.ascontiguousarray(bp), np.ascontiguousarray(by), np.ascontiguousarray(bz), P)[2],
                P.weights) <= stop_residual
            if settled:
                starts_left = 0
        if best_ok is not None:
            if starts_left > 0:  # more independent starts, keep the lowest energy
                starts_left -= 1
                pos0, yaw0, z0 = fresh_poses()
                continue
            pos[best_ok[4]] = best_ok[1]
            yaw[best_ok[4]] = best_ok[2]
            zc[best_ok[4]] = best_ok[3]
            break
        if tries_left > 0:
            tries_left -= 1
            pos0, yaw0, z0 = fresh_poses()
            continue
        if on_failure == "report":
            pos[part] = bp
            yaw[part] = by
            zc[part] = bz
            warnings.append(f"hard constraints still violated after {solves} solve(s); kept as is (on_failure='report')")
            break
        cand = np.flatnonzero(viol > 0)
        drop_local = min(cand, key=lambda c: (priority[part[c]], -viol[c], -part[c]))
        d = int(part[drop_local])
        active[d] = False
        for t in below:  # what stood on it goes with it
            cur = t
            while cur in below and active[gb.index[t]]:
                cur = below[cur]
                if cur == ids[d]:
                    active[gb.index[t]] = False
                    dropped_reason[t] = f"stands on {ids[d]!r}, which was dropped"
        dropped_reason[ids[d]] = _conflict_reason(chk, drop_local, part, ids, n, solves)
        # warm start the rest from this solve
        pos0 = pos0.copy()
        yaw0 = yaw0.copy()
        z0 = z0.copy()
        pos0[part] = bp
        yaw0[part] = by
        z0[part] = bz
        tries_left = int(restarts)
        starts_left = 0

    t_report = time.perf_counter()
    placed = active.copy()
    idx = np.flatnonzero(placed)
    energy = 0.0
    residuals = {t: {"rms": 0.0, "count": 0, "max": 0.0, "violated": 0} for t in CONSTRAINT_TYPES}
    z_base = zc[:n] - 0.5 * height
    chk, _ = check_memo(idx, pos[idx], yaw[idx], z_base[idx])
    nav = 1.0
    if len(idx):
        P, part, counts, rows = build_memo(placed)
        e, sq, mx, cnt = evaluate(np.ascontiguousarray(pos[part]), np.ascontiguousarray(yaw[part]),
                                  np.ascontiguousarray(zc[part]), P)
        energy = float(e)
        for t, name in enumerate(CONSTRAINT_TYPES):
            residuals[name] = {
                "rms": float(np.sqrt(sq[t] / max(1, counts[name]))),
                "count": int(counts[name]),
                "max": float(mx[t]),
                "violated": int(cnt[t]),
            }
        per_constraint = _constraint_report(
            constraints, cons["source"], rows,
            row_values(np.ascontiguousarray(pos[part]), np.ascontiguousarray(yaw[part]),
                       np.ascontiguousarray(zc[part]), P),
        )
        on_floor = idx[np.abs(z_base[idx]) < 1e-6]
        nav = navigability(region, footprints(pos[on_floor], yaw[on_floor], size[on_floor]), navigability_erode_m)
    else:
        per_constraint = _constraint_report(constraints, {}, {}, ())
        nav = navigability(region, [], navigability_erode_m)
    report = {
        "collisions": len(chk["overlaps"]),
        "out_of_floor": int((chk["outside_m2"] > AREA_TOL_M2).sum()),
        "in_forbidden": int((chk["forbidden_m2"] > AREA_TOL_M2).sum()),
        "unplaced": [ids[i] for i in range(n) if not placed[i]],
        "unplaced_reasons": dict(dropped_reason),
        "energy": energy,
        "iterations": total_iters,
        "solves": solves,
        "residuals": residuals,
        "unsatisfied": {k: v["violated"] for k, v in residuals.items() if v["violated"]},
        "constraints": per_constraint,
        "navigability": float(nav),
        "collision_mode": collision,
        "warnings": warnings,
    }
    gposes = {g.id: (float(pos[n + k, 0]), float(pos[n + k, 1]), float(yaw[n + k]))
              for k, g in enumerate(gb.groups) if np.isfinite(pos[n + k, 0])}
    out_pos = np.ascontiguousarray(pos[:n])
    out_yaw = np.ascontiguousarray(yaw[:n])
    out_z = np.ascontiguousarray(z_base)
    for a in (out_pos, out_yaw, out_z, placed):
        a.setflags(write=False)
    t_end = time.perf_counter()
    seconds = {"setup": t_report - t_start - t_solve - t_check, "solve": t_solve, "check": t_check,
               "report": t_end - t_report, "total": t_end - t_start}
    return LayoutResult(out_pos, out_yaw, placed, energy, total_iters, report, ids=tuple(ids), z_m=out_z,
                        groups=gposes, seconds=seconds)


def solve_layout_sa(items, container, walls_m, **kwargs) -> LayoutResult:
    """The simulated-annealing baseline: :func:`solve_layout` with ``solver="sa"`` (same arguments)."""
    kwargs["solver"] = "sa"
    return solve_layout(items, container, walls_m, **kwargs)


def solve_variants(items, container, walls_m, *, seeds: Sequence[int] = (0, 1, 2, 3), **kwargs) -> list[LayoutResult]:
    """Several layout suggestions from different random starts, best first (the paper's Fig. 15).

    Runs :func:`solve_layout` once per seed (with ``starts=1`` unless given)
    and sorts the results: fewer unplaced items first, then lower energy.

    Returns
    -------
    list of LayoutResult, one per seed.
    """
    seeds = list(seeds)
    if not seeds:
        raise LayoutInputError("`seeds` must hold at least one seed")
    kwargs.setdefault("starts", 1)
    res = [solve_layout(items, container, walls_m, seed=int(s), **kwargs) for s in seeds]
    order = sorted(range(len(res)), key=lambda k: (len(res[k].report["unplaced"]), res[k].energy, k))
    out = []
    for k in order:
        res[k].report["seed"] = seeds[k]
        out.append(res[k])
    return out


def solver_compiled() -> bool:
    """Whether numba's on-disk cache already holds the PBD solver for this source.

    False means the next solve compiles it first (a minute or two on a
    2-core machine, once per install; ``.ci/setup.sh`` does it ahead of
    time). Best effort: True when the cache cannot be inspected, so that
    nothing warns without cause.
    """
    import os

    try:
        folder = run_pbd._cache.cache_path  # numba's cache of this dispatcher (private, hence the guard)
        stem = f"{os.path.splitext(os.path.basename(run_pbd.py_func.__code__.co_filename))[0]}.run_pbd-"
        return any(f.startswith(stem) and f.endswith(".nbi") for f in os.listdir(folder))
    except Exception:  # noqa: BLE001 (any failure to look means: do not claim it is cold)
        return True

