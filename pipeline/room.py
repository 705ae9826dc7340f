"""The rest of the room from the scene parse: doors, windows, what already stands on the floor.

:func:`understand_room` takes the floor polygon fitted to the mask
(:func:`pipeline.floor.fit_floor_polygon`), the network's
:class:`~models.room.RoomParse` of the same photo and the camera, and returns
the floor with

- its exterior edges retyped where the parse says what rises behind them: a
  ``door`` where the first thing above the edge (up the image column, beyond
  the floor) is a door, ``window`` where a window or curtain shows above the
  wall within ``window_look_frac`` of the image height, ``occluder`` where a
  standing thing does, ``wall`` where a wall does; image borders keep their type;
- forbidden zones (:attr:`pipeline.scene.Floor.forbidden`, which the layout
  keeps empty): in front of each door a clearance region ``door_depth_m`` deep
  (default 0.9 m) as wide as the door; the footprints of the standing things;

and a :class:`RoomReport`: per-class pixel shares, the standing things with
their floor footprints in metres, the door and window zones, and the
full-resolution mask of the standing things' pixels (the composite's
occluders: a virtual piece behind a real one is hidden by it).

A standing thing (bed, cabinet, table, chair, sofa, shelf, armchair, plant,
person, and ``other`` where it touches the floor) is a connected region of
the parse whose bottom meets the floor mask. Its footprint is where it meets
the floor (the region's lowest pixel per column with floor below it,
back-projected onto the floor), extended ``standing_depth_m`` away from the
camera (what is behind its front is not seen) and grown by 5 cm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np
import shapely
from shapely.geometry import MultiPoint, Polygon

from pipeline.scene import Camera, Floor

__all__ = ["RoomReport", "understand_room", "door_clearances", "window_zones_for_tall"]

MIN_STANDING_PX = 12
"""Regions of the parse (at the network's resolution) smaller than this many pixels are noise."""


@dataclass(frozen=True, eq=False)
class RoomReport:
    """What :func:`understand_room` found (see the module docstring)."""

    shares: dict
    ground: str
    standing: tuple = ()
    """(class name, footprint Polygon in the floor frame) per standing thing."""
    door_zones: tuple = ()
    window_zones: tuple = ()
    standing_mask: np.ndarray | None = field(default=None, repr=False)
    """(H, W) bool: the standing things' pixels that are not floor (the composite's occluders)."""

    def to_dict(self) -> dict:
        """Plain JSON-able values for ``scene.json`` (``report["room"]``)."""
        def ring(p):
            return [[round(float(x), 4), round(float(y), 4)] for x, y in np.asarray(p.exterior.coords)[:-1]]

        return {
            "shares": {k: round(float(v), 4) for k, v in self.shares.items()},
            "ground": self.ground,
            "standing": [{"class": c, "footprint_m": ring(p), "area_m2": round(float(p.area), 3)}
                         for c, p in self.standing],
            "door_clearance_m": [ring(p) for p in self.door_zones],
            "window_zones_m": [ring(p) for p in self.window_zones],
        }


def _look_up(labels, floor_small, uv_small, look_px):
    """For points (n, 2) on the floor's edge (parse pixels): the first non-floor class up the column, and whether a
    window class shows within ``look_px`` above. Returns (first (n,) int, -1 where none; window (n,) bool)."""
    from models.room import FLOOR_CLASSES, WINDOW_CLASSES

    h, w = labels.shape
    first = np.full(len(uv_small), -1, np.int64)
    window = np.zeros(len(uv_small), bool)
    for i, (u, v) in enumerate(uv_small):
        c = int(round(u))
        if not 0 <= c < w or not np.isfinite(v):
            continue
        r0 = min(h - 1, int(round(v)))
        col = labels[max(0, r0 - look_px):r0 + 1, c][::-1]  # from the edge upward
        fl = floor_small[max(0, r0 - look_px):r0 + 1, c][::-1]
        above = col[~(fl | np.isin(col, FLOOR_CLASSES))]
        if len(above):
            first[i] = int(above[0])
            window[i] = bool(np.isin(above, WINDOW_CLASSES).any())
    return first, window


def _retype_edges(floor: Floor, labels, floor_small, camera: Camera, look_frac: float, step_m: float = 0.1) -> Floor:
    """The floor with each non-border exterior edge cut into pieces of about ``step_m`` and each piece typed by what
    rises behind it (runs of one type merged again into one edge)."""
    from models.room import DOOR_CLASSES, STANDING_CLASSES, WALL_CLASSES

    h, w = labels.shape
    W, H = camera.size_wh
    sx, sy = w / W, h / H
    xy = np.asarray(floor.polygon.exterior.coords)
    look_px = max(2, int(round(look_frac * h)))
    ring, types = [], []
    for i, et in enumerate(floor.edge_types):
        a, b = xy[i], xy[i + 1]
        n = 1 if et == "image_border" else max(1, int(math.ceil(np.hypot(*(b - a)) / step_m)))
        if n == 1 and et == "image_border":
            ring.append(a)
            types.append(et)
            continue
        t = (np.arange(n) + 0.5) / n
        mid = a[None] + t[:, None] * (b - a)[None]
        uv = camera.project(np.c_[mid, np.zeros(n)])
        uv_s = (uv + 0.5) * [sx, sy] - 0.5 - [0.0, 1.0]  # one parse pixel above the edge
        first, window = _look_up(labels, floor_small, uv_s, look_px)
        sub = np.where(np.isin(first, DOOR_CLASSES), "door",
                       np.where(np.isin(first, STANDING_CLASSES), "occluder",
                                np.where(window, "window", np.where(np.isin(first, WALL_CLASSES), "wall", et))))
        if n >= 3:  # a lone piece between two of another type takes theirs
            lone = (sub[:-2] == sub[2:]) & (sub[1:-1] != sub[:-2])
            sub[1:-1][lone] = sub[:-2][lone]
        for k in range(n):
            if k == 0 or sub[k] != sub[k - 1]:
                ring.append(a + (k / n) * (b - a))
                types.append(str(sub[k]))
    # merge the last run into the first when the ring starts inside a run
    if len(types) > 1 and types[0] == types[-1] and len(ring) > 3:
        pass  # an extra collinear vertex is harmless
    poly = Polygon(ring, [r.coords for r in floor.polygon.interiors])
    return Floor(polygon=poly, edge_types=tuple(types), segmenter=floor.segmenter, forbidden=floor.forbidden)


def _edge_zones(floor: Floor, types, kind: str, depth_m: float) -> tuple:
    """Rectangles ``depth_m`` deep on the floor side of each edge of ``kind`` (the ring is counter-clockwise)."""
    xy = np.asarray(floor.polygon.exterior.coords)
    zones = []
    for i, et in enumerate(types):
        if et != kind:
            continue
        a, b = xy[i], xy[i + 1]
        d = b - a
        L = float(np.hypot(*d))
        if L < 1e-3:
            continue
        n = np.array([-d[1], d[0]]) / L  # inward (left) normal of a counter-clockwise ring
        zones.append(Polygon([a, b, b + depth_m * n, a + depth_m * n]))
    if not zones:
        return ()
    merged = shapely.unary_union(zones)  # a door split into several edges gives one region
    return tuple(g for g in getattr(merged, "geoms", [merged]) if isinstance(g, Polygon) and g.area > 1e-4)


def door_clearances(floor: Floor, edge_types=None, depth_m: float = 0.9) -> tuple:
    """The clearance regions in front of the floor's ``door`` edges: as wide as the door, ``depth_m`` deep.

    Parameters
    ----------
    floor : Floor
    edge_types : tuple of str or None
        Types of the exterior edges (default ``floor.edge_types``).
    depth_m : float

    Returns
    -------
    tuple of shapely Polygon
    """
    return _edge_zones(floor, floor.edge_types if edge_types is None else edge_types, "door", depth_m)


def _standing(rp, mask: np.ndarray, camera: Camera, floor: Floor, depth_m: float):
    """Standing things: (class, footprint) pairs and their full-resolution pixel mask."""
    from models.room import CLASSES, STANDING_CLASSES

    from pipeline.floor import backproject_to_floor

    labels = rp.labels
    h, w = labels.shape
    W, H = camera.size_wh
    floor_small = cv2.resize(mask.view(np.uint8), (w, h), interpolation=cv2.INTER_AREA) > 0
    c = camera.center_floor_m[:2]
    found, keep = [], np.zeros((h, w), bool)
    for k in STANDING_CLASSES:
        region = (labels == k) & ~floor_small
        if not region.any():
            continue
        n, lab, stats, _ = cv2.connectedComponentsWithStats(region.view(np.uint8), connectivity=8)
        for j in range(1, n):
            if stats[j, cv2.CC_STAT_AREA] < MIN_STANDING_PX:
                continue
            comp = lab == j
            # the component's pixels with floor right below them: where it stands on the floor
            contact = comp & np.vstack([floor_small[1:], np.zeros((1, w), bool)]) & ~np.vstack([comp[1:], np.zeros((1, w), bool)])
            vs, us = np.nonzero(contact)
            if len(us) < 2:
                continue
            uv = np.c_[(us + 0.5) * (W / w) - 0.5, (vs + 1.0) * (H / h) - 0.5]
            xy = backproject_to_floor(uv, camera)
            xy = xy[np.all(np.isfinite(xy), axis=1)]
            if len(xy) < 2:
                continue
            away = xy - c
            away /= np.maximum(np.linalg.norm(away, axis=1, keepdims=True), 1e-9)
            fp = MultiPoint(np.r_[xy, xy + depth_m * away]).convex_hull.buffer(0.05, quad_segs=4)
            if not fp.intersects(floor.polygon.buffer(0.1)) or fp.area < 0.01:
                continue
            found.append((CLASSES[k], shapely.make_valid(fp)))
            keep |= comp
    full = cv2.resize(keep.view(np.uint8), (W, H), interpolation=cv2.INTER_NEAREST).view(bool) & ~mask
    return tuple(found), full


def understand_room(floor: Floor, rp, mask: np.ndarray, camera: Camera, *, ground: str = "indoor",
                    door_depth_m: float = 0.9, window_depth_m: float = 0.5, standing_depth_m: float = 0.4,
                    window_look_frac: float = 0.35) -> tuple[Floor, RoomReport]:
    """Type the floor's edges and find doors, windows and standing things (see the module docstring).

    Parameters
    ----------
    floor : Floor
        From :func:`pipeline.floor.fit_floor_polygon` on ``mask``.
    rp : models.room.RoomParse
        The network's parse of the photo.
    mask : ndarray of shape (H, W), bool
        The floor mask (``(W, H) == camera.size_wh``).
    camera : Camera
    ground : str
        ``"indoor"`` or ``"outdoor"`` (what the container is; recorded).
    door_depth_m : float
        Depth of the clearance region in front of a door.
    window_depth_m : float
        Depth of the zone in front of a window where tall pieces do not stand.
    standing_depth_m : float
        A standing thing's footprint reaches this far behind where it meets the floor.
    window_look_frac : float
        How far up the image (fraction of its height) above a wall edge a window counts.

    Returns
    -------
    floor : Floor
        Same polygon, retyped edges, forbidden zones: door clearances and standing footprints added.
    report : RoomReport
    """
    m = np.asarray(mask, bool)
    h, w = rp.shape_hw
    floor_small = cv2.resize(m.view(np.uint8), (w, h), interpolation=cv2.INTER_AREA) > 0
    typed = _retype_edges(floor, rp.labels, floor_small, camera, window_look_frac) if ground == "indoor" else floor
    doors = door_clearances(typed, typed.edge_types, door_depth_m)
    windows = _edge_zones(typed, typed.edge_types, "window", window_depth_m)
    standing, smask = _standing(rp, m, camera, floor, standing_depth_m)
    forbidden = tuple(floor.forbidden) + doors + tuple(p for _, p in standing)
    new = Floor(polygon=typed.polygon, edge_types=typed.edge_types, segmenter=floor.segmenter, forbidden=forbidden)
    return new, RoomReport(shares=rp.shares(), ground=ground, standing=standing, door_zones=doors,
                           window_zones=windows, standing_mask=smask)


def window_zones_for_tall(report: RoomReport | None, furniture, *, tall_m: float = 1.0) -> tuple:
    """The window zones the layout keeps clear: all of them when the list has a floor piece taller than
    ``tall_m``, else none.

    The solver has one set of forbidden zones for every piece, so a list with a tall piece keeps its low
    pieces out of the window zones too.
    """
    if report is None or not report.window_zones:
        return ()
    tall = [it for it in getattr(furniture, "items", ()) if float(it.size_m[2]) > tall_m and not it.small
            and not it.floor_covering and it.on in (None, ("floor",))]
    return report.window_zones if tall else ()
