"""Constraint maths of the position-based layout solver (Weiss et al., Sec. 3.3).

Each constraint type has

- a row in :data:`CONSTRAINT_TYPES` (its index into the solver's per-type
  arrays), an energy weight ``gamma`` for eq. (1) and a stiffness schedule
  (:data:`STIFFNESS`, evaluated by :func:`stiffness`);
- a constraint function ``C`` (0 when satisfied; inequality constraints
  count only their violated side);
- a projection: a pure numba function that moves the state arrays in place
  (Gauss-Seidel: the next constraint sees the result) and returns ``C``
  measured BEFORE the move.

State arrays (shared with :mod:`synth.pbd`): ``pos (n, 2)`` metres,
``yaw (n,)`` radians, ``half (n, 2)`` half width / half depth, ``inv_mass
(n,)`` with 0 meaning pinned, ``clear (n, 4)`` clearance depths in metres on the
faces back, left, front, right.

Energy weights follow the paper's Sec. 4 (150 collision and accessibility,
20 wall constraints, 1 the rest). Containment ("layout boundaries", a hard
constraint here because the floor ends at image borders and holes) is
weighted like collisions, 150, not like the soft wall terms: a layout that
leaves the photo's floor is as wrong as one with an overlap.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .geometry import point_rect_push_s, rect_gap_s, region_signed_distance_s, sat_mtv_s

__all__ = [
    "project_distance_chain",
    "CONSTRAINT_TYPES",
    "ENERGY_WEIGHTS",
    "STIFFNESS",
    "stiffness",
    "schedule_arrays",
    "mod_tau",
    "wrap_angle",
    "project_collision",
    "project_wall_collision",
    "collision_value",
    "project_containment",
    "project_containment_probes",
    "containment_value",
    "containment_probes",
    "deep_inside",
    "nearest_wall",
    "wall_target_yaw",
    "wall_values",
    "project_wall",
    "parallel_value",
    "project_parallel",
    "clearance_box",
    "accessibility_value",
    "project_accessibility",
    "FACES",
    "distance_value",
    "project_distance",
    "facing_value",
    "project_facing",
    "balance_value",
    "project_balance",
    "gap_value",
    "project_gap",
    "sphere_collision_value",
    "project_sphere_collision",
    "lane_value",
    "lane_value_cs",
    "project_lane",
    "project_lane_cs",
    "mass_centre_value",
    "project_mass_centre",
    "stack_value",
    "stack_yaw_value",
    "project_stack",
    "rigid_fit",
    "project_rigid",
    "rigid_residual",
    "curve_point",
    "curve_values",
    "project_curve",
]

#: Constraint types, in the order of the solver's per-type arrays.
CONSTRAINT_TYPES = (
    "collision",
    "containment",
    "wall_distance",
    "wall_orientation",
    "accessibility",
    "distance",
    "orientation",
    "visual_balance",
    "traffic_lane",
    "heat_point",
    "symmetry",
    "stacking",
    "group",
)
(
    T_COLLISION,
    T_CONTAINMENT,
    T_WALL_DISTANCE,
    T_WALL_ORIENTATION,
    T_ACCESSIBILITY,
    T_DISTANCE,
    T_ORIENTATION,
    T_BALANCE,
    T_LANE,
    T_HEAT,
    T_SYMMETRY,
    T_STACKING,
    T_GROUP,
) = range(13)

#: Weights gamma of eq. (1), per constraint type.
ENERGY_WEIGHTS = {
    "collision": 150.0,
    "containment": 150.0,
    "wall_distance": 20.0,
    "wall_orientation": 20.0,
    "accessibility": 150.0,
    "distance": 1.0,
    "orientation": 1.0,
    "visual_balance": 1.0,
    "traffic_lane": 1.0,
    "heat_point": 1.0,
    "symmetry": 1.0,
    "stacking": 1.0,
    "group": 1.0,
}

GVOTE = 1.0
MODE_CONSTANT, MODE_DECREASE, MODE_INCREASE = 0, 1, 2
_MODES = {"constant": MODE_CONSTANT, "decrease": MODE_DECREASE, "increase": MODE_INCREASE}

#: Stiffness schedule per type: (k0, M, mode). ``decrease`` is the paper's
#: k_l = 1 - (1 - k0)^(M / l); ``increase`` mirrors it, k_l = 1 - (1 - k0)^(l / M)
#: (soft first, rigid later: a continuation that lets objects pass each other
#: early on); ``constant`` keeps k0 (hard constraints).
STIFFNESS = {
    "collision": (0.5, 5.0, "increase"),
    "containment": (1.0, 1.0, "constant"),
    "wall_distance": (0.8, 1.0, "constant"),
    "wall_orientation": (1.0, 1.0, "constant"),
    "accessibility": (0.5, 10.0, "increase"),
    "distance": (0.5, 50.0, "decrease"),
    "orientation": (0.5, 50.0, "decrease"),
    "visual_balance": (0.2, 50.0, "decrease"),
    "traffic_lane": (0.5, 5.0, "increase"),
    "heat_point": (0.5, 50.0, "decrease"),
    "symmetry": (0.5, 50.0, "decrease"),
    "stacking": (1.0, 1.0, "constant"),
    "group": (1.0, 1.0, "constant"),
}


@numba.njit(cache=True)
def stiffness(k0, m, l, mode):
    """Stiffness at iteration ``l >= 1`` of a schedule ``(k0, m, mode)``.

    >>> round(stiffness(0.5, 10.0, 10, 1), 6), round(stiffness(0.5, 10.0, 20, 1), 6)
    (0.5, 0.292893)
    >>> stiffness(0.5, 5.0, 1000, 2) > 0.99
    True
    """
    if k0 >= 1.0:
        return 1.0
    if k0 <= 0.0:
        return 0.0
    if mode == MODE_DECREASE:
        return 1.0 - (1.0 - k0) ** (m / l)
    if mode == MODE_INCREASE:
        return 1.0 - (1.0 - k0) ** (l / m)
    return k0


def schedule_arrays(schedules: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-type arrays ``(k0, M, mode)`` from a ``{type: (k0, M, mode_name)}`` dict."""
    k0 = np.zeros(len(CONSTRAINT_TYPES))
    m = np.ones(len(CONSTRAINT_TYPES))
    mode = np.zeros(len(CONSTRAINT_TYPES), dtype=np.int64)
    for t, name in enumerate(CONSTRAINT_TYPES):
        a, b, c = schedules[name]
        k0[t], m[t], mode[t] = float(a), float(b), _MODES[c]
    return k0, m, mode


