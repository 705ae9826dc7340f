"""The exact check of a layout's hard constraints: footprints, overlaps, the floor, and navigability.

:func:`check_layout` is the one checker: the solver's restarts and drops,
its report and the pipeline all measure a layout with it.
"""

from __future__ import annotations

import math

import numpy as np
import shapely
import shapely.geometry
import shapely.ops

from .geometry import convex_overlap_areas
from .items import LayoutInputError

__all__ = ["AREA_TOL_M2", "check_layout", "footprints", "footprint_corners", "navigability", "prepared"]

#: Overlap / outside area (m^2) above which the exact check counts a violation.
AREA_TOL_M2 = 1e-6


def footprints(pos_m: np.ndarray, yaw_rad: np.ndarray, size_m: np.ndarray) -> list[shapely.geometry.Polygon]:
    """Oriented footprint polygons, one per row of ``pos_m (n, 2)``, ``yaw_rad (n,)``, ``size_m (n, 2 or 3)``."""
    corners = footprint_corners(pos_m, yaw_rad, size_m)
    return list(shapely.polygons(corners)) if len(corners) else []


def footprint_corners(pos_m: np.ndarray, yaw_rad: np.ndarray, size_m: np.ndarray) -> np.ndarray:
    """Corners (n, 4, 2) of the footprints of :func:`footprints`, counter-clockwise."""
    pos = np.asarray(pos_m, dtype=np.float64).reshape(-1, 2)
    yaw = np.asarray(yaw_rad, dtype=np.float64).reshape(-1)
    if len(pos) == 0:
        return np.zeros((0, 4, 2))
    half = 0.5 * np.asarray(size_m, dtype=np.float64).reshape(len(pos), -1)[:, :2]
    # rect_corners for all rows at once (same operations, same floats), one vectorised shapely call
    c = np.array([math.cos(float(a)) for a in yaw])[:, None]
    s = np.array([math.sin(float(a)) for a in yaw])[:, None]
    lx = np.array([-1.0, 1.0, 1.0, -1.0])[None, :] * half[:, :1]
    ly = np.array([-1.0, -1.0, 1.0, 1.0])[None, :] * half[:, 1:2]
    corners = np.empty((len(pos), 4, 2))
    corners[:, :, 0] = pos[:, :1] + c * lx - s * ly
    corners[:, :, 1] = pos[:, 1:2] + s * lx + c * ly
    return corners


