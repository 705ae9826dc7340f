"""Support surfaces, footprints, proximity constraints and sampling (sections 3.2, 5.2).

Everything is in the floor frame (metres, z up, yaw counter-clockwise about
z, 0 = the object's front faces +y). A supporting object's ``pos_m`` is the
centre of its footprint at its base.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely
import shapely.geometry

from synth.caps.semantics import CapsError, SurfaceSpec

__all__ = [
    "RequestError",
    "SupportObject",
    "Surface",
    "Near",
    "Away",
    "footprint_local_xy",
    "rotate_xy",
    "surfaces_of",
    "floor_surface",
    "sample_uniform",
    "density_weights",
]

CIRCLE_SIDES = 16


class RequestError(CapsError):
    """A placement request that cannot be acted on: unknown surface, bad count, impossible relation."""


@dataclass(frozen=True)
class SupportObject:
    """A piece of furniture (or any object) whose surfaces others may rest on.

    Parameters
    ----------
    id : str
    cls : str
        Its class in the semantic database.
    size_m : (float, float, float)
        ``(width, depth, height)``.
    pos_m : (float, float, float)
        Centre of its footprint at its base, floor frame.
    yaw_rad : float
    overrides : dict
        Instance overrides of the class defaults (``can_support``, ``surfaces``, ...).
    """

    id: str
    cls: str
    size_m: tuple
    pos_m: tuple
    yaw_rad: float = 0.0
    overrides: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Surface:
    """One support surface, as a polygon at a height.

    ``clearance_m`` bounds the height of what rests on it (the gap to the
    shelf above; ``inf`` for an open top).
    """

    id: str
    owner_id: str
    owner_cls: str
    z_m: float
    polygon: shapely.Polygon
    clearance_m: float
    yaw_rad: float

    @property
    def area_m2(self) -> float:
        return float(self.polygon.area)


@dataclass(frozen=True)
class Near:
    """A ``NEAR`` proximity constraint with a placement density (sections 3.2.2 and 5.2).

    The container is restricted to the anchor's footprint grown by
    ``distance_m``. ``density``: ``"uniform"``; ``"gaussian"`` weighs
    positions by ``exp(-d^2 / 2 sigma^2)`` with ``d`` the distance to the
    anchor's footprint; ``"directional"`` multiplies that by
    ``exp(kappa (cos(a - direction) - 1))`` with ``a`` the bearing from the
    anchor's centre in the anchor's frame, measured counter-clockwise from its
    front (+y): 90 degrees is the anchor's own left (-x).
    """

    anchor: str
    distance_m: float
    density: str = "uniform"
    sigma_m: float | None = None
    direction_deg: float = 0.0
    kappa: float = 4.0


@dataclass(frozen=True)
class Away:
    """An ``AWAY`` proximity constraint: the anchor's footprint grown by ``distance_m`` is forbidden."""

    anchor: str
    distance_m: float