@numba.njit(cache=True, inline="always")
def mod_tau(x):
    """``x % (2 pi)`` (Python's modulo, the same float) without the call numba makes for a float modulo.

    On ``[-2 pi, 4 pi)``, where the angles the solver wraps nearly always
    lie (yaws are not wrapped in the state, so one that has turned further
    takes the fallback), one subtraction or addition gives the same float:
    ``fmod`` is exact, ``x - 2 pi`` is exact for ``x`` in ``[2 pi, 4 pi)``
    (Sterbenz), and below 0 Python's modulo is ``fmod(x, 2 pi) + 2 pi =
    x + 2 pi``.
    Anything else (zeros, NaN) takes the modulo itself.
    """
    tau = 2.0 * math.pi
    if 0.0 < x < tau:  # not 0: Python's modulo gives +0.0 for -0.0
        return x
    if tau <= x < 2.0 * tau:
        return x - tau
    if -tau <= x < 0.0:
        return x + tau
    return x % tau


@numba.njit(cache=True)
def wrap_angle(a):
    """Angle wrapped to [-pi, pi)."""
    return mod_tau(a + math.pi) - math.pi


# --- collision (oriented footprints, SAT) -------------------------------------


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
    s = k * c / wsum
    pos[i, 0] -= s * inv_mass[i] * nx
    pos[i, 1] -= s * inv_mass[i] * ny
    pos[j, 0] += s * inv_mass[j] * nx
    pos[j, 1] += s * inv_mass[j] * ny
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
    s = k * ov / wsum
    pos[i, 0] -= s * inv_mass[i] * sg * tx
    pos[i, 1] -= s * inv_mass[i] * sg * ty
    pos[j, 0] += s * inv_mass[j] * sg * tx
    pos[j, 1] += s * inv_mass[j] * sg * ty
    return c


# --- containment (floor region, holes, forbidden zones) -----------------------


_PROBE_X = (-1.0, 1.0, 1.0, -1.0, 0.0, 1.0, 0.0, -1.0)
_PROBE_Y = (-1.0, -1.0, 1.0, 1.0, -1.0, 0.0, 1.0, 0.0)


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


# --- distance and orientation to wall (eq. 13, 17) ----------------------------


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


# --- accessibility (clearance on the four faces, Sec. 3.3.8) ------------------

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
    s = k * c / wsum
    pos[j, 0] -= s * inv_mass[j] * nx
    pos[j, 1] -= s * inv_mass[j] * ny
    pos[i, 0] += s * inv_mass[i] * nx
    pos[i, 1] += s * inv_mass[i] * ny
    return c


