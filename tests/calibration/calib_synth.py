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


def board_texture(cols, rows, px_per_square=64, margin=WHITE):
    """Board with one square of margin (white by default); square (i, j) (i, j = 0 at corner 0's outer square) black if i + j even."""
    P = px_per_square
    W, H = (cols + 3) * P, (rows + 3) * P
    X, Y = np.meshgrid(np.arange(W), np.arange(H))
    i, j = X // P - 1, Y // P - 1
    on = (i >= 0) & (i <= cols) & (j >= 0) & (j <= rows)
    tex = np.full((H, W), margin, np.uint8)
    tex[on] = WHITE
    tex[on & ((i + j) % 2 == 0)] = BLACK
    return tex


def render_board(cols, rows, square_m, K, cam_from_floor, size_wh, *, supersample=3, noise=2.0, seed=0, px_per_square=64,
                 margin=WHITE, floor=FLOOR, origin_m=(0.0, 0.0), background=None):
    """Grey uint8 photo (h, w) of the board on a plain floor, antialiased by supersampling.

    ``margin`` and ``floor`` are the grey levels of the board's margin and the
    floor; ``origin_m`` shifts the board on the floor; ``background`` (h, w)
    uint8, when given, is the photo the board is drawn into (another board).
    """
    w, h = size_wh
    P, s, q = px_per_square, square_m, supersample
    tex = board_texture(cols, rows, P, margin=margin)
    ox, oy = origin_m
    A = np.array([[s / P, 0, 0.5 * s / P - 2 * s + ox], [0, s / P, 0.5 * s / P - 2 * s + oy], [0, 0, 1.0]])
    T = np.asarray(cam_from_floor)
    Hf = np.asarray(K) @ np.column_stack([T[:3, 0], T[:3, 1], T[:3, 3]])
    S = np.array([[q, 0, 0.5 * q - 0.5], [0, q, 0.5 * q - 0.5], [0, 0, 1.0]])
    M = S @ Hf @ A
    big = cv2.warpPerspective(tex, M, (w * q, h * q), flags=cv2.INTER_LINEAR, borderValue=int(floor))
    img = cv2.resize(big, (w, h), interpolation=cv2.INTER_AREA).astype(np.float64)
    if background is not None:
        inside = cv2.warpPerspective(np.ones_like(tex), M, (w * q, h * q), flags=cv2.INTER_LINEAR, borderValue=0)
        a = cv2.resize(inside.astype(np.float32), (w, h), interpolation=cv2.INTER_AREA)
        img = a * img + (1 - a) * background.astype(np.float64)
    img += np.random.default_rng(seed).normal(0, noise, img.shape)
    return np.clip(img + 0.5, 0, 255).astype(np.uint8)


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
