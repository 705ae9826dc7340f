"""Visibility from a viewer: pieces standing between the viewer and a target do not hide most of it.

The viewer stands at a floor point ``c`` with its eye at height ``h_c``
(for a photo, the camera centre). A row is a pair (occluder ``i``, target
``j``). Along the ray from ``c`` through j's centre, ``i`` hides ``j``
when it is nearer (its centre's distance along the ray is less than j's),
its footprint overlaps the sight wedge from ``c`` to j's footprint
(lateral extents measured perpendicular to the ray, the wedge scaled to
i's distance) and its top rises above the sight line from the eye to j's
base at i's distance. It hides the share ``f_v`` of j's height below
where the line from the eye over i's top meets ``j`` (1 once i's top is
above the sight line to j's top), so the hidden share of j is about
``f_v`` times the overlap's share of the wedge. The value is the lateral
move of ``i`` across the ray that brings the overlap down to
``(1 - min_fraction) / f_v`` of j's apparent width there: the overlap
beyond that allowance when ``i`` straddles the wedge's edge, the way out
of the wedge when ``i`` lies within it or covers it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numba
import numpy as np

from ..items import LayoutInputError, check_weight
from .registry import CONSTRAINT_TYPES

#: Index of this family's type in the per-type arrays.
T_VISIBLE = CONSTRAINT_TYPES.index("visible")


@dataclass(frozen=True)
class Visible:
    """Keep ``items`` at least ``min_fraction`` unhidden, seen from ``viewer_xy_m`` at ``viewer_height_m``.

    ``occluders`` are the pieces that may hide them (empty: every other
    piece of the layout). Pieces that stand on one another do not hide each
    other.
    """

    items: tuple[str, ...]
    viewer_xy_m: tuple[float, float]
    viewer_height_m: float
    occluders: tuple[str, ...] = ()
    min_fraction: float = 0.7
    weight: float = 1.0  # multiplies its share of the energy and strengthens its projection (k -> 1 - (1 - k)^w)
    label: str = field(default="", compare=False)  # shown with its residual in the report (e.g. where it was written)

    bucket: ClassVar[str | None] = "visible"  # problem builder's list this request joins
    items_only: ClassVar[bool] = True  # names items only, not groups

    #: Its list form (read by ``pipeline.furniture``): ``type: visible``; the viewer comes from the camera.
    LIST_SCHEMA: ClassVar[dict] = {
        "type": "visible",
        "doc": "the pieces `items` stay at least `min_fraction` unhidden by the `occluders` (default: every other "
               "piece), seen from the camera",
        "refs": ({"name": "items", "doc": "the pieces that must be seen"},
                 {"name": "occluders", "required": False, "doc": "the pieces that may hide them (default: all)"}),
        "params": ({"name": "min_fraction", "kind": "fraction", "default": 0.7,
                    "doc": "least share of each piece's apparent width left unhidden"},),
        "context": {"viewer_xy_m": "viewer_xy_m", "viewer_height_m": "viewer_height_m"},
    }

    def named(self) -> list[str]:
        """The ids this constraint names, in its own order."""
        return [*self.items, *self.occluders]

    def __post_init__(self):
        object.__setattr__(self, "items", tuple(self.items))
        object.__setattr__(self, "occluders", tuple(self.occluders))
        owner = f"Visible({list(self.items)!r})"
        try:
            xy = tuple(float(v) for v in self.viewer_xy_m)
            h = float(self.viewer_height_m)
            f = float(self.min_fraction)
        except (TypeError, ValueError):
            xy, h, f = (), math.nan, math.nan
        if len(xy) != 2 or not all(math.isfinite(v) for v in xy):
            raise LayoutInputError(f"{owner}: `viewer_xy_m` must be a finite (x, y) in metres, "
                                   f"got {self.viewer_xy_m!r}")
        if not (math.isfinite(h) and h > 0):
            raise LayoutInputError(f"{owner}: `viewer_height_m` must be a positive height in metres, "
                                   f"got {self.viewer_height_m!r}")
        if not (0.0 <= f <= 1.0):
            raise LayoutInputError(f"{owner}: `min_fraction` must be in [0, 1], got {self.min_fraction!r}")
        if not self.items:
            raise LayoutInputError(f"{owner}: name at least one item to keep visible")
        object.__setattr__(self, "viewer_xy_m", xy)
        object.__setattr__(self, "viewer_height_m", h)
        object.__setattr__(self, "min_fraction", f)
        check_weight(self, owner)


#: The report's rows of this family: (key of ``rows``, unit of its value in
#: :func:`synth.pbd.row_values`), in the order row_values returns them.
REPORT_ROWS = (("visible", "m"),)

#: Request types of this family (what a caller passes in ``constraints=``).
REQUESTS = (Visible,)

#: Fields of :class:`synth.pbd.Problem` this family adds: (name, what it holds).
FIELDS = (
    ("vis_idx", "(v, 2) int64: (occluder i, target j)"),
    ("vis_par", "(v, 4) float64: viewer x, y and eye height (metres), least visible fraction"),
    ("vis_w", "(v,) float64: weight of each visibility row"),
)


@numba.njit(cache=True, inline="always")
def _extent(yaw, half, i, nx, ny):
    """Half the width of footprint ``i`` measured along the unit direction ``n``."""
    c = math.cos(yaw[i])
    s = math.sin(yaw[i])
    return half[i, 0] * abs(c * nx + s * ny) + half[i, 1] * abs(-s * nx + c * ny)


@numba.njit(cache=True)
def visible_value(pos, yaw, z, half, height, i, j, cx, cy, hc, min_frac):
    """Occluder ``i`` hiding target ``j`` from the viewer ``(cx, cy)`` at eye height ``hc``: ``(C, nx, ny, ratio)``.

    ``C`` >= 0 in metres (see the module's docstring); ``n`` is the unit
    direction across the ray in which ``i`` moves out of the wedge
    (``grad_{p_i} C = -n``) and ``ratio`` is i's distance along the ray
    over j's (``grad_{p_j} C = ratio n``). ``z`` holds the centres' heights.
    """
    dx = pos[j, 0] - cx
    dy = pos[j, 1] - cy
    dj = math.sqrt(dx * dx + dy * dy)
    if dj < 1e-9:
        return 0.0, 1.0, 0.0, 0.0
    ux = dx / dj
    uy = dy / dj
    nx = -uy
    ny = ux
    rx = pos[i, 0] - cx
    ry = pos[i, 1] - cy
    si = rx * ux + ry * uy
    if si <= 1e-9 or si >= dj:
        return 0.0, nx, ny, 0.0  # behind the viewer, or not nearer than the target
    ratio = si / dj
    # share of j's height hidden behind i: the line from the eye over i's top meets j at ``hit``
    hit = hc + (z[i] + 0.5 * height[i] - hc) / ratio
    f_v = min(1.0, (hit - (z[j] - 0.5 * height[j])) / max(height[j], 1e-9))
    if f_v <= 0.0:
        return 0.0, nx, ny, ratio  # below the sight line to the target's base
    ti = rx * nx + ry * ny
    ei = _extent(yaw, half, i, nx, ny)
    w = _extent(yaw, half, j, nx, ny) * ratio  # the wedge's half width at i's distance
    ov = min(ti + ei, w) - max(ti - ei, -w)
    allowed = (1.0 - min_frac) * 2.0 * w / f_v  # hidden area ~ f_v * ov of the 2 w wide wedge
    if ov <= allowed:
        return 0.0, nx, ny, ratio
    if ti < 0.0:
        nx = -nx
        ny = -ny
    return (w - allowed + ei) - abs(ti), nx, ny, ratio


@numba.njit(cache=True)
def project_visible(pos, yaw, z, half, height, inv_mass, i, j, cx, cy, hc, min_frac, k):
    """Eq. (2)-(3) on :func:`visible_value`: ``i`` and ``j`` move across the ray by inverse masses; returns C before."""
    c, nx, ny, ratio = visible_value(pos, yaw, z, half, height, i, j, cx, cy, hc, min_frac)
    wi = inv_mass[i]
    wj = inv_mass[j]
    den = wi + wj * ratio * ratio
    if c <= 0.0 or den <= 0.0:
        return c
    s = k * c / den
    pos[i, 0] += s * wi * nx
    pos[i, 1] += s * wi * ny
    pos[j, 0] -= s * wj * ratio * nx
    pos[j, 1] -= s * wj * ratio * ny
    return c


@numba.njit(cache=True, inline="always")
def visible_row(pos, yaw, z, P, q):
    """The value of visibility row ``q`` of ``P``."""
    c, nx, ny, ratio = visible_value(pos, yaw, z, P.half, P.height, P.vis_idx[q, 0], P.vis_idx[q, 1],
                                     P.vis_par[q, 0], P.vis_par[q, 1], P.vis_par[q, 2], P.vis_par[q, 3])
    return c


def _stack_root(below, x):
    while x in below:
        x = below[x]
    return x


def rows(req, pt) -> tuple[dict, dict]:
    """Problem fields of the (occluder, target) rows among the particles ``pt`` and the request behind each row."""
    local = pt.local
    active = [req.ids[k] for k in pt.idx]
    idx, par, wt, src = [], [], [], []
    for c in req.cons["visible"]:
        occ = [x for x in (c.occluders or active) if x in local and x in req.ids]
        for b in c.items:
            if b not in local:
                continue
            for a in occ:
                if a == b or _stack_root(req.below, a) == _stack_root(req.below, b):
                    continue
                idx.append((local[a], local[b]))
                par.append((c.viewer_xy_m[0], c.viewer_xy_m[1], c.viewer_height_m, c.min_fraction))
                wt.append(c.weight)
                src.append(c)
    fields = dict(vis_idx=np.array(idx, dtype=np.int64).reshape(-1, 2),
                  vis_par=np.array(par, dtype=np.float64).reshape(-1, 4),
                  vis_w=np.array(wt, dtype=np.float64))
    return fields, {"visible": src}


def counts(P) -> dict:
    """Number of constraints of this family's type in ``P``: one per (occluder, target) row."""
    return {"visible": P.vis_idx.shape[0]}