# --- pairwise distance (eq. 4-6; focal point distance, Sec. 3.3.2) -----------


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
def _correct_pair(pos, i, j, wi, wj, s, ux, uy):
    """Eq. (2)-(3) for a pair along the unit axis ``u`` (from j to i): i moves by ``-s w_i u``, j by ``+s w_j u``."""
    pos[i, 0] -= s * wi * ux
    pos[i, 1] -= s * wi * uy
    pos[j, 0] += s * wj * ux
    pos[j, 1] += s * wj * uy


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
    _correct_pair(pos, i, j, wi, wj, k * c / (wi + wj), ux, uy)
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


# --- pairwise orientation: object i faces object j (eq. 16) -------------------


@numba.njit(cache=True, inline="always")
def facing_value(pos, yaw, i, j, tol=0.0):
    """``C = wrap(yaw_i - yaw')`` where ``yaw'`` turns i's front (+y) towards ``p_j``.

    With a tolerance ``tol`` (radians) the part of the angle beyond it, with
    its sign: an item turned less than ``tol`` away counts as facing ``j``.
    """
    dx = pos[j, 0] - pos[i, 0]
    dy = pos[j, 1] - pos[i, 1]
    if dx == 0.0 and dy == 0.0:
        return 0.0
    c = wrap_angle(yaw[i] - math.atan2(-dx, dy))
    if c > tol:
        return c - tol
    if c < -tol:
        return c + tol
    return 0.0


@numba.njit(cache=True, inline="always")
def project_facing(pos, yaw, inv_mass, i, j, k, tol=0.0):
    """Rotate ``i`` by ``-k C`` (the smallest rotation towards facing ``j``, within ``tol``); positions stay."""
    c = facing_value(pos, yaw, i, j, tol)
    if inv_mass[i] > 0.0:
        yaw[i] -= k * c
    return c


# --- visual balance (eq. 12) ---------------------------------------------------


@numba.njit(cache=True)
def balance_value(pos, area, centre):
    """``C = 0.5 |m - c|^2`` with ``m`` the area-weighted mean of the centres.

    Returns ``(C, mx - cx, my - cy)``; ``grad_{p_j} C = (a_j / A) (m - c)``.
    """
    tot = area.sum()
    mx = (area * pos[:, 0]).sum() / tot
    my = (area * pos[:, 1]).sum() / tot
    ex = mx - centre[0]
    ey = my - centre[1]
    return 0.5 * (ex * ex + ey * ey), ex, ey


@numba.njit(cache=True)
def project_balance(pos, inv_mass, area, centre, k):
    """Eq. (2)-(3) for the visual balance: shift the movable objects so ``m`` nears ``c``."""
    c, ex, ey = balance_value(pos, area, centre)
    tot = area.sum()
    g2 = 0.0
    for j in range(pos.shape[0]):
        g = area[j] / tot
        g2 += inv_mass[j] * g * g * (ex * ex + ey * ey)
    if c <= 0.0 or g2 <= 0.0:
        return c
    s = k * c / g2
    for j in range(pos.shape[0]):
        g = area[j] / tot
        pos[j, 0] -= s * inv_mass[j] * g * ex
        pos[j, 1] -= s * inv_mass[j] * g * ey
    return c


# --- pairwise distance between footprints (the furniture list's gaps) ---------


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
    _correct_pair(pos, i, j, wi, wj, k * c / (wi + wj), ux, uy)
    return c


# --- collision between bounding circles (the paper's eq. 15) ------------------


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
    s = k * c / wsum
    pos[i, 0] -= s * inv_mass[i] * ux
    pos[i, 1] -= s * inv_mass[i] * uy
    pos[j, 0] += s * inv_mass[j] * ux
    pos[j, 1] += s * inv_mass[j] * uy
    return c


# --- traffic lane (eq. 7-8) ---------------------------------------------------


