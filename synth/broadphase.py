"""Broad phase of the pair constraints: pairs whose bounding circles overlap, on a uniform grid."""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def typical_radius(radius):
    """The 90th percentile of the positive radii (the grid's cell size is twice it); 0 when none."""
    r = radius[radius > 0.0]
    if r.shape[0] == 0:
        return 0.0
    r = np.sort(r)
    return r[min(r.shape[0] - 1, int(0.9 * r.shape[0]))]


@numba.njit(cache=True)
def candidate_pairs(pos, radius):
    """Pairs ``(i, j), i < j`` whose bounding circles overlap, via a uniform grid (spatial hash).

    The cell size follows the typical radius (twice the 90th percentile),
    so a few large objects (a stage, a carousel) do not make the grid
    coarse; objects larger than half a cell are tested against all others.

    Parameters
    ----------
    pos : ndarray of shape (n, 2), float64
        Centres.
    radius : ndarray of shape (n,), float64
        Bounding-circle radii (footprint plus clearance plus margin); 0
        leaves a particle out (group particles).

    Returns
    -------
    ndarray of shape (p, 2), int64
        Deterministic for given inputs.
    """
    return grid_pairs(pos, radius, typical_radius(radius))


@numba.njit(cache=True)
def grid_pairs(pos, radius, r90):
    """:func:`candidate_pairs` with the typical radius given (computed once per solve).

    One pass over the grid cells with a half stencil (each pair tested
    once), reading the small objects' data sorted by cell; the output
    grows by doubling. Pairs come in grid order, then the large objects'.
    """
    n = pos.shape[0]
    if n < 2:
        return np.zeros((0, 2), dtype=np.int64)
    xmin = np.inf
    ymin = np.inf
    xmax = -np.inf
    ymax = -np.inf
    m_act = 0
    for i in range(n):
        if radius[i] <= 0.0:
            continue
        m_act += 1
        xmin = min(xmin, pos[i, 0])
        xmax = max(xmax, pos[i, 0])
        ymin = min(ymin, pos[i, 1])
        ymax = max(ymax, pos[i, 1])
    if m_act < 2 or not (math.isfinite(xmin + xmax + ymin + ymax)):
        return np.zeros((0, 2), dtype=np.int64)
    wx = xmax - xmin
    wy = ymax - ymin
    cell = max(2.0 * r90, math.sqrt(max(wx * wy, 1e-12) / m_act), 1e-9)
    nx = min(int(wx / cell) + 1, 4 * m_act + 1)
    ny = min(int(wy / cell) + 1, max(1, (16 * m_act) // nx + 1))
    cell = max(cell, wx / nx * (1.0 + 1e-12), wy / ny * (1.0 + 1e-12))
    big = np.zeros(n, dtype=np.bool_)
    cid = np.full(n, -1, dtype=np.int64)
    cx = np.zeros(n, dtype=np.int64)
    cy = np.zeros(n, dtype=np.int64)
    nbig = 0
    for i in range(n):
        if radius[i] <= 0.0:
            continue
        if radius[i] > 0.5 * cell:
            big[i] = True
            nbig += 1
            continue
        cx[i] = min(nx - 1, max(0, int((pos[i, 0] - xmin) / cell)))
        cy[i] = min(ny - 1, max(0, int((pos[i, 1] - ymin) / cell)))
        cid[i] = cx[i] * ny + cy[i]
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    for i in range(n):
        if cid[i] >= 0:
            start[cid[i] + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(max(1, start[nx * ny]), dtype=np.int64)
    for i in range(n):
        if cid[i] >= 0:
            order[fill[cid[i]]] = i
            fill[cid[i]] += 1
    bigs = np.empty(nbig, dtype=np.int64)
    k = 0
    for i in range(n):
        if big[i]:
            bigs[k] = i
            k += 1
    # the small objects' data in cell order, so the neighbour loops read memory in sequence
    msm = order.shape[0] if start[nx * ny] > 0 else 0
    sx = np.empty(msm)
    sy = np.empty(msm)
    sr = np.empty(msm)
    for t in range(msm):
        sx[t] = pos[order[t], 0]
        sy[t] = pos[order[t], 1]
        sr[t] = radius[order[t]]
    out = np.empty((4 * m_act + 16, 2), dtype=np.int64)
    m = 0
    for gx in range(nx):
        for gy in range(ny):
            c0 = gx * ny + gy
            for t in range(start[c0], start[c0 + 1]):
                # the same cell (later entries), then the half stencil of neighbours
                for nb in range(5):
                    if nb == 0:
                        hx, hy = gx, gy
                    elif nb == 1:
                        hx, hy = gx + 1, gy - 1
                    elif nb == 2:
                        hx, hy = gx + 1, gy
                    elif nb == 3:
                        hx, hy = gx + 1, gy + 1
                    else:
                        hx, hy = gx, gy + 1
                    if hx >= nx or hy < 0 or hy >= ny:
                        continue
                    c = hx * ny + hy
                    t2 = t + 1 if nb == 0 else start[c]
                    for u in range(t2, start[c + 1]):
                        dx = sx[u] - sx[t]
                        dy = sy[u] - sy[t]
                        rr = sr[t] + sr[u]
                        if dx * dx + dy * dy < rr * rr:
                            if m == out.shape[0]:
                                out = _grow(out)
                            i = order[t]
                            j = order[u]
                            out[m, 0] = min(i, j)
                            out[m, 1] = max(i, j)
                            m += 1
    for a in range(nbig):  # a big object against every other (each pair once)
        i = bigs[a]
        for j in range(n):
            if radius[j] <= 0.0 or j == i or (big[j] and j < i):
                continue
            dx = pos[j, 0] - pos[i, 0]
            dy = pos[j, 1] - pos[i, 1]
            rr = radius[i] + radius[j]
            if dx * dx + dy * dy < rr * rr:
                if m == out.shape[0]:
                    out = _grow(out)
                out[m, 0] = min(i, j)
                out[m, 1] = max(i, j)
                m += 1
    return out[:m]


@numba.njit(cache=True)
def _grow(out):
    bigger = np.empty((2 * out.shape[0], 2), dtype=np.int64)
    bigger[: out.shape[0]] = out
    return bigger


@numba.njit(cache=True)
def bounding_radius(half, clear, margin):
    """Radius (n,) of a circle around each footprint and its clearance boxes, plus ``margin``."""
    n = half.shape[0]
    r = np.empty(n)
    for i in range(n):
        ex = half[i, 0] + max(clear[i, 1], clear[i, 3])
        ey = half[i, 1] + max(clear[i, 0], clear[i, 2])
        r[i] = math.sqrt(ex * ex + ey * ey) + margin
    return r
