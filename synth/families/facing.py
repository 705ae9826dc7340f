"""Pairwise orientation: object i turns its front towards object j (eq. 16); a focal point (Sec. 3.3.2)
is members at a distance round a focus, facing it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numba
import numpy as np

from ..items import LayoutInputError, check_weight, unchecked
from .base import wrap_angle
from .distance import Distance


@dataclass(frozen=True)
class Facing:
    """Item ``a`` turns its front (+y) towards the centre of item ``b`` (eq. 16)."""

    a: str
    b: str
    weight: float = 1.0  # multiplies its share of the energy and strengthens its projection (k -> 1 - (1 - k)^w)
    tolerance_rad: float = 0.0  # turned this far from facing b still counts as facing it
    label: str = field(default="", compare=False)  # shown with its residual in the report (e.g. where it was written)

    bucket: ClassVar[str | None] = 'facing'  # problem builder's list this request joins

    def named(self) -> list[str]:
        """The ids this constraint names, in its own order."""
        return [self.a, self.b]

    def __post_init__(self):
        if self.a == self.b:
            raise LayoutInputError(f"Facing({self.a!r}, {self.b!r}): an item cannot face itself")
        check_weight(self, f"Facing({self.a!r}, {self.b!r})")
        t = float(self.tolerance_rad)
        if not (math.isfinite(t) and 0.0 <= t < math.pi):
            raise LayoutInputError(f"Facing({self.a!r}, {self.b!r}): `tolerance_rad` must be in [0, pi), "
                                   f"got {self.tolerance_rad!r}")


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

    bucket: ClassVar[str | None] = None  # problem builder's list this request joins

    def named(self) -> list[str]:
        """The ids this constraint names, in its own order."""
        return [*self.members, self.focus]

    def __post_init__(self):
        object.__setattr__(self, "members", tuple(self.members))
        d, t = float(self.distance_m), float(self.tolerance_m)
        if not (math.isfinite(d) and math.isfinite(t) and d > 0 and 0 <= t <= d):
            raise LayoutInputError(
                f"FocalPoint({self.focus!r}): need distance_m > 0 and 0 <= tolerance_m <= distance_m, "
                f"got {self.distance_m}, {self.tolerance_m}"
            )
        check_weight(self, f"FocalPoint({self.focus!r})")
        if self.focus in self.members:
            raise LayoutInputError(f"FocalPoint({self.focus!r}): the focus cannot be one of its own members")

    def expand(self) -> list:
        """The Distance and Facing constraints this stands for (with its weight)."""
        lo = float(self.distance_m) - float(self.tolerance_m)
        hi = float(self.distance_m) + float(self.tolerance_m)
        out: list = []
        for m in self.members:  # checked by __post_init__, so built unchecked (a theatre has hundreds)
            out.append(unchecked(Distance, a=m, b=self.focus, min_m=lo, max_m=hi, anchor_b=True,
                                  weight=self.weight))
            if self.face:
                out.append(unchecked(Facing, a=m, b=self.focus, weight=self.weight))
        return out


#: The report's rows of this family: (key of ``rows``, unit of its value in
#: :func:`synth.pbd.row_values`), in the order row_values returns them.
REPORT_ROWS = (("facing", "rad"),)

#: Request types of this family (what a caller passes in ``constraints=``).
REQUESTS = (Facing, FocalPoint)


#: Fields of :class:`synth.pbd.Problem` this family adds: (name, what it holds).
FIELDS = (
    ("face_idx", "(f, 2) int64: i faces j"),
    ("face_w", "(f,) float64: weight of each facing row"),
    ("face_tol", "(f,) float64: angle from facing j that still counts as facing it, radians"),
)


@numba.njit(cache=True, inline="always")
def facing_value(pos, yaw, i, j, tol=0.0):
    """``C = wrap(yaw_i - yaw')`` where ``yaw'`` turns i's front (+y) towards ``p_j``.

    With a tolerance ``tol`` (radians) the part of the angle beyond it, with
    its sign: an item turned less than ``tol`` away counts as facing ``j``.
    """
    dx = pos[j, 0] - pos[i, 0]
    dy = pos[j, 1] - pos[i, 1]
    if dx == 0.0 and dy == 0.0:
        return 0.0
    c = wrap_angle(yaw[i] - math.atan2(-dx, dy))
    if c > tol:
        return c - tol
    if c < -tol:
        return c + tol
    return 0.0


@numba.njit(cache=True, inline="always")
def project_facing(pos, yaw, inv_mass, i, j, k, tol=0.0):
    """Rotate ``i`` by ``-k C`` (the smallest rotation towards facing ``j``, within ``tol``); positions stay."""
    c = facing_value(pos, yaw, i, j, tol)
    if inv_mass[i] > 0.0:
        yaw[i] -= k * c
    return c


def rows(req, pt) -> tuple[dict, dict]:
    """Problem fields of the facing rows among the particles ``pt`` and the request behind each row."""
    local = pt.local
    face = [c for c in req.cons["facing"] if c.a in local and c.b in local]
    fields = dict(face_idx=np.array([(local[c.a], local[c.b]) for c in face], dtype=np.int64).reshape(-1, 2),
                  face_w=np.array([c.weight for c in face], dtype=np.float64),
                  face_tol=np.array([c.tolerance_rad for c in face], dtype=np.float64))
    return fields, {"facing": face}


def counts(P) -> dict:
    """Number of constraints of this family's types in the problem ``P``."""
    return {"orientation": P.face_idx.shape[0]}