@numba.njit(cache=True, inline="always")
def lane_value(pos, yaw, half, i, j, vx, vy, width, side=0.0):
    """Traffic lane: object i keeps clear of the lane along ``v`` from particle j (eq. 7-8).

    ``v = (vx, vy)`` is given in j's frame (x right, y front) and rotates
    with j; the lane is the segment from ``p_j`` to ``p_j + v``. The ghost
    point ``p_vproj`` is the point of that segment nearest to ``p_i``
    (eq. 8, parameter clamped to [0, 1]). ``d = width + r_i``, where ``r_i``
    is the half extent of i's footprint across the lane, so ``width`` is the
    lane's half width. Inequality ``C = |p_i - p_vproj| - d >= 0``: returns
    ``(C, ux, uy)`` with ``C`` 0 when clear and ``u = grad_{p_i} C``.
    ``side`` +1 (-1): i belongs left (right) of the lane, along the normal
    ``n = (-w_y, w_x) / |w|``; inside the lane on the other side (beside
    the segment, not beyond its ends), ``C = -(|(p_i - p_vproj) . n| + d)``
    with ``u = side n``: the way out is across the lane.
    """
    return lane_value_cs(pos, yaw, math.cos(yaw[j]), math.sin(yaw[j]), half, i, j, vx, vy, width, side)


@numba.njit(cache=True, inline="always")
def lane_value_cs(pos, yaw, cj, sj, half, i, j, vx, vy, width, side=0.0):
    """:func:`lane_value` with the cosine and sine of ``yaw[j]`` given (the loops over a lane's rows
    compute them once per origin), the same floats.

    A footprint whose centre is farther from the segment than the lane's
    half width plus ``hx + hy`` (at least its half extent across the lane,
    whatever its yaw) is clear without its own yaw being looked at.
    """
    wx = cj * vx - sj * vy
    wy = sj * vx + cj * vy
    vv = wx * wx + wy * wy
    rx = pos[i, 0] - pos[j, 0]
    ry = pos[i, 1] - pos[j, 1]
    t = 0.0
    if vv > 0.0:
        t = min(1.0, max(0.0, (rx * wx + ry * wy) / vv))
    qx = pos[j, 0] + t * wx
    qy = pos[j, 1] + t * wy
    dx = pos[i, 0] - qx
    dy = pos[i, 1] - qy
    d = math.sqrt(dx * dx + dy * dy)
    # clear for any yaw (the factor covers the rounding of the extent below, which can exceed
    # hx + hy by a few ulps): the same value and gradient as the full computation
    if d >= 1e-12 and d >= width + (half[i, 0] + half[i, 1]) * (1.0 + 1e-9):
        return 0.0, dx / d, dy / d
    vl = math.sqrt(vv) if vv > 0.0 else 1.0
    nx = -wy / vl
    ny = wx / vl
    if d < 1e-12:
        ux, uy = nx, ny
    else:
        ux, uy = dx / d, dy / d
    ci = math.cos(yaw[i])
    si = math.sin(yaw[i])
    r = half[i, 0] * abs(ci * nx + si * ny) + half[i, 1] * abs(-si * nx + ci * ny)
    v = d - (width + r)
    if v < 0.0 and side != 0.0 and 0.0 < t < 1.0:
        lat = dx * nx + dy * ny
        if lat * side < 0.0:
            return -(abs(lat) + width + r), side * nx, side * ny
    return (v if v < 0.0 else 0.0), ux, uy


@numba.njit(cache=True, inline="always")
def project_lane(pos, yaw, half, inv_mass, i, j, vx, vy, width, side, anchor_j, k):
    """Push i out of the lane; the ghost point is rigidly attached to j (inverse mass ``w_j``, 0 with ``anchor_j``)."""
    return project_lane_cs(pos, yaw, math.cos(yaw[j]), math.sin(yaw[j]), half, inv_mass, i, j, vx, vy, width, side,
                           anchor_j, k)


@numba.njit(cache=True, inline="always")
def project_lane_cs(pos, yaw, cj, sj, half, inv_mass, i, j, vx, vy, width, side, anchor_j, k):
    """:func:`project_lane` with the cosine and sine of ``yaw[j]`` given (see :func:`lane_value_cs`)."""
    c, ux, uy = lane_value_cs(pos, yaw, cj, sj, half, i, j, vx, vy, width, side)
    wi = inv_mass[i]
    wj = 0.0 if anchor_j else inv_mass[j]
    if c >= 0.0 or wi + wj <= 0.0:
        return c
    _correct_pair(pos, i, j, wi, wj, k * c / (wi + wj), ux, uy)
    return c


# --- heat point, focal-point symmetry, visual balance (eq. 9-12) --------------


