"""Collision: oriented footprints pushed apart along the SAT minimum translation (Sec. 3.3.1), or
bounding circles (eq. 15); two objects against one wall part along it (Fig. 8b). Hard.
"""

from __future__ import annotations

import math

import numba

from ..geometry import sat_mtv_s
from .base import correct_pair


#: ``Problem.collide``: oriented footprints (SAT), bounding circles (eq. 15), or no collisions.
COLLIDE_OBB, COLLIDE_SPHERE, COLLIDE_OFF = 0, 1, 2


@numba.njit(cache=True)
def collision_value(pos, yaw, half, i, j, margin):
    """Penetration depth of footprints ``i`` and ``j``, each grown by ``margin / 2``.

    Returns ``(C, nx, ny)``: ``C >= 0`` and the unit direction from i to j.
    ``grad_{p_j} C = -(nx, ny)``, ``grad_{p_i} C = (nx, ny)`` where C > 0.
    """
    g = 0.5 * margin
    return sat_mtv_s(pos[i, 0], pos[i, 1], yaw[i], half[i, 0] + g, half[i, 1] + g,
                     pos[j, 0], pos[j, 1], yaw[j], half[j, 0] + g, half[j, 1] + g)


@numba.njit(cache=True, inline="always")
def project_collision(pos, yaw, half, inv_mass, i, j, k, margin):
    """Push footprints ``i`` and ``j`` apart along their minimum translation.

    Eq. (2)-(3) with the SAT depth as C: the correction is shared in
    proportion to the inverse masses (a pinned object does not move).
    Returns C before the move (margin included).
    """
    c, nx, ny = collision_value(pos, yaw, half, i, j, margin)
    wsum = inv_mass[i] + inv_mass[j]
    if c <= 0.0 or wsum <= 0.0:
        return c
    correct_pair(pos, i, j, inv_mass[i], inv_mass[j], k * c / wsum, nx, ny)
    return c


@numba.njit(cache=True, inline="always")
def project_wall_collision(pos, yaw, half, inv_mass, i, j, walls, w, k, margin):
    """Collision of two objects standing against the same wall ``w`` (Sec. 3.3.9, Fig. 8b).

    Pushing them apart along the minimum translation would push one off the
    wall and fight the wall constraint; instead the overlap is resolved
    between their wall points, i.e. along the wall's tangent. Returns the
    SAT depth C before the move (margin included).
    """
    c, nx, ny = collision_value(pos, yaw, half, i, j, margin)
    wsum = inv_mass[i] + inv_mass[j]
    if c <= 0.0 or wsum <= 0.0:
        return c
    ex = walls[w, 2] - walls[w, 0]
    ey = walls[w, 3] - walls[w, 1]
    length = math.sqrt(ex * ex + ey * ey)
    tx = ex / length
    ty = ey / length
    g = 0.5 * margin
    ri = (half[i, 0] + g) * abs(math.cos(yaw[i]) * tx + math.sin(yaw[i]) * ty) + (half[i, 1] + g) * abs(
        -math.sin(yaw[i]) * tx + math.cos(yaw[i]) * ty)
    rj = (half[j, 0] + g) * abs(math.cos(yaw[j]) * tx + math.sin(yaw[j]) * ty) + (half[j, 1] + g) * abs(
        -math.sin(yaw[j]) * tx + math.cos(yaw[j]) * ty)
    d = (pos[j, 0] - pos[i, 0]) * tx + (pos[j, 1] - pos[i, 1]) * ty
    ov = ri + rj - abs(d)
    if ov <= 0.0:
        return c
    sg = 1.0 if d >= 0.0 else -1.0
    correct_pair(pos, i, j, inv_mass[i], inv_mass[j], k * ov / wsum, sg * tx, sg * ty)
    return c


@numba.njit(cache=True)
def sphere_collision_value(pos, radius, i, j):
    """Eq. (15) as a violation: ``C = min(0, |p_ij| - (r_i + r_j))``, with ``u`` from j to i."""
    dx = pos[i, 0] - pos[j, 0]
    dy = pos[i, 1] - pos[j, 1]
    d = math.sqrt(dx * dx + dy * dy)
    if d < 1e-12:
        ux, uy = 1.0, 0.0
    else:
        ux, uy = dx / d, dy / d
    c = d - (radius[i] + radius[j])
    return (c if c < 0.0 else 0.0), ux, uy


@numba.njit(cache=True)
def project_sphere_collision(pos, radius, inv_mass, i, j, k):
    """Separate the bounding circles of i and j (eq. 6 on eq. 15); returns C before."""
    c, ux, uy = sphere_collision_value(pos, radius, i, j)
    wsum = inv_mass[i] + inv_mass[j]
    if c >= 0.0 or wsum <= 0.0:
        return c
    correct_pair(pos, i, j, inv_mass[i], inv_mass[j], k * c / wsum, ux, uy)
    return c


def counts(P) -> dict:
    """Number of constraints of this family's types in ``P``: every pair of objects (none with collisions off)."""
    n = int(P.solid.sum())
    return {"collision": n * (n - 1) // 2 if P.collide != COLLIDE_OFF else 0}
