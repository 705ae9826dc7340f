"""Contact shadows: ambient occlusion where pieces meet the floor and where they stand on each other.

Two approximations of the light the pieces keep from reaching what they stand on, both in [0, 1]
(0 none, 1 fully occluded), both cheap on a CPU:

- **On the floor** (:func:`floor_occlusion`): each part's footprint (the
  convex hull of its vertices seen from above) is drawn into a metric floor
  raster with a weight that falls with the part's height above the floor
  (``exp(-z / FALLOFF_M)``) and grows with its own height; the parts are
  grouped in height bands, each blurred by a radius that grows with its
  height: a leg on the floor makes a small dark spot, a sofa's base 9 cm up
  a wide soft shade, a rug 1 cm thick almost nothing.
- **On other pieces** (:func:`piece_occlusion`): for a piece standing on
  another (a vase on a table, a table on a rug), the rendered pixels at the
  height of its base are found from the render's depth, taken into the
  piece's own frame, and darkened by its blurred footprint there.

The renderer multiplies the floor's shade by the first (on floor pixels
only: :func:`pipeline.composite.floor_shading`) and the furniture's colour
by the second.
"""

from __future__ import annotations

import cv2
import numba
import numpy as np

__all__ = ["floor_occlusion", "piece_occlusion", "FALLOFF_M", "BANDS_M", "STACKED_MIN_Z_M"]

FALLOFF_M = 0.2
"""Height above the floor over which a part's occlusion of the floor falls to 1/e."""

BANDS_M = (0.0, 0.03, 0.12, 0.3, 0.6)
"""Height bands of parts' bottoms: the parts of one band are blurred together (radius growing with height)."""

STACKED_MIN_Z_M = 0.3
"""A piece whose lowest point is higher than this stands on another and leaves no contact on the floor."""