@numba.njit(cache=True, inline="always")
def _mass_centre_target(pos, yaw, mem, wt, kind, tx, ty, ref):
    tot = 0.0
    mx = 0.0
    my = 0.0
    for a in range(mem.shape[0]):
        tot += wt[a]
        mx += wt[a] * pos[mem[a], 0]
        my += wt[a] * pos[mem[a], 1]
    mx /= tot
    my /= tot
    if ref < 0:
        return mx, my, tx, ty
    c = math.cos(yaw[ref])
    s = math.sin(yaw[ref])
    wx = c * tx - s * ty
    wy = s * tx + c * ty
    if kind == 0:  # heat point relative to particle ref
        return mx, my, pos[ref, 0] + wx, pos[ref, 1] + wy
    # symmetry: project m onto the ray from p_ref along w (eq. 11)
    vv = wx * wx + wy * wy
    t = 0.0
    if vv > 0.0:
        t = max(0.0, ((mx - pos[ref, 0]) * wx + (my - pos[ref, 1]) * wy) / vv)
    return mx, my, pos[ref, 0] + t * wx, pos[ref, 1] + t * wy


@numba.njit(cache=True, inline="always")
def mass_centre_value(pos, yaw, mem, wt, kind, tx, ty, ref):
    """Heat point (eq. 9), focal-point symmetry (eq. 11) and visual balance (eq. 12).

    ``m`` is the ``wt``-weighted mean of the centres of ``mem`` (masses for a
    heat point, footprint areas for visual balance). The target ``q`` is
    ``(tx, ty)`` in the floor frame when ``ref < 0``; with ``kind == 0`` and
    ``ref >= 0`` it is the offset ``(tx, ty)`` in particle ``ref``'s frame;
    with ``kind == 1`` (symmetry) it is the projection of ``m`` onto the
    ray from ``p_ref`` along ``(tx, ty)`` (in ``ref``'s frame).
    ``C = 0.5 |m - q|^2``; returns ``(C, ex, ey)`` with ``e = m - q``, so
    ``grad_{p_j} C = (wt_j / sum wt) e`` (eq. 10, q held fixed).
    """
    mx, my, qx, qy = _mass_centre_target(pos, yaw, mem, wt, kind, tx, ty, ref)
    ex = mx - qx
    ey = my - qy
    return 0.5 * (ex * ex + ey * ey), ex, ey


@numba.njit(cache=True, inline="always")
def project_mass_centre(pos, yaw, inv_mass, mem, wt, kind, tx, ty, ref, k):
    """Eq. (2)-(3) for :func:`mass_centre_value`: shift the movable members; returns C before."""
    c, ex, ey = mass_centre_value(pos, yaw, mem, wt, kind, tx, ty, ref)
    tot = wt.sum()
    g2 = 0.0
    for a in range(mem.shape[0]):
        g = wt[a] / tot
        g2 += inv_mass[mem[a]] * g * g * (ex * ex + ey * ey)
    if c <= 0.0 or g2 <= 0.0:
        return c
    s = k * c / g2
    for a in range(mem.shape[0]):
        g = wt[a] / tot
        j = mem[a]
        pos[j, 0] -= s * inv_mass[j] * g * ex
        pos[j, 1] -= s * inv_mass[j] * g * ey
    return c


# --- vertical stacking (eq. 18-19) --------------------------------------------


@numba.njit(cache=True, inline="always")
def stack_value(pos, z, height, i, j):
    """Object j stacked on object i: ``(C_z, C_x, C_y)`` of eq. (18)-(19).

    ``C_z = z_j - (z_i + (h_i + h_j) / 2)`` (centres), ``C_x = x_j - x_i``,
    ``C_y = y_j - y_i`` (signed; the paper's ``|x_j - x_i|`` is their
    magnitude). Each has gradient +1 for j and -1 for i on its coordinate.
    """
    return (z[j] - (z[i] + 0.5 * (height[i] + height[j])), pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1])


@numba.njit(cache=True, inline="always")
def stack_yaw_value(yaw, i, j):
    """Object j stacked on object i lies square on it: ``C = yaw_j - yaw_i`` wrapped to [-pi/2, pi/2).

    Either way round counts (a book may lie reversed on the one below, not
    across it), so a smaller object stays within the footprint of the one
    it stands on. Gradient +1 for j and -1 for i. Not in the paper's eq.
    (18)-(19), which leave the yaw free: a pile of books then turns every
    which way, and the turned ones overhang the one below.
    """
    return (yaw[j] - yaw[i] + 0.5 * math.pi) % math.pi - 0.5 * math.pi


