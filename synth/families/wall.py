"""Distance and orientation to the nearest wall (eq. 13, 17): a back against it, or edges parallel to it.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .base import wrap_angle


#: Fields of :class:`synth.pbd.Problem` this family adds: (name, what it holds).
FIELDS = (
    ("walls", "(k, 4) float64: wall segments"),
    ("wall_n", "(k, 2) float64: inward wall normals"),
)


@numba.njit(cache=True)
def nearest_wall(p, walls, min_len):
    """Index of the wall segment nearest to point ``p`` (first one on ties), -1 if none.

    ``walls`` is (k, 4): ``(x0, y0, x1, y1)`` per segment. Walls at least
    ``min_len`` long (an object's width: the back fits on them) are
    preferred; only when there is none does a shorter one count.
    """
    best = np.inf
    bi = -1
    best_short = np.inf
    bi_short = -1
    for w in range(walls.shape[0]):
        x0 = walls[w, 0]
        y0 = walls[w, 1]
        ex = walls[w, 2] - x0
        ey = walls[w, 3] - y0
        ll = ex * ex + ey * ey
        t = 0.0
        if ll > 0.0:
            t = min(1.0, max(0.0, ((p[0] - x0) * ex + (p[1] - y0) * ey) / ll))
        d2 = (p[0] - x0 - t * ex) ** 2 + (p[1] - y0 - t * ey) ** 2
        if ll >= min_len * min_len:
            if d2 < best:
                best = d2
                bi = w
        elif d2 < best_short:
            best_short = d2
            bi_short = w
    return bi if bi >= 0 else bi_short


@numba.njit(cache=True)
def wall_target_yaw(wall_n, w):
    """Yaw that makes an object's front (+y) look along the wall's inward normal."""
    return math.atan2(-wall_n[w, 0], wall_n[w, 1])


@numba.njit(cache=True, inline="always")
def wall_values(pos, yaw, half, i, walls, wall_n, w, gap, gap_hi=-1.0):
    """Against-wall constraint values of object ``i`` for wall ``w``.

    Returns ``(c_dist, c_extent, c_yaw)``:

    - ``c_dist = (p - a) . n - (half_depth + gap)``: signed distance of the
      centre from the wall line minus where it should be, so the back face
      sits ``gap`` in front of the wall (equality, eq. 13; gradient ``n``).
      With ``gap_hi > gap`` it is the inequality ``gap <= back gap <= gap_hi``
      (0 inside the range, measured from the violated bound);
    - ``c_extent``: how far the centre lies outside the stretch of the wall
      along which the whole back face fits (0 inside; gradient ``+-t``);
    - ``c_yaw = wrap(yaw - target)``: the smallest rotation error.
    """
    x0 = walls[w, 0]
    y0 = walls[w, 1]
    ex = walls[w, 2] - x0
    ey = walls[w, 3] - y0
    length = math.sqrt(ex * ex + ey * ey)
    tx = ex / length
    ty = ey / length
    rx = pos[i, 0] - x0
    ry = pos[i, 1] - y0
    c_dist = rx * wall_n[w, 0] + ry * wall_n[w, 1] - (half[i, 1] + gap)
    if gap_hi > gap:
        if c_dist > gap_hi - gap:
            c_dist = c_dist - (gap_hi - gap)
        elif c_dist > 0.0:
            c_dist = 0.0
    tau = rx * tx + ry * ty
    lo = half[i, 0]
    hi = length - half[i, 0]
    if lo > hi:
        lo = 0.5 * length
        hi = lo
    c_ext = 0.0
    if tau < lo:
        c_ext = tau - lo
    elif tau > hi:
        c_ext = tau - hi
    c_yaw = wrap_angle(yaw[i] - wall_target_yaw(wall_n, w))
    return c_dist, c_ext, c_yaw


@numba.njit(cache=True, inline="always")
def project_wall(pos, yaw, half, inv_mass, i, walls, wall_n, w, k_dist, k_yaw, gap, gap_hi=-1.0):
    """Put object ``i``'s back against wall ``w``, facing away from it.

    Orientation first (the smallest rotation, scaled by ``k_yaw``, Sec.
    3.3.11), then distance and extent along the wall normal and tangent
    (eq. 13 with a fixed wall point, so only ``p_i`` moves). Returns the
    three values of :func:`wall_values` before the move.
    """
    cd, ce, cy = wall_values(pos, yaw, half, i, walls, wall_n, w, gap, gap_hi)
    if inv_mass[i] <= 0.0:
        return cd, ce, cy
    yaw[i] = yaw[i] - k_yaw * cy
    ex = walls[w, 2] - walls[w, 0]
    ey = walls[w, 3] - walls[w, 1]
    length = math.sqrt(ex * ex + ey * ey)
    pos[i, 0] -= k_dist * (cd * wall_n[w, 0] + ce * ex / length)
    pos[i, 1] -= k_dist * (cd * wall_n[w, 1] + ce * ey / length)
    return cd, ce, cy


@numba.njit(cache=True)
def parallel_value(yaw, i, wall_n, w):
    """Orientation-to-wall error of a free object (eq. 17): its back or a side faces the wall, not its front.

    ``C = ((yaw_i - target + pi/4) mod pi/2) - pi/4``, the smallest rotation
    that makes the footprint's edges parallel to wall ``w``, except that
    the front never turns to the wall: within 45 degrees of that, ``C`` is
    the rotation to the nearer side-on yaw instead (up to 90 degrees);
    ``dC/dyaw = 1``. (A chair set square to a wall should not face it.)
    """
    d = wrap_angle(yaw[i] - wall_target_yaw(wall_n, w))
    if d > 0.75 * math.pi:
        return d - 0.5 * math.pi
    if d < -0.75 * math.pi:
        return d + 0.5 * math.pi
    q = 0.5 * math.pi
    return (d + 0.25 * math.pi) % q - 0.25 * math.pi


@numba.njit(cache=True)
def project_parallel(yaw, inv_mass, i, wall_n, w, k):
    """Rotate free object ``i`` by ``-k C`` towards parallel to wall ``w``; returns C before."""
    c = parallel_value(yaw, i, wall_n, w)
    if inv_mass[i] > 0.0:
        yaw[i] -= k * c
    return c


def rows(req, pt) -> tuple[dict, dict]:
    """Problem fields of the walls (the same for every active set)."""
    return dict(walls=req.walls4, wall_n=req.wall_n), {}


def counts(P) -> dict:
    """Number of constraints of this family's types in ``P``: distance and extent per object against a wall,
    orientation per object against or parallel to one."""
    against = int(P.against.sum())
    return {"wall_distance": 2 * against,
            "wall_orientation": against + (int(P.parallel.sum()) if P.walls.shape[0] else 0)}
