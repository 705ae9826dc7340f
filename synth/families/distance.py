"""Pairwise distance (eq. 4-6) between centres or footprints; chains of centre distances solved as one
system.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numba
import numpy as np

from ..geometry import rect_gap_s
from ..items import LayoutInputError, check_weight
from .base import correct_pair


_BETWEEN = ("centres", "footprints")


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

    bucket: ClassVar[str | None] = 'distance'  # problem builder's list this request joins

    def named(self) -> list[str]:
        """The ids this constraint names, in its own order."""
        return [self.a, self.b]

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
        check_weight(self, f"Distance({self.a!r}, {self.b!r})")


#: The report's rows of this family: (key of ``rows``, unit of its value in
#: :func:`synth.pbd.row_values`), in the order row_values returns them.
REPORT_ROWS = (("distance", "m"),)

#: Request types of this family (what a caller passes in ``constraints=``).
REQUESTS = (Distance,)


#: Fields of :class:`synth.pbd.Problem` this family adds: (name, what it holds).
FIELDS = (
    ("dist_idx", "(d, 2) int64: distance pairs (i, j)"),
    ("dist_lim", "(d, 2) float64: (lo, hi)"),
    ("dist_anchor", "(d,) bool: j does not move (focal point)"),
    ("dist_mode", "(d,) int64: 0 between centres, 1 between footprints"),
    ("dist_chained", "(d,) bool: projected with its chain (chain_*), not on its own"),
    ("chain_ptr", "(K + 1,) int64: CSR offsets into chain_mem of each chain of centre distances"),
    ("chain_mem", "(k,) int64: each chain's particles in order"),
    ("chain_lim", "(k, 2) float64: (lo, hi) of the link from each particle to the next (a chain's last row unused)"),
    ("dist_w", "(d,) float64: weight of each distance row (energy factor; stiffness k -> 1 - (1 - k)^w)"),
)


@numba.njit(cache=True)
def distance_value(pos, i, j, lo, hi):
    """Violation of ``lo <= |p_i - p_j| <= hi``: ``(C, ux, uy)``.

    ``C = |p_ij| - hi`` above the range, ``|p_ij| - lo`` below it (negative),
    0 inside; ``u`` is the unit vector from j to i, so ``grad_{p_i} C = u``
    and ``grad_{p_j} C = -u`` (eq. 5). An equality constraint has ``lo == hi``.
    """
    dx = pos[i, 0] - pos[j, 0]
    dy = pos[i, 1] - pos[j, 1]
    d = math.sqrt(dx * dx + dy * dy)
    if d < 1e-12:
        ux, uy = 1.0, 0.0  # coincident centres: separate along +x (deterministic)
    else:
        ux, uy = dx / d, dy / d
    if d > hi:
        return d - hi, ux, uy
    if d < lo:
        return d - lo, ux, uy
    return 0.0, ux, uy


@numba.njit(cache=True)
def project_distance(pos, inv_mass, i, j, lo, hi, anchor_j, k):
    """Eq. (6): move ``i`` and ``j`` along their axis into the distance range.

    With ``anchor_j`` the second object acts as a focal point of infinite
    mass for this constraint (Sec. 3.3.2): only ``i`` moves. Returns C before.
    """
    c, ux, uy = distance_value(pos, i, j, lo, hi)
    wi = inv_mass[i]
    wj = 0.0 if anchor_j else inv_mass[j]
    if c == 0.0 or wi + wj <= 0.0:
        return c
    correct_pair(pos, i, j, wi, wj, k * c / (wi + wj), ux, uy)
    return c


@numba.njit(cache=True)
def project_distance_chain(pos, inv_mass, nodes, lim, k):
    """Project a chain of centre distances at once: ``lim[a]`` bounds ``|p[nodes[a+1]] - p[nodes[a]]|``.

    The links' constraints share their inner nodes, so one at a time
    (:func:`project_distance`) a correction crosses a chain of ``m`` links
    in about ``m`` sweeps and its slowest mode settles in about ``m**2``.
    Here the violated links are linearised together: ``J W J^T lam = -C``
    with ``J`` their gradients (eq. 5) and ``W`` the inverse masses, a
    tridiagonal system solved exactly (Thomas), and every node moves by
    ``k W J^T lam`` (the global projection of position-based dynamics; one
    link alone gives eq. 6). Links inside their range are left out of the
    system (``lam = 0``). Returns False, having moved nothing, when the
    system is singular (then the caller projects the links one by one).
    """
    m = nodes.shape[0] - 1
    ux = np.empty(m)
    uy = np.empty(m)
    c = np.zeros(m)
    act = np.zeros(m, dtype=np.bool_)
    for a in range(m):
        # distance_value's convention: u from the first node to the second is grad_{p_second} C
        c[a], ux[a], uy[a] = distance_value(pos, nodes[a + 1], nodes[a], lim[a, 0], lim[a, 1])
        act[a] = c[a] != 0.0 and inv_mass[nodes[a]] + inv_mass[nodes[a + 1]] > 0.0
    # forward sweep of the Thomas algorithm on the active rows (inactive rows: lam = 0)
    cp = np.zeros(m)
    rp = np.zeros(m)
    for a in range(m):
        if not act[a]:
            continue
        d = inv_mass[nodes[a]] + inv_mass[nodes[a + 1]]
        r = -c[a]
        if a > 0 and act[a - 1]:
            lo_off = -inv_mass[nodes[a]] * (ux[a - 1] * ux[a] + uy[a - 1] * uy[a])
            d -= lo_off * cp[a - 1]
            r -= lo_off * rp[a - 1]
        if d <= 1e-12:
            return False
        up = 0.0
        if a + 1 < m and act[a + 1]:
            up = -inv_mass[nodes[a + 1]] * (ux[a] * ux[a + 1] + uy[a] * uy[a + 1])
        cp[a] = up / d
        rp[a] = r / d
    for a in range(m - 1, -1, -1):  # back substitution, in place: rp becomes lambda (0 on inactive rows)
        if act[a] and a + 1 < m:
            rp[a] -= cp[a] * rp[a + 1]
    for a in range(m):
        if act[a]:
            s = k * rp[a]
            i0 = nodes[a]
            i1 = nodes[a + 1]
            pos[i1, 0] += s * inv_mass[i1] * ux[a]
            pos[i1, 1] += s * inv_mass[i1] * uy[a]
            pos[i0, 0] -= s * inv_mass[i0] * ux[a]
            pos[i0, 1] -= s * inv_mass[i0] * uy[a]
    return True


@numba.njit(cache=True, inline="always")
def gap_value(pos, yaw, half, i, j, lo, hi):
    """Violation of ``lo <= gap(i, j) <= hi`` for the gap between the oriented footprints.

    ``gap`` is :func:`synth.geometry.rect_gap_s` (closest-point distance
    when apart, minus the SAT depth when overlapping). Returns ``(C, ux,
    uy)`` like :func:`distance_value`: ``u`` points from j to i and is
    ``grad_{p_i} C`` (``grad_{p_j} C = -u``) for translations.
    """
    g, nx, ny = rect_gap_s(pos[j, 0], pos[j, 1], yaw[j], half[j, 0], half[j, 1],
                           pos[i, 0], pos[i, 1], yaw[i], half[i, 0], half[i, 1])
    if g > hi:
        return g - hi, nx, ny
    if g < lo:
        return g - lo, nx, ny
    return 0.0, nx, ny


@numba.njit(cache=True, inline="always")
def project_gap(pos, yaw, half, inv_mass, i, j, lo, hi, anchor_j, k):
    """Eq. (6) with the footprint gap as C: move i and j along the closest-point direction."""
    c, ux, uy = gap_value(pos, yaw, half, i, j, lo, hi)
    wi = inv_mass[i]
    wj = 0.0 if anchor_j else inv_mass[j]
    if c == 0.0 or wi + wj <= 0.0:
        return c
    correct_pair(pos, i, j, wi, wj, k * c / (wi + wj), ux, uy)
    return c


@numba.njit(cache=True, inline="always")
def distance_row(pos, yaw, half, P, q):
    """Value of distance row ``q`` of ``P``: between footprints (gap) or centres, outside its range."""
    i = P.dist_idx[q, 0]
    j = P.dist_idx[q, 1]
    if P.dist_mode[q] == 1:
        c, ux, uy = gap_value(pos, yaw, half, i, j, P.dist_lim[q, 0], P.dist_lim[q, 1])
    else:
        c, ux, uy = distance_value(pos, i, j, P.dist_lim[q, 0], P.dist_lim[q, 1])
    return c


def distance_chains(dist_idx, dist_lim, dist_anchor, dist_mode, enabled=True):
    """Chains among the centre distances, for :func:`project_distance_chain`.

    A chain is a connected set of at least two centre-distance constraints
    (neither end anchored) forming a simple path: every particle in at most
    two of them, no cycle, no pair constrained twice. Branched or cyclic
    sets stay with the one-at-a-time projection, as everything does when
    ``enabled`` is False. Chains come in the order of their smallest
    particle, each walked from the smaller of its two ends.

    Returns the Problem fields ``(dist_chained, chain_ptr, chain_mem, chain_lim)``.
    """
    idx = np.ascontiguousarray(np.asarray(dist_idx, dtype=np.int64).reshape(-1, 2))
    lim = np.ascontiguousarray(np.asarray(dist_lim, dtype=np.float64).reshape(-1, 2))
    mode = np.ascontiguousarray(np.asarray(dist_mode, dtype=np.int64).reshape(-1))
    anchor = np.ascontiguousarray(np.asarray(dist_anchor, dtype=np.bool_).reshape(-1))
    return _distance_chains(idx, lim, anchor, mode, bool(enabled))


@numba.njit(cache=True)
def _distance_chains(idx, lim, anchor, mode, enabled):
    """:func:`distance_chains` on typed arrays: adjacency in CSR form, components by breadth-first search."""
    d = idx.shape[0]
    chained = np.zeros(d, dtype=np.bool_)
    nn = 0
    for q in range(d):
        nn = max(nn, idx[q, 0] + 1, idx[q, 1] + 1)
    ok = np.zeros(d, dtype=np.bool_)
    deg = np.zeros(nn + 1, dtype=np.int64)
    if enabled:
        for q in range(d):
            if mode[q] == 0 and not anchor[q] and idx[q, 0] != idx[q, 1]:
                ok[q] = True
                deg[idx[q, 0]] += 1
                deg[idx[q, 1]] += 1
    start = np.zeros(nn + 1, dtype=np.int64)  # CSR: the links of particle v are adj[start[v]:start[v + 1]]
    for v in range(nn):
        start[v + 1] = start[v] + deg[v]
    fill = start[:nn].copy()
    adj_v = np.empty(start[nn], dtype=np.int64)
    adj_q = np.empty(start[nn], dtype=np.int64)
    for q in range(d):
        if ok[q]:
            for e in range(2):
                v, u = idx[q, e], idx[q, 1 - e]
                adj_v[fill[v]] = u
                adj_q[fill[v]] = q
                fill[v] += 1
    seen = np.zeros(nn, dtype=np.bool_)
    comp = np.empty(nn, dtype=np.int64)
    ptr = np.zeros(nn + 1, dtype=np.int64)
    mem = np.empty(nn, dtype=np.int64)
    rows = np.empty(nn, dtype=np.int64)
    n_chains = 0
    n_mem = 0
    for s0 in range(nn):
        if deg[s0] == 0 or seen[s0]:
            continue
        # the component of s0 (its smallest particle: every smaller one with links is seen already)
        seen[s0] = True
        comp[0] = s0
        size = 1
        top = 0
        while top < size:
            v = comp[top]
            top += 1
            for e in range(start[v], start[v + 1]):
                u = adj_v[e]
                if not seen[u]:
                    seen[u] = True
                    comp[size] = u
                    size += 1
        links = 0
        ends = 0
        first_end = nn
        branched = False
        for a in range(size):
            v = comp[a]
            links += deg[v]
            if deg[v] == 1:
                ends += 1
                first_end = min(first_end, v)
            elif deg[v] > 2:
                branched = True
        links //= 2
        # connected with one link fewer than particles: a tree (no cycle, no pair twice); two ends and
        # no particle in three links: a path
        if links < 2 or links != size - 1 or ends != 2 or branched:
            continue
        v = first_end
        prev = -1
        while True:
            mem[n_mem] = v
            nxt = -1
            for e in range(start[v], start[v + 1]):
                if adj_v[e] != prev:
                    nxt = e
                    break
            if nxt < 0:
                rows[n_mem] = -1  # the chain's last particle: no link onwards
                n_mem += 1
                break
            rows[n_mem] = adj_q[nxt]
            chained[adj_q[nxt]] = True
            n_mem += 1
            prev = v
            v = adj_v[nxt]
        n_chains += 1
        ptr[n_chains] = n_mem
    chain_lim = np.zeros((n_mem, 2))
    for a in range(n_mem):
        if rows[a] >= 0:
            chain_lim[a, 0] = lim[rows[a], 0]
            chain_lim[a, 1] = lim[rows[a], 1]
    return chained, ptr[: n_chains + 1].copy(), mem[:n_mem].copy(), chain_lim


def rows(req, pt) -> tuple[dict, dict]:
    """Problem fields of the distance rows among the particles ``pt`` and the request behind each row.

    ``req`` is the solve's :class:`synth.problem.LayoutRequest`, ``pt`` the
    active :class:`synth.problem.Particles`. Rows of another weight are left
    out of chains (a chain is solved at one stiffness), as gap rows are.
    """
    local = pt.local
    dist = [c for c in req.cons["distance"] if c.a in local and c.b in local]
    dist_idx = np.array([(local[c.a], local[c.b]) for c in dist], dtype=np.int64).reshape(-1, 2)
    dist_lim = np.array([(c.min_m, c.max_m) for c in dist], dtype=np.float64).reshape(-1, 2)
    dist_anchor = np.array([c.anchor_b for c in dist], dtype=bool)
    dist_mode = np.array([int(c.between == "footprints") for c in dist], dtype=np.int64)
    dist_w = np.array([c.weight for c in dist], dtype=np.float64)
    chained, ch_ptr, ch_mem, ch_lim = distance_chains(dist_idx, dist_lim, dist_anchor,
                                                      np.where(dist_w == 1.0, dist_mode, 1),
                                                      enabled=req.config.distance_chains)
    fields = dict(dist_idx=dist_idx, dist_lim=dist_lim, dist_anchor=dist_anchor, dist_mode=dist_mode, dist_w=dist_w,
                  dist_chained=chained, chain_ptr=ch_ptr, chain_mem=ch_mem, chain_lim=ch_lim)
    return fields, {"distance": dist}


def counts(P) -> dict:
    """Number of constraints of this family's types in the problem ``P``."""
    return {"distance": P.dist_idx.shape[0]}