@numba.njit(cache=True, inline="always")
def project_stack(pos, yaw, z, height, inv_mass, z_inv_mass, i, j, k):
    """Eq. (6) on each of the three stacking constraints and on :func:`stack_yaw_value`;
    ``z_inv_mass`` 0 = resting on the floor."""
    cz, cx, cy = stack_value(pos, z, height, i, j)
    cyaw = stack_yaw_value(yaw, i, j)
    wz = z_inv_mass[i] + z_inv_mass[j]
    if wz > 0.0:
        z[i] += k * cz * z_inv_mass[i] / wz
        z[j] -= k * cz * z_inv_mass[j] / wz
    w = inv_mass[i] + inv_mass[j]
    if w > 0.0:
        pos[i, 0] += k * cx * inv_mass[i] / w
        pos[j, 0] -= k * cx * inv_mass[j] / w
        pos[i, 1] += k * cy * inv_mass[i] / w
        pos[j, 1] -= k * cy * inv_mass[j] / w
        yaw[i] += k * cyaw * inv_mass[i] / w
        yaw[j] -= k * cyaw * inv_mass[j] / w
    return cz, cx, cy


# --- groups (Sec. 3.2) --------------------------------------------------------


@numba.njit(cache=True)
def rigid_fit(pos, yaw, inv_mass, g, mem, local, solid):
    """Best rigid pose ``(x, y, yaw)`` of group particle ``g`` for its members (2D shape matching).

    Members ``mem`` sit at ``local (m, 3)`` = ``(x, y, yaw)`` in the group
    frame. The group particle itself takes part with weight equal to the
    members' total mass (so constraints on the group move it), at local
    ``(0, 0, 0)``. Weights are masses (a pinned member weighs 1e12). The
    rotation is the weighted Procrustes angle of the positions together with
    each particle's yaw as a vote (weighted like a position at the group's
    typical radius).
    """
    m = mem.shape[0]
    wts = np.empty(m + 1)
    px = np.empty(m + 1)
    py = np.empty(m + 1)
    lx = np.empty(m + 1)
    ly = np.empty(m + 1)
    msum = 0.0
    for a in range(m):
        w = inv_mass[mem[a]]
        wts[a] = 1e12 if w <= 0.0 else 1.0 / w
        msum += wts[a]
        px[a] = pos[mem[a], 0]
        py[a] = pos[mem[a], 1]
        lx[a] = local[a, 0]
        ly[a] = local[a, 1]
    # an item the sweep's constraints moved off its place in the group weighs as much as all the members:
    # a wall pushing one member moves the group as one body, not by that member's share of the mass
    cg = math.cos(yaw[g])
    sg = math.sin(yaw[g])
    for a in range(m):
        if solid[mem[a]] and wts[a] < 1e11:
            ex = pos[mem[a], 0] - (pos[g, 0] + cg * local[a, 0] - sg * local[a, 1])
            ey = pos[mem[a], 1] - (pos[g, 1] + sg * local[a, 0] + cg * local[a, 1])
            if ex * ex + ey * ey > 1e-12:
                wts[a] = max(wts[a], msum)
    wts[m] = msum if inv_mass[g] > 0.0 else 1e15
    px[m] = pos[g, 0]
    py[m] = pos[g, 1]
    lx[m] = 0.0
    ly[m] = 0.0
    tot = wts.sum()
    cx = (wts * px).sum() / tot
    cy = (wts * py).sum() / tot
    lcx = (wts * lx).sum() / tot
    lcy = (wts * ly).sum() / tot
    sc = 0.0
    sd = 0.0
    spread = 0.0
    for a in range(m + 1):
        ax = lx[a] - lcx
        ay = ly[a] - lcy
        bx = px[a] - cx
        by = py[a] - cy
        sd += wts[a] * (ax * bx + ay * by)
        sc += wts[a] * (ax * by - ay * bx)
        spread += wts[a] * (ax * ax + ay * ay)
    # orientation votes: each particle's yaw (less its local yaw) counts like a
    # position at the group's typical radius, so a turn of the group particle
    # (a Facing constraint on the group) turns the group
    rho2 = spread / tot if spread > 1e-9 * tot else 1.0
    sc += GVOTE * wts[m] * rho2 * math.sin(yaw[g])
    sd += GVOTE * wts[m] * rho2 * math.cos(yaw[g])
    for a in range(m):
        sc += wts[a] * rho2 * math.sin(yaw[mem[a]] - local[a, 2])
        sd += wts[a] * rho2 * math.cos(yaw[mem[a]] - local[a, 2])
    th = math.atan2(sc, sd)
    c = math.cos(th)
    s = math.sin(th)
    return cx - (c * lcx - s * lcy), cy - (s * lcx + c * lcy), th


