"""The solve policy: independent starts, restarts after a failed exact check, and drops.

Each request is solved from ``starts`` random initial layouts; the valid
result of lowest energy wins (a valid start that meets every constraint to
``stop_residual`` ends the search). After a failed exact check the solve is
retried ``restarts`` times from fresh random poses; if it still fails, one
object is dropped among those with a violation: the one of lowest
``priority``, then with the most violations, then the one latest in
``items`` (the list order is read as the user's order of importance), and
what stands on it goes with it; the others are re-solved from where they
were. Before any solve, if the footprints' total area exceeds the free
floor area, objects are dropped in the order (lowest priority, latest in
list) until it does not.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .checker import AREA_TOL_M2, check_layout
from .families.collision import COLLIDE_OFF
from .pbd import evaluate, run_pbd, worst_residual
from .problem import Built, LayoutRequest, build_problem
from .report import conflict_reason
from .sa import run_sa, sa_units
from .warmstart import PoseSampler

__all__ = ["BestState", "Outcome", "SolvePolicy"]


@dataclass(frozen=True)
class BestState:
    """The lowest-energy layout so far that passed the exact check.

    ``pos (m, 2)``, ``yaw (m,)``, ``z (m,)`` (centres) of the particles
    ``part`` (request indices), its ``energy`` and the key of its exact
    check in the memo (kept while it is the best).
    """

    energy: float
    pos: np.ndarray
    yaw: np.ndarray
    z: np.ndarray
    part: np.ndarray
    check_key: tuple


@dataclass
class Outcome:
    """What the policy ended with: poses of every particle (NaN where unplaced), the ``active`` items,
    why each dropped one was dropped, iteration and solve counts, and the seconds in solvers and checks."""

    pos: np.ndarray
    yaw: np.ndarray
    zc: np.ndarray
    active: np.ndarray
    dropped_reason: dict = field(default_factory=dict)
    iterations: int = 0
    solves: int = 0
    t_solve: float = 0.0
    t_check: float = 0.0


class SolvePolicy:
    """Runs the starts, restarts and drops of one request (see the module docstring).

    The exact checks and the problems are memoised: the final report
    re-checks and re-evaluates the layout the loop accepted (same active set
    -> same problem; same poses -> same exact check).
    """

    def __init__(self, req: LayoutRequest, init=None):
        self.req = req
        self.cfg = req.config
        self.rng = np.random.default_rng(self.cfg.seed)
        self.sample = PoseSampler(req, self.rng, init, self.cfg.warm_start)
        self._built: dict = {}
        self._checked: dict = {}

    def problem(self, active) -> Built:
        """:func:`synth.problem.build_problem`, memoised for the last active set."""
        key = active.tobytes()
        if key not in self._built:
            self._built.clear()  # the final report asks for the last active set
            self._built[key] = build_problem(self.req, active)
        return self._built[key]

    def check(self, item_idx, p, y, zb, keep=None):
        """check_layout, memoised; entries other than ``keep`` (a key) and this one are forgotten."""
        p, y, zb = np.ascontiguousarray(p), np.ascontiguousarray(y), np.ascontiguousarray(zb)
        key = (np.asarray(item_idx, dtype=np.int64).tobytes(), p.tobytes(), y.tobytes(), zb.tobytes())
        if key not in self._checked:
            for k in [k for k in self._checked if k != keep]:
                del self._checked[k]
            self._checked[key] = check_layout(p, y, self.req.size[item_idx], self.req.container, self.req.fpolys,
                                              z_m=zb)
        return self._checked[key], key

    def _drop_too_large(self, active, reasons):
        """Drop objects (lowest priority, latest in list) while the footprints exceed the free floor's area."""
        req = self.req
        free_area = req.region.area
        ground = ~req.stacked
        for i in sorted(range(req.n), key=lambda i: (req.priority[i], -i)):
            if req.area[active & ground].sum() <= free_area:
                break
            if not ground[i]:
                continue
            active[i] = False
            reasons[req.ids[i]] = (f"total footprint {req.area[ground].sum():.2f} m^2 exceeds the free floor "
                                   f"area {free_area:.2f} m^2")

    def _solve(self, P, part, pos0, yaw0, z0):
        """One run of the configured solver from the given poses: ``(pos, yaw, z, energy, iterations)``."""
        cfg = self.cfg
        if cfg.solver == "pbd":
            return run_pbd(
                np.ascontiguousarray(pos0[part]), np.ascontiguousarray(yaw0[part]), np.ascontiguousarray(z0[part]),
                P, int(cfg.max_iters), int(cfg.patience), float(cfg.rel_tol), float(cfg.stop_residual),
                float(cfg.abs_tol), int(cfg.energy_every), int(cfg.polish_iters), float(cfg.chebyshev_rho),
                int(cfg.chebyshev_delay),
            )
        units, sub_ptr, sub_mem = sa_units(P)
        x0, y0, x1, y1 = self.req.solver_region.bounds
        z_in = np.ascontiguousarray(z0[part])
        e0 = evaluate(np.ascontiguousarray(pos0[part]), np.ascontiguousarray(yaw0[part]), z_in, P)[0]
        bp, by, e_run, it_count, _ = run_sa(
            np.ascontiguousarray(pos0[part]), np.ascontiguousarray(yaw0[part]), z_in, P, units, sub_ptr,
            sub_mem, 0.1 * math.hypot(x1 - x0, y1 - y0), 0.05 * float(e0) + 1e-3, int(cfg.sa_iters),
            int(cfg.sa_window), float(cfg.sa_tol), int(self.rng.integers(2**31 - 1)),
        )
        return bp, by, z_in, e_run, it_count

    def _violations(self, chk):
        """Violations per object of an exact check; with collisions off only the floor counts (Theater-2)."""
        if COLLIDE_OFF == self.req.collide:
            return ((chk["outside_m2"] > AREA_TOL_M2) + (chk["forbidden_m2"] > AREA_TOL_M2)).astype(np.int64)
        return chk["violations"]

    def _settled(self, P, best: BestState) -> bool:
        """Whether the best state meets every constraint to ``stop_residual`` (later starts cannot win)."""
        evaluated = evaluate(np.ascontiguousarray(best.pos), np.ascontiguousarray(best.yaw),
                             np.ascontiguousarray(best.z), P)
        return worst_residual(evaluated[2], P.weights) <= self.cfg.stop_residual

    def _drop(self, out: Outcome, chk, viol, part):
        """Drop one object with a violation (lowest priority, most violations, latest), and what stands on it."""
        req = self.req
        ids, below, active = req.ids, req.below, out.active
        cand = np.flatnonzero(viol > 0)
        drop_local = min(cand, key=lambda c: (req.priority[part[c]], -viol[c], -part[c]))
        d = int(part[drop_local])
        active[d] = False
        for t in below:  # what stood on it goes with it
            cur = t
            while cur in below and active[req.groups.index[t]]:
                cur = below[cur]
                if cur == ids[d]:
                    active[req.groups.index[t]] = False
                    out.dropped_reason[t] = f"stands on {ids[d]!r}, which was dropped"
        out.dropped_reason[ids[d]] = conflict_reason(chk, drop_local, part, ids, req.n, out.solves)

    def run(self) -> Outcome:
        """Solve until a start passes the exact check (and no later start may win), dropping objects as needed."""
        req, cfg = self.req, self.cfg
        N = req.n + len(req.groups.groups)
        out = Outcome(np.full((N, 2), np.nan), np.full(N, np.nan), np.full(N, np.nan), np.ones(req.n, dtype=bool))
        self._drop_too_large(out.active, out.dropped_reason)
        pos0, yaw0, z0 = self.sample()
        tries_left = int(cfg.restarts)
        starts_left = cfg.starts_for(req.n) - 1
        best = None
        while out.active.any():
            built = self.problem(out.active)
            P, part = built.P, built.part
            t_loop = time.perf_counter()
            bp, by, bz, e_run, it_count = self._solve(P, part, pos0, yaw0, z0)
            t_check_start = time.perf_counter()
            out.t_solve += t_check_start - t_loop
            out.iterations += int(it_count)
            out.solves += 1
            ni = int(P.solid.sum())
            chk, chk_key = self.check(part[:ni], bp[:ni], by[:ni], bz[:ni] - 0.5 * req.height[part[:ni]],
                                      keep=None if best is None else best.check_key)
            out.t_check += time.perf_counter() - t_check_start
            viol = self._violations(chk)
            if not viol.any() and (best is None or e_run < best.energy):
                best = BestState(e_run, bp, by, bz, part, chk_key)
                if cfg.stop_residual > 0.0 and starts_left > 0 and self._settled(P, best):
                    starts_left = 0
            if best is not None:
                if starts_left > 0:  # more independent starts, keep the lowest energy
                    starts_left -= 1
                    pos0, yaw0, z0 = self.sample()
                    continue
                out.pos[best.part], out.yaw[best.part], out.zc[best.part] = best.pos, best.yaw, best.z
                break
            if tries_left > 0:
                tries_left -= 1
                pos0, yaw0, z0 = self.sample()
                continue
            if cfg.on_failure == "report":
                out.pos[part], out.yaw[part], out.zc[part] = bp, by, bz
                req.warnings.append(f"hard constraints still violated after {out.solves} solve(s); kept as is "
                                    "(on_failure='report')")
                break
            self._drop(out, chk, viol, part)
            # warm start the rest from this solve
            pos0, yaw0, z0 = pos0.copy(), yaw0.copy(), z0.copy()
            pos0[part], yaw0[part], z0[part] = bp, by, bz
            tries_left = int(cfg.restarts)
            starts_left = 0
        return out
