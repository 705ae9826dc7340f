"""Accessibility: clearance boxes on an object's four faces that other footprints keep out of (Sec. 3.3.8).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..geometry import sat_mtv_s
from .base import correct_pair


#: Faces of an object, in the paper's order (and the columns of ``clear``).
FACES = ("back", "left", "front", "right")


@numba.njit(cache=True)
def clearance_box(pos, yaw, half, clear, j, face):
    """Clearance rectangle on one face of object ``j``: ``(centre (2,), half (2,))``.

    ``clear (n, 4)`` holds the depths for the faces back (-y), left (-x),
    front (+y), right (+x) of the object frame; the box spans the face and
    extends ``clear[j, face]`` metres out from it, rigidly attached to ``j``.
    Its axes are the object's (same yaw).
    """
    cx, cy, hx, hy = _clearance_box_s(pos, yaw, half, clear, j, face)
    return np.array([cx, cy]), np.array([hx, hy])


@numba.njit(cache=True)
def _clearance_box_s(pos, yaw, half, clear, j, face):
    c = math.cos(yaw[j])
    s = math.sin(yaw[j])
    dep = clear[j, face]
    if face == 0 or face == 2:
        off = (half[j, 1] + 0.5 * dep) * (1.0 if face == 2 else -1.0)
        return pos[j, 0] - s * off, pos[j, 1] + c * off, half[j, 0], 0.5 * dep
    off = (half[j, 0] + 0.5 * dep) * (1.0 if face == 3 else -1.0)
    return pos[j, 0] + c * off, pos[j, 1] + s * off, 0.5 * dep, half[j, 1]


@numba.njit(cache=True, inline="always")
def accessibility_value(pos, yaw, half, clear, j, i, face):
    """Depth of footprint ``i`` inside the clearance box on ``face`` of ``j``, ``(C, nx, ny)``.

    The direction points from the box towards ``i``; 0 when that face asks
    for no clearance.
    """
    if clear[j, face] <= 0.0 or i == j:
        return 0.0, 0.0, 0.0
    cx, cy, hx, hy = _clearance_box_s(pos, yaw, half, clear, j, face)
    return sat_mtv_s(cx, cy, yaw[j], hx, hy, pos[i, 0], pos[i, 1], yaw[i], half[i, 0], half[i, 1])


@numba.njit(cache=True, inline="always")
def project_accessibility(pos, yaw, half, clear, inv_mass, j, i, face, k):
    """Push footprint ``i`` out of the clearance box on ``face`` of ``j``; ``j`` moves back.

    The box is a ghost rigidly attached to ``j`` (it takes ``j``'s inverse
    mass), as the paper does with accessibility centres. Returns C before.
    """
    c, nx, ny = accessibility_value(pos, yaw, half, clear, j, i, face)
    wsum = inv_mass[i] + inv_mass[j]
    if c <= 0.0 or wsum <= 0.0:
        return c
    correct_pair(pos, j, i, inv_mass[j], inv_mass[i], k * c / wsum, nx, ny)
    return c


def counts(P) -> dict:
    """Number of constraints of this family's types in ``P``: each clearance box against every other object."""
    return {"accessibility": int((P.clear > 0).sum()) * max(0, int(P.solid.sum()) - 1)}
