"""How much of each placed piece the photo shows: projected boxes in depth order.

Each piece's box (its footprint and height, in the floor frame) is projected
through the scene camera (pinhole, no distortion: a fraction does not need
it); its silhouette is the convex hull of the projected corners, clipped to
the image. Pieces nearer the camera (by the depth of their box centre) hide
what their silhouettes cover of the ones behind. The visible fraction of a
piece is its silhouette's area left uncovered over the silhouette's area
inside the image; rugs and small objects on surfaces hide nothing here.
"""

from __future__ import annotations

import math

import numpy as np
import shapely.geometry
import shapely.ops

__all__ = ["visible_fractions", "box_corners_floor"]


def box_corners_floor(p) -> np.ndarray:
    """``(8, 3)`` corners of a placement's box in the floor frame, metres."""
    w, d, h = (float(v) for v in p.size_m)
    c, s = math.cos(p.yaw_rad), math.sin(p.yaw_rad)
    x0, y0, z0 = (float(v) for v in p.pos_m)
    out = []
    for lx, ly in ((-w / 2, -d / 2), (w / 2, -d / 2), (w / 2, d / 2), (-w / 2, d / 2)):
        gx, gy = x0 + c * lx - s * ly, y0 + s * lx + c * ly
        out += [(gx, gy, z0), (gx, gy, z0 + h)]
    return np.asarray(out)


def _silhouette(camera, p):
    """``(polygon in pixels, depth m)`` of a placement's box, or ``(None, depth)`` when it is behind the camera."""
    X = np.c_[box_corners_floor(p), np.ones(8)] @ np.asarray(camera.cam_from_floor).T
    depth = float(np.linalg.norm(X[:, :3].mean(axis=0)))
    if (X[:, 2] <= 1e-3).any():
        return None, depth
    uv = (X[:, :3] / X[:, 2:3]) @ np.asarray(camera.K).T
    return shapely.geometry.MultiPoint(uv[:, :2].tolist()).convex_hull, depth


def visible_fractions(camera, placements, *, skip_ids=()) -> dict[str, float]:
    """``{id: visible fraction in 0..1}`` of each placement not in ``skip_ids`` (hidden ones still hide others).

    A piece wholly outside the picture gets 0.
    """
    w, h = camera.size_wh
    frame = shapely.geometry.box(0, 0, w, h)
    sil = []
    for p in placements:
        poly, depth = _silhouette(camera, p)
        sil.append((depth, p, None if poly is None else poly.intersection(frame)))
    sil.sort(key=lambda t: t[0])
    out: dict[str, float] = {}
    nearer = []
    for depth, p, poly in sil:
        if poly is None or poly.area <= 0:
            if p.id not in skip_ids:
                out[p.id] = 0.0
            continue
        if p.id not in skip_ids:
            cover = shapely.ops.unary_union(nearer) if nearer else None
            hidden = poly.intersection(cover).area if cover is not None else 0.0
            out[p.id] = float(max(0.0, 1.0 - hidden / poly.area))
        if float(p.size_m[2]) > 0.05:  # a rug hides nothing
            nearer.append(poly)
    return {p.id: out[p.id] for p in placements if p.id in out}