@numba.njit(cache=True)
def project_rigid(pos, yaw, inv_mass, g, mem, local, k, solid):
    """Rigid group: fit the group pose (:func:`rigid_fit`) and move every member towards its place in it.

    Constraint per member: ``C = |p_k - (p_g + R(yaw_g) l_k)|`` (and the yaw
    error); with ``k = 1`` the members end exactly rigid relative to each
    other, i.e. corrections on any member act on the group as a whole.
    Returns the sum of squared member errors before the move (metres^2 plus
    radians^2).
    """
    gx, gy, th = rigid_fit(pos, yaw, inv_mass, g, mem, local, solid)
    c = math.cos(th)
    s = math.sin(th)
    err = 0.0
    if inv_mass[g] > 0.0:
        pos[g, 0] = gx
        pos[g, 1] = gy
        yaw[g] = th
    for a in range(mem.shape[0]):
        q = mem[a]
        tx = gx + c * local[a, 0] - s * local[a, 1]
        ty = gy + s * local[a, 0] + c * local[a, 1]
        dy = wrap_angle(th + local[a, 2] - yaw[q])
        ex = tx - pos[q, 0]
        ey = ty - pos[q, 1]
        err += ex * ex + ey * ey + dy * dy
        if inv_mass[q] > 0.0:
            pos[q, 0] += k * ex
            pos[q, 1] += k * ey
            yaw[q] += k * dy
    return err


@numba.njit(cache=True)
def rigid_residual(pos, yaw, inv_mass, g, mem, local):
    """Sum of squared member errors of a rigid group at the pose of particle ``g`` (no fit, no move)."""
    c = math.cos(yaw[g])
    s = math.sin(yaw[g])
    err = 0.0
    for a in range(mem.shape[0]):
        q = mem[a]
        ex = pos[g, 0] + c * local[a, 0] - s * local[a, 1] - pos[q, 0]
        ey = pos[g, 1] + s * local[a, 0] + c * local[a, 1] - pos[q, 1]
        dy = wrap_angle(yaw[g] + local[a, 2] - yaw[q])
        err += ex * ex + ey * ey + dy * dy
    return err


@numba.njit(cache=True)
def curve_point(pos, yaw, g, kind, par, qx, qy):
    """Nearest point of group ``g``'s curve to ``(qx, qy)``: ``(x, y, s, tx, ty, length)``.

    The curve lives in the group particle's frame. ``kind == 0``: the
    segment ``(par[0], par[1]) -> (par[2], par[3])``. ``kind == 1``: the
    arc of radius ``R = par[2]`` about the local centre ``(par[0], par[1])``
    from angle ``par[3]`` to ``par[4]`` (radians, counter-clockwise from the
    local +x axis). ``s`` is the arc length of that point from the curve's
    start (the parametric coordinate that orders the members), ``t`` the
    unit tangent in the direction of increasing ``s``.
    """
    return _curve_point_cs(pos, g, math.cos(yaw[g]), math.sin(yaw[g]), kind, par, qx, qy)


@numba.njit(cache=True, inline="always")
def _curve_point_cs(pos, g, c, s, kind, par, qx, qy):
    """:func:`curve_point` with the cosine and sine of the group's yaw given (hoisted by the loops over members)."""
    rx = qx - pos[g, 0]
    ry = qy - pos[g, 1]
    lx = c * rx + s * ry
    ly = -s * rx + c * ry
    if kind == 0:
        ex = par[2] - par[0]
        ey = par[3] - par[1]
        ll = math.sqrt(ex * ex + ey * ey)
        t = 0.0
        if ll > 0.0:
            t = min(ll, max(0.0, ((lx - par[0]) * ex + (ly - par[1]) * ey) / ll))
        ux = ex / ll if ll > 0.0 else 1.0
        uy = ey / ll if ll > 0.0 else 0.0
        px = par[0] + t * ux
        py = par[1] + t * uy
        length = ll
        sv = t
        tlx, tly = ux, uy
    else:
        r = par[2]
        a0 = par[3]
        span = par[4] - par[3]
        a = math.atan2(ly - par[1], lx - par[0])
        da = mod_tau(a - a0)
        if da > span:  # outside the arc: nearest end
            if da - span < 2.0 * math.pi - da:
                da = span
            else:
                da = 0.0
        ang = a0 + da
        ca = math.cos(ang)
        sa = math.sin(ang)
        px = par[0] + r * ca
        py = par[1] + r * sa
        length = r * span
        sv = r * da
        tlx, tly = -sa, ca
    return (pos[g, 0] + c * px - s * py, pos[g, 1] + s * px + c * py, sv,
            c * tlx - s * tly, s * tlx + c * tly, length)


