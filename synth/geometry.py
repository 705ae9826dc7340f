"""Geometry kernels of the layout solver: oriented rectangles and the floor region.

Conventions (see ``../shared/ARCHITECTURE.md``): floor frame in metres, z up;
``yaw_rad`` is counter-clockwise about z and 0 means the object's front
(its +y face) looks along floor +y. An object's footprint is the rectangle
of half extents ``half_m = (width / 2, depth / 2)`` centred on ``pos_m``,
with its x axis ``u = (cos yaw, sin yaw)`` and its front axis
``v = (-sin yaw, cos yaw)``.

The floor region the objects must stay on (container minus holes minus
forbidden zones) is held as flat arrays, so the numba kernels can use it:

- ``segs (m, 4)`` float64: every boundary edge ``(x0, y0, x1, y1)`` of every
  ring, oriented so that the region lies to the LEFT of each edge;
- ``reflex (r, 2)`` float64: the region's reflex vertices (hole corners,
  inner corners of an L), the only boundary points that can poke into a
  footprint whose corners all lie inside the region.

The kernels are compiled with numba (``cache=True``) and also callable from
Python, which is how the tests exercise them.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import shapely
import shapely.geometry
from shapely.geometry.polygon import orient

__all__ = [
    "convex_overlap_areas",
    "rect_corners",
    "rect_polygon",
    "sat_mtv",
    "sat_mtv_s",
    "point_rect_push",
    "point_rect_push_s",
    "region_arrays",
    "region_signed_distance",
    "region_signed_distance_s",
    "point_in_region",
    "wall_normals",
    "merge_walls",
    "rect_gap_s",
]


@numba.njit(cache=True)
def rect_corners(pos_m, yaw_rad, half_m):
    """Corners of an oriented footprint, counter-clockwise, shape (4, 2) float64.

    Parameters
    ----------
    pos_m : ndarray of shape (2,), float64
        Centre of the footprint.
    yaw_rad : float
        Counter-clockwise rotation about z.
    half_m : ndarray of shape (2,), float64
        Half width and half depth.

    Examples
    --------
    >>> import numpy as np
    >>> rect_corners(np.zeros(2), 0.0, np.array([1.0, 0.5])).tolist()
    [[-1.0, -0.5], [1.0, -0.5], [1.0, 0.5], [-1.0, 0.5]]
    """
    c = math.cos(yaw_rad)
    s = math.sin(yaw_rad)
    out = np.empty((4, 2))
    sx = (-1.0, 1.0, 1.0, -1.0)
    sy = (-1.0, -1.0, 1.0, 1.0)
    for k in range(4):
        lx = sx[k] * half_m[0]
        ly = sy[k] * half_m[1]
        out[k, 0] = pos_m[0] + c * lx - s * ly
        out[k, 1] = pos_m[1] + s * lx + c * ly
    return out


def rect_polygon(pos_m, yaw_rad, half_m) -> shapely.geometry.Polygon:
    """The footprint as a shapely Polygon (same corners as :func:`rect_corners`)."""
    return shapely.geometry.Polygon(
        rect_corners(np.asarray(pos_m, dtype=np.float64), float(yaw_rad), np.asarray(half_m, dtype=np.float64))
    )


@numba.njit(cache=True)
def sat_mtv(pa, yaw_a, half_a, pb, yaw_b, half_b):
    """Separating-axis test of two oriented rectangles, with the minimum translation.

    Parameters
    ----------
    pa, pb : ndarray of shape (2,), float64
        Centres of rectangles A and B.
    yaw_a, yaw_b : float
        Their yaws in radians.
    half_a, half_b : ndarray of shape (2,), float64
        Their half extents (half width, half depth).

    Returns
    -------
    depth : float
        Penetration depth in metres: the length of the shortest translation
        of B that separates it from A. 0.0 when the rectangles are apart (or
        just touch); never negative.
    nx, ny : float
        Unit direction of that translation (from A towards B). Moving B by
        ``depth * (nx, ny)`` (or A by the opposite) makes them touch.

    Examples
    --------
    >>> import numpy as np
    >>> h = np.array([1.0, 1.0])
    >>> d, nx, ny = sat_mtv(np.zeros(2), 0.0, h, np.array([1.5, 0.2]), 0.0, h)
    >>> round(d, 9), nx, ny
    (0.5, 1.0, 0.0)
    """
    return sat_mtv_s(pa[0], pa[1], yaw_a, half_a[0], half_a[1], pb[0], pb[1], yaw_b, half_b[0], half_b[1])


@numba.njit(cache=True)
def sat_mtv_s(pax, pay, yaw_a, hax, hay, pbx, pby, yaw_b, hbx, hby):
    """:func:`sat_mtv` on scalars (centre x, y, yaw, half width, half depth of A, then of B); no allocation."""
    ca = math.cos(yaw_a)
    sa = math.sin(yaw_a)
    cb = math.cos(yaw_b)
    sb = math.sin(yaw_b)
    # axes: ua, va, ub, vb
    ax = (ca, -sa, cb, -sb)
    ay = (sa, ca, sb, cb)
    dx = pbx - pax
    dy = pby - pay
    best = np.inf
    bnx = 0.0
    bny = 0.0
    for k in range(4):
        x = ax[k]
        y = ay[k]
        ra = hax * abs(x * ca + y * sa) + hay * abs(-x * sa + y * ca)
        rb = hbx * abs(x * cb + y * sb) + hby * abs(-x * sb + y * cb)
        d = dx * x + dy * y
        ov = ra + rb - abs(d)
        if ov <= 0.0:
            return 0.0, 0.0, 0.0
        if ov < best:
            best = ov
            if d >= 0.0:
                bnx = x
                bny = y
            else:
                bnx = -x
                bny = -y
    return best, bnx, bny


@numba.njit(cache=True)
def point_rect_push(q, pos_m, yaw_rad, half_m):
    """How far a point lies inside an oriented rectangle, and the way out.

    Parameters
    ----------
    q : ndarray of shape (2,), float64
        The point.
    pos_m, yaw_rad, half_m
        The rectangle, as in :func:`rect_corners`.

    Returns
    -------
    depth : float
        Shortest distance the RECTANGLE must move so that ``q`` is no longer
        strictly inside it; 0.0 when ``q`` is outside.
    nx, ny : float
        Unit direction to move the rectangle.
    """
    return point_rect_push_s(q[0], q[1], pos_m[0], pos_m[1], yaw_rad, half_m[0], half_m[1])


@numba.njit(cache=True)
def point_rect_push_s(qx, qy, px, py, yaw_rad, hx, hy):
    """:func:`point_rect_push` on scalars; no allocation."""
    c = math.cos(yaw_rad)
    s = math.sin(yaw_rad)
    rx = qx - px
    ry = qy - py
    lx = c * rx + s * ry
    ly = -s * rx + c * ry
    ox = hx - abs(lx)
    oy = hy - abs(ly)
    if ox <= 0.0 or oy <= 0.0:
        return 0.0, 0.0, 0.0
    if ox <= oy:
        sg = -1.0 if lx >= 0.0 else 1.0
        return ox, sg * c, sg * s
    sg = -1.0 if ly >= 0.0 else 1.0
    return oy, -sg * s, sg * c


def _ring_segments(coords: np.ndarray) -> np.ndarray:
    xy = np.asarray(coords, dtype=np.float64)[:, :2]
    return np.concatenate([xy[:-1], xy[1:]], axis=1)


def _ring_reflex(coords: np.ndarray) -> np.ndarray:
    """Vertices of a ring (region on the left) where the boundary turns right."""
    xy = np.asarray(coords, dtype=np.float64)[:-1, :2]
    if len(xy) < 3:
        return np.zeros((0, 2))
    e_in = xy - np.roll(xy, 1, axis=0)
    e_out = np.roll(xy, -1, axis=0) - xy
    cross = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
    return xy[cross < -1e-12]


def region_arrays(region) -> tuple[np.ndarray, np.ndarray]:
    """Flatten a shapely (Multi)Polygon into the solver's boundary arrays.

    Parameters
    ----------
    region : shapely Polygon or MultiPolygon
        Where objects may stand; holes are obstacles.

    Returns
    -------
    segs : ndarray of shape (m, 4), float64
        Boundary edges ``(x0, y0, x1, y1)``, region on the left of each.
    reflex : ndarray of shape (r, 2), float64
        Reflex vertices of the region.

    Examples
    --------
    >>> import shapely.geometry
    >>> segs, reflex = region_arrays(shapely.geometry.box(0, 0, 2, 1))
    >>> segs.shape, reflex.shape
    ((4, 4), (0, 2))
    """
    parts = list(getattr(region, "geoms", [region]))
    segs, reflex = [], []
    for p in parts:
        if p.is_empty or p.geom_type != "Polygon":
            continue
        p = orient(p, 1.0)
        for ring in [p.exterior, *p.interiors]:
            segs.append(_ring_segments(ring.coords))
            reflex.append(_ring_reflex(ring.coords))
    if not segs:
        return np.zeros((0, 4)), np.zeros((0, 2))
    return np.ascontiguousarray(np.concatenate(segs)), np.ascontiguousarray(np.concatenate(reflex).reshape(-1, 2))


@numba.njit(cache=True)
def _closest_on_segment(qx, qy, x0, y0, x1, y1):
    ex = x1 - x0
    ey = y1 - y0
    ll = ex * ex + ey * ey
    t = 0.0
    if ll > 0.0:
        t = ((qx - x0) * ex + (qy - y0) * ey) / ll
        if t < 0.0:
            t = 0.0
        elif t > 1.0:
            t = 1.0
    return x0 + t * ex, y0 + t * ey


@numba.njit(cache=True)
def point_in_region(q, segs):
    """Even-odd test of a point against the region's boundary edges (bool).

    Points exactly on the boundary may go either way.
    """
    return _point_in_region_s(q[0], q[1], segs)


@numba.njit(cache=True, inline="always")
def _point_in_region_s(qx, qy, segs):
    inside = False
    for k in range(segs.shape[0]):
        x0 = segs[k, 0]
        y0 = segs[k, 1]
        x1 = segs[k, 2]
        y1 = segs[k, 3]
        if (y0 > qy) != (y1 > qy):
            xc = x0 + (qy - y0) * (x1 - x0) / (y1 - y0)
            if qx < xc:
                inside = not inside
    return inside


@numba.njit(cache=True)
def region_signed_distance(q, segs):
    """Signed distance of a point to the region boundary, and the way inwards.

    Parameters
    ----------
    q : ndarray of shape (2,), float64
    segs : ndarray of shape (m, 4), float64
        From :func:`region_arrays`.

    Returns
    -------
    dist : float
        Distance to the nearest boundary point, positive inside the region,
        negative outside (``-inf`` for an empty region).
    gx, gy : float
        Gradient of ``dist`` with respect to ``q`` (unit length): the
        direction in which a point goes deeper into the region.
    """
    return region_signed_distance_s(q[0], q[1], segs)


@numba.njit(cache=True, inline="always")
def region_signed_distance_s(qx, qy, segs):
    """:func:`region_signed_distance` of the point ``(qx, qy)``; no allocation."""
    best = np.inf
    bx = 0.0
    by = 0.0
    bk = -1
    for k in range(segs.shape[0]):
        cx, cy = _closest_on_segment(qx, qy, segs[k, 0], segs[k, 1], segs[k, 2], segs[k, 3])
        d2 = (qx - cx) ** 2 + (qy - cy) ** 2
        if d2 < best:
            best = d2
            bx = cx
            by = cy
            bk = k
    if bk < 0:
        return -np.inf, 0.0, 0.0
    d = math.sqrt(best)
    if d < 1e-12:
        # on the boundary: use the inward (left) normal of the nearest edge
        ex = segs[bk, 2] - segs[bk, 0]
        ey = segs[bk, 3] - segs[bk, 1]
        el = math.hypot(ex, ey)
        if el > 0.0:
            return 0.0, -ey / el, ex / el
        return 0.0, 0.0, 0.0
    if _point_in_region_s(qx, qy, segs):
        return d, (qx - bx) / d, (qy - by) / d
    return -d, (bx - qx) / d, (by - qy) / d


@numba.njit(cache=True)
def convex_overlap_areas(corners, ij):
    """Area of ``corners[i] ∩ corners[j]`` for each row ``(i, j)`` of ``ij (p, 2)``.

    ``corners (n, 4, 2)``: convex quadrilaterals, counter-clockwise (the
    footprints' corners). ``corners[i]`` is clipped by the four edges of
    ``corners[j]`` (Sutherland-Hodgman) and the shoelace formula gives the
    area; like GEOS's overlay, exact up to rounding (about 1e-15 m^2 here).
    """
    out = np.zeros(ij.shape[0])
    buf_a = np.empty((16, 2))
    buf_b = np.empty((16, 2))
    for p in range(ij.shape[0]):
        i = ij[p, 0]
        j = ij[p, 1]
        m = 4
        for k in range(4):
            buf_a[k, 0] = corners[i, k, 0]
            buf_a[k, 1] = corners[i, k, 1]
        for e in range(4):
            ax = corners[j, e, 0]
            ay = corners[j, e, 1]
            ex = corners[j, (e + 1) % 4, 0] - ax
            ey = corners[j, (e + 1) % 4, 1] - ay
            q = 0
            for k in range(m):
                px = buf_a[k, 0]
                py = buf_a[k, 1]
                nx = buf_a[(k + 1) % m, 0]
                ny = buf_a[(k + 1) % m, 1]
                dp = ex * (py - ay) - ey * (px - ax)  # >= 0: on the inner (left) side
                dn = ex * (ny - ay) - ey * (nx - ax)
                if dp >= 0.0:
                    buf_b[q, 0] = px
                    buf_b[q, 1] = py
                    q += 1
                if (dp >= 0.0) != (dn >= 0.0):
                    t = dp / (dp - dn)
                    buf_b[q, 0] = px + t * (nx - px)
                    buf_b[q, 1] = py + t * (ny - py)
                    q += 1
            m = q
            if m < 3:
                break
            for k in range(m):
                buf_a[k, 0] = buf_b[k, 0]
                buf_a[k, 1] = buf_b[k, 1]
        if m < 3:
            continue
        a2 = 0.0
        for k in range(m):
            a2 += buf_a[k, 0] * buf_a[(k + 1) % m, 1] - buf_a[(k + 1) % m, 0] * buf_a[k, 1]
        out[p] = max(0.0, 0.5 * a2)
    return out


def wall_normals(walls_m: np.ndarray, container) -> np.ndarray:
    """Unit normals of wall segments pointing into the container.

    Parameters
    ----------
    walls_m : ndarray of shape (k, 2, 2), float64
        Wall segments ``[[x0, y0], [x1, y1]]``.
    container : shapely Polygon
        The floor; the normal points to the side of each wall the floor is on.

    Returns
    -------
    ndarray of shape (k, 2), float64

    Examples
    --------
    >>> import numpy as np, shapely.geometry
    >>> wall_normals(np.array([[[0.0, 0.0], [2.0, 0.0]]]), shapely.geometry.box(0, 0, 2, 2)).tolist()
    [[-0.0, 1.0]]
    """
    walls = np.asarray(walls_m, dtype=np.float64).reshape(-1, 2, 2)
    out = np.zeros((len(walls), 2))
    e = walls[:, 1] - walls[:, 0]
    length = np.hypot(e[:, 0], e[:, 1])
    ok = length > 0.0
    if not ok.any():
        return out
    a, b, e, length = walls[ok, 0], walls[ok, 1], e[ok], length[ok]
    left = np.stack([-e[:, 1], e[:, 0]], axis=1) / length[:, None]
    # compare how much floor lies in a strip on either side of the wall (all strips in one GEOS call)
    off = np.maximum(0.05, 0.25 * length)[:, None] * left
    strips = shapely.polygons(np.concatenate([np.stack([a, b, b + off, a + off], axis=1),
                                              np.stack([a, b, b - off, a - off], axis=1)]))
    area = shapely.area(shapely.intersection(container, strips))
    m = len(a)
    out[ok] = np.where((area[:m] >= area[m:])[:, None], left, -left)
    return out


def merge_walls(walls_m: np.ndarray, tol_m: float = 0.05) -> np.ndarray:
    """Join chains of wall segments that form one straight wall.

    A segmented floor outline gives a wall as many short, slightly bent
    pieces; the solver wants the whole wall, so that a sofa can stand
    along it. Consecutive segments (each starting where the previous ended,
    within ``tol_m``) are merged while every vertex of the chain stays
    within ``tol_m`` of the line from its first to its last point. A chain
    that closes a ring is joined across the ring's start too.

    Parameters
    ----------
    walls_m : ndarray of shape (k, 2, 2), float64
        Wall segments in outline order.
    tol_m : float
        Largest distance of a chain vertex from the merged segment.

    Returns
    -------
    ndarray of shape (k', 2, 2), float64, k' <= k

    Examples
    --------
    >>> import numpy as np
    >>> w = np.array([[[0, 0], [1, 0.01]], [[1, 0.01], [2, 0]], [[2, 0], [2, 1]]], dtype=float)
    >>> merge_walls(w).tolist()
    [[[0.0, 0.0], [2.0, 0.0]], [[2.0, 0.0], [2.0, 1.0]]]
    """
    walls = np.asarray(walls_m, dtype=np.float64).reshape(-1, 2, 2)
    if len(walls) < 2:
        return walls.copy()

    def straight(pts):
        a, b = pts[0], pts[-1]
        e = b - a
        length = float(np.hypot(*e))
        if length == 0.0:
            return False
        n = np.array([-e[1], e[0]]) / length
        return bool(np.all(np.abs((pts - a) @ n) <= tol_m))

    chains = [[walls[0, 0], walls[0, 1]]]
    for a, b in walls[1:]:
        cur = chains[-1]
        if np.hypot(*(a - cur[-1])) <= tol_m and straight(np.array(cur + [b])):
            cur.append(b)
        else:
            chains.append([a, b])
    if len(chains) > 1:
        first, last = chains[0], chains[-1]
        if np.hypot(*(first[0] - last[-1])) <= tol_m and straight(np.array(last + first[1:])):
            chains[0] = last + first[1:]
            chains.pop()
    return np.array([[c[0], c[-1]] for c in chains], dtype=np.float64).reshape(-1, 2, 2)


@numba.njit(cache=True)
def rect_gap_s(pax, pay, yaw_a, hax, hay, pbx, pby, yaw_b, hbx, hby):
    """Signed gap between two oriented rectangles A and B, and its gradient with respect to B's centre.

    Returns ``(gap, nx, ny)``: the Euclidean distance between the closest
    points of the two footprints when they are apart, minus the SAT
    penetration depth when they overlap (so the gap is continuous through
    contact); ``(nx, ny)`` is the unit direction from A towards B, which is
    ``d gap / d p_B`` (and ``-d gap / d p_A``) for translations.

    Examples
    --------
    >>> g, nx, ny = rect_gap_s(0.0, 0.0, 0.0, 1.0, 1.0, 3.0, 0.0, 0.0, 0.5, 0.5)
    >>> round(g, 9), nx, ny
    (1.5, 1.0, 0.0)
    """
    depth, nx, ny = sat_mtv_s(pax, pay, yaw_a, hax, hay, pbx, pby, yaw_b, hbx, hby)
    if depth > 0.0:
        return -depth, nx, ny
    ca = rect_corners(np.array([pax, pay]), yaw_a, np.array([hax, hay]))
    cb = rect_corners(np.array([pbx, pby]), yaw_b, np.array([hbx, hby]))
    best = np.inf
    bx = 1.0
    by = 0.0
    for side in range(2):
        for k in range(4):
            if side == 0:
                qx = cb[k, 0]
                qy = cb[k, 1]
            else:
                qx = ca[k, 0]
                qy = ca[k, 1]
            for e in range(4):
                if side == 0:
                    x0, y0, x1, y1 = ca[e, 0], ca[e, 1], ca[(e + 1) % 4, 0], ca[(e + 1) % 4, 1]
                else:
                    x0, y0, x1, y1 = cb[e, 0], cb[e, 1], cb[(e + 1) % 4, 0], cb[(e + 1) % 4, 1]
                cx, cy = _closest_on_segment(qx, qy, x0, y0, x1, y1)
                d2 = (qx - cx) ** 2 + (qy - cy) ** 2
                if d2 < best:
                    best = d2
                    if side == 0:  # corner of B minus point of A
                        bx = qx - cx
                        by = qy - cy
                    else:
                        bx = cx - qx
                        by = cy - qy
    d = math.sqrt(best)
    if d < 1e-12:
        dx = pbx - pax
        dy = pby - pay
        dl = math.hypot(dx, dy)
        if dl < 1e-12:
            return 0.0, 1.0, 0.0
        return 0.0, dx / dl, dy / dl
    return d, bx / d, by / d
