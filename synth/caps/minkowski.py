"""Minkowski sums and differences for CAPS spatial planning (paper section 3.2.3).

All polygons live in one plane (a support surface seen from above, floor
frame, metres). A footprint ``b_xy`` is a convex polygon given by its
vertices relative to the object's reference point (its footprint centre), so
``O^t`` is the footprint translated by ``t``.

- permitted translations ``T_p = {t : O^t ⊆ S}`` = ``S ⊖ O`` (S simple, possibly
  non-convex, holes allowed), computed exactly as
  ``(S - b0) \\ (∂S ⊕ (-O))``: a translate of a convex set lies inside ``S``
  iff one of its points does and it crosses no boundary edge of ``S``; each
  ``edge ⊕ (-O)`` is convex.
- forbidden translations ``T_f = {t : O^t ∩ F ≠ ∅}`` = ``F ⊕ (-O)`` for convex
  ``F`` (the convex-convex case, O'Rourke's edge merge).
- safe translations = ``T_p \\ T_f``.

Results are shapely geometries, exact up to floating point.
"""

from __future__ import annotations

import numpy as np
import shapely
import shapely.geometry
from shapely.geometry.polygon import orient

#: Grid (metres) of the snap-rounded overlay that unites the container edges' Minkowski sums and
#: subtracts them. GEOS's floating-point overlay of these sums (overlapping neighbours whose shared
#: corners differ by ulps) is not robust: on 10 of 5,000 random convex containers with a far box
#: beside them it dropped a permitted region (up to 1.8 m^2) or kept one where nothing fits. Snap
#: rounding to a nanometre is robust (0 of 5,000), moves areas by about perimeter x 1e-9 m, and
#: costs about twice the floating overlay (bench/caps.py).
OVERLAY_GRID_M = 1e-9

__all__ = [
    "OVERLAY_GRID_M",
    "convex_xy",
    "lowest_first",
    "minkowski_sum_convex",
    "minkowski_sums_convex",
    "minkowski_difference",
    "forbidden_translations",
    "safe_translations",
    "convex_pieces",
]


def convex_xy(geom) -> np.ndarray:
    """Counter-clockwise vertices of the convex hull of ``geom``.

    Parameters
    ----------
    geom : shapely geometry or array_like of shape (n, 2)

    Returns
    -------
    ndarray of shape (k, 2), float64
        Hull vertices, counter-clockwise, without the closing repeat.

    >>> convex_xy([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]]).shape
    (4, 2)
    """
    if not isinstance(geom, shapely.Geometry):
        geom = shapely.multipoints(np.asarray(geom, dtype=np.float64).reshape(-1, 2))
    hull = shapely.convex_hull(geom)
    if hull.geom_type != "Polygon" or hull.area <= 0:
        raise ValueError("`geom` must span an area (got a degenerate hull: point or segment)")
    hull = orient(hull, 1.0)
    return np.asarray(hull.exterior.coords, dtype=np.float64)[:-1]


def minkowski_sum_convex(a_xy, b_xy) -> np.ndarray:
    """Minkowski sum of two convex polygons by merging their edges by angle.

    Parameters
    ----------
    a_xy, b_xy : array_like of shape (n, 2) and (m, 2)
        Vertices of convex polygons (use :func:`convex_xy` for a hull).

    Returns
    -------
    ndarray of shape (n + m, 2), float64
        Vertices of ``A ⊕ B``, counter-clockwise (collinear vertices kept).

    >>> sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    >>> shapely.Polygon(minkowski_sum_convex(sq, sq)).area
    4.0
    """
    poly = minkowski_sums_convex([np.asarray(a_xy, dtype=np.float64)], b_xy)[0]
    return np.asarray(poly.exterior.coords, dtype=np.float64)[:-1]


def _ccw_lowest_first(p: np.ndarray) -> np.ndarray:
    """Batch of convex polygons (k, n, 2): counter-clockwise, lowest-leftmost vertex first."""
    x, y = p[..., 0], p[..., 1]
    area2 = np.sum(x[:, :-1] * y[:, 1:] - x[:, 1:] * y[:, :-1], axis=1) + (x[:, -1] * y[:, 0] - x[:, 0] * y[:, -1])
    if np.any(area2 < 0):
        p = np.where((area2 < 0)[:, None, None], p[:, ::-1], p)
    y = p[..., 1]
    ymin = y.min(axis=1, keepdims=True)
    tol = 1e-12 * (1.0 + np.abs(ymin))
    xkey = np.where(y <= ymin + tol, p[..., 0], np.inf)
    start = np.argmin(xkey, axis=1)
    idx = (start[:, None] + np.arange(p.shape[1])[None, :]) % p.shape[1]
    return np.take_along_axis(p, idx[..., None], axis=1)


