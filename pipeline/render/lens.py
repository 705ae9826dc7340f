"""Lens distortion: the scene is rendered with the pinhole ``K`` on a canvas large enough for the
distorted view, then warped with ``cv2.remap`` (:func:`_distortion_maps`); with zero distortion the warp
is skipped. Only the output window that can see a crop is warped (:func:`_warp_window`).
"""

from __future__ import annotations

import cv2
import numpy as np

from pipeline.render.compose import _unpremultiply
from pipeline.scene import Camera


def _distortion_maps(camera: Camera):
    """Remap tables from the pinhole render to the distorted image, plus the canvas it needs.

    Returns ``None`` when the camera has no distortion; otherwise
    ``(map_x, map_y, (left, top, width, height))`` where the pinhole canvas
    has ``left``/``top`` extra output pixels before the image.
    """
    if not np.any(camera.dist_coeffs != 0):
        return None
    key = (np.asarray(camera.K, np.float64).tobytes(), np.asarray(camera.dist_coeffs, np.float64).tobytes(),
           tuple(camera.size_wh))
    if _DIST_CACHE.get("key") == key:
        return _DIST_CACHE["maps"]
    maps = _compute_distortion_maps(camera)
    _DIST_CACHE.update(key=key, maps=maps)
    return maps


_DIST_CACHE: dict = {}


def _compute_distortion_maps(camera: Camera):
    w, h = camera.size_wh
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    pts = np.stack([u.ravel(), v.ravel()], 1).reshape(-1, 1, 2)
    und = cv2.undistortPoints(
        pts, camera.K, camera.dist_coeffs, R=None, P=camera.K,
        criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-7),
    ).reshape(h, w, 2)
    lo = np.floor(np.nanmin(und.reshape(-1, 2), axis=0)) - 2
    hi = np.ceil(np.nanmax(und.reshape(-1, 2), axis=0)) + 2
    left, top = int(max(0.0, -lo[0])), int(max(0.0, -lo[1]))
    cw = int(min(max(hi[0] + 1, w), 3 * w)) + left
    ch = int(min(max(hi[1] + 1, h), 3 * h)) + top
    map_x = (und[..., 0] + left).astype(np.float32)
    map_y = (und[..., 1] + top).astype(np.float32)
    return map_x, map_y, (left, top, cw, ch)


def _lens_warp(dist, x0c: int, y0c: int, crop_w: int, crop_h: int, size_wh, pm_c, a_c, d_c=None):
    """Warp a pinhole crop (premultiplied colour, coverage, optional depth) through the lens into the image.

    Only the output window that can read the crop (:func:`_warp_window`) is
    remapped; every pixel outside it would read the remap's zero border, so
    pasting the window into zero frames gives the whole-frame warp bit for bit.

    Returns
    -------
    (window, color, alpha, depth) or None
        ``window`` a (rows, cols) pair of slices; straight colour (h, w, 3),
        coverage (h, w) and depth (h, w, nearest-neighbour; None without
        ``d_c``) of that window, float32. None when no output pixel sees the crop.
    """
    win = _warp_window(dist, x0c, y0c, crop_w, crop_h, size_wh)
    if win is None:
        return None
    mx, my = dist[0][win] - np.float32(x0c), dist[1][win] - np.float32(y0c)

    def warp(a, interp=cv2.INTER_LINEAR):
        return cv2.remap(np.ascontiguousarray(a, dtype=np.float32), mx, my, interp,
                         borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)

    alpha = warp(a_c)
    color = _unpremultiply(warp(pm_c), alpha)
    return win, color, alpha, (None if d_c is None else warp(d_c, cv2.INTER_NEAREST))


def _warp_window(dist, x0c: int, y0c: int, crop_w: int, crop_h: int, size_wh) -> tuple[slice, slice] | None:
    """The output rows and columns whose lens remap can read the pinhole crop ``(x0c, y0c, crop_w, crop_h)``.

    A bilinear lookup at ``(mx, my)`` reads the crop only when ``-1 < mx < crop_w`` and ``-1 < my < crop_h``
    (the border is 0); a pixel outside the window returned stays 0 in the warp. The tables are scanned
    in a band around the crop's corners seen through the lens (every 8th pixel), widened to the whole
    frame when the window reaches the band's edge; None when no pixel reads the crop.
    """
    map_x, map_y = dist[0], dist[1]
    w, h = size_wh
    lo_x, hi_x = np.float32(x0c - 2), np.float32(x0c + crop_w + 1)
    lo_y, hi_y = np.float32(y0c - 2), np.float32(y0c + crop_h + 1)

    def scan(rs: slice, cs: slice):
        mx, my = map_x[rs, cs], map_y[rs, cs]
        hit = (mx > lo_x) & (mx < hi_x) & (my > lo_y) & (my < hi_y)
        rows, cols = np.flatnonzero(hit.any(1)), np.flatnonzero(hit.any(0))
        if not len(rows):
            return None
        return (rs.start + rows[0], rs.start + rows[-1] + 1, cs.start + cols[0], cs.start + cols[-1] + 1)

    # a coarse look (every 8th pixel, the crop widened by 64 canvas pixels) finds the band
    sub_x, sub_y = map_x[::8, ::8], map_y[::8, ::8]
    near = ((sub_x > lo_x - 64) & (sub_x < hi_x + 64) & (sub_y > lo_y - 64) & (sub_y < hi_y + 64))
    rows, cols = np.flatnonzero(near.any(1)), np.flatnonzero(near.any(0))
    box = None
    if len(rows):
        band = (slice(max(0, 8 * rows[0] - 16), min(h, 8 * rows[-1] + 24)),
                slice(max(0, 8 * cols[0] - 16), min(w, 8 * cols[-1] + 24)))
        box = scan(*band)
        if box is not None:
            r0, r1, c0, c1 = box
            touches = ((r0 == band[0].start and r0 > 0) or (r1 == band[0].stop and r1 < h)
                       or (c0 == band[1].start and c0 > 0) or (c1 == band[1].stop and c1 < w))
            if touches:
                box = None
    if box is None:  # the band missed some of it (or found nothing): the whole frame, exactly
        box = scan(slice(0, h), slice(0, w))
        if box is None:
            return None
    r0, r1, c0, c1 = box
    return slice(int(r0), int(r1)), slice(int(c0), int(c1))
