"""Containment (layout boundaries): every footprint stays on the free floor (holes and forbidden
zones are outside). Hard: the floor ends at image borders and holes.
"""

from __future__ import annotations

import math

import numba

from ..geometry import point_rect_push_s, region_signed_distance_s


_PROBE_X = (-1.0, 1.0, 1.0, -1.0, 0.0, 1.0, 0.0, -1.0)
_PROBE_Y = (-1.0, -1.0, 1.0, 1.0, -1.0, 0.0, 1.0, 0.0)

#: Fields of :class:`synth.pbd.Problem` this family adds: (name, what it holds).
FIELDS = (
    ("segs", "(m, 4) float64: region boundary edges (region on the left)"),
    ("reflex", "(r, 2) float64: reflex vertices of the region"),
)


@numba.njit(cache=True)
def _probe(c, s, hx, hy, k):
    """Offset from the centre of probe ``k`` (4 corners, then 4 edge midpoints) of a footprint."""
    x = _PROBE_X[k] * hx
    y = _PROBE_Y[k] * hy
    return c * x - s * y, s * x + c * y


@numba.njit(cache=True, inline="always")
def deep_inside(pos, half, i, segs, margin):
    """True when footprint ``i`` grown by ``margin`` certainly lies inside the region.

    Its centre is inside and farther from every boundary edge than the
    radius of the grown footprint's bounding circle: then every probe is
    farther than ``margin`` inside and no reflex vertex (a boundary point)
    can reach the footprint, so containment has nothing to do (one
    signed-distance query instead of eight).
    """
    r = math.sqrt(half[i, 0] ** 2 + half[i, 1] ** 2) + 1.5 * margin + 1e-9
    d, gx, gy = region_signed_distance_s(pos[i, 0], pos[i, 1], segs)
    return d > r


@numba.njit(cache=True, inline="always")
def containment_value(pos, yaw, half, i, segs, reflex, margin):
    """Containment violation of footprint ``i`` (footprint grown by ``margin``).

    Returns ``(c_sq, c_max)``: the sum of squares and the largest of the
    per-probe violations: how far each corner and edge midpoint lies outside
    the region (``max(0, margin - signed distance)``), and how deep each
    reflex vertex of the region pokes into the footprint.
    """
    if deep_inside(pos, half, i, segs, margin):
        return 0.0, 0.0
    return containment_probes(pos, yaw, half, i, segs, reflex, margin)


@numba.njit(cache=True, inline="always")
def containment_probes(pos, yaw, half, i, segs, reflex, margin):
    """:func:`containment_value` without its :func:`deep_inside` test, for loops that made it already."""
    c = math.cos(yaw[i])
    s = math.sin(yaw[i])
    c_sq = 0.0
    c_max = 0.0
    for k in range(8):
        ox, oy = _probe(c, s, half[i, 0], half[i, 1], k)
        d, gx, gy = region_signed_distance_s(pos[i, 0] + ox, pos[i, 1] + oy, segs)
        v = margin - d
        if v > 0.0:
            c_sq += v * v
            c_max = max(c_max, v)
    for r in range(reflex.shape[0]):
        dep, nx, ny = point_rect_push_s(reflex[r, 0], reflex[r, 1], pos[i, 0], pos[i, 1], yaw[i],
                                        half[i, 0] + margin, half[i, 1] + margin)
        if dep > 0.0:
            c_sq += dep * dep
            c_max = max(c_max, dep)
    return c_sq, c_max


@numba.njit(cache=True, inline="always")
def project_containment(pos, yaw, half, inv_mass, i, segs, reflex, k, margin, rotate):
    """Move footprint ``i`` back onto the region.

    Each probe point outside (or closer than ``margin`` to the boundary) is
    moved along the gradient of the signed distance, i.e. towards its
    nearest boundary point; with ``rotate`` the move is shared between
    translation and rotation about the centre as for a rigid body (inverse
    inertia of the rectangle), so a box too long for a corridor across
    turns to fit along it; without, it is a translation. Each reflex vertex
    inside the grown footprint pushes the footprint off it along its
    shallowest axis. Gauss-Seidel over the probes. Returns the largest
    violation before the move.
    """
    if inv_mass[i] <= 0.0 or deep_inside(pos, half, i, segs, margin):
        return 0.0
    return project_containment_probes(pos, yaw, half, i, segs, reflex, k, margin, rotate)


@numba.njit(cache=True, inline="always")
def project_containment_probes(pos, yaw, half, i, segs, reflex, k, margin, rotate):
    """:func:`project_containment` of a movable footprint, without its :func:`deep_inside` test, for
    loops that made it already."""
    c_max = 0.0
    # rotational inertia over mass of a w x d rectangle: (w^2 + d^2) / 12
    inertia = (half[i, 0] ** 2 + half[i, 1] ** 2) / 3.0
    for kk in range(8):
        c = math.cos(yaw[i])
        s = math.sin(yaw[i])
        ox, oy = _probe(c, s, half[i, 0], half[i, 1], kk)
        d, gx, gy = region_signed_distance_s(pos[i, 0] + ox, pos[i, 1] + oy, segs)
        v = margin - d
        if v > 0.0 and math.isfinite(v):
            c_max = max(c_max, v)
            if rotate:
                # rigid-body PBD: the probe's correction is shared between
                # translation (weight 1) and rotation (weight (r x g)^2 / I)
                rxg = ox * gy - oy * gx
                w_rot = rxg * rxg / inertia
                sc = k * v / (1.0 + w_rot)
                pos[i, 0] += sc * gx
                pos[i, 1] += sc * gy
                yaw[i] += sc * rxg / inertia
            else:
                pos[i, 0] += k * v * gx
                pos[i, 1] += k * v * gy
    for r in range(reflex.shape[0]):
        dep, nx, ny = point_rect_push_s(reflex[r, 0], reflex[r, 1], pos[i, 0], pos[i, 1], yaw[i],
                                        half[i, 0] + margin, half[i, 1] + margin)
        if dep > 0.0:
            c_max = max(c_max, dep)
            pos[i, 0] += k * dep * nx
            pos[i, 1] += k * dep * ny
    return c_max


def rows(req, pt) -> tuple[dict, dict]:
    """Problem fields of the floor region (the same for every active set)."""
    return dict(segs=req.segs, reflex=req.reflex), {}


def counts(P) -> dict:
    """Number of constraints of this family's types in ``P``: one per object."""
    return {"containment": int(P.solid.sum())}