def _fill_max(layer: np.ndarray, hull_px16: np.ndarray, value: float) -> None:
    """``layer = max(layer, value)`` inside a convex polygon (raster coordinates with 4 fractional bits)."""
    pts = hull_px16.reshape(-1, 2)
    x0, y0 = np.maximum(pts.min(0) // 16 - 1, 0)
    x1, y1 = np.minimum(pts.max(0) // 16 + 2, [layer.shape[1], layer.shape[0]])
    if x1 <= x0 or y1 <= y0:
        return
    sub = np.zeros((y1 - y0, x1 - x0), np.float32)
    cv2.fillConvexPoly(sub, (pts - [16 * x0, 16 * y0]).astype(np.int32), float(value), lineType=cv2.LINE_AA, shift=4)
    np.maximum(layer[y0:y1, x0:x1], sub, out=layer[y0:y1, x0:x1])


def floor_occlusion(fr, parts_world, *, blur_m: float) -> np.ndarray:
    """Occlusion of the floor by the parts standing over it, in ``fr``'s raster, float32 in [0, 1].

    Parameters
    ----------
    fr : pipeline.render.shadows._FloorRaster
        The metric floor raster (``zeros()``, ``to_px(xy)``, ``res_m``).
    parts_world : sequence of sequence of ndarray of shape (n, 3)
        Per piece, its parts' vertices in the floor frame, metres (a piece
        without parts: one array, its whole mesh, whose vertices within
        5 cm of its lowest make the footprint).
    blur_m : float
        Twice the blur (Gaussian sigma) of the lowest band (parts touching the
        floor), metres; band ``k`` is blurred by half of ``blur_m`` plus half
        its bottom height.
    """
    layers = [fr.zeros() for _ in BANDS_M[:-1]]
    for parts in parts_world:
        if min(float(v[:, 2].min()) for v in parts) > STACKED_MIN_Z_M:
            continue
        if len(parts) == 1:  # a plain mesh: its footprint near the floor, as one part
            v = parts[0]
            parts = [v[v[:, 2] < max(0.5, v[:, 2].min() + 0.05)]]
        for v in parts:
            if len(v) < 3:
                continue
            z0, z1 = float(v[:, 2].min()), float(v[:, 2].max())
            band = int(np.searchsorted(BANDS_M, max(z0, 0.0), side="right")) - 1
            if band >= len(layers):
                continue
            weight = float(np.exp(-max(z0, 0.0) / FALLOFF_M) * min(1.0, (z1 - z0) / 0.15))
            if weight < 0.02:
                continue
            _fill_max(layers[band], cv2.convexHull(fr.to_px(v[:, :2]).reshape(-1, 1, 2)), weight)
    free = None  # the unoccluded fraction: independent occluders' fractions multiply
    for k, layer in enumerate(layers):
        if not layer.any():
            continue
        blurred = _blur(layer, (0.5 * blur_m + 0.5 * BANDS_M[k]) / fr.res_m)
        free = 1.0 - blurred if free is None else free * (1.0 - blurred)
    return fr.zeros() if free is None else 1.0 - free


def _blur(layer: np.ndarray, sigma_px: float) -> np.ndarray:
    """Gaussian blur of a raster; wide blurs run on a raster shrunk by up to ``sigma / 3`` (same result, smooth)."""
    f = int(max(1, min(8, sigma_px // 3)))
    if f == 1:
        return cv2.GaussianBlur(layer, (0, 0), sigmaX=sigma_px, sigmaY=sigma_px, borderType=cv2.BORDER_CONSTANT)
    h, w = layer.shape
    hs, ws = -(-h // f), -(-w // f)
    pad = np.zeros((hs * f, ws * f), np.float32)
    pad[:h, :w] = layer
    small = cv2.resize(pad, (ws, hs), interpolation=cv2.INTER_AREA)
    s = np.sqrt(max(sigma_px**2 - (f**2 - 1) / 12.0, 0.25)) / f  # the box average already blurred a little
    small = cv2.GaussianBlur(small, (0, 0), sigmaX=s, sigmaY=s, borderType=cv2.BORDER_CONSTANT)
    # back to full size: pixel centres of the small raster sit at (i + 0.5) * f - 0.5 of the big one
    xs = ((np.arange(w, dtype=np.float32) + 0.5) / f - 0.5)[None, :].repeat(h, 0)
    ys = ((np.arange(h, dtype=np.float32) + 0.5) / f - 0.5)[:, None].repeat(w, 1)
    return cv2.remap(small, xs, ys, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def _footprint_raster(parts_obj, res_m: float, sigma_m: float):
    """A piece's blurred footprint in its own frame: (raster, x0, y0) with raster float32 in [0, 1].

    ``parts_obj`` holds vertex arrays (n, 3) in the object frame; each part within 1 cm of the piece's
    lowest point adds the convex hull of its lowest vertices (four legs make four spots, not one rectangle).
    """
    z_min = min(float(v[:, 2].min()) for v in parts_obj)
    lows = [v[v[:, 2] < z_min + 0.01] for v in parts_obj if v[:, 2].min() < z_min + 0.01]
    allxy = np.concatenate([v[:, :2] for v in lows])
    pad = 3.0 * sigma_m + 2 * res_m
    x0, y0 = allxy.min(0) - pad
    x1, y1 = allxy.max(0) + pad
    nx, ny = int(np.ceil((x1 - x0) / res_m)) + 1, int(np.ceil((y1 - y0) / res_m)) + 1
    ras = np.zeros((ny, nx), np.float32)
    for low in lows:
        pts = np.round((low[:, :2] - [x0, y0]) / res_m * 16).astype(np.int32)
        cv2.fillConvexPoly(ras, cv2.convexHull(pts.reshape(-1, 1, 2)), 1.0, lineType=cv2.LINE_AA, shift=4)
    s = sigma_m / res_m
    return cv2.GaussianBlur(ras, (0, 0), sigmaX=s, sigmaY=s, borderType=cv2.BORDER_CONSTANT), x0, y0


def piece_occlusion(K, cam_from_floor, origin_px, depth_m: np.ndarray, pieces, *, strength: float = 0.45,
                    above_m: float = 0.012, below_m: float = 0.02):
    """Darkening of rendered pixels where other pieces stand on them, for one rendered (pinhole) frame.

    Parameters
    ----------
    K : ndarray of shape (3, 3)
        Pinhole intrinsics of the image the frame is cut from.
    cam_from_floor : ndarray of shape (4, 4)
    origin_px : (int, int)
        Image pixel ``(u, v)`` of the frame's pixel (0, 0).
    depth_m : ndarray of shape (h, w) and dtype float32
        Camera z of the rendered pieces (0 where none).
    pieces : sequence of (vertices_obj, floor_from_object (4, 4), base_z_obj)
        The pieces that stand on others: their vertices in their own frame
        (an array (n, 3), or a list of such, one per part),
        their pose, and the height (object frame) of the surface they stand
        on (their lowest point, or the top of a rug their feet sink into).
    strength : float
        Darkening right under a piece's edge (0..1).
    above_m, below_m : float
        Pixels from ``below_m`` under a piece's base to ``above_m`` over it
        count as the surface it stands on (the occlusion fades over ``above_m``).

    Returns
    -------
    ndarray of shape (h, w) and dtype float32, or None
        A linear-light factor in [1 - strength, 1] (None when no piece darkens anything).
    """
    h, w = depth_m.shape
    K = np.asarray(K, np.float64)
    T = np.asarray(cam_from_floor, np.float64)
    R, t = T[:3, :3], T[:3, 3]
    factor = None
    for v_obj, floor_from_object, z_base in pieces:
        parts_obj = [np.asarray(v, np.float64) for v in (v_obj if isinstance(v_obj, (list, tuple)) else [v_obj])]
        allv = np.concatenate(parts_obj)
        size = np.ptp(allv, axis=0)
        # the shade reaches about as far as the foot is wide (a leg: a small spot; a vase: a ring), and no
        # further than the piece is tall
        z_min = float(allv[:, 2].min())
        feet = [np.ptp(v[v[:, 2] < z_min + 0.01][:, :2], axis=0).min() for v in parts_obj if v[:, 2].min() < z_min + 0.01]
        sigma = float(np.clip(min(0.5 * min(feet), 0.08 * size[2] + 0.004), 0.004, 0.03))
        res = 0.002 if max(size[:2]) < 0.6 else 0.005
        ras, rx0, ry0 = _footprint_raster(parts_obj, res, sigma)
        # the image box of the footprint region at the base height
        ny, nx = ras.shape
        z_base = float(z_base)
        corners = np.array([[rx0, ry0], [rx0 + nx * res, ry0], [rx0, ry0 + ny * res], [rx0 + nx * res, ry0 + ny * res]])
        P = np.asarray(floor_from_object, np.float64)
        world = np.c_[corners, np.full(4, z_base)] @ P[:3, :3].T + P[:3, 3]
        cam = world @ R.T + t
        if np.any(cam[:, 2] <= 0.05):
            continue
        uv = (cam[:, :2] / cam[:, 2:]) * [K[0, 0], K[1, 1]] + [K[0, 2], K[1, 2]] - np.asarray(origin_px, float)
        c0, r0 = np.maximum(np.floor(uv.min(0)).astype(int) - 1, 0)
        c1, r1 = np.minimum(np.ceil(uv.max(0)).astype(int) + 2, [w, h])
        if c1 <= c0 or r1 <= r0:
            continue
        win = depth_m[r0:r1, c0:c1]
        uu = (np.arange(c0, c1) + origin_px[0] - K[0, 2]) / K[0, 0]
        vv = (np.arange(r0, r1) + origin_px[1] - K[1, 2]) / K[1, 1]
        # camera -> floor -> object frame, in one affine map
        A = np.ascontiguousarray(np.linalg.inv(P) @ np.linalg.inv(T))
        band, map_x, map_y, (b0, b1, d0, d1) = _band_maps(win, uu, vv, A, z_base, above_m, below_m, rx0, ry0, res)
        if b1 <= b0:
            continue
        # only the box of pixels in the band can darken: the rest of the window keeps a factor of 1
        sub = (slice(b0, b1), slice(d0, d1))
        band, map_x, map_y = band[sub], map_x[sub], map_y[sub]
        r0, r1, c0, c1 = r0 + b0, r0 + b1, c0 + d0, c0 + d1
        occ = cv2.remap(ras, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)
        f = (1.0 - strength * occ * band).astype(np.float32)
        if factor is None:
            factor = np.ones((h, w), np.float32)
        np.minimum(factor[r0:r1, c0:c1], f, out=factor[r0:r1, c0:c1])
    return factor


@numba.njit(cache=True)
def _band_maps(depth, uu, vv, A, z_base, above_m, below_m, rx0, ry0, res):
    """One pass over a depth window (h, w) for :func:`piece_occlusion`.

    Each rendered pixel (``depth`` > 0) is taken into the piece's frame by ``A`` (camera to object, (4, 4));
    its band weight is 1 from ``below_m`` under the base up to it, ``exp(-dz / above_m)`` above, 0 elsewhere
    (float64 (h, w)), and its footprint raster lookup ``((x - rx0) / res, (y - ry0) / res)`` (float32 maps,
    0 off the band). Also returns the box ``(r0, r1, c0, c1)`` of pixels in the band (``r1 <= r0``: none).
    """
    h, w = depth.shape
    band = np.zeros((h, w))
    mx = np.zeros((h, w), np.float32)
    my = np.zeros((h, w), np.float32)
    r0, r1, c0, c1 = h, 0, w, 0
    for y in range(h):
        for x in range(w):
            z = np.float64(depth[y, x])
            if not z > 0:
                continue
            xc = uu[x] * z
            yc = vv[y] * z
            oz = A[2, 0] * xc + A[2, 1] * yc + A[2, 2] * z + A[2, 3] - z_base
            if not oz > -below_m:
                continue
            band[y, x] = np.exp(-oz / above_m) if oz > 0 else 1.0
            mx[y, x] = np.float32(((A[0, 0] * xc + A[0, 1] * yc + A[0, 2] * z + A[0, 3]) - rx0) / res)
            my[y, x] = np.float32(((A[1, 0] * xc + A[1, 1] * yc + A[1, 2] * z + A[1, 3]) - ry0) / res)
            r0 = min(r0, y)
            r1 = max(r1, y + 1)
            c0 = min(c0, x)
            c1 = max(c1, x + 1)
    return band, mx, my, (r0, r1, c0, c1)
