"""Simulated-annealing Metropolis-Hastings baseline (Make It Home style) over the PBD energy.

The state and the energy are those of :mod:`synth.pbd` (eq. 1 through
:func:`synth.pbd.evaluate`), so both solvers are compared on one objective.
Each step proposes one move on one unit, a movable particle that is not a
member of a rigid group (moving a group particle carries its members and
whatever stands on them along):

- shift (probability 0.5): a Gaussian step of ``scale`` metres, shrinking
  with the temperature;
- rotate (0.3): a Gaussian turn of pi/4 radians, shrinking likewise, or
  with probability 0.3 a quarter turn;
- swap (0.2): two solid units exchange positions.

The move is accepted with the Metropolis rule ``min(1, exp(-dE / T))``; the
temperature falls linearly from ``t0`` to 0 over ``max_iters`` steps (the
paper's "linear, evenly-spaced schedule for about 20,000 iterations"), and
the run stops early when the best energy has improved by less than
``tol`` (0.1 %) over the last ``window`` (1,500) steps. The best state seen
is returned.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .borrow import borrowed
from .pbd import evaluate

__all__ = ["sa_units", "run_sa"]


def sa_units(P) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The movable units of a :class:`synth.pbd.Problem` and what each carries.

    Returns
    -------
    units : ndarray of shape (u,), int64
        Particles a move may pick: movable (inverse mass > 0) and not a member of a rigid group.
    sub_ptr : ndarray of shape (n + 1,), int64
    sub_mem : ndarray of shape (s,), int64
        CSR lists: ``sub_mem[sub_ptr[i]:sub_ptr[i + 1]]`` are particle ``i``
        and everything that moves with it (its group members, recursively,
        and what is stacked on them).
    """
    n = len(P.inv_mass)
    children: list[list[int]] = [[] for _ in range(n)]
    rigid_member = np.zeros(n, dtype=bool)
    for q, g in enumerate(P.rg_group):
        mem = P.rg_mem[P.rg_ptr[q]:P.rg_ptr[q + 1]]
        children[int(g)].extend(int(m) for m in mem)
        rigid_member[mem] = True
    for q, g in enumerate(P.cg_group):
        children[int(g)].extend(int(m) for m in P.cg_mem[P.cg_ptr[q]:P.cg_ptr[q + 1]])
    for b, t in P.stack_idx:
        children[int(b)].append(int(t))
    ptr = [0]
    mem: list[int] = []
    for i in range(n):
        seen, todo = [], [i]
        while todo:
            c = todo.pop()
            if c in seen:
                continue
            seen.append(c)
            todo.extend(children[c])
        mem.extend(seen)
        ptr.append(len(mem))
    units = np.flatnonzero((P.inv_mass > 0) & ~rigid_member).astype(np.int64)
    return units, np.array(ptr, dtype=np.int64), np.array(mem, dtype=np.int64)


@numba.njit(cache=True)
def run_sa(pos, yaw, z, P, units, sub_ptr, sub_mem, scale, t0, max_iters, window, tol, seed):
    """Anneal from ``(pos, yaw, z)``; returns ``(best_pos, best_yaw, best_energy, iterations, accepted)``.

    Parameters
    ----------
    pos, yaw, z : ndarray of shape (n, 2), (n,), (n,)
        Initial state (copied).
    P : synth.pbd.Problem
    units, sub_ptr, sub_mem
        From :func:`sa_units`.
    scale : float
        Shift step at the initial temperature, metres.
    t0 : float
        Initial temperature (energy units).
    max_iters, window : int
    tol : float
        Stop when the best energy improved by less than this fraction over ``window`` steps.
    seed : int
    """
    # the arrays the loop works on, lent to it as borrowed views (see synth.borrow), as in run_pbd;
    # ``work`` holds them until the loop has returned
    work = (pos.copy(), yaw.copy(), pos.copy(), yaw.copy(), np.full(window, np.inf), np.empty_like(pos),
            np.empty_like(yaw))
    best_e, it, accepted = _sa_loop(borrowed(work), borrowed(z), borrowed(P), borrowed(units), borrowed(sub_ptr),
                                    borrowed(sub_mem), scale, t0, max_iters, window, tol, seed)
    return work[2], work[3], best_e, it, accepted


@numba.njit(cache=True)
def _sa_loop(work, z, P, units, sub_ptr, sub_mem, scale, t0, max_iters, window, tol, seed):
    """The loop of :func:`run_sa` on its work arrays ``(pos, yaw, best_pos, best_yaw, hist, save_p, save_y)``
    (borrowed views; the state and the best state start as copies of the initial state); returns
    ``(best_energy, iterations, accepted)``."""
    pos, yaw, best_pos, best_yaw, hist, save_p, save_y = work
    np.random.seed(seed)
    nu = units.shape[0]
    e, sq, mx, cnt = evaluate(pos, yaw, z, P)
    best_e = e
    accepted = 0
    it = 0
    if nu == 0:
        return best_e, 0, 0
    for it in range(1, max_iters + 1):
        frac = 1.0 - (it - 1) / max_iters
        temp = t0 * frac
        save_p[:, :] = pos
        save_y[:] = yaw
        r = np.random.random()
        u = units[np.random.randint(nu)]
        a0 = sub_ptr[u]
        a1 = sub_ptr[u + 1]
        if r < 0.5:
            s = scale * (0.05 + 0.95 * frac)
            dx = np.random.normal() * s
            dy = np.random.normal() * s
            for a in range(a0, a1):
                pos[sub_mem[a], 0] += dx
                pos[sub_mem[a], 1] += dy
        elif r < 0.8:
            if np.random.random() < 0.3:
                d = 0.5 * math.pi * (1.0 if np.random.random() < 0.5 else -1.0)
            else:
                d = np.random.normal() * 0.25 * math.pi * (0.05 + 0.95 * frac)
            c = math.cos(d)
            sn = math.sin(d)
            cx = pos[u, 0]
            cy = pos[u, 1]
            for a in range(a0, a1):
                q = sub_mem[a]
                rx = pos[q, 0] - cx
                ry = pos[q, 1] - cy
                pos[q, 0] = cx + c * rx - sn * ry
                pos[q, 1] = cy + sn * rx + c * ry
                yaw[q] += d
        else:
            v = units[np.random.randint(nu)]
            if v != u:
                dx = pos[v, 0] - pos[u, 0]
                dy = pos[v, 1] - pos[u, 1]
                for a in range(a0, a1):
                    pos[sub_mem[a], 0] += dx
                    pos[sub_mem[a], 1] += dy
                for a in range(sub_ptr[v], sub_ptr[v + 1]):
                    pos[sub_mem[a], 0] -= dx
                    pos[sub_mem[a], 1] -= dy
        e_new, sq, mx, cnt = evaluate(pos, yaw, z, P)
        de = e_new - e
        if de <= 0.0 or (temp > 0.0 and np.random.random() < math.exp(-de / temp)):
            e = e_new
            accepted += 1
            if e < best_e:
                best_e = e
                best_pos[:, :] = pos
                best_yaw[:] = yaw
        else:
            pos[:, :] = save_p
            yaw[:] = save_y
        old = hist[it % window]
        hist[it % window] = best_e
        if it >= window and best_e > old * (1.0 - tol):
            break
        if best_e <= 1e-9:
            break
    return best_e, it, accepted
