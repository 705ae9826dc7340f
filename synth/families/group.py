"""Groups (Sec. 3.2): rigid groups (shape matching) and members along a segment or arc.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from ..items import LayoutInputError, as_members
from .base import mod_tau, wrap_angle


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
        object.__setattr__(self, "members", as_members(self.members, owner))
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
        object.__setattr__(self, "members", as_members(self.members, owner))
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
        object.__setattr__(self, "members", as_members(self.members, owner))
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


class Groups:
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


def curve_of(g):
    if isinstance(g, SegmentGroup):
        return 0, (-0.5 * g.length_m, 0.0, 0.5 * g.length_m, 0.0, 0.0)
    return 1, g.curve()


#: Fields of :class:`synth.pbd.Problem` this family adds: (name, what it holds).
FIELDS = (
    ("rg_ptr", "(G + 1,) int64: CSR offsets of rigid groups"),
    ("rg_mem", "(g,) int64: members"),
    ("rg_local", "(g, 3) float64: member pose (x, y, yaw) in the group frame"),
    ("rg_group", "(G,) int64: the group's particle"),
    ("cg_ptr", "(C + 1,) int64: CSR offsets of curve groups"),
    ("cg_mem", "(c,) int64: members in parametric order"),
    ("cg_group", "(C,) int64: the group's particle"),
    ("cg_kind", "(C,) int64: 0 segment, 1 arc"),
    ("cg_par", "(C, 5) float64: curve parameters (see synth.families.group.curve_point)"),
    ("cg_tol", "(C,) float64: allowed distance from the curve"),
    ("cg_gap", "(C,) float64: least arc-length spacing of consecutive members"),
)


@numba.njit(cache=True)
def rigid_fit(pos, yaw, inv_mass, g, mem, local, solid):
    """Best rigid pose ``(x, y, yaw)`` of group particle ``g`` for its members (2D shape matching).

    Members ``mem`` sit at ``local (m, 3)`` = ``(x, y, yaw)`` in the group
    frame. The group particle itself takes part with weight equal to the
    members' total mass (so constraints on the group move it), at local
    ``(0, 0, 0)``. Weights are masses (a pinned member weighs 1e12). The
    rotation is the weighted Procrustes angle of the positions together with
    each particle's yaw as a vote (weighted like a position at the group's
    typical radius).
    """
    m = mem.shape[0]
    wts = np.empty(m + 1)
    px = np.empty(m + 1)
    py = np.empty(m + 1)
    lx = np.empty(m + 1)
    ly = np.empty(m + 1)
    msum = 0.0
    for a in range(m):
        w = inv_mass[mem[a]]
        wts[a] = 1e12 if w <= 0.0 else 1.0 / w
        msum += wts[a]
        px[a] = pos[mem[a], 0]
        py[a] = pos[mem[a], 1]
        lx[a] = local[a, 0]
        ly[a] = local[a, 1]
    # an item the sweep's constraints moved off its place in the group weighs as much as all the members:
    # a wall pushing one member moves the group as one body, not by that member's share of the mass
    cg = math.cos(yaw[g])
    sg = math.sin(yaw[g])
    for a in range(m):
        if solid[mem[a]] and wts[a] < 1e11:
            ex = pos[mem[a], 0] - (pos[g, 0] + cg * local[a, 0] - sg * local[a, 1])
            ey = pos[mem[a], 1] - (pos[g, 1] + sg * local[a, 0] + cg * local[a, 1])
            if ex * ex + ey * ey > 1e-12:
                wts[a] = max(wts[a], msum)
    wts[m] = msum if inv_mass[g] > 0.0 else 1e15
    px[m] = pos[g, 0]
    py[m] = pos[g, 1]
    lx[m] = 0.0
    ly[m] = 0.0
    tot = wts.sum()
    cx = (wts * px).sum() / tot
    cy = (wts * py).sum() / tot
    lcx = (wts * lx).sum() / tot
    lcy = (wts * ly).sum() / tot
    sc = 0.0
    sd = 0.0
    spread = 0.0
    for a in range(m + 1):
        ax = lx[a] - lcx
        ay = ly[a] - lcy
        bx = px[a] - cx
        by = py[a] - cy
        sd += wts[a] * (ax * bx + ay * by)
        sc += wts[a] * (ax * by - ay * bx)
        spread += wts[a] * (ax * ax + ay * ay)
    # orientation votes: each particle's yaw (less its local yaw) counts like a
    # position at the group's typical radius, so a turn of the group particle
    # (a Facing constraint on the group) turns the group
    rho2 = spread / tot if spread > 1e-9 * tot else 1.0
    sc += wts[m] * rho2 * math.sin(yaw[g])
    sd += wts[m] * rho2 * math.cos(yaw[g])
    for a in range(m):
        sc += wts[a] * rho2 * math.sin(yaw[mem[a]] - local[a, 2])
        sd += wts[a] * rho2 * math.cos(yaw[mem[a]] - local[a, 2])
    th = math.atan2(sc, sd)
    c = math.cos(th)
    s = math.sin(th)
    return cx - (c * lcx - s * lcy), cy - (s * lcx + c * lcy), th


@numba.njit(cache=True)
def project_rigid(pos, yaw, inv_mass, g, mem, local, k, solid):
    """Rigid group: fit the group pose (:func:`rigid_fit`) and move every member towards its place in it.

    Constraint per member: ``C = |p_k - (p_g + R(yaw_g) l_k)|`` (and the yaw
    error); with ``k = 1`` the members end exactly rigid relative to each
    other, i.e. corrections on any member act on the group as a whole.
    Returns the sum of squared member errors before the move (metres^2 plus
    radians^2).
    """
    gx, gy, th = rigid_fit(pos, yaw, inv_mass, g, mem, local, solid)
    c = math.cos(th)
    s = math.sin(th)
    err = 0.0
    if inv_mass[g] > 0.0:
        pos[g, 0] = gx
        pos[g, 1] = gy
        yaw[g] = th
    for a in range(mem.shape[0]):
        q = mem[a]
        tx = gx + c * local[a, 0] - s * local[a, 1]
        ty = gy + s * local[a, 0] + c * local[a, 1]
        dy = wrap_angle(th + local[a, 2] - yaw[q])
        ex = tx - pos[q, 0]
        ey = ty - pos[q, 1]
        err += ex * ex + ey * ey + dy * dy
        if inv_mass[q] > 0.0:
            pos[q, 0] += k * ex
            pos[q, 1] += k * ey
            yaw[q] += k * dy
    return err


@numba.njit(cache=True)
def rigid_residual(pos, yaw, inv_mass, g, mem, local):
    """Sum of squared member errors of a rigid group at the pose of particle ``g`` (no fit, no move)."""
    c = math.cos(yaw[g])
    s = math.sin(yaw[g])
    err = 0.0
    for a in range(mem.shape[0]):
        q = mem[a]
        ex = pos[g, 0] + c * local[a, 0] - s * local[a, 1] - pos[q, 0]
        ey = pos[g, 1] + s * local[a, 0] + c * local[a, 1] - pos[q, 1]
        dy = wrap_angle(yaw[g] + local[a, 2] - yaw[q])
        err += ex * ex + ey * ey + dy * dy
    return err


@numba.njit(cache=True)
def curve_point(pos, yaw, g, kind, par, qx, qy):
    """Nearest point of group ``g``'s curve to ``(qx, qy)``: ``(x, y, s, tx, ty, length)``.

    The curve lives in the group particle's frame. ``kind == 0``: the
    segment ``(par[0], par[1]) -> (par[2], par[3])``. ``kind == 1``: the
    arc of radius ``R = par[2]`` about the local centre ``(par[0], par[1])``
    from angle ``par[3]`` to ``par[4]`` (radians, counter-clockwise from the
    local +x axis). ``s`` is the arc length of that point from the curve's
    start (the parametric coordinate that orders the members), ``t`` the
    unit tangent in the direction of increasing ``s``.
    """
    return _curve_point_cs(pos, g, math.cos(yaw[g]), math.sin(yaw[g]), kind, par, qx, qy)


@numba.njit(cache=True, inline="always")
def _curve_point_cs(pos, g, c, s, kind, par, qx, qy):
    """:func:`curve_point` with the cosine and sine of the group's yaw given (hoisted by the loops over members)."""
    rx = qx - pos[g, 0]
    ry = qy - pos[g, 1]
    lx = c * rx + s * ry
    ly = -s * rx + c * ry
    if kind == 0:
        ex = par[2] - par[0]
        ey = par[3] - par[1]
        ll = math.sqrt(ex * ex + ey * ey)
        t = 0.0
        if ll > 0.0:
            t = min(ll, max(0.0, ((lx - par[0]) * ex + (ly - par[1]) * ey) / ll))
        ux = ex / ll if ll > 0.0 else 1.0
        uy = ey / ll if ll > 0.0 else 0.0
        px = par[0] + t * ux
        py = par[1] + t * uy
        length = ll
        sv = t
        tlx, tly = ux, uy
    else:
        r = par[2]
        a0 = par[3]
        span = par[4] - par[3]
        a = math.atan2(ly - par[1], lx - par[0])
        da = mod_tau(a - a0)
        if da > span:  # outside the arc: nearest end
            if da - span < 2.0 * math.pi - da:
                da = span
            else:
                da = 0.0
        ang = a0 + da
        ca = math.cos(ang)
        sa = math.sin(ang)
        px = par[0] + r * ca
        py = par[1] + r * sa
        length = r * span
        sv = r * da
        tlx, tly = -sa, ca
    return (pos[g, 0] + c * px - s * py, pos[g, 1] + s * px + c * py, sv,
            c * tlx - s * tly, s * tlx + c * tly, length)


