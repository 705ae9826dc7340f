"""Heat point, focal-point symmetry and visual balance (eq. 9-12): a weighted centre of mass at a target.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numba
import numpy as np

from ..items import LayoutInputError, as_members, as_pair, check_weight
from .registry import T_BALANCE, T_HEAT, T_SYMMETRY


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

    bucket: ClassVar[str | None] = 'heat'  # problem builder's list this request joins

    def named(self) -> list[str]:
        """The ids this constraint names, in its own order."""
        return [*self.members] + ([self.relative_to] if self.relative_to is not None else [])

    def __post_init__(self):
        owner = "HeatPoint"
        object.__setattr__(self, "members", as_members(self.members, owner))
        object.__setattr__(self, "target_m", as_pair(self.target_m, "target_m", owner))
        check_weight(self, owner)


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

    bucket: ClassVar[str | None] = 'symmetry'  # problem builder's list this request joins

    def named(self) -> list[str]:
        """The ids this constraint names, in its own order."""
        return [*self.members, self.focus]

    def __post_init__(self):
        owner = f"Symmetry(focus={self.focus!r})"
        object.__setattr__(self, "members", as_members(self.members, owner))
        object.__setattr__(self, "direction", as_pair(self.direction, "direction", owner))
        if math.hypot(*self.direction) == 0:
            raise LayoutInputError(f"{owner}: `direction` must be non-zero")
        check_weight(self, owner)


#: The report's rows of this family: (key of ``rows``, unit of its value in
#: :func:`synth.pbd.row_values`), in the order row_values returns them.
REPORT_ROWS = (("mc", "m"),)

#: Request types of this family (what a caller passes in ``constraints=``).
REQUESTS = (HeatPoint, Symmetry,)


#: Fields of :class:`synth.pbd.Problem` this family adds: (name, what it holds).
FIELDS = (
    ("mc_ptr", "(H + 1,) int64: CSR offsets into mc_mem of each mass-centre constraint"),
    ("mc_mem", "(h,) int64: members"),
    ("mc_wt", "(h,) float64: their weights (mass or area)"),
    ("mc_kind", "(H,) int64: 0 heat point / balance, 1 symmetry"),
    ("mc_par", "(H, 2) float64: target (or direction for symmetry)"),
    ("mc_ref", "(H,) int64: particle the target is relative to, -1 = floor frame"),
    ("mc_type", "(H,) int64: constraint type index (heat_point, symmetry, visual_balance)"),
    ("mc_w", "(H,) float64: weight of each mass-centre constraint"),
)


@numba.njit(cache=True, inline="always")
def _mass_centre_target(pos, yaw, mem, wt, kind, tx, ty, ref):
    tot = 0.0
    mx = 0.0
    my = 0.0
    for a in range(mem.shape[0]):
        tot += wt[a]
        mx += wt[a] * pos[mem[a], 0]
        my += wt[a] * pos[mem[a], 1]
    mx /= tot
    my /= tot
    if ref < 0:
        return mx, my, tx, ty
    c = math.cos(yaw[ref])
    s = math.sin(yaw[ref])
    wx = c * tx - s * ty
    wy = s * tx + c * ty
    if kind == 0:  # heat point relative to particle ref
        return mx, my, pos[ref, 0] + wx, pos[ref, 1] + wy
    # symmetry: project m onto the ray from p_ref along w (eq. 11)
    vv = wx * wx + wy * wy
    t = 0.0
    if vv > 0.0:
        t = max(0.0, ((mx - pos[ref, 0]) * wx + (my - pos[ref, 1]) * wy) / vv)
    return mx, my, pos[ref, 0] + t * wx, pos[ref, 1] + t * wy


@numba.njit(cache=True, inline="always")
def mass_centre_value(pos, yaw, mem, wt, kind, tx, ty, ref):
    """Heat point (eq. 9), focal-point symmetry (eq. 11) and visual balance (eq. 12).

    ``m`` is the ``wt``-weighted mean of the centres of ``mem`` (masses for a
    heat point, footprint areas for visual balance). The target ``q`` is
    ``(tx, ty)`` in the floor frame when ``ref < 0``; with ``kind == 0`` and
    ``ref >= 0`` it is the offset ``(tx, ty)`` in particle ``ref``'s frame;
    with ``kind == 1`` (symmetry) it is the projection of ``m`` onto the
    ray from ``p_ref`` along ``(tx, ty)`` (in ``ref``'s frame).
    ``C = 0.5 |m - q|^2``; returns ``(C, ex, ey)`` with ``e = m - q``, so
    ``grad_{p_j} C = (wt_j / sum wt) e`` (eq. 10, q held fixed).
    """
    mx, my, qx, qy = _mass_centre_target(pos, yaw, mem, wt, kind, tx, ty, ref)
    ex = mx - qx
    ey = my - qy
    return 0.5 * (ex * ex + ey * ey), ex, ey


@numba.njit(cache=True, inline="always")
def project_mass_centre(pos, yaw, inv_mass, mem, wt, kind, tx, ty, ref, k):
    """Eq. (2)-(3) for :func:`mass_centre_value`: shift the movable members; returns C before."""
    c, ex, ey = mass_centre_value(pos, yaw, mem, wt, kind, tx, ty, ref)
    tot = wt.sum()
    g2 = 0.0
    for a in range(mem.shape[0]):
        g = wt[a] / tot
        g2 += inv_mass[mem[a]] * g * g * (ex * ex + ey * ey)
    if c <= 0.0 or g2 <= 0.0:
        return c
    s = k * c / g2
    for a in range(mem.shape[0]):
        g = wt[a] / tot
        j = mem[a]
        pos[j, 0] -= s * inv_mass[j] * g * ex
        pos[j, 1] -= s * inv_mass[j] * g * ey
    return c


def rows(req, pt) -> tuple[dict, dict]:
    """Problem fields of the mass-centre rows (heat points, symmetries, then the visual balance) among the
    particles ``pt``, and the request behind each row.

    Members weigh their masses (a pinned one 1e6); the balance weighs the
    placed footprints' areas.
    """
    local, inv, idx = pt.local, pt.inv, pt.idx
    mc = []  # (members, weights, kind, par, ref, type)
    mc_of = []  # the constraint of each row of mc

    def masses(ms):
        return [1.0 / inv[local[x]] if inv[local[x]] > 0 else 1e6 for x in ms]

    for c in req.cons["heat"]:
        ms = [x for x in c.members if x in local]
        if ms and (c.relative_to is None or c.relative_to in local):
            mc.append(([local[x] for x in ms], masses(ms), 0, c.target_m,
                       -1 if c.relative_to is None else local[c.relative_to], T_HEAT))
            mc_of.append(c)
    for c in req.cons["symmetry"]:
        ms = [x for x in c.members if x in local]
        if ms and c.focus in local:
            mc.append(([local[x] for x in ms], masses(ms), 1, c.direction, local[c.focus], T_SYMMETRY))
            mc_of.append(c)
    balance = req.balance
    if balance is not None and idx:
        mc.append((list(range(len(idx))), list(req.area[idx]), 0, tuple(req.balance_c), -1, T_BALANCE))
        mc_of.append(balance)
    fields = dict(
        mc_ptr=np.cumsum([0] + [len(r[0]) for r in mc]).astype(np.int64),
        mc_mem=np.array([x for r in mc for x in r[0]], dtype=np.int64),
        mc_wt=np.array([x for r in mc for x in r[1]], dtype=np.float64),
        mc_kind=np.array([r[2] for r in mc], dtype=np.int64),
        mc_par=np.array([r[3] for r in mc], dtype=np.float64).reshape(-1, 2),
        mc_ref=np.array([r[4] for r in mc], dtype=np.int64),
        mc_type=np.array([r[5] for r in mc], dtype=np.int64),
        mc_w=np.array([c.weight for c in mc_of], dtype=np.float64),
    )
    return fields, {"mc": mc_of}


def counts(P) -> dict:
    """Number of constraints of this family's types in the problem ``P``."""
    return {"heat_point": int((P.mc_type == T_HEAT).sum()), "symmetry": int((P.mc_type == T_SYMMETRY).sum())}
