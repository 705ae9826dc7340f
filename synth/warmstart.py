"""Initial poses: uniform samples on the floor, warm-started towards heat points and focal-point rings."""

from __future__ import annotations

import math

import numpy as np
import shapely

from .families.facing import FocalPoint
from .families.group import RigidGroup, curve_of
from .families.mass_centre import HeatPoint

__all__ = ["PoseSampler", "sample_in", "warm_start", "ring_runs", "spread"]

def sample_in(region, rng, k) -> np.ndarray:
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


def ring_runs(ok) -> list[tuple[int, int]]:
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


def spread(m: int, lengths) -> list[int]:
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


def warm_start(p, y, index, free, pinned, heats, focals, region, rng, half=None):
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
        runs = ring_runs(ok)
        phase = rng.uniform(0.0, 1.0)
        slot = np.concatenate([(a0 + ((np.arange(k) + 0.5 * phase + 0.25) * (run / k)).astype(int)) % n_ang
                               for (a0, run), k in zip(runs, spread(len(ms), [r for _, r in runs])) if k])
        a = ang[slot].tolist()
        q = f + c.distance_m * np.array([[math.cos(t), math.sin(t)] for t in a]).reshape(-1, 2)
        p[mi] = q
        # the front (+y turned by yaw) points at the focus
        y[mi] = [math.atan2(-(f[0] - qx), f[1] - qy) for qx, qy in q.tolist()]
        done.update(ms)


class PoseSampler:
    """Fresh initial poses ``(pos (N, 2), yaw (N,), z (N,))`` of every particle of a request, one draw per call.

    Positions are uniform on the solver's floor, yaws uniform; then the
    given ``init`` poses or, with ``warm``, :func:`warm_start`; groups put
    their members at their offsets (outer groups first), pinned items take
    their pins and stacked ones stand on what is below them (z of centres).
    """

    def __init__(self, req, rng, init, warm):
        self.req, self.rng, self.init, self.warm = req, rng, init, warm
        gb = req.groups
        self.pinned_ids = {it.id for it in req.items if it.pinned is not None}
        free_top = {it.id for it in req.items
                    if it.pinned is None and it.id not in gb.parent and it.id not in req.below}
        self.free_top = free_top | {g.id for g in gb.groups if g.id not in gb.parent}
        self.heat_init = [c for c in req.constraints if isinstance(c, HeatPoint) and c.relative_to is None]
        self.focal_init = [c for c in req.constraints if isinstance(c, FocalPoint)]

    def __call__(self):
        req, rng, init = self.req, self.rng, self.init
        gb, n = req.groups, req.n
        N = n + len(gb.groups)
        p = sample_in(req.solver_region, rng, N)
        y = rng.uniform(0.0, 2.0 * np.pi, N)
        if init is not None:
            p[:n] = np.asarray(init[0], dtype=np.float64).reshape(n, 2)
            y[:n] = np.asarray(init[1], dtype=np.float64).reshape(n)
        elif self.warm:
            warm_start(p, y, gb.index, self.free_top, self.pinned_ids, self.heat_init, self.focal_init,
                       req.solver_region, rng, 0.5 * req.size[:, :2])
        self._place_groups(p, y)
        for i, it in enumerate(req.items):
            if it.pinned is not None:
                p[i] = it.pinned[:2]
                y[i] = it.pinned[2]
        zc = 0.5 * np.concatenate([req.height, np.zeros(len(gb.groups))])
        for t in sorted(req.below, key=lambda t: req.stack_depth[t]):
            i, b = gb.index[t], gb.index[req.below[t]]
            zc[i] = zc[b] + 0.5 * (req.height[b] + req.height[i])
            p[i] = p[b]
        return p, y, zc

    def _place_groups(self, p, y):
        """Members of each group at their offsets (rigid) or spread along its curve, outer groups first."""
        gb, n, init = self.req.groups, self.req.n, self.init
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
                kind, par = curve_of(g)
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