@numba.njit(cache=True)
def curve_values(pos, yaw, g, kind, par, mem, tol, gap):
    """Residuals of a curve group: ``(sum of squares, largest)`` over its constraints.

    Per member: ``C = max(0, |p_k - q_k| - tol)`` with ``q_k`` its nearest
    curve point (a distance inequality to an infinite-mass particle, Sec.
    3.2). Per consecutive pair in ``mem`` (the parametric order):
    ``C = min(0, s_{k+1} - s_k - gap)``: members keep their order along the
    curve, at least ``gap`` metres apart in arc length.
    """
    sq = 0.0
    mx = 0.0
    prev = 0.0
    cg = math.cos(yaw[g])
    sg = math.sin(yaw[g])
    for a in range(mem.shape[0]):
        q = mem[a]
        x, y, sv, tx, ty, length = _curve_point_cs(pos, g, cg, sg, kind, par, pos[q, 0], pos[q, 1])
        d = math.sqrt((pos[q, 0] - x) ** 2 + (pos[q, 1] - y) ** 2) - tol
        if d > 0.0:
            sq += d * d
            mx = max(mx, d)
        if a > 0:
            o = sv - prev - gap
            if o < 0.0:
                sq += o * o
                mx = max(mx, -o)
        prev = sv
    return sq, mx


