"""Floor and wall textures: scikit-image's bundled photographs tiled, and procedural wood, tiles, carpet
and concrete."""

from __future__ import annotations

from functools import lru_cache

import cv2
import numpy as np

from models.synthroom.spec import RoomSpec


@lru_cache(maxsize=None)
def _photo_texture(name: str) -> np.ndarray:
    """A scikit-image bundled photograph as float32 (h, w, 3) in [0, 1], normalised to mean 1 per channel."""
    import skimage.data

    img = np.asarray(getattr(skimage.data, name)())
    if img.dtype == bool:
        img = img.astype(np.uint8) * 255
    if img.ndim == 2:
        img = np.repeat(img[..., None], 3, axis=2)
    img = img[..., :3].astype(np.float32) / 255.0
    return img / np.maximum(img.reshape(-1, 3).mean(0), 1e-3)


def _tiled_photo(name: str, rng, tw: int, th: int, tile_px: int) -> np.ndarray:
    """``name`` tiled (with random mirror and crop) over (th, tw), each tile ``tile_px`` wide; float32 (th, tw, 3)."""
    src = _photo_texture(name)
    sh, sw = src.shape[:2]
    c = int(rng.integers(0, max(1, sw // 4)))
    r = int(rng.integers(0, max(1, sh // 4)))
    crop = src[r:, c:]
    if rng.random() < 0.5:
        crop = crop[:, ::-1]
    tile_px = max(8, int(tile_px))
    tile = cv2.resize(np.ascontiguousarray(crop), (tile_px, max(8, int(tile_px * crop.shape[0] / crop.shape[1]))),
                      interpolation=cv2.INTER_AREA)
    reps_y = th // tile.shape[0] + 1
    reps_x = tw // tile.shape[1] + 1
    return np.tile(tile, (reps_y, reps_x, 1))[:th, :tw]


def _noise(rng, shape_hw, cells):
    """Smooth value noise in about [-1, 1], (H, W) float32, with ``cells`` random knots across."""
    H, W = shape_hw
    cy, cx = max(2, int(round(cells * H / max(H, W)))), max(2, int(cells))
    g = rng.uniform(-1, 1, (cy + 1, cx + 1)).astype(np.float32)
    return cv2.resize(g, (W, H), interpolation=cv2.INTER_CUBIC)


def _floor_texture(spec: RoomSpec, rng, extent_m, px_per_m):
    """sRGB uint8 texture of the floor over ``extent_m`` (width, depth) in the material's frame."""
    tw = max(16, int(round(extent_m[0] * px_per_m)))
    th = max(16, int(round(extent_m[1] * px_per_m)))
    X = (np.arange(tw, dtype=np.float32) + 0.5)[None, :] / px_per_m
    Y = (np.arange(th, dtype=np.float32) + 0.5)[:, None] / px_per_m
    base = np.asarray(spec.floor_rgb, np.float32)
    s = spec.floor_scale_m
    k = spec.floor_kind
    if k == "wood":
        row = np.floor(Y / s).astype(np.int64)
        nrows = int(row.max()) + 2
        plank_len = s * rng.uniform(5, 10)
        offs = rng.uniform(0, plank_len, nrows).astype(np.float32)
        xo = X + offs[row]
        pid = np.floor(xo / plank_len).astype(np.int64)
        tint = rng.uniform(-0.12, 0.12, (nrows, int(pid.max()) + 2)).astype(np.float32)
        t = tint[np.broadcast_to(row, pid.shape), pid]
        grain = 0.06 * np.sin(2 * np.pi * (Y * rng.uniform(25, 45) + 1.5 * _noise(rng, (th, tw), 12))).astype(np.float32)
        fine = 0.04 * _noise(rng, (th, tw), max(8, tw // 6))
        shade = 1 + t + grain + fine
        seam_w = max(0.003, 1.2 / px_per_m)
        seam = (np.mod(Y, s) < seam_w) | (np.mod(xo, plank_len) < seam_w)
        shade = np.where(seam, 0.55, shade)
    elif k == "tiles":
        grout = max(0.004, 1.2 / px_per_m)
        tid_x, tid_y = np.floor(X / s).astype(np.int64), np.floor(Y / s).astype(np.int64)
        tint = rng.uniform(-0.05, 0.05, (int(tid_y.max()) + 2, int(tid_x.max()) + 2)).astype(np.float32)
        shade = 1 + tint[tid_y, tid_x] + 0.03 * _noise(rng, (th, tw), max(8, tw // 8))
        is_grout = (np.mod(X, s) < grout) | (np.mod(Y, s) < grout)
        grout_level = rng.choice([0.6, 0.75, 1.25])
        shade = np.where(is_grout, grout_level, shade)
    elif k == "carpet":
        shade = 1 + 0.10 * _noise(rng, (th, tw), max(8, tw // 3)) + 0.05 * _noise(rng, (th, tw), 10)
    elif k == "photo":
        tex = _tiled_photo(spec.floor_photo, rng, tw, th, s * px_per_m)
        grey = tex.mean(axis=2, keepdims=True)
        sat = rng.uniform(0.0, 1.0)
        img = np.clip(base[None, None, :] * (grey + sat * (tex - grey)), 0, 1)
        return (img * 255 + 0.5).astype(np.uint8)
    else:  # concrete
        shade = 1 + 0.08 * _noise(rng, (th, tw), 6) + 0.04 * _noise(rng, (th, tw), max(8, tw // 5))
        speck = rng.random((th, tw)) < 0.004
        shade = np.where(speck, shade * 0.7, shade)
    img = np.clip(base[None, None, :] * np.asarray(shade, np.float32)[..., None], 0, 1)
    return (img * 255 + 0.5).astype(np.uint8)