def check_layout(pos_m, yaw_rad, size_m, container, forbidden=(), z_m=None) -> dict:
    """Exact check of the hard constraints (shapely, and convex clipping for footprint overlaps).

    Parameters
    ----------
    pos_m : ndarray of shape (n, 2)
    yaw_rad : ndarray of shape (n,)
    size_m : ndarray of shape (n, 3) or (n, 2)
    container : shapely Polygon or MultiPolygon (holes are obstacles)
    forbidden : sequence of shapely Polygon
    z_m : ndarray of shape (n,), optional
        Base heights; footprints overlap only where the objects' vertical
        extents ``[z, z + height]`` overlap too (stacks). Default: all 0.

    Returns
    -------
    dict
        ``overlaps``: list of ``(i, j, area_m2)`` with ``i < j`` and area >
        ``AREA_TOL_M2``; ``outside_m2 (n,)``: footprint area off the
        container; ``forbidden_m2 (n,)``: footprint area on forbidden zones;
        ``violations (n,)`` int: how many of these each object takes part in.

    Examples
    --------
    >>> import numpy as np, shapely.geometry
    >>> r = check_layout(np.array([[1.0, 1.0], [1.5, 1.0]]), np.zeros(2), np.ones((2, 3)),
    ...                  shapely.geometry.box(0, 0, 4, 4))
    >>> [(i, j, round(a, 3)) for i, j, a in r["overlaps"]], r["violations"].tolist()
    ([(0, 1, 0.5)], [1, 1])
    """
    corners = footprint_corners(pos_m, yaw_rad, size_m)
    arr = shapely.polygons(corners) if len(corners) else np.empty(0, dtype=object)
    polys = list(arr)
    n = len(polys)
    size_arr = np.asarray(size_m, dtype=np.float64).reshape(n, -1) if n else np.zeros((0, 3))
    if z_m is not None and size_arr.shape[1] < 3:
        raise LayoutInputError("`check_layout` with `z_m` needs sizes of shape (n, 3) (with heights)")
    overlaps = []
    if n > 1:
        tree = shapely.STRtree(polys)
        a, b = tree.query(polys, predicate="intersects")
        keep = a < b
        ij = np.unique(np.stack([a[keep], b[keep]], axis=1), axis=0).reshape(-1, 2).astype(np.int64)  # sorted pairs
        if z_m is not None and len(ij):
            z = np.asarray(z_m, dtype=np.float64)
            top = z + size_arr[:, 2]
            ij = ij[np.minimum(top[ij[:, 0]], top[ij[:, 1]]) - np.maximum(z[ij[:, 0]], z[ij[:, 1]]) > 1e-6]
        if len(ij):
            # overlap areas of the quadrilaterals by convex clipping (rounding-exact, as GEOS's); GEOS
            # decides the few within rounding of the tolerance
            area = convex_overlap_areas(np.ascontiguousarray(corners), ij)
            near = np.abs(area - AREA_TOL_M2) <= 1e-12
            if near.any():
                area[near] = shapely.area(shapely.intersection(arr[ij[near, 0]], arr[ij[near, 1]]))
            hit = area > AREA_TOL_M2
            overlaps = list(zip(ij[hit, 0].tolist(), ij[hit, 1].tolist(), area[hit].tolist()))
    outside = np.zeros(n)
    if n:
        # a footprint in the container's interior has nothing outside: overlay only the others
        # (a prepared copy: the caller's polygon is left as it is)
        inside = shapely.contains_properly(prepared(container), arr)
        if not inside.all():
            outside[~inside] = shapely.area(shapely.difference(arr[~inside], container))
    fa = np.zeros(n)
    if n and len(forbidden):
        forb = shapely.ops.unary_union(list(forbidden))
        touch = shapely.intersects(prepared(forb), arr)
        if touch.any():
            fa[touch] = shapely.area(shapely.intersection(arr[touch], forb))
    viol = np.zeros(n, dtype=np.int64)
    for i, j, _ in overlaps:
        viol[i] += 1
        viol[j] += 1
    viol += outside > AREA_TOL_M2
    viol += fa > AREA_TOL_M2
    return {"overlaps": overlaps, "outside_m2": outside, "forbidden_m2": fa, "violations": viol}


def prepared(geom):
    """A prepared copy of ``geom`` (fast repeated predicates)."""
    g = shapely.from_wkb(shapely.to_wkb(geom))
    shapely.prepare(g)
    return g


def _union(polys):
    """Union of polygons, by GEOS's disjoint-subset union where shapely has it (>= 2.1): furniture
    footprints are mostly pairwise disjoint."""
    polys = list(polys)
    if hasattr(shapely, "disjoint_subset_union_all"):
        return shapely.disjoint_subset_union_all(polys)
    return shapely.ops.unary_union(polys)


def navigability(region, polys, erode_m: float = 0.2) -> float:
    """Share of the free floor (region minus footprints), eroded by ``erode_m``, in its largest piece.

    Parameters
    ----------
    region : shapely (Multi)Polygon
        Where one may walk (floor minus holes and forbidden zones).
    polys : sequence of shapely Polygon
        Footprints of the objects standing on the floor.
    erode_m : float
        Half the width of a person: free floor narrower than ``2 erode_m``
        cannot be walked through.

    Returns
    -------
    float in [0, 1]: 1.0 when the walkable floor is one connected piece,
    0.0 when none is left.

    Examples
    --------
    >>> import shapely.geometry
    >>> room = shapely.geometry.box(0, 0, 4, 2)
    >>> round(navigability(room, [shapely.geometry.box(1.9, 0, 2.1, 2)]), 6)  # a wall across: two halves
    0.5
    """
    free = region.difference(_union(polys)) if len(polys) else region
    walk = free.buffer(-float(erode_m), join_style="mitre") if erode_m > 0 else free
    parts = [g for g in getattr(walk, "geoms", [walk]) if g.area > 0]
    tot = sum(g.area for g in parts)
    if tot <= 0:
        return 0.0
    return float(max(g.area for g in parts) / tot)
