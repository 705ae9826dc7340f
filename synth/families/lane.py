"""Traffic lane (eq. 7-8): objects keep out of a lane along a vector from an origin particle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numba
import numpy as np

from ..items import LayoutInputError, as_members, as_pair, check_weight
from .base import correct_pair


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

    bucket: ClassVar[str | None] = 'lane'  # problem builder's list this request joins

    def named(self) -> list[str]:
        """The ids this constraint names, in its own order."""
        return [*self.members, self.origin]

    def __post_init__(self):
        owner = f"TrafficLane(origin={self.origin!r})"
        object.__setattr__(self, "members", as_members(self.members, owner))
        object.__setattr__(self, "vector_m", as_pair(self.vector_m, "vector_m", owner))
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
        check_weight(self, owner)


#: The report's rows of this family: (key of ``rows``, unit of its value in
#: :func:`synth.pbd.row_values`), in the order row_values returns them.
REPORT_ROWS = (("lane", "m"),)

#: Request types of this family (what a caller passes in ``constraints=``).
REQUESTS = (TrafficLane,)


#: Fields of :class:`synth.pbd.Problem` this family adds: (name, what it holds).
FIELDS = (
    ("lane_idx", "(L, 2) int64: object i keeps out of the lane from particle j"),
    ("lane_par", "(L, 4) float64: lane vector (x, y) in j's frame, half width, side i leaves by (+1 left, -1 right)"),
    ("lane_anchor", "(L,) bool: j does not move"),
    ("lane_w", "(L,) float64: weight of each lane row"),
)


@numba.njit(cache=True, inline="always")
def lane_value(pos, yaw, half, i, j, vx, vy, width, side=0.0):
    """Traffic lane: object i keeps clear of the lane along ``v`` from particle j (eq. 7-8).

    ``v = (vx, vy)`` is given in j's frame (x right, y front) and rotates
    with j; the lane is the segment from ``p_j`` to ``p_j + v``. The ghost
    point ``p_vproj`` is the point of that segment nearest to ``p_i``
    (eq. 8, parameter clamped to [0, 1]). ``d = width + r_i``, where ``r_i``
    is the half extent of i's footprint across the lane, so ``width`` is the
    lane's half width. Inequality ``C = |p_i - p_vproj| - d >= 0``: returns
    ``(C, ux, uy)`` with ``C`` 0 when clear and ``u = grad_{p_i} C``.
    ``side`` +1 (-1): i belongs left (right) of the lane, along the normal
    ``n = (-w_y, w_x) / |w|``; inside the lane on the other side (beside
    the segment, not beyond its ends), ``C = -(|(p_i - p_vproj) . n| + d)``
    with ``u = side n``: the way out is across the lane.
    """
    return lane_value_cs(pos, yaw, math.cos(yaw[j]), math.sin(yaw[j]), half, i, j, vx, vy, width, side)


@numba.njit(cache=True, inline="always")
def lane_value_cs(pos, yaw, cj, sj, half, i, j, vx, vy, width, side=0.0):
    """:func:`lane_value` with the cosine and sine of ``yaw[j]`` given (the loops over a lane's rows
    compute them once per origin), the same floats.

    A footprint whose centre is farther from the segment than the lane's
    half width plus ``hx + hy`` (at least its half extent across the lane,
    whatever its yaw) is clear without its own yaw being looked at.
    """
    wx = cj * vx - sj * vy
    wy = sj * vx + cj * vy
    vv = wx * wx + wy * wy
    rx = pos[i, 0] - pos[j, 0]
    ry = pos[i, 1] - pos[j, 1]
    t = 0.0
    if vv > 0.0:
        t = min(1.0, max(0.0, (rx * wx + ry * wy) / vv))
    qx = pos[j, 0] + t * wx
    qy = pos[j, 1] + t * wy
    dx = pos[i, 0] - qx
    dy = pos[i, 1] - qy
    d = math.sqrt(dx * dx + dy * dy)
    # clear for any yaw (the factor covers the rounding of the extent below, which can exceed
    # hx + hy by a few ulps): the same value and gradient as the full computation
    if d >= 1e-12 and d >= width + (half[i, 0] + half[i, 1]) * (1.0 + 1e-9):
        return 0.0, dx / d, dy / d
    vl = math.sqrt(vv) if vv > 0.0 else 1.0
    nx = -wy / vl
    ny = wx / vl
    if d < 1e-12:
        ux, uy = nx, ny
    else:
        ux, uy = dx / d, dy / d
    ci = math.cos(yaw[i])
    si = math.sin(yaw[i])
    r = half[i, 0] * abs(ci * nx + si * ny) + half[i, 1] * abs(-si * nx + ci * ny)
    v = d - (width + r)
    if v < 0.0 and side != 0.0 and 0.0 < t < 1.0:
        lat = dx * nx + dy * ny
        if lat * side < 0.0:
            return -(abs(lat) + width + r), side * nx, side * ny
    return (v if v < 0.0 else 0.0), ux, uy


@numba.njit(cache=True, inline="always")
def project_lane(pos, yaw, half, inv_mass, i, j, vx, vy, width, side, anchor_j, k):
    """Push i out of the lane; the ghost point is rigidly attached to j (inverse mass ``w_j``, 0 with ``anchor_j``)."""
    return project_lane_cs(pos, yaw, math.cos(yaw[j]), math.sin(yaw[j]), half, inv_mass, i, j, vx, vy, width, side,
                           anchor_j, k)


@numba.njit(cache=True, inline="always")
def project_lane_cs(pos, yaw, cj, sj, half, inv_mass, i, j, vx, vy, width, side, anchor_j, k):
    """:func:`project_lane` with the cosine and sine of ``yaw[j]`` given (see :func:`lane_value_cs`)."""
    c, ux, uy = lane_value_cs(pos, yaw, cj, sj, half, i, j, vx, vy, width, side)
    wi = inv_mass[i]
    wj = 0.0 if anchor_j else inv_mass[j]
    if c >= 0.0 or wi + wj <= 0.0:
        return c
    correct_pair(pos, i, j, wi, wj, k * c / (wi + wj), ux, uy)
    return c


@numba.njit(cache=True, inline="always")
def origin_trig(yaw, j, lj, cj, sj):
    """``(j, cos yaw_j, sin yaw_j)``, reusing ``(cj, sj)`` when ``j`` is ``lj``: consecutive rows of a
    lane share its origin, whose yaw nothing changes within one loop over the lanes (one cosine and
    sine per lane, not per row)."""
    if j != lj:
        return j, math.cos(yaw[j]), math.sin(yaw[j])
    return j, cj, sj


def rows(req, pt) -> tuple[dict, dict]:
    """Problem fields of the lane rows (one per member) among the particles ``pt`` and the request behind each."""
    local = pt.local
    lanes = req.cons["lane"]
    lane_rows = [(local[mm], local[c.origin], c.vector_m[0], c.vector_m[1], c.half_width_m,
                  float(c.sides[a]) if c.sides else 0.0, c.anchor)
                 for c in lanes if c.origin in local for a, mm in enumerate(c.members) if mm in local]
    lane_of = [c for c in lanes if c.origin in local for mm in c.members if mm in local]
    fields = dict(lane_idx=np.array([r[:2] for r in lane_rows], dtype=np.int64).reshape(-1, 2),
                  lane_par=np.array([r[2:6] for r in lane_rows], dtype=np.float64).reshape(-1, 4),
                  lane_anchor=np.array([r[6] for r in lane_rows], dtype=bool),
                  lane_w=np.array([c.weight for c in lane_of], dtype=np.float64))
    return fields, {"lane": lane_of}


def counts(P) -> dict:
    """Number of constraints of this family's types in the problem ``P``."""
    return {"traffic_lane": P.lane_idx.shape[0]}