@numba.njit(cache=True)
def curve_values(pos, yaw, g, kind, par, mem, tol, gap):
    """Residuals of a curve group: ``(sum of squares, largest)`` over its constraints.

    Per member: ``C = max(0, |p_k - q_k| - tol)`` with ``q_k`` its nearest
    curve point (a distance inequality to an infinite-mass particle, Sec.
    3.2). Per consecutive pair in ``mem`` (the parametric order):
    ``C = min(0, s_{k+1} - s_k - gap)``: members keep their order along the
    curve, at least ``gap`` metres apart in arc length.
    """
    sq = 0.0
    mx = 0.0
    prev = 0.0
    cg = math.cos(yaw[g])
    sg = math.sin(yaw[g])
    for a in range(mem.shape[0]):
        q = mem[a]
        x, y, sv, tx, ty, length = _curve_point_cs(pos, g, cg, sg, kind, par, pos[q, 0], pos[q, 1])
        d = math.sqrt((pos[q, 0] - x) ** 2 + (pos[q, 1] - y) ** 2) - tol
        if d > 0.0:
            sq += d * d
            mx = max(mx, d)
        if a > 0:
            o = sv - prev - gap
            if o < 0.0:
                sq += o * o
                mx = max(mx, -o)
        prev = sv
    return sq, mx


@numba.njit(cache=True)
def project_curve(pos, yaw, inv_mass, g, kind, par, mem, tol, gap, k, measure=True):
    """Project a curve group's constraints (see :func:`curve_values`), members in parametric order.

    The curve point of each member is a ghost rigidly attached to the group
    particle: its correction moves the group by the group's inverse mass
    (0 gives the paper's infinite-mass curve point). The ordering
    constraint moves consecutive members apart along their tangents.
    Returns ``curve_values`` before the move (``(0, 0)`` without ``measure``,
    which the solver loop passes: it measures once per iteration elsewhere).
    """
    sq, mx = curve_values(pos, yaw, g, kind, par, mem, tol, gap) if measure else (0.0, 0.0)
    wg = inv_mass[g]
    cg = math.cos(yaw[g])  # the projections below move positions only: the group's yaw holds
    sg = math.sin(yaw[g])
    m = mem.shape[0]
    # each member's arc length and tangent, kept for the ordering loop while neither the member nor
    # the group has moved since (the same floats as computing them again there)
    arc_s = np.empty(m)
    tan_x = np.empty(m)
    tan_y = np.empty(m)
    fresh = np.empty(m, dtype=np.bool_)
    group_moved = False
    for a in range(m):
        q = mem[a]
        x, y, sv, tx, ty, length = _curve_point_cs(pos, g, cg, sg, kind, par, pos[q, 0], pos[q, 1])
        arc_s[a] = sv
        tan_x[a] = tx
        tan_y[a] = ty
        fresh[a] = True
        dx = pos[q, 0] - x
        dy = pos[q, 1] - y
        d = math.sqrt(dx * dx + dy * dy)
        c = d - tol
        wq = inv_mass[q]
        if c > 0.0 and wq + wg > 0.0:
            s = k * c / (d * (wq + wg))
            pos[q, 0] -= s * wq * dx
            pos[q, 1] -= s * wq * dy
            pos[g, 0] += s * wg * dx
            pos[g, 1] += s * wg * dy
            fresh[a] = False
            group_moved = group_moved or wg > 0.0  # every curve point kept so far has moved with it
    if group_moved:
        fresh[:] = False
    for a in range(m - 1):
        q0 = mem[a]
        q1 = mem[a + 1]
        for b in range(a, a + 2):
            if not fresh[b]:
                qb = mem[b]
                x, y, arc_s[b], tan_x[b], tan_y[b], length = _curve_point_cs(pos, g, cg, sg, kind, par, pos[qb, 0],
                                                                             pos[qb, 1])
                fresh[b] = True
        o = arc_s[a + 1] - arc_s[a] - gap
        w0 = inv_mass[q0]
        w1 = inv_mass[q1]
        if o < 0.0 and w0 + w1 > 0.0:
            sc = k * o / (w0 + w1)
            pos[q0, 0] += sc * w0 * tan_x[a]
            pos[q0, 1] += sc * w0 * tan_y[a]
            pos[q1, 0] -= sc * w1 * tan_x[a + 1]
            pos[q1, 1] -= sc * w1 * tan_y[a + 1]
            fresh[a + 1] = False  # q1 moved: measured again as the next pair's first
    return sq, mx