def rotate_xy(xy: np.ndarray, yaw_rad: float) -> np.ndarray:
    """Rotate points (n, 2) counter-clockwise by ``yaw_rad``."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.asarray(xy, dtype=np.float64) @ np.array([[c, s], [-s, c]])


def footprint_local_xy(size_m, shape: str = "rect") -> np.ndarray:
    """Footprint vertices in the object's frame, counter-clockwise, shape (n, 2).

    ``rect``: the width x depth rectangle; ``circle``: a regular 16-gon
    inscribed in the ellipse of that width and depth.

    >>> footprint_local_xy((2.0, 1.0, 1.0)).tolist()
    [[-1.0, -0.5], [1.0, -0.5], [1.0, 0.5], [-1.0, 0.5]]
    """
    w, d = float(size_m[0]), float(size_m[1])
    if shape == "circle":
        a = np.arange(CIRCLE_SIDES) * (2 * np.pi / CIRCLE_SIDES)
        return np.stack([0.5 * w * np.cos(a), 0.5 * d * np.sin(a)], axis=1)
    return np.array([[-w / 2, -d / 2], [w / 2, -d / 2], [w / 2, d / 2], [-w / 2, d / 2]])


def _rect_poly(cx, cy, yaw, x0, y0, x1, y1) -> shapely.Polygon:
    local = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    return shapely.Polygon(rotate_xy(local, yaw) + [cx, cy])


def surfaces_of(obj: SupportObject, specs: tuple[SurfaceSpec, ...]) -> list[Surface]:
    """The support surfaces of a supporting object from its class's surface specs.

    ``top``: the footprint inset by ``inset_m`` (and cut to its front
    ``front_frac`` of depth, e.g. a sofa seat) at height ``z_m`` above the base
    (default the object's height). ``shelves``: ``count`` shelves; shelf ``i``
    is at ``bottom_m + i * pitch`` with ``pitch = (height - bottom_m) / count``,
    and its clearance is ``pitch - board_m`` (the gap to the board above).

    Returns
    -------
    list of Surface
        Ids are ``"<owner>/top"``, ``"<owner>/shelf<i>"`` (0 is the lowest).
    """
    w, d, h = (float(v) for v in obj.size_m)
    x, y, z = (float(v) for v in obj.pos_m)
    out = []
    for spec in specs:
        x0, x1 = -w / 2 + spec.inset_m, w / 2 - spec.inset_m
        y1 = d / 2 - spec.inset_m
        y0 = y1 - spec.front_frac * (d - 2 * spec.inset_m)
        if x1 <= x0 or y1 <= y0:
            raise RequestError(
                f"`{obj.id}` ({obj.cls}) of size {obj.size_m} is too small for its surface inset {spec.inset_m} m; "
                "make it larger or lower `inset_m`"
            )
        poly = _rect_poly(x, y, obj.yaw_rad, x0, y0, x1, y1)
        if spec.kind == "top":
            zt = h if spec.z_m is None else spec.z_m
            out.append(Surface(f"{obj.id}/top", obj.id, obj.cls, z + zt, poly, spec.clearance_m, obj.yaw_rad))
        else:
            pitch = (h - spec.bottom_m) / spec.count
            clear = pitch - spec.board_m
            if clear <= 0:
                raise RequestError(
                    f"`{obj.id}` ({obj.cls}): {spec.count} shelves in {h} m leave no clearance; use fewer shelves"
                )
            for i in range(spec.count):
                out.append(
                    Surface(f"{obj.id}/shelf{i}", obj.id, obj.cls, z + spec.bottom_m + i * pitch, poly, clear, obj.yaw_rad)
                )
    return out


def floor_surface(polygon) -> Surface:
    """The floor as a support surface (owner ``"floor"``, height 0, open above)."""
    return Surface("floor", "floor", "floor", 0.0, shapely.Polygon(polygon), math.inf, 0.0)


def sample_uniform(region, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points uniformly distributed in a polygonal region (vectorised).

    Rejection sampling in the bounding box when the region fills enough of
    it; otherwise triangulates the region (constrained Delaunay) and samples
    triangles by area, then barycentric coordinates. Both are exactly uniform.

    Returns
    -------
    ndarray of shape (n, 2), float64 (shape (0, 2) for an empty region)
    """
    if region.is_empty or region.area <= 0:
        return np.empty((0, 2))
    # rejection in the bounding box first (exact, and cheap when the region fills it well)
    x0, y0, x1, y1 = region.bounds
    trial = rng.uniform((x0, y0), (x1, y1), (4 * n, 2))
    shapely.prepare(region)
    hit = trial[shapely.contains_xy(region, trial[:, 0], trial[:, 1])]
    if len(hit) >= n:
        return hit[:n]
    polys = [g for g in getattr(region, "geoms", [region]) if g.geom_type == "Polygon" and g.area > 0]
    tris = []
    for p in polys:
        ring = np.asarray(p.exterior.coords, dtype=np.float64)[:-1]
        if not p.interiors and len(ring) <= 12 and abs(p.convex_hull.area - p.area) <= 1e-12 * p.area:
            # convex: a fan from vertex 0
            tris.append(np.stack([np.repeat(ring[:1], len(ring) - 2, axis=0), ring[1:-1], ring[2:]], axis=1))
            continue
        tri = shapely.constrained_delaunay_triangles(p)
        tris.append(shapely.get_coordinates(tri).reshape(-1, 4, 2)[:, :3])
    t = np.concatenate(tris)
    e1 = t[:, 1] - t[:, 0]
    e2 = t[:, 2] - t[:, 0]
    area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    k = rng.choice(len(t), size=n, p=area / area.sum())
    r1 = rng.random(n)
    r2 = rng.random(n)
    flip = r1 + r2 > 1
    r1[flip], r2[flip] = 1 - r1[flip], 1 - r2[flip]
    return t[k, 0] + r1[:, None] * e1[k] + r2[:, None] * e2[k]


def density_weights(xy: np.ndarray, nears: list[tuple[Near, shapely.Polygon, np.ndarray, float]]) -> np.ndarray:
    """Placement density (unnormalised) at candidate points (section 5.2).

    Parameters
    ----------
    xy : ndarray of shape (n, 2)
    nears : list of (Near, anchor footprint, anchor centre (2,), anchor yaw)

    Returns
    -------
    ndarray of shape (n,), float64, positive
    """
    logw = np.zeros(len(xy))
    for near, fp, centre, yaw in nears:
        if near.density == "uniform":
            continue
        sigma = near.sigma_m if near.sigma_m else max(near.distance_m / 2, 1e-3)
        dist = shapely.distance(fp, shapely.points(xy))
        logw -= dist**2 / (2 * sigma**2)
        if near.density == "directional":
            rel = rotate_xy(xy - centre, -yaw)  # anchor frame
            bearing = np.arctan2(-rel[:, 0], rel[:, 1])  # ccw from +y
            logw += near.kappa * (np.cos(bearing - math.radians(near.direction_deg)) - 1)
    return np.exp(logw - logw.max()) if len(logw) else logw
