"""Segmentation priors from the calibrated geometry: where the floor must be, and where it cannot be.

The board with its white margin is sure floor; above the floor plane's
vanishing line (the horizon) nothing is floor. :func:`floor_priors` builds
the :class:`models.segment.Priors` the segmenters take from these.
"""

from __future__ import annotations

import numpy as np

from pipeline.scene import Board, Camera

__all__ = ["floor_priors", "horizon_line"]


def floor_priors(camera: Camera, board: Board | None):
    """Segmentation priors from the geometry: the board with its margin is floor, above the horizon is not."""
    from models.segment import Priors

    sure = []
    if board is not None:
        ring = np.asarray(board.footprint_m(margin_squares=0.9).exterior.coords)[:-1]
        dense = np.concatenate([np.linspace(ring[i], ring[(i + 1) % len(ring)], 16, endpoint=False) for i in range(len(ring))])
        uv = camera.project(np.c_[dense, np.zeros(len(dense))])
        if np.all(np.isfinite(uv)):
            sure.append(uv)
    return Priors(sure_floor_px=tuple(sure), horizon=tuple(float(v) for v in horizon_line(camera)), floor_side_sign=-1)


def horizon_line(camera: Camera) -> np.ndarray:
    """The floor plane's vanishing line ``(a, b, c)``: ``a*u + b*v + c = 0`` in (undistorted) pixels.

    Floor pixels have ``a*u + b*v + c < 0``.

    >>> import numpy as np
    >>> R = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)  # looking along +y, level
    >>> T = np.eye(4); T[:3, :3] = R; T[:3, 3] = R @ [0, 0, -1.5]
    >>> cam = Camera(np.array([[500, 0, 320], [0, 500, 240], [0, 0, 1.0]]), np.zeros(5), (640, 480), T, "t")
    >>> l = horizon_line(cam); bool(abs(l[0] * 320 + l[1] * 240 + l[2]) < 1e-9)
    True
    >>> bool(l[0] * 320 + l[1] * 400 + l[2] < 0)  # below the horizon is floor
    True
    """
    n_cam = camera.R[:, 2]  # floor +z in camera coordinates
    line = np.linalg.inv(camera.K).T @ n_cam
    return line / np.linalg.norm(line[:2])
