"""Rows: objects that stand side by side along a surface's front (books on a shelf, spines out).

An orientation constraint with a ``row`` (:class:`synth.caps.semantics.Row`)
stands its objects turned, each at the leftmost place along the surface's
front where it is safe; this module finds that place in a safe region of
centres (the planning of :mod:`synth.caps.minkowski`).
"""

from __future__ import annotations

import numpy as np
import shapely

from synth.caps.planning import rotate_xy

__all__ = ["leftmost_on_row"]


def leftmost_on_row(safe, surface_polygon, yaw_rad: float, depth_m: float, setback_m: float) -> np.ndarray | None:
    """The leftmost safe centre on a surface's row line, or None when the row is full.

    Parameters
    ----------
    safe : shapely geometry
        Safe centres of the object's footprint (floor frame, metres).
    surface_polygon : shapely Polygon
        The surface; its own frame is turned by ``yaw_rad`` (x along its
        width, left to right, +y towards its front).
    yaw_rad : float
    depth_m : float
        The object's depth: its front face is ``setback_m`` behind the
        surface's front edge (a setback above 0 keeps the row line inside
        the safe region rather than along its edge).
    setback_m : float

    Returns
    -------
    ndarray of shape (2,) or None

    >>> box = shapely.box(-0.5, -0.1, 0.5, 0.1)
    >>> leftmost_on_row(shapely.box(-0.3, -0.1, 0.4, 0.05), box, 0.0, 0.1, 0.01).round(3).tolist()
    [-0.3, 0.04]
    """
    centre = np.asarray(surface_polygon.centroid.coords[0])
    local = rotate_xy(np.asarray(surface_polygon.exterior.coords) - centre, -yaw_rad)
    x0, x1 = local[:, 0].min(), local[:, 0].max()
    y_row = local[:, 1].max() - depth_m / 2 - setback_m
    ends = rotate_xy(np.array([[x0 - 1.0, y_row], [x1 + 1.0, y_row]]), yaw_rad) + centre
    hits = shapely.get_coordinates(safe.intersection(shapely.LineString(ends)))
    if not len(hits):
        return None
    return hits[int(np.argmin(rotate_xy(hits - centre, -yaw_rad)[:, 0]))]