@numba.njit(cache=True)
def project_curve(pos, yaw, inv_mass, g, kind, par, mem, tol, gap, k, measure=True):
    """Project a curve group's constraints (see :func:`curve_values`), members in parametric order.

    The curve point of each member is a ghost rigidly attached to the group
    particle: its correction moves the group by the group's inverse mass
    (0 gives the paper's infinite-mass curve point). The ordering
    constraint moves consecutive members apart along their tangents.
    Returns ``curve_values`` before the move (``(0, 0)`` without ``measure``,
    which the solver loop passes: it measures once per iteration elsewhere).
    """
    sq, mx = curve_values(pos, yaw, g, kind, par, mem, tol, gap) if measure else (0.0, 0.0)
    wg = inv_mass[g]
    cg = math.cos(yaw[g])  # the projections below move positions only: the group's yaw holds
    sg = math.sin(yaw[g])
    m = mem.shape[0]
    # each member's arc length and tangent, kept for the ordering loop while neither the member nor
    # the group has moved since (the same floats as computing them again there)
    arc_s = np.empty(m)
    tan_x = np.empty(m)
    tan_y = np.empty(m)
    fresh = np.empty(m, dtype=np.bool_)
    group_moved = False
    for a in range(m):
        q = mem[a]
        x, y, sv, tx, ty, length = _curve_point_cs(pos, g, cg, sg, kind, par, pos[q, 0], pos[q, 1])
        arc_s[a] = sv
        tan_x[a] = tx
        tan_y[a] = ty
        fresh[a] = True
        dx = pos[q, 0] - x
        dy = pos[q, 1] - y
        d = math.sqrt(dx * dx + dy * dy)
        c = d - tol
        wq = inv_mass[q]
        if c > 0.0 and wq + wg > 0.0:
            s = k * c / (d * (wq + wg))
            pos[q, 0] -= s * wq * dx
            pos[q, 1] -= s * wq * dy
            pos[g, 0] += s * wg * dx
            pos[g, 1] += s * wg * dy
            fresh[a] = False
            group_moved = group_moved or wg > 0.0  # every curve point kept so far has moved with it
    if group_moved:
        fresh[:] = False
    for a in range(m - 1):
        q0 = mem[a]
        q1 = mem[a + 1]
        for b in range(a, a + 2):
            if not fresh[b]:
                qb = mem[b]
                x, y, arc_s[b], tan_x[b], tan_y[b], length = _curve_point_cs(pos, g, cg, sg, kind, par, pos[qb, 0],
                                                                             pos[qb, 1])
                fresh[b] = True
        o = arc_s[a + 1] - arc_s[a] - gap
        w0 = inv_mass[q0]
        w1 = inv_mass[q1]
        if o < 0.0 and w0 + w1 > 0.0:
            sc = k * o / (w0 + w1)
            pos[q0, 0] += sc * w0 * tan_x[a]
            pos[q0, 1] += sc * w0 * tan_y[a]
            pos[q1, 0] -= sc * w1 * tan_x[a + 1]
            pos[q1, 1] -= sc * w1 * tan_y[a + 1]
            fresh[a + 1] = False  # q1 moved: measured again as the next pair's first
    return sq, mx


