"""Synthetic checkerboard photos with a known camera, drawn with OpenCV (test helper)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data"

BLACK, WHITE, FLOOR = 30, 225, 110


def look_at(center_floor_m, target_floor_m) -> np.ndarray:
    """``cam_from_floor`` (4, 4) of a camera at ``center_floor_m`` looking at ``target_floor_m``, no roll."""
    c = np.asarray(center_floor_m, dtype=np.float64)
    z = np.asarray(target_floor_m, dtype=np.float64) - c
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.stack([x, y, z])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = -R @ c
    return T


def board_texture(cols, rows, px_per_square=64, margin=WHITE, levels=(BLACK, WHITE)):
    """Board with one square of margin (white by default); square (i, j) (i, j = 0 at corner 0's outer square) black if i + j even.

    ``levels`` are the grey levels of the black and the white squares.
    """
    P = px_per_square
    W, H = (cols + 3) * P, (rows + 3) * P
    X, Y = np.meshgrid(np.arange(W), np.arange(H))
    i, j = X // P - 1, Y // P - 1
    on = (i >= 0) & (i <= cols) & (j >= 0) & (j <= rows)
    tex = np.full((H, W), margin, np.uint8)
    tex[on] = levels[1]
    tex[on & ((i + j) % 2 == 0)] = levels[0]
    return tex


def render_board(cols, rows, square_m, K, cam_from_floor, size_wh, *, supersample=3, noise=2.0, seed=0, px_per_square=64,
                 margin=WHITE, floor=FLOOR, origin_m=(0.0, 0.0), background=None, levels=(BLACK, WHITE),
                 fast=False):
    """Grey uint8 photo (h, w) of the board on a plain floor, antialiased by supersampling.

    ``margin`` and ``floor`` are the grey levels of the board's margin and the
    floor; ``levels`` those of its black and white squares; ``origin_m``
    shifts the board on the floor; ``background`` (h, w) uint8, when given,
    is the photo the board is drawn into (another board, or a room).
    ``fast`` (with a ``background``, for 12 MP photos) supersamples only the
    board's bounding box and computes in float32 with float32 noise (other
    noise draws than the float64 default).
    """
    w, h = size_wh
    P, s, q = px_per_square, square_m, supersample
    tex = board_texture(cols, rows, P, margin=margin, levels=levels)
    ox, oy = origin_m
    A = np.array([[s / P, 0, 0.5 * s / P - 2 * s + ox], [0, s / P, 0.5 * s / P - 2 * s + oy], [0, 0, 1.0]])
    T = np.asarray(cam_from_floor)
    Hf = np.asarray(K) @ np.column_stack([T[:3, 0], T[:3, 1], T[:3, 3]])
    S = np.array([[q, 0, 0.5 * q - 0.5], [0, q, 0.5 * q - 0.5], [0, 0, 1.0]])
    rng = np.random.default_rng(seed)
    if fast and background is not None:
        th, tw = tex.shape
        quad = np.array([[-0.5, -0.5, 1], [tw - 0.5, -0.5, 1], [tw - 0.5, th - 0.5, 1], [-0.5, th - 0.5, 1]]) @ (Hf @ A).T
        if np.all(quad[:, 2] > 0):
            uv = quad[:, :2] / quad[:, 2:]
            x0, y0 = (max(0, int(np.floor(v)) - 2) for v in uv.min(axis=0))
            x1, y1 = min(w, int(np.ceil(uv[:, 0].max())) + 3), min(h, int(np.ceil(uv[:, 1].max())) + 3)
        else:
            x0, y0, x1, y1 = 0, 0, w, h
        img = background.astype(np.float32)
        if x1 > x0 and y1 > y0:
            sw, sh = x1 - x0, y1 - y0
            M = S @ np.array([[1, 0, -x0], [0, 1, -y0], [0, 0, 1.0]]) @ Hf @ A
            big = cv2.warpPerspective(tex, M, (sw * q, sh * q), flags=cv2.INTER_LINEAR, borderValue=int(floor))
            inside = cv2.warpPerspective(np.full_like(tex, 255), M, (sw * q, sh * q), flags=cv2.INTER_LINEAR, borderValue=0)
            sub = cv2.resize(big, (sw, sh), interpolation=cv2.INTER_AREA).astype(np.float32)
            a = cv2.resize(inside, (sw, sh), interpolation=cv2.INTER_AREA).astype(np.float32) / np.float32(255)
            img[y0:y1, x0:x1] = a * sub + (1 - a) * img[y0:y1, x0:x1]
        img += rng.standard_normal(img.shape, dtype=np.float32) * np.float32(noise)
    else:
        M = S @ Hf @ A
        big = cv2.warpPerspective(tex, M, (w * q, h * q), flags=cv2.INTER_LINEAR, borderValue=int(floor))
        img = cv2.resize(big, (w, h), interpolation=cv2.INTER_AREA).astype(np.float64)
        if background is not None:
            inside = cv2.warpPerspective(np.ones_like(tex), M, (w * q, h * q), flags=cv2.INTER_LINEAR, borderValue=0)
            a = cv2.resize(inside.astype(np.float32), (w, h), interpolation=cv2.INTER_AREA)
            img = a * img + (1 - a) * background.astype(np.float64)
        img += rng.normal(0, noise, img.shape)
    img += 0.5
    return np.clip(img, 0, 255, out=img).astype(np.uint8)


def project(K, cam_from_floor, pts_floor):
    T = np.asarray(cam_from_floor)
    pc = pts_floor @ T[:3, :3].T + T[:3, 3]
    uv = pc @ np.asarray(K).T
    return uv[:, :2] / uv[:, 2:3]


def need(path: Path):
    import pytest

    if not path.exists():
        pytest.skip(f"test data {path} is absent (see ../shared/data/README.md)")
    return path
