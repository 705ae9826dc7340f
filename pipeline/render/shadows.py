"""Floor shadows and contact darkening.

By default the furniture's triangles are projected along the key light onto
the floor plane in a metric floor raster (:class:`_FloorRaster`), which is
then seen through the camera (exact for a floor receiver, and fast on a CPU
renderer). The contact shadow is a blurred footprint in the same raster;
pieces standing on other pieces darken those (:func:`_apply_piece_contact`),
and floor coverings take the floor's shadows (:func:`_shade_coverings`).
"""

from __future__ import annotations

import cv2
import numba
import numpy as np

from pipeline.render.camera import floor_xy_from_pixels
from pipeline.render.objects import Lighting
from pipeline.scene import Camera


_FLOOR_XY_CACHE: dict = {}


def _pixel_floor_xy(camera: Camera, dist):
    """Floor point of every output pixel (through the lens when ``dist`` is given), cached for the last camera."""
    key = (np.asarray(camera.K, np.float64).tobytes(), np.asarray(camera.dist_coeffs, np.float64).tobytes(),
           np.asarray(camera.cam_from_floor, np.float64).tobytes(), tuple(camera.size_wh))
    if _FLOOR_XY_CACHE.get("key") == key:
        return _FLOOR_XY_CACHE["value"]
    if dist is None:
        xy, hits = floor_xy_from_pixels(camera)
    else:  # the undistorted (pinhole) position of each pixel is the remap table minus the canvas offset
        map_x, map_y, (left, top, _, _) = dist
        u = map_x.astype(np.float64) - left
        v = map_y.astype(np.float64) - top
        M = camera.R.T @ np.linalg.inv(camera.K)
        c = camera.center_floor_m
        rays = [M[i, 0] * u + M[i, 1] * v + M[i, 2] for i in range(3)]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -c[2] / rays[2]
        hits = np.isfinite(t) & (t > 0)
        t = np.where(hits, t, np.nan)
        xy = np.stack([(rays[0] * t + c[0]), (rays[1] * t + c[1])], axis=-1).astype(np.float32)
    _FLOOR_XY_CACHE.update(key=key, value=(xy, hits))
    return xy, hits


class _FloorRaster:
    """A metric raster on the floor plane and its lookup from image pixels."""

    def __init__(self, camera: Camera, xy_all: np.ndarray, pad_m: float, res_m: float = 0.01, dist=None):
        x0, y0 = xy_all.min(0) - pad_m
        x1, y1 = xy_all.max(0) + pad_m
        n = ((x1 - x0) / res_m + 1) * ((y1 - y0) / res_m + 1)
        if n > 4_000_000:  # keep the raster small for huge layouts
            res_m *= float(np.sqrt(n / 4_000_000))
        self.x0, self.y0, self.res_m = float(x0), float(y0), float(res_m)
        self.nx = int(np.ceil((x1 - x0) / res_m)) + 1
        self.ny = int(np.ceil((y1 - y0) / res_m)) + 1
        xy, hits = _pixel_floor_xy(camera, dist)
        self.map_x, self.map_y, box = _raster_maps(xy, hits, float(x0), float(y0), float(res_m), self.nx, self.ny)
        # the image rows/columns that see the raster at all (lookups elsewhere give the border value)
        self.box = (slice(box[0], box[1]), slice(box[2], box[3])) if box[1] > box[0] else None

    def zeros(self) -> np.ndarray:
        return np.zeros((self.ny, self.nx), np.float32)

    def to_px(self, xy: np.ndarray) -> np.ndarray:
        """Floor points (n, 2) to raster coordinates, 4 fractional bits (for cv2's ``shift=4``)."""
        return np.round((np.asarray(xy) - [self.x0, self.y0]) / self.res_m * 16).astype(np.int32)

    def sample(self, raster: np.ndarray, border: float = 0.0) -> np.ndarray:
        """The raster seen through the camera, (H, W) float32 (``border`` off the raster)."""
        out = np.full(self.map_x.shape, border, np.float32)
        if self.box is not None:
            out[self.box] = cv2.remap(raster, self.map_x[self.box], self.map_y[self.box], cv2.INTER_LINEAR,
                                      borderMode=cv2.BORDER_CONSTANT, borderValue=float(border))
        return out