def _edge_angles(e: np.ndarray) -> np.ndarray:
    """Polar angles in [0, 2 pi) of a batch of edge cycles (k, n, 2) starting at the lowest vertex.

    The first edge leaves the lowest vertex (angle in [0, pi)) and the last
    one enters it (angle in (pi, 2 pi]); rounding near 0 / 2 pi is folded
    accordingly so the merge order cannot wrap around.
    """
    ang = np.mod(np.arctan2(e[..., 1], e[..., 0]), 2 * np.pi)
    ang[:, 0] = np.where(ang[:, 0] > np.pi, ang[:, 0] - 2 * np.pi, ang[:, 0])
    ang[:, -1] = np.where(ang[:, -1] < np.pi / 2, ang[:, -1] + 2 * np.pi, ang[:, -1])
    return ang


def lowest_first(xy) -> np.ndarray:
    """A convex polygon's vertices (n, 2), counter-clockwise from its lowest-leftmost vertex.

    Polygons in this form can be passed to :func:`minkowski_sums_convex` with
    ``normalised=True``, which skips re-ordering them.
    """
    return _ccw_lowest_first(np.asarray(xy, dtype=np.float64)[None])[0]


def minkowski_sums_convex(polys_xy, b_xy, *, normalised: bool = False) -> np.ndarray:
    """``P_i ⊕ B`` for many convex polygons at once (vectorised edge merge).

    Parameters
    ----------
    polys_xy : sequence of array_like (n_i, 2), or ndarray (k, n, 2)
        Convex polygons, either orientation. Segments (2 vertices) are allowed.
    b_xy : array_like of shape (m, 2)
        A convex polygon.
    normalised : bool
        The polygons are already in :func:`lowest_first` order.

    Returns
    -------
    ndarray of shape (k,), object
        shapely Polygons with ``n + m`` vertices (collinear and repeated
        vertices kept).

    >>> sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    >>> [float(a) for a in shapely.area(minkowski_sums_convex([sq, sq[:2]], sq))]
    [4.0, 2.0]
    """
    b = np.asarray(b_xy, dtype=np.float64)
    if isinstance(polys_xy, np.ndarray) and polys_xy.ndim == 3:
        p = polys_xy.astype(np.float64)
    else:
        polys = [np.asarray(q, dtype=np.float64) for q in polys_xy]
        if not polys:
            return np.empty(0, dtype=object)
        n = max(len(q) for q in polys)
        p = np.empty((len(polys), n, 2))
        for i, q in enumerate(polys):
            p[i, : len(q)] = q
            p[i, len(q):] = q[-1]
    k = len(p)
    if k == 0:
        return np.empty(0, dtype=object)
    if not normalised:
        p = _ccw_lowest_first(p)
    bb = _ccw_lowest_first(b[None])[0]
    ep = np.concatenate([p[:, 1:], p[:, :1]], axis=1) - p
    eb = np.broadcast_to(np.concatenate([bb[1:], bb[:1]]) - bb, (k, len(bb), 2))
    edges = np.concatenate([ep, eb], axis=1)
    ang = np.concatenate([_edge_angles(ep), _edge_angles(eb.copy())], axis=1)
    order = np.argsort(ang, axis=1, kind="stable")
    steps = np.cumsum(np.take_along_axis(edges, order[..., None], axis=1), axis=1)
    start = (p[:, 0] + bb[0])[:, None, :]
    verts = np.concatenate([start, start + steps[:, :-1]], axis=1)
    return shapely.polygons(verts)


def _ring_edges(poly) -> np.ndarray:
    """Every boundary edge of a polygon or multipolygon, shape (m, 2, 2)."""
    segs = []
    for part in getattr(poly, "geoms", [poly]):
        for ring in [part.exterior, *part.interiors]:
            xy = np.asarray(ring.coords, dtype=np.float64)
            segs.append(np.stack([xy[:-1], xy[1:]], axis=1))
    return np.concatenate(segs) if segs else np.empty((0, 2, 2))


def minkowski_difference(container, b_xy):
    """Permitted translations ``{t : O^t ⊆ container}`` for a convex footprint.

    Parameters
    ----------
    container : shapely Polygon or MultiPolygon
        Simple polygon(s), possibly non-convex, holes allowed.
    b_xy : array_like of shape (m, 2)
        Convex footprint relative to its reference point.

    Returns
    -------
    shapely geometry
        Polygon, MultiPolygon or empty: the set of translations ``t``.

    >>> box = shapely.box(0, 0, 4, 2)
    >>> fp = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    >>> minkowski_difference(box, fp).bounds
    (0.5, 0.5, 3.5, 1.5)
    """
    b = np.asarray(b_xy, dtype=np.float64)
    if container.is_empty:
        return shapely.Polygon()
    if container.geom_type == "Polygon" and not container.interiors:
        ring = np.asarray(container.exterior.coords, dtype=np.float64)[:-1]
        if len(ring) <= 8 and _is_convex_ring(ring):
            return _convex_difference(ring, b)
    shifted = shapely.transform(container, lambda xy: xy - b[0])
    edges = _ring_edges(container)
    sums = minkowski_sums_convex(edges, -b)
    return shifted.difference(shapely.union_all(sums, grid_size=OVERLAY_GRID_M), grid_size=OVERLAY_GRID_M)


