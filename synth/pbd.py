"""The position-based dynamics loop (Weiss et al., Algorithm 1), in numba.

One iteration reads as three verbs: update the stiffnesses; project the
standing constraints (wall distance and orientation, pairwise distance,
facing, visual balance); generate the pair constraints (spatial-grid broad
phase) and project accessibility and collision (SAT narrow phase) on them;
finally project containment, the constraint that must hold at the end.
Projections are Gauss-Seidel: each sees the previous one's result; the
order of pairs alternates between forward and backward sweeps (the paper's
interleaving). A chain of centre distances (chairs spaced one after
another) is projected as one block: its violated links linearised together
and solved exactly (a tridiagonal system), which a chain of ``m`` links
projected link by link approaches only in about ``m**2`` sweeps.

The problem (everything but the pose) travels as one :class:`Problem`
namedtuple of flat arrays (numba reads its fields by name); see
:data:`PROBLEM_FIELDS` for the shape and meaning of each.

Collision constraints may be projected in a batch instead (``jacobi``):
the corrections of all pairs are summed per object and applied averaged,
scaled by 1.2 (Macklin et al.), as the paper's batch mode.

The energy of eq. (1), ``E = sqrt(sum_j gamma_j C_j^2)``, is evaluated on
the state before each iteration (or every ``energy_every``-th: the
evaluation costs about as much as the projections); the best state
evaluated is returned (one that meets the hard constraints beats any that
does not, then lower energy wins), and the loop ends when the best has not improved for ``patience``
iterations (the paper's rule; "improved" means by more than ``rel_tol``
of the best energy ``patience`` iterations earlier plus ``abs_tol``), or
the energy is below 1e-9, or the hard constraints hold and every residual
is below ``stop_residual``, or after ``max_iters`` iterations.

One broad phase (uniform grid, sorted by cell) runs per iteration, on the
state before it; the energy and the pair projections share its pairs.

The sweeps may be accelerated (``cheby_rho``): after a warm-up each sweep's
result is over-relaxed against the state two sweeps back, with Chebyshev
weights (Wang 2015, as for position-based dynamics there). It shortens
the slow modes of the Gauss-Seidel sweeps (corrections that travel along
chains of coupled constraints, crowds settling); a tail drawn out by the
decreasing stiffnesses, whose every correction shrinks, gains little.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numba
import numpy as np

from .borrow import borrowed
from .broadphase import candidate_pairs, grid_pairs, typical_radius
from .families import modules
from .families.registry import (
    CONSTRAINT_TYPES,
    MODE_DECREASE,
    MODE_INCREASE,
    T_ACCESSIBILITY,
    T_BALANCE,
    T_COLLISION,
    T_CONTAINMENT,
    T_DISTANCE,
    T_GROUP,
    T_HEAT,
    T_LANE,
    T_ORIENTATION,
    T_STACKING,
    T_SYMMETRY,
    T_WALL_DISTANCE,
    T_WALL_ORIENTATION,
    stiffness,
)
from .families.accessibility import accessibility_value, project_accessibility
from .families.base import correct_pair, weighted_stiffness
from .families.collision import (COLLIDE_OBB, COLLIDE_OFF, COLLIDE_SPHERE, collision_value, project_collision,
                                 project_sphere_collision, project_wall_collision, sphere_collision_value)
from .families.containment import containment_probes, deep_inside, project_containment_probes
from .families.distance import distance_row, project_distance, project_distance_chain, project_gap
from .families.facing import facing_value, project_facing
from .families.group import curve_values, project_curve, project_rigid, rigid_residual
from .families.lane import lane_value_cs, origin_trig, project_lane_cs
from .families.mass_centre import mass_centre_value, project_mass_centre
from .families.stack import project_stack, stack_value, stack_yaw_value
from .families.visibility import T_VISIBLE, project_visible, visible_row
from .families.wall import nearest_wall, parallel_value, project_parallel, project_wall, wall_values

__all__ = ["evaluate", "evaluate_pairs", "row_values", "project_all_pairs", "run_pbd", "worst_residual", "N_TYPES",
           "Problem", "PROBLEM_FIELDS", "COLLIDE_OBB", "COLLIDE_SPHERE", "COLLIDE_OFF"]

N_TYPES = len(CONSTRAINT_TYPES)

#: Fields of every object (particle) of a :class:`Problem`. n particles: objects, then group particles.
PARTICLE_FIELDS = (
    ("half", "(n, 2) float64: half width, half depth (0 for group particles)"),
    ("height", "(n,) float64: heights, metres"),
    ("inv_mass", "(n,) float64: inverse masses, 0 = pinned"),
    ("z_inv", "(n,) float64: inverse mass of the vertical coordinate (0 = stands on the floor)"),
    ("solid", "(n,) bool: has a footprint (False for group particles)"),
    ("clear", "(n, 4) float64: clearance depths back, left, front, right"),
    ("against", "(n,) bool: back against the nearest wall"),
    ("parallel", "(n,) bool: edges parallel to the nearest wall"),
    ("wall_gap", "(n, 2) float64: range (lo, hi) of the back's gap to the wall; hi <= lo: equality at lo"),
)

#: Fields of the solver's settings, after the families' rows.
SETTINGS_FIELDS = (
    ("weights", "(T,) float64: energy weights"),
    ("k0", "(T,) float64"),
    ("m_rate", "(T,) float64"),
    ("mode", "(T,) int64: stiffness schedules"),
    ("radius", "(n,) float64: broad-phase radius (footprint, clearance, margin)"),
    ("sphere_r", "(n,) float64: bounding-circle radius of the footprint (sphere collisions)"),
    ("collide", "int: 0 oriented footprints (SAT), 1 bounding circles (eq. 15), 2 off"),
    ("jacobi", "bool: batch (Jacobi, x1.2) collision projection instead of Gauss-Seidel"),
    ("margin", "float: gap the projections aim for"),
)


#: Fields of :class:`Problem`: (name, what it holds).
#: The families' fields come from the modules of :data:`synth.families.registry.TABLE`, in its order.
PROBLEM_FIELDS = PARTICLE_FIELDS + tuple(f for mod in modules() for f in getattr(mod, "FIELDS", ())) + SETTINGS_FIELDS


Problem = namedtuple("Problem", [f for f, _ in PROBLEM_FIELDS])
Problem.__doc__ = "The layout problem as flat arrays; fields: " + "; ".join(f"``{a}`` {b}" for a, b in PROBLEM_FIELDS)


@numba.njit(cache=True)
def _add(sq, mx, cnt, t, c):
    a = abs(c)
    sq[t] += c * c
    if a > mx[t]:
        mx[t] = a
    if a > 1e-6:
        cnt[t] += 1


@numba.njit(cache=True, inline="always")
def _acc(s, m, k, c):
    """:func:`_add` on scalars: ``(s + c^2, max(m, |c|), k + (|c| > 1e-6))``, the same floats."""
    a = abs(c)
    return s + c * c, (a if a > m else m), (k + 1 if a > 1e-6 else k)


@numba.njit(cache=True)
def _asks_clearance(clear, i):
    return clear[i, 0] > 0.0 or clear[i, 1] > 0.0 or clear[i, 2] > 0.0 or clear[i, 3] > 0.0


@numba.njit(cache=True)
def _vertical_overlap(z, height, i, j):
    return abs(z[i] - z[j]) < 0.5 * (height[i] + height[j]) - 1e-9


@numba.njit(cache=True)
def evaluate(pos, yaw, z, P):
    """Energy (eq. 1) of a state and its per-type residuals; see :func:`evaluate_pairs`."""
    return evaluate_pairs(pos, yaw, z, P, candidate_pairs(pos, P.radius))


@numba.njit(cache=True)
def evaluate_pairs(pos, yaw, z, P, pairs):
    """Energy (eq. 1) of a state and its per-type residuals, given the broad phase's ``pairs``.

    ``pairs`` (p, 2) int64 must hold every pair whose bounding circles
    (``P.radius``) overlap in this state (a superset is fine).

    Collision and containment are measured on the footprints themselves
    (no margin), so a valid layout has zero residual there; the wall
    distance targets a gap of ``margin`` (where containment puts the back).
    Collisions count only between solid objects whose vertical extents
    overlap, and not at all with ``P.collide == COLLIDE_OFF``.

    Returns
    -------
    energy : float
    sq : ndarray of shape (N_TYPES,), float64
        Sum of squared constraint values per type.
    mx : ndarray of shape (N_TYPES,), float64
        Largest absolute constraint value per type.
    cnt : ndarray of shape (N_TYPES,), int64
        Number of constraints per type whose value exceeds 1e-6.
    """
    n = pos.shape[0]
    sq = np.zeros(N_TYPES)
    mx = np.zeros(N_TYPES)
    cnt = np.zeros(N_TYPES, dtype=np.int64)
    extra = np.zeros(N_TYPES)  # (w - 1) C^2 of the rows whose weight is not 1: energy only, not the residuals
    half = P.half
    # each loop sums into local scalars, stored once after it (summing into the arrays row by row
    # cost more than the rows' values on the theatres); the sums run in the same order either way
    s_c, m_c, k_c = sq[T_COLLISION], mx[T_COLLISION], cnt[T_COLLISION]
    s_a, m_a, k_a = sq[T_ACCESSIBILITY], mx[T_ACCESSIBILITY], cnt[T_ACCESSIBILITY]
    for p in range(pairs.shape[0]):
        i = pairs[p, 0]
        j = pairs[p, 1]
        if not (P.solid[i] and P.solid[j]) or not _vertical_overlap(z, P.height, i, j):
            continue
        if P.collide != COLLIDE_OFF:
            c, nx_, ny_ = collision_value(pos, yaw, half, i, j, 0.0)
            if c > 0.0:
                s_c, m_c, k_c = _acc(s_c, m_c, k_c, c)
        if not (_asks_clearance(P.clear, i) or _asks_clearance(P.clear, j)):
            continue  # no clearance box on either: nothing to measure
        for a in range(2):
            jj = j if a == 0 else i
            ii = i if a == 0 else j
            for f in range(4):
                if P.clear[jj, f] <= 0.0:
                    continue  # no clearance on this face: value 0 (as accessibility_value says), not counted
                c, nx_, ny_ = accessibility_value(pos, yaw, half, P.clear, jj, ii, f)
                if c > 0.0:
                    s_a, m_a, k_a = _acc(s_a, m_a, k_a, c)
    sq[T_COLLISION], mx[T_COLLISION], cnt[T_COLLISION] = s_c, m_c, k_c
    sq[T_ACCESSIBILITY], mx[T_ACCESSIBILITY], cnt[T_ACCESSIBILITY] = s_a, m_a, k_a
    walls = P.walls
    s_k, m_k, k_k = sq[T_CONTAINMENT], mx[T_CONTAINMENT], cnt[T_CONTAINMENT]
    s_d, m_d, k_d = sq[T_WALL_DISTANCE], mx[T_WALL_DISTANCE], cnt[T_WALL_DISTANCE]
    s_o, m_o, k_o = sq[T_WALL_ORIENTATION], mx[T_WALL_ORIENTATION], cnt[T_WALL_ORIENTATION]
    for i in range(n):
        if not P.solid[i]:
            continue
        if not deep_inside(pos, half, i, P.segs, 0.0):  # as in project_all_pairs
            c_sq, c_mx = containment_probes(pos, yaw, half, i, P.segs, P.reflex, 0.0)
            s_k += c_sq
            m_k = max(m_k, c_mx)
            k_k += c_mx > 1e-6
        if P.against[i] and walls.shape[0] > 0:
            w = nearest_wall(pos[i], walls, 2.0 * half[i, 0])
            cd, ce, cy = wall_values(pos, yaw, half, i, walls, P.wall_n, w, P.wall_gap[i, 0], P.wall_gap[i, 1])
            s_d, m_d, k_d = _acc(s_d, m_d, k_d, cd)
            s_d, m_d, k_d = _acc(s_d, m_d, k_d, ce)
            s_o, m_o, k_o = _acc(s_o, m_o, k_o, cy)
        elif P.parallel[i] and walls.shape[0] > 0:
            w = nearest_wall(pos[i], walls, 0.0)
            s_o, m_o, k_o = _acc(s_o, m_o, k_o, parallel_value(yaw, i, P.wall_n, w))
    sq[T_CONTAINMENT], mx[T_CONTAINMENT], cnt[T_CONTAINMENT] = s_k, m_k, k_k
    sq[T_WALL_DISTANCE], mx[T_WALL_DISTANCE], cnt[T_WALL_DISTANCE] = s_d, m_d, k_d
    sq[T_WALL_ORIENTATION], mx[T_WALL_ORIENTATION], cnt[T_WALL_ORIENTATION] = s_o, m_o, k_o
    s_, m_, k_, x_ = sq[T_DISTANCE], mx[T_DISTANCE], cnt[T_DISTANCE], extra[T_DISTANCE]
    for q in range(P.dist_idx.shape[0]):
        c = distance_row(pos, yaw, half, P, q)
        s_, m_, k_ = _acc(s_, m_, k_, c)
        x_ += (P.dist_w[q] - 1.0) * c * c
    sq[T_DISTANCE], mx[T_DISTANCE], cnt[T_DISTANCE], extra[T_DISTANCE] = s_, m_, k_, x_
    s_, m_, k_, x_ = sq[T_ORIENTATION], mx[T_ORIENTATION], cnt[T_ORIENTATION], extra[T_ORIENTATION]
    for q in range(P.face_idx.shape[0]):
        c = facing_value(pos, yaw, P.face_idx[q, 0], P.face_idx[q, 1], P.face_tol[q])
        s_, m_, k_ = _acc(s_, m_, k_, c)
        x_ += (P.face_w[q] - 1.0) * c * c
    sq[T_ORIENTATION], mx[T_ORIENTATION], cnt[T_ORIENTATION], extra[T_ORIENTATION] = s_, m_, k_, x_
    s_, m_, k_, x_ = sq[T_LANE], mx[T_LANE], cnt[T_LANE], extra[T_LANE]
    lj, cj, sj = -1, 1.0, 0.0
    for q in range(P.lane_idx.shape[0]):
        lj, cj, sj = origin_trig(yaw, P.lane_idx[q, 1], lj, cj, sj)
        c, ux, uy = lane_value_cs(pos, yaw, cj, sj, half, P.lane_idx[q, 0], lj, P.lane_par[q, 0],
                                  P.lane_par[q, 1], P.lane_par[q, 2], P.lane_par[q, 3])
        s_, m_, k_ = _acc(s_, m_, k_, c)
        x_ += (P.lane_w[q] - 1.0) * c * c
    sq[T_LANE], mx[T_LANE], cnt[T_LANE], extra[T_LANE] = s_, m_, k_, x_
    for q in range(P.mc_kind.shape[0]):
        a0 = P.mc_ptr[q]
        a1 = P.mc_ptr[q + 1]
        c, ex, ey = mass_centre_value(pos, yaw, P.mc_mem[a0:a1], P.mc_wt[a0:a1], P.mc_kind[q], P.mc_par[q, 0],
                                      P.mc_par[q, 1], P.mc_ref[q])
        _add(sq, mx, cnt, P.mc_type[q], c)
        extra[P.mc_type[q]] += (P.mc_w[q] - 1.0) * c * c
    for q in range(P.stack_idx.shape[0]):
        cz, cx, cy = stack_value(pos, z, P.height, P.stack_idx[q, 0], P.stack_idx[q, 1])
        _add(sq, mx, cnt, T_STACKING, cz)
        _add(sq, mx, cnt, T_STACKING, cx)
        _add(sq, mx, cnt, T_STACKING, cy)
        _add(sq, mx, cnt, T_STACKING, stack_yaw_value(yaw, P.stack_idx[q, 0], P.stack_idx[q, 1]))
    for q in range(P.rg_group.shape[0]):
        a0 = P.rg_ptr[q]
        a1 = P.rg_ptr[q + 1]
        err = rigid_residual(pos, yaw, P.inv_mass, P.rg_group[q], P.rg_mem[a0:a1], P.rg_local[a0:a1])
        sq[T_GROUP] += err
        mx[T_GROUP] = max(mx[T_GROUP], math.sqrt(err))
        cnt[T_GROUP] += err > 1e-12
    for q in range(P.cg_group.shape[0]):
        a0 = P.cg_ptr[q]
        a1 = P.cg_ptr[q + 1]
        c_sq, c_mx = curve_values(pos, yaw, P.cg_group[q], P.cg_kind[q], P.cg_par[q], P.cg_mem[a0:a1],
                                  P.cg_tol[q], P.cg_gap[q])
        sq[T_GROUP] += c_sq
        mx[T_GROUP] = max(mx[T_GROUP], c_mx)
        cnt[T_GROUP] += c_mx > 1e-6
    s_, m_, k_, x_ = sq[T_VISIBLE], mx[T_VISIBLE], cnt[T_VISIBLE], extra[T_VISIBLE]
    for q in range(P.vis_idx.shape[0]):
        c = visible_row(pos, yaw, z, P, q)
        s_, m_, k_ = _acc(s_, m_, k_, c)
        x_ += (P.vis_w[q] - 1.0) * c * c
    sq[T_VISIBLE], mx[T_VISIBLE], cnt[T_VISIBLE], extra[T_VISIBLE] = s_, m_, k_, x_
    e = 0.0
    for t in range(N_TYPES):
        e += P.weights[t] * (sq[t] + extra[t])
    return math.sqrt(e), sq, mx, cnt


@numba.njit(cache=True)
def row_values(pos, yaw, z, P):
    """Each soft constraint row's absolute value in a state, for the report's per-constraint residuals.

    Returns ``(dist, face, lane, mc, stack, stack_yaw, vis)``, one value per row of
    ``P.dist_idx``, ``P.face_idx``, ``P.lane_idx``, the mass-centre rows
    (``P.mc_kind``: heat point, symmetry, balance), ``P.stack_idx`` (twice) and ``P.vis_idx``: the
    distance outside its range or the lane intrusion (metres), the facing
    angle beyond its tolerance (radians), the mass centre's distance from its target (metres,
    ``sqrt(2 C)`` of eq. 9's ``C = |e|^2 / 2``), the largest of a stack's
    three offsets (metres), how far it is turned from square on the one
    below (radians) and how far an occluder must move out of a target's
    sight wedge (metres). :func:`evaluate_pairs` sums the same values.
    """
    half = P.half
    nd = P.dist_idx.shape[0]
    dist = np.zeros(nd)
    for q in range(nd):
        dist[q] = abs(distance_row(pos, yaw, half, P, q))
    nf = P.face_idx.shape[0]
    face = np.zeros(nf)
    for q in range(nf):
        face[q] = abs(facing_value(pos, yaw, P.face_idx[q, 0], P.face_idx[q, 1], P.face_tol[q]))
    nl = P.lane_idx.shape[0]
    lane = np.zeros(nl)
    lj, cj, sj = -1, 1.0, 0.0
    for q in range(nl):
        lj, cj, sj = origin_trig(yaw, P.lane_idx[q, 1], lj, cj, sj)
        c, ux, uy = lane_value_cs(pos, yaw, cj, sj, half, P.lane_idx[q, 0], lj, P.lane_par[q, 0],
                                  P.lane_par[q, 1], P.lane_par[q, 2], P.lane_par[q, 3])
        lane[q] = abs(c)
    nm = P.mc_kind.shape[0]
    mc = np.zeros(nm)
    for q in range(nm):
        a0 = P.mc_ptr[q]
        a1 = P.mc_ptr[q + 1]
        c, ex, ey = mass_centre_value(pos, yaw, P.mc_mem[a0:a1], P.mc_wt[a0:a1], P.mc_kind[q], P.mc_par[q, 0],
                                      P.mc_par[q, 1], P.mc_ref[q])
        mc[q] = math.sqrt(2.0 * abs(c))
    ns = P.stack_idx.shape[0]
    stack = np.zeros(ns)
    stack_yaw = np.zeros(ns)
    for q in range(ns):
        cz, cx, cy = stack_value(pos, z, P.height, P.stack_idx[q, 0], P.stack_idx[q, 1])
        stack[q] = max(abs(cz), abs(cx), abs(cy))
        stack_yaw[q] = abs(stack_yaw_value(yaw, P.stack_idx[q, 0], P.stack_idx[q, 1]))
    nv = P.vis_idx.shape[0]
    vis = np.zeros(nv)
    for q in range(nv):
        vis[q] = visible_row(pos, yaw, z, P, q)
    return dist, face, lane, mc, stack, stack_yaw, vis


@numba.njit(cache=True, inline="always")
def _project_pairs(pos, yaw, z, P, kk, wall_of, forward, dp, dcnt, pairs, has_clear):
    half = P.half
    npairs = pairs.shape[0]
    for t in range(npairs):
        p = t if forward else npairs - 1 - t
        i = pairs[p, 0]
        j = pairs[p, 1]
        if not (has_clear[i] or has_clear[j]):
            continue
        if not (P.solid[i] and P.solid[j]) or not _vertical_overlap(z, P.height, i, j):
            continue
        for f in range(4):
            # a face with no clearance has nothing to project: tested here, the call (and its
            # arguments' reference counting) is skipped for it
            if P.clear[j, f] > 0.0:
                project_accessibility(pos, yaw, half, P.clear, P.inv_mass, j, i, f, kk[T_ACCESSIBILITY])
            if P.clear[i, f] > 0.0:
                project_accessibility(pos, yaw, half, P.clear, P.inv_mass, i, j, f, kk[T_ACCESSIBILITY])
    if P.collide == COLLIDE_OFF:
        return
    if P.jacobi:
        dp[:, :] = 0.0
        dcnt[:] = 0.0
    for t in range(npairs):
        p = t if forward else npairs - 1 - t
        i = pairs[p, 0]
        j = pairs[p, 1]
        if not (P.solid[i] and P.solid[j]) or not _vertical_overlap(z, P.height, i, j):
            continue
        if P.jacobi:
            # batch: measure on the state at the start of the sweep, apply averaged
            wsum = P.inv_mass[i] + P.inv_mass[j]
            if wsum <= 0.0:
                continue
            if P.collide == COLLIDE_SPHERE:
                c, ux, uy = sphere_collision_value(pos, P.sphere_r, i, j)
                c = -c
                nx, ny = -ux, -uy
            else:
                c, nx, ny = collision_value(pos, yaw, half, i, j, P.margin)
            if c <= 0.0:
                continue
            correct_pair(dp, i, j, P.inv_mass[i], P.inv_mass[j], kk[T_COLLISION] * c / wsum, nx, ny)
            dcnt[i] += 1.0
            dcnt[j] += 1.0
        elif P.collide == COLLIDE_SPHERE:
            project_sphere_collision(pos, P.sphere_r, P.inv_mass, i, j, kk[T_COLLISION])
        elif wall_of[i] >= 0 and wall_of[i] == wall_of[j]:
            project_wall_collision(pos, yaw, half, P.inv_mass, i, j, P.walls, wall_of[i], kk[T_COLLISION], P.margin)
        else:
            project_collision(pos, yaw, half, P.inv_mass, i, j, kk[T_COLLISION], P.margin)
    if P.jacobi:
        for i in range(pos.shape[0]):
            if dcnt[i] > 0.0:
                pos[i, 0] += 1.2 * dp[i, 0] / dcnt[i]
                pos[i, 1] += 1.2 * dp[i, 1] / dcnt[i]


@numba.njit(cache=True, inline="always")
def project_rigid_groups(pos, yaw, P, k):
    """Project every rigid group of ``P`` with stiffness ``k``, inner groups first (the builder's order)."""
    for q in range(P.rg_group.shape[0]):
        a0 = P.rg_ptr[q]
        a1 = P.rg_ptr[q + 1]
        project_rigid(pos, yaw, P.inv_mass, P.rg_group[q], P.rg_mem[a0:a1], P.rg_local[a0:a1], k, P.solid)


@numba.njit(cache=True)
def _has_clearance(clear):
    """(n,) bool: the object asks for clearance on at least one face."""
    n = clear.shape[0]
    out = np.empty(n, dtype=np.bool_)
    for i in range(n):
        out[i] = _asks_clearance(clear, i)
    return out


@numba.njit(cache=True)
def project_all_pairs(pos, yaw, z, P, kk, l, wall_of, dp, dcnt, pairs, has_clear=None):
    """One iteration of constraint projections (Algorithm 1, lines 6-9), in place.

    ``pairs`` (p, 2) int64 are the broad phase's candidates for the pair
    constraints (built once per iteration, before the standing projections,
    with a skin so that what those move is still covered). ``has_clear``
    (n,) bool, which objects ask for clearance, is computed from ``P`` when
    not given (:func:`run_pbd` computes it once per solve).

    Order: wall distance and orientation, pairwise distance (each chain of
    centre distances as one system, see :func:`distance_chains`), orientation,
    traffic lanes, heat point / symmetry / balance, stacking, curve groups,
    visibility, then the regenerated pair constraints (accessibility, collision), the
    layout boundaries and finally rigid groups. Odd iterations sweep each
    list forwards, even ones backwards (interleaving).
    """
    n = pos.shape[0]
    half = P.half
    forward = l % 2 == 1
    walls = P.walls
    if walls.shape[0] > 0:
        for t in range(n):
            i = t if forward else n - 1 - t
            wall_of[i] = -1
            if not P.solid[i]:
                continue
            if P.against[i]:
                w = nearest_wall(pos[i], walls, 2.0 * half[i, 0])
                wall_of[i] = w
                project_wall(pos, yaw, half, P.inv_mass, i, walls, P.wall_n, w, kk[T_WALL_DISTANCE],
                             kk[T_WALL_ORIENTATION], P.wall_gap[i, 0], P.wall_gap[i, 1])
            elif P.parallel[i]:
                w = nearest_wall(pos[i], walls, 0.0)
                project_parallel(yaw, P.inv_mass, i, P.wall_n, w, kk[T_WALL_ORIENTATION])
    nd = P.dist_idx.shape[0]
    for t in range(nd):
        q = t if forward else nd - 1 - t
        if P.dist_chained[q]:
            continue
        i = P.dist_idx[q, 0]
        j = P.dist_idx[q, 1]
        k = weighted_stiffness(kk[T_DISTANCE], P.dist_w[q])
        if P.dist_mode[q] == 1:
            project_gap(pos, yaw, half, P.inv_mass, i, j, P.dist_lim[q, 0], P.dist_lim[q, 1], P.dist_anchor[q], k)
        else:
            project_distance(pos, P.inv_mass, i, j, P.dist_lim[q, 0], P.dist_lim[q, 1], P.dist_anchor[q], k)
    nch = P.chain_ptr.shape[0] - 1
    for t in range(nch):
        q = t if forward else nch - 1 - t
        a0 = P.chain_ptr[q]
        a1 = P.chain_ptr[q + 1]
        if not project_distance_chain(pos, P.inv_mass, P.chain_mem[a0:a1], P.chain_lim[a0:a1 - 1], kk[T_DISTANCE]):
            for b in range(a1 - 1 - a0):  # a singular system: the links one by one, in the sweep's order
                a = a0 + b if forward else a1 - 2 - b
                project_distance(pos, P.inv_mass, P.chain_mem[a + 1], P.chain_mem[a], P.chain_lim[a, 0],
                                 P.chain_lim[a, 1], False, kk[T_DISTANCE])
    nf = P.face_idx.shape[0]
    for t in range(nf):
        q = t if forward else nf - 1 - t
        project_facing(pos, yaw, P.inv_mass, P.face_idx[q, 0], P.face_idx[q, 1],
                       weighted_stiffness(kk[T_ORIENTATION], P.face_w[q]), P.face_tol[q])
    nl = P.lane_idx.shape[0]
    lj, cj, sj = -1, 1.0, 0.0  # lane projections move positions only: an origin's yaw holds over the loop
    for t in range(nl):
        q = t if forward else nl - 1 - t
        lj, cj, sj = origin_trig(yaw, P.lane_idx[q, 1], lj, cj, sj)
        project_lane_cs(pos, yaw, cj, sj, half, P.inv_mass, P.lane_idx[q, 0], lj, P.lane_par[q, 0],
                        P.lane_par[q, 1], P.lane_par[q, 2], P.lane_par[q, 3], P.lane_anchor[q],
                        weighted_stiffness(kk[T_LANE], P.lane_w[q]))
    nh = P.mc_kind.shape[0]
    for t in range(nh):
        q = t if forward else nh - 1 - t
        a0 = P.mc_ptr[q]
        a1 = P.mc_ptr[q + 1]
        project_mass_centre(pos, yaw, P.inv_mass, P.mc_mem[a0:a1], P.mc_wt[a0:a1], P.mc_kind[q], P.mc_par[q, 0],
                            P.mc_par[q, 1], P.mc_ref[q], weighted_stiffness(kk[P.mc_type[q]], P.mc_w[q]))
    for q in range(P.stack_idx.shape[0]):  # bottom-up: the builder lists stacks from the floor up
        project_stack(pos, yaw, z, P.height, P.inv_mass, P.z_inv, P.stack_idx[q, 0], P.stack_idx[q, 1],
                      kk[T_STACKING])
    for q in range(P.cg_group.shape[0]):
        a0 = P.cg_ptr[q]
        a1 = P.cg_ptr[q + 1]
        project_curve(pos, yaw, P.inv_mass, P.cg_group[q], P.cg_kind[q], P.cg_par[q], P.cg_mem[a0:a1],
                      P.cg_tol[q], P.cg_gap[q], kk[T_GROUP], False)
    nv = P.vis_idx.shape[0]
    for t in range(nv):
        q = t if forward else nv - 1 - t
        project_visible(pos, yaw, z, half, P.height, P.inv_mass, P.vis_idx[q, 0], P.vis_idx[q, 1], P.vis_par[q, 0],
                        P.vis_par[q, 1], P.vis_par[q, 2], P.vis_par[q, 3],
                        weighted_stiffness(kk[T_VISIBLE], P.vis_w[q]))
    if has_clear is None:
        hc = _has_clearance(P.clear)
    else:
        hc = has_clear
    _project_pairs(pos, yaw, z, P, kk, wall_of, forward, dp, dcnt, pairs, hc)
    for t in range(n):
        i = t if forward else n - 1 - t
        # the deep-inside test here, then the probes alone: measured, this loop is faster than with
        # the test inside the projection (most footprints are deep inside)
        if P.solid[i] and P.inv_mass[i] > 0.0 and not deep_inside(pos, half, i, P.segs, P.margin):
            project_containment_probes(pos, yaw, half, i, P.segs, P.reflex, kk[T_CONTAINMENT], P.margin,
                                       not P.against[i])
    project_rigid_groups(pos, yaw, P, kk[T_GROUP])


@numba.njit(cache=True)
def worst_residual(mx, weights):
    """The largest residual of a state's per-type maxima ``mx`` (:func:`evaluate_pairs`), as a distance.

    Types of zero weight are left out; for the quadratic heat point, symmetry
    and balance (``C = |e|^2 / 2``, eq. 9) the distance ``|e|`` counts. An
    accessibility violation counts as infinite (its clearances must be
    free). This is what ``stop_residual`` is compared with.
    """
    if mx[T_ACCESSIBILITY] > 1e-9:
        return np.inf
    worst = 0.0
    for t in range(N_TYPES):
        if weights[t] > 0.0:
            v = mx[t]
            if t == T_HEAT or t == T_SYMMETRY or t == T_BALANCE:
                v = math.sqrt(2.0 * v)
            worst = max(worst, v)
    return worst


@numba.njit(cache=True)
def run_pbd(pos, yaw, z, P, max_iters, patience, rel_tol, stop_residual=0.0, abs_tol=0.0, energy_every=1,
            polish=0, cheby_rho=0.0, cheby_delay=10):
    """Iterate Algorithm 1 from ``(pos, yaw, z)``; return the best state seen.

    Parameters
    ----------
    pos : ndarray of shape (n, 2), float64
        Initial centres (copied, not modified).
    yaw : ndarray of shape (n,), float64
        Initial yaws (copied).
    z : ndarray of shape (n,), float64
        Initial heights of the centres (copied).
    P : Problem
    max_iters, patience : int
    rel_tol, abs_tol : float
        The loop ends once the best energy (and the best energy of any
        state, feasible or not) is not lower than ``(1 - rel_tol)`` times
        itself ``patience`` iterations earlier minus ``abs_tol``, with the
        same feasibility then and now: the paper's "not improved for
        ``patience`` iterations", with the window's start as reference
        (a slow creep of a fraction of a percent per window is a plateau).
        0 and 0: any decrease counts.
    stop_residual : float
        Also stop once the hard constraints hold (no collision, all on the
        floor, clearances free) and no constraint's absolute value exceeds
        this (metres or radians; for the quadratic heat point, symmetry and
        balance, the distance behind it); 0 turns this test off.
    energy_every : int
        Evaluate the energy (and consider the state for the best) before
        every ``energy_every``-th iteration only (1: every iteration, as
        Algorithm 1; 2 halves the cost of the energy, which is about as
        much as the projections'); the plateau test still counts iterations.
    polish : int
        When no state met the hard constraints, up to this many extra sweeps
        from the best state with every schedule at its limit (decreasing
        stiffnesses 0, increasing 1), stopping at the first state that
        meets them; they count in ``iterations``.
    cheby_rho, cheby_delay : float, int
        Chebyshev semi-iterative acceleration (Wang 2015): 0 (default) runs
        the plain sweeps. Otherwise, from iteration ``cheby_delay`` on, the
        state after each sweep ``x^`` becomes ``w (x^ - x') + x'``, where
        ``x'`` is the state two sweeps back and ``w`` follows the recurrence
        ``w = 2 / (2 - rho^2)`` at ``cheby_delay``, then
        ``w <- 4 / (4 - rho^2 w)`` (rising towards ``2 / (1 + sqrt(1 - rho^2))``).
        The energy, the best state and the stop rule see the relaxed states
        as they see any other (rigid groups are projected again after the
        relaxation, so that every state has them exact); the polish sweeps
        are never relaxed.

    Returns
    -------
    best_pos : ndarray of shape (n, 2)
    best_yaw : ndarray of shape (n,)
    best_z : ndarray of shape (n,)
    best_energy : float
    iterations : int
        Number of projection sweeps run.
    """
    n = pos.shape[0]
    # every array the loop works on is allocated here and lent to it as a borrowed view (see
    # synth.borrow): ``work`` holds them until the loop has returned
    work = (pos.copy(), yaw.copy(), z.copy(), pos.copy(), yaw.copy(), z.copy(), np.full(n, -1, dtype=np.int64),
            np.zeros((n, 2)), np.zeros(n), np.zeros(max_iters + 2, dtype=np.bool_), np.zeros(max_iters + 2),
            np.zeros(max_iters + 2), np.empty(N_TYPES), P.radius.copy(), _has_clearance(P.clear), pos.copy(),
            yaw.copy(), z.copy(), pos.copy(), yaw.copy(), z.copy())
    best_e, iters = _pbd_loop(borrowed(work), borrowed(P), max_iters, patience, rel_tol, stop_residual, abs_tol,
                              energy_every, polish, cheby_rho, cheby_delay)
    return work[3], work[4], work[5], best_e, iters


@numba.njit(cache=True)
def _pbd_loop(work, P, max_iters, patience, rel_tol, stop_residual, abs_tol, energy_every, polish, cheby_rho,
              cheby_delay):
    """The loop of :func:`run_pbd` on its work arrays (borrowed views); returns ``(best_energy, iterations)``.

    ``work``: the state ``(pos, yaw, z)`` (copies of the initial state), the best state (likewise), then
    ``wall_of``, ``dp``, ``dcnt``, the plateau test's histories ``hist_f``, ``hist_e``, ``hist_any``,
    ``kk``, ``broad`` (a copy of ``P.radius``), ``has_clear``, and the previous and current states
    of the Chebyshev acceleration (copies of the initial state).
    """
    (pos, yaw, z, best_pos, best_yaw, best_z, wall_of, dp, dcnt, hist_f, hist_e, hist_any, kk, broad, has_clear,
     prev_pos, prev_yaw, prev_z, cur_pos, cur_yaw, cur_z) = work
    n = pos.shape[0]
    best_e = np.inf
    iters = 0
    best_feasible = False
    any_e = np.inf
    # hist_*: the best (feasibility, energy) and the best energy of any state after each iteration,
    # for the plateau test against the window's start.
    # One broad phase per iteration, shared by the energy and the projections; the skin
    # covers what the standing projections move before the pair projections run
    r90 = typical_radius(P.radius)
    for i in range(n):
        if broad[i] > 0.0:
            broad[i] += 0.25 * r90
    # without collisions and clearances no pair constraint exists: no broad phase at all
    need_pairs = P.collide != COLLIDE_OFF or has_clear.any()
    no_pairs = np.zeros((0, 2), dtype=np.int64)
    omega = 1.0
    for l in range(1, max_iters + 2):
        pairs = grid_pairs(pos, broad, r90 + 0.25 * r90) if need_pairs else no_pairs
        if (l - 1) % energy_every == 0 or l > max_iters:
            e, sq, mx, cnt = evaluate_pairs(pos, yaw, z, P, pairs)
            # a state that meets the hard constraints (no overlap, on the floor)
            # beats any that does not; among equals the lower energy wins. The
            # search goes on while either the best feasible or the best overall
            # energy improves.
            feasible = sq[T_COLLISION] + sq[T_CONTAINMENT] <= 1e-18
            stored = False
            if e < any_e:
                any_e = e
            if best_e == np.inf or (feasible and not best_feasible) or (feasible == best_feasible and e < best_e):
                stored = True
                best_e = e
                best_feasible = feasible
                best_pos[:, :] = pos
                best_yaw[:] = yaw
                best_z[:] = z
            if e <= 1e-9 or l > max_iters:
                break
            if stored and feasible and stop_residual > 0.0 and worst_residual(mx, P.weights) <= stop_residual:
                break
        hist_f[l] = best_feasible
        hist_e[l] = best_e
        hist_any[l] = any_e
        if l > patience:
            w = l - patience
            if (hist_f[w] == best_feasible and best_e >= hist_e[w] * (1.0 - rel_tol) - abs_tol
                    and any_e >= hist_any[w] * (1.0 - rel_tol) - abs_tol):
                break
        iters = l
        for t in range(N_TYPES):
            kk[t] = stiffness(P.k0[t], P.m_rate[t], l, P.mode[t])
        if cheby_rho > 0.0:
            cur_pos[:, :] = pos
            cur_yaw[:] = yaw
            cur_z[:] = z
        project_all_pairs(pos, yaw, z, P, kk, l, wall_of, dp, dcnt, pairs, has_clear)
        if cheby_rho > 0.0:
            if l < cheby_delay:
                omega = 1.0
            elif l == cheby_delay:
                omega = 2.0 / (2.0 - cheby_rho * cheby_rho)
            else:
                omega = 4.0 / (4.0 - cheby_rho * cheby_rho * omega)
            if omega != 1.0:  # x <- omega (x_projected - x_{l-2}) + x_{l-2}; pinned coordinates stay
                for i in range(n):
                    if P.inv_mass[i] > 0.0:
                        pos[i, 0] = omega * (pos[i, 0] - prev_pos[i, 0]) + prev_pos[i, 0]
                        pos[i, 1] = omega * (pos[i, 1] - prev_pos[i, 1]) + prev_pos[i, 1]
                        yaw[i] = omega * (yaw[i] - prev_yaw[i]) + prev_yaw[i]
                    if P.z_inv[i] > 0.0:
                        z[i] = omega * (z[i] - prev_z[i]) + prev_z[i]
                # the relaxation moves a rigid group's members apart from it: put them back
                project_rigid_groups(pos, yaw, P, kk[T_GROUP])
            prev_pos[:, :] = cur_pos
            prev_yaw[:] = cur_yaw
            prev_z[:] = cur_z
    if polish > 0 and not best_feasible:
        # the schedules' limit from the best state: decreasing stiffnesses at 0, increasing at 1
        pos[:, :] = best_pos
        yaw[:] = best_yaw
        z[:] = best_z
        for t in range(N_TYPES):
            kk[t] = 0.0 if P.mode[t] == MODE_DECREASE else (1.0 if P.mode[t] == MODE_INCREASE else P.k0[t])
        for q in range(polish + 1):
            pairs = grid_pairs(pos, broad, r90 + 0.25 * r90) if need_pairs else no_pairs
            e, sq, mx, cnt = evaluate_pairs(pos, yaw, z, P, pairs)
            feasible = sq[T_COLLISION] + sq[T_CONTAINMENT] <= 1e-18
            if (feasible and not best_feasible) or (feasible == best_feasible and e < best_e):
                best_e = e
                best_feasible = feasible
                best_pos[:, :] = pos
                best_yaw[:] = yaw
                best_z[:] = z
            if feasible or q == polish:
                break
            iters += 1
            project_all_pairs(pos, yaw, z, P, kk, iters, wall_of, dp, dcnt, pairs, has_clear)
    return best_e, iters