@numba.njit(cache=True)
def _raster_maps(xy, hits, x0, y0, res_m, nx, ny):
    """Raster lookup tables (H, W) float32 (-10 where the pixel's ray misses the floor) and the row/column
    box ``(r0, r1, c0, c1)`` of pixels that land on or next to the raster (``r1 <= r0`` when none do)."""
    H, W = hits.shape
    mx = np.empty((H, W), np.float32)
    my = np.empty((H, W), np.float32)
    r0, r1, c0, c1 = H, 0, W, 0
    for y in range(H):
        for x in range(W):
            if hits[y, x]:
                u = np.float32((np.float64(xy[y, x, 0]) - x0) / res_m)
                v = np.float32((np.float64(xy[y, x, 1]) - y0) / res_m)
                mx[y, x] = u
                my[y, x] = v
                if -2.0 <= u <= nx + 1.0 and -2.0 <= v <= ny + 1.0:
                    r0 = min(r0, y)
                    r1 = max(r1, y + 1)
                    c0 = min(c0, x)
                    c1 = max(c1, x + 1)
            else:
                mx[y, x] = -10.0
                my[y, x] = -10.0
    return mx, my, (r0, r1, c0, c1)


def _apply_piece_contact(camera: Camera, objects, world_verts, origin_px, depth_c, color_c, strength: float) -> None:
    """Darken, in place, the rendered colour of pieces where other pieces stand on them (see :mod:`pipeline.contact`).

    A piece stands on another when its lowest point is above the floor (on a table, a shelf), or when it
    stands on the floor inside a flat covering (a rug, under 5 cm thick) that its feet sink into.
    ``color_c`` is pyrender's gamma-encoded colour (``linear ** (1 / 2.2)``), so the linear-light occlusion
    factor is applied to it raised to 1 / 2.2.
    """
    from pipeline.contact import piece_occlusion

    flat = [(v[:, :2].min(0), v[:, :2].max(0), float(v[:, 2].max())) for v in world_verts
            if v[:, 2].max() < 0.05 and v[:, 2].min() < 0.005]
    pieces = []
    for o, v in zip(objects, world_verts):
        z0 = float(v[:, 2].min())
        base = None
        if z0 > 0.005:
            base = z0
        elif v[:, 2].max() >= 0.05:
            lo, hi = v[:, :2].min(0), v[:, :2].max(0)
            tops = [top for a, b, top in flat if np.all(lo < b) and np.all(hi > a)]
            base = max(tops) if tops else None
        if base is None:
            continue
        T = o.floor_from_object
        verts = (np.asarray(o.mesh.vertices, np.float64) if o.parts is None or o.color_rgb is not None else
                 [np.asarray(p.mesh.vertices, np.float64) for p in o.parts])
        pieces.append((verts, T, base - float(T[2, 3])))
    if not pieces:
        return
    f = piece_occlusion(camera.K, camera.cam_from_floor, origin_px, np.asarray(depth_c, np.float32), pieces,
                        strength=float(strength))
    if f is None:
        return
    # the factor is 1 outside the pieces' footprints: darken only the box where it is not
    rows, cols = np.flatnonzero((f < 1).any(1)), np.flatnonzero((f < 1).any(0))
    if len(rows):
        box = (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1))
        color_c[box] *= np.power(f[box], np.float32(1 / 2.2))[..., None]