def _is_convex_ring(ring: np.ndarray) -> bool:
    e = np.concatenate([ring[1:], ring[:1]]) - ring
    e2 = np.concatenate([e[1:], e[:1]])
    cross = e[:, 0] * e2[:, 1] - e[:, 1] * e2[:, 0]
    scale = np.abs(e).max() ** 2
    return bool(np.all(cross >= -1e-12 * scale) or np.all(cross <= 1e-12 * scale))


def _convex_difference(ring: np.ndarray, b: np.ndarray):
    """``A ⊖ B`` for convex ``A``: every edge's half-plane moved inward by B's support.

    ``t + b ∈ A`` for all ``b`` iff ``n_i · t <= c_i - max_b n_i · b`` for every
    edge (outward normal ``n_i``); the half-planes are clipped one by one
    (Sutherland-Hodgman) starting from ``A - b0``.
    """
    if np.sum(ring[:-1, 0] * ring[1:, 1] - ring[1:, 0] * ring[:-1, 1]) + ring[-1, 0] * ring[0, 1] - ring[0, 0] * ring[-1, 1] < 0:
        ring = ring[::-1]
    e = np.concatenate([ring[1:], ring[:1]]) - ring
    normal = np.stack([e[:, 1], -e[:, 0]], axis=1)  # outward for a ccw ring
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    offset = np.einsum("ij,ij->i", normal, ring) - (normal @ b.T).max(axis=1)
    poly = [(float(x), float(y)) for x, y in ring - b[0]]
    for (nx, ny), c in zip(normal.tolist(), offset.tolist()):
        d = [nx * x + ny * y - c for x, y in poly]
        if max(d) <= 0:
            continue
        if min(d) > 0:
            return shapely.Polygon()
        out = []
        m = len(poly)
        for k in range(m):
            k2 = (k + 1) % m
            if d[k] <= 0:
                out.append(poly[k])
            if (d[k] <= 0) != (d[k2] <= 0):
                f = d[k] / (d[k] - d[k2])
                out.append((poly[k][0] + f * (poly[k2][0] - poly[k][0]), poly[k][1] + f * (poly[k2][1] - poly[k][1])))
        poly = out
    # a cut through (or next to) a vertex leaves it twice, a hair apart: GEOS reads the hair-long
    # edge as a self-intersection, so vertices within 1e-12 m of the previous kept one are dropped
    kept = []
    for q in poly:
        if not kept or abs(q[0] - kept[-1][0]) > 1e-12 or abs(q[1] - kept[-1][1]) > 1e-12:
            kept.append(q)
    while len(kept) > 1 and abs(kept[0][0] - kept[-1][0]) <= 1e-12 and abs(kept[0][1] - kept[-1][1]) <= 1e-12:
        kept.pop()
    poly = kept
    if len(poly) < 3:
        return shapely.Polygon()
    res = shapely.Polygon(poly)
    return res if res.area > 0 else shapely.Polygon()


def forbidden_translations(forbidden_xy, b_xy):
    """Forbidden translations ``{t : O^t ∩ F_i ≠ ∅ for some i}`` = ``∪ F_i ⊕ (-O)``.

    Parameters
    ----------
    forbidden_xy : sequence of array_like (n_i, 2)
        Convex forbidden polygons.
    b_xy : array_like of shape (m, 2)
        Convex footprint relative to its reference point.

    Returns
    -------
    shapely geometry
    """
    sums = minkowski_sums_convex(forbidden_xy, -np.asarray(b_xy, dtype=np.float64))
    return shapely.union_all(sums) if len(sums) else shapely.Polygon()


def safe_translations(container, forbidden_xy, b_xy):
    """Safe translations ``T_p \\ T_f`` (paper section 3.2.3).

    >>> box = shapely.box(0, 0, 4, 2)
    >>> fp = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]])
    >>> round(safe_translations(box, [[[1, 0], [3, 0], [3, 2], [1, 2]]], fp).area, 9)
    0.0
    """
    permitted = minkowski_difference(container, b_xy)
    if len(forbidden_xy) == 0 or permitted.is_empty:
        return permitted
    return permitted.difference(forbidden_translations(forbidden_xy, b_xy))


def convex_pieces(poly) -> list[np.ndarray]:
    """Split a polygon into convex pieces (itself when convex, else triangles).

    Forbidden polygons must be convex for the convex-convex sum; a user's
    non-convex forbidden polygon is split first.

    Returns
    -------
    list of ndarray (n_i, 2)
    """
    out = []
    for part in getattr(poly, "geoms", [poly]):
        if part.is_empty or part.area <= 0:
            continue
        if not part.interiors and abs(part.convex_hull.area - part.area) <= 1e-12 * max(part.area, 1.0):
            out.append(convex_xy(part))
            continue
        tris = shapely.constrained_delaunay_triangles(part)
        for t in tris.geoms:
            out.append(np.asarray(t.exterior.coords, dtype=np.float64)[:-1])
    return out