def rows(req, pt) -> tuple[dict, dict]:
    """Problem fields of the active groups ``pt.groups``: rigid ones inner first, then curve groups."""
    local, gb = pt.local, req.groups
    rg = [g for g in pt.groups if isinstance(g, RigidGroup)]
    rg = sorted(rg, key=lambda g: -gb.depth[g.id])  # inner groups first
    rg_rows = [[(local[mm], off) for mm, off in zip(g.members, g.offsets) if mm in local] for g in rg]
    cg = [g for g in pt.groups if not isinstance(g, RigidGroup)]
    cg_rows = [[local[mm] for mm in g.members if mm in local] for g in cg]
    fields = dict(
        rg_ptr=np.cumsum([0] + [len(r) for r in rg_rows]).astype(np.int64),
        rg_mem=np.array([x for r in rg_rows for x, _ in r], dtype=np.int64),
        rg_local=np.array([o for r in rg_rows for _, o in r], dtype=np.float64).reshape(-1, 3),
        rg_group=np.array([local[g.id] for g in rg], dtype=np.int64),
        cg_ptr=np.cumsum([0] + [len(r) for r in cg_rows]).astype(np.int64),
        cg_mem=np.array([x for r in cg_rows for x in r], dtype=np.int64),
        cg_group=np.array([local[g.id] for g in cg], dtype=np.int64),
        cg_kind=np.array([curve_of(g)[0] for g in cg], dtype=np.int64),
        cg_par=np.array([curve_of(g)[1] for g in cg], dtype=np.float64).reshape(-1, 5),
        cg_tol=np.array([g.tolerance_m for g in cg], dtype=np.float64),
        cg_gap=np.array([g.spacing_m for g in cg], dtype=np.float64),
    )
    return fields, {}


def counts(P) -> dict:
    """Number of constraints of groups in ``P``: one per rigid member, a tolerance per curve member and a
    spacing per consecutive pair."""
    sizes = np.diff(P.cg_ptr)
    return {"group": int(P.rg_mem.shape[0]) + sum(2 * int(k) - 1 for k in sizes if k)}