def _shadow_raster(fr: _FloorRaster, world_tris, direction, *, penumbra_m: float, world_parts=None) -> np.ndarray:
    """Hard shadow of the triangles on the floor plane along ``direction``, softened; in [0, 1].

    ``world_parts`` (per object, a list of its parts' world vertices, or None) stands in for an object's
    triangles: a procedural part is (nearly) convex, so its shadow is the convex hull of its vertices slid
    down the light, one polygon instead of hundreds of triangles.
    """
    d = np.asarray(direction, np.float64)
    d = d / np.linalg.norm(d)
    occ = fr.zeros()
    if world_parts is None:
        world_parts = [None] * len(world_tris)
    for tris, parts in zip(world_tris, world_parts):  # (m, 3, 3)
        if parts is not None:
            for v in parts:
                proj = v[:, :2] - d[:2] * (np.maximum(v[:, 2], 0.0) / d[2])[:, None]
                cv2.fillConvexPoly(occ, cv2.convexHull(fr.to_px(proj).reshape(-1, 1, 2)), 1.0, lineType=cv2.LINE_8,
                                   shift=4)
            continue
        z = np.maximum(tris[..., 2], 0.0)
        proj = tris[..., :2] - d[:2] * (z / d[2])[..., None]  # slide each vertex down the light ray to z = 0
        pts = fr.to_px(proj.reshape(-1, 2)).reshape(-1, 3, 2)
        for tri in pts:
            cv2.fillConvexPoly(occ, tri, 1.0, lineType=cv2.LINE_8, shift=4)
    if penumbra_m > 0:
        sigma = penumbra_m / fr.res_m
        occ = cv2.GaussianBlur(occ, (0, 0), sigmaX=sigma, sigmaY=sigma, borderType=cv2.BORDER_CONSTANT)
    return occ


FLAT_COVERING_M = 0.05
"""A piece lower than this (a rug) is a floor covering: it casts no shadow and takes the floor's shadows."""


def _shade_coverings(camera: Camera, dist, covering_verts, color, depth, shadow, contact) -> None:
    """Darken, in place, the rendered pixels of floor coverings (and what stands on the floor within a few cm)
    by the floor's shadow and contact ratios, as the composite darkens the floor (both are sRGB ratios).

    A pixel counts when its rendered depth is within a few centimetres of the floor plane's depth there.
    """
    h, w = depth.shape
    pts = np.concatenate([np.c_[v[:, :2], np.zeros(len(v))] for v in covering_verts])
    uv = camera.project(pts)
    uv = uv[np.all(np.isfinite(uv), axis=1)]
    if not len(uv):
        return
    c0, r0 = np.maximum(np.floor(uv.min(0)).astype(int) - 2, 0)
    c1, r1 = np.minimum(np.ceil(uv.max(0)).astype(int) + 3, [w, h])
    if c1 <= c0 or r1 <= r0:
        return
    xy, hits = _pixel_floor_xy(camera, dist)
    win = (slice(r0, r1), slice(c0, c1))
    R, t = camera.R, camera.t
    z_floor = R[2, 0] * xy[win][..., 0] + R[2, 1] * xy[win][..., 1] + np.float32(t[2])
    z = depth[win]
    on = hits[win] & (z > 0) & (z > z_floor - np.float32(0.06) * np.maximum(z_floor, 1.0) / 3.0)
    if not on.any():
        return
    f = (shadow[win] * contact[win]).astype(np.float32)
    color[win] *= np.where(on, f, np.float32(1.0))[..., None]


def _lambert_ratio(light: "Lighting", occ: np.ndarray) -> np.ndarray:
    """sRGB ratio of a matte floor's shade with the key light blocked by ``occ`` over unblocked."""
    d = np.asarray(light.key_dir_floor, np.float64)
    cos = -d[2] / np.linalg.norm(d)
    direct = light.key_intensity * cos / np.pi  # pyrender's Lambert term: albedo / pi * E * cos
    amb = light.ambient
    lin = (amb + direct * (1.0 - occ)) / max(amb + direct, 1e-9)
    return np.power(np.clip(lin, 0, 1), 1 / 2.2).astype(np.float32)  # pyrender outputs x ** (1 / 2.2)
