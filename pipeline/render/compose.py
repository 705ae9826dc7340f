"""From rendered buffers to image maps: the supersampling box filter, straight colour from premultiplied,
and the split compositing of a full-resolution depth pass with a half-resolution colour pass.

Supersampling: a frame is rendered at ``ssaa`` times the resolution and box
filtered down; every output pixel is the mean of an ``ssaa x ssaa`` block
whose centre is the output pixel's centre.

Split frames (see ``render_objects(split=)``): coverage and depth from a
full-resolution depth-only pass without MSAA (coverage softened by a 3x3
tent), colour from a half-resolution 4x MSAA pass upsampled inside the
silhouettes (about 3x less CPU than one full-resolution MSAA pass).
"""

from __future__ import annotations

import cv2
import numba
import numpy as np


def downsample_box(img: np.ndarray, s: int) -> np.ndarray:
    """Mean over ``s x s`` blocks: (H*s, W*s[, C]) -> (H, W[, C]) float32.

    >>> downsample_box(np.arange(16, dtype=np.float32).reshape(4, 4), 2).tolist()
    [[2.5, 4.5], [10.5, 12.5]]
    """
    x = np.ascontiguousarray(img, dtype=np.float32)
    if s == 1:
        return x
    H, W = x.shape[0] // s, x.shape[1] // s
    # INTER_AREA with an integer factor is exactly the block mean (and much faster than numpy)
    return cv2.resize(x[: H * s, : W * s], (W, H), interpolation=cv2.INTER_AREA)


def _unpremultiply(premult: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """Straight colour from premultiplied colour (0 where alpha is 0), float32."""
    inv = np.zeros_like(alpha, dtype=np.float32)
    np.divide(np.float32(1), alpha, out=inv, where=alpha > 0)
    return (premult * inv[..., None]).astype(np.float32, copy=False)


@numba.njit(cache=True)
def _fill_straight(rgba):
    """Straight colour in [0, 1] from premultiplied RGBA uint8 (h, w, 4); empty pixels next to covered ones
    get their covered neighbours' alpha-weighted mean (so bilinear lookups at silhouettes stay on the object)."""
    h, w = rgba.shape[0], rgba.shape[1]
    out = np.zeros((h, w, 3), np.float32)
    for y in range(h):
        for x in range(w):
            a = np.float32(rgba[y, x, 3])
            if a > 0:
                for c in range(3):
                    out[y, x, c] = min(np.float32(rgba[y, x, c]) / a, np.float32(1.0))
                continue
            sa = np.float32(0.0)
            s0 = np.float32(0.0)
            s1 = np.float32(0.0)
            s2 = np.float32(0.0)
            for yy in range(max(y - 1, 0), min(y + 2, h)):
                for xx in range(max(x - 1, 0), min(x + 2, w)):
                    sa += np.float32(rgba[yy, xx, 3])
                    s0 += np.float32(rgba[yy, xx, 0])
                    s1 += np.float32(rgba[yy, xx, 1])
                    s2 += np.float32(rgba[yy, xx, 2])
            if sa > 0:
                out[y, x, 0] = min(s0 / sa, np.float32(1.0))
                out[y, x, 1] = min(s1 / sa, np.float32(1.0))
                out[y, x, 2] = min(s2 / sa, np.float32(1.0))
    return out


@numba.njit(cache=True)
def _compose_split(window_depth, straight_half, color, alpha, depth_m, znear, zfar):
    """Full-resolution colour, coverage and depth from a full-resolution depth pass and half-resolution colour.

    ``window_depth`` (H, W) float32 (1 = empty); ``straight_half`` (ceil(H/2), ceil(W/2), 3) from
    :func:`_fill_straight`; writes ``color`` (H, W, 3), ``alpha`` (H, W) (3x3 tent of the hard coverage)
    and ``depth_m`` (H, W) (camera z, 0 where empty). Full-resolution pixel ``x`` sits at half-resolution
    ``(x + 0.5) / 2 - 0.5`` (both are pixel-centre grids of the same camera).
    """
    H, W = window_depth.shape
    h2, w2 = straight_half.shape[0], straight_half.shape[1]
    nf = znear * zfar
    fn = zfar - znear
    # the tent is separable: (1, 2, 1) along each row of the hard coverage, then down the columns
    hs = np.zeros((H, W), np.int8)
    for y in range(H):
        for x in range(W):
            if window_depth[y, x] < 1.0:
                hs[y, x] += 2
                if x > 0:
                    hs[y, x - 1] += 1
                if x + 1 < W:
                    hs[y, x + 1] += 1
    for y in range(H):
        for x in range(W):
            acc = 2 * np.int32(hs[y, x])
            if y > 0:
                acc += hs[y - 1, x]
            if y + 1 < H:
                acc += hs[y + 1, x]
            a = np.float32(acc) * np.float32(1.0 / 16.0)
            alpha[y, x] = a
            d = window_depth[y, x]
            depth_m[y, x] = nf / (zfar - d * fn) if d < 1.0 else np.float32(0.0)
            if a <= 0:
                color[y, x, 0] = 0.0
                color[y, x, 1] = 0.0
                color[y, x, 2] = 0.0
                continue
            sx = min(max((x + 0.5) * 0.5 - 0.5, 0.0), w2 - 1.0)
            sy = min(max((y + 0.5) * 0.5 - 0.5, 0.0), h2 - 1.0)
            x0 = int(sx)
            y0 = int(sy)
            x1 = min(x0 + 1, w2 - 1)
            y1 = min(y0 + 1, h2 - 1)
            fx = np.float32(sx - x0)
            fy = np.float32(sy - y0)
            for c in range(3):
                top = straight_half[y0, x0, c] * (1 - fx) + straight_half[y0, x1, c] * fx
                bot = straight_half[y1, x0, c] * (1 - fx) + straight_half[y1, x1, c] * fx
                color[y, x, c] = top * (1 - fy) + bot * fy
