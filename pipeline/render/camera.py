"""The photo's camera in OpenGL: where OpenCV camera axes (x right, y down, z forward) become OpenGL camera
axes (x right, y up, z backward), see :func:`gl_camera_pose` and :func:`intrinsics_camera`; depth buffer
values to metres; each pixel's floor point; the canvas box the objects cover.

Pixel convention: OpenCV puts the centre of pixel ``(u, v) = (0, 0)`` at
``(0, 0)``; OpenGL puts it at window coordinate ``(0.5, 0.5)``. The
intrinsics camera therefore shifts the principal point by half a pixel, so a
floor point rendered here lands where :meth:`pipeline.scene.Camera.project`
says.
"""

from __future__ import annotations

import numpy as np

from pipeline.render.gl import _pyrender
from pipeline.scene import Camera


ZNEAR_M = 0.05
ZFAR_M = 200.0


# OpenCV camera (x right, y down, z forward) -> OpenGL camera (x right, y up, z backward).
_CV_FROM_GL = np.diag([1.0, -1.0, -1.0, 1.0])


def gl_camera_pose(cam_from_floor: np.ndarray) -> np.ndarray:
    """The OpenGL camera pose in the floor frame (pyrender's camera node pose).

    Parameters
    ----------
    cam_from_floor : ndarray of shape (4, 4)
        Floor frame to OpenCV camera frame.

    Returns
    -------
    ndarray of shape (4, 4) and dtype float64
        ``floor_from_glcam``: maps OpenGL camera points (x right, y up,
        z backward) to floor points.

    >>> pose = gl_camera_pose(np.eye(4))
    >>> (pose @ [0, 0, -1, 1]).tolist()   # GL looks down -z = OpenCV +z
    [0.0, 0.0, 1.0, 1.0]
    """
    T = np.asarray(cam_from_floor, dtype=np.float64)
    if T.shape != (4, 4):
        raise ValueError(f"`cam_from_floor` must have shape (4, 4), got {T.shape}")
    floor_from_cv = np.linalg.inv(T)
    return floor_from_cv @ _CV_FROM_GL


def intrinsics_camera(K: np.ndarray, *, scale: float = 1.0, offset_px=(0.0, 0.0), znear: float = ZNEAR_M,
                      zfar: float = ZFAR_M):
    """A pyrender IntrinsicsCamera equivalent to OpenCV's ``K``.

    Parameters
    ----------
    K : ndarray of shape (3, 3)
        OpenCV intrinsics for the output image (skew is ignored).
    scale : float
        Render resolution over output resolution (supersampling factor).
    offset_px : (float, float)
        Output pixels of extra canvas left and above the image (the principal
        point moves by this much).

    The half-pixel shift maps OpenCV pixel centres (integers) onto OpenGL
    pixel centres (integers + 0.5), before and after scaling.
    """
    pyrender = _pyrender()
    K = np.asarray(K, dtype=np.float64)
    fx, fy = K[0, 0] * scale, K[1, 1] * scale
    cx = (K[0, 2] + offset_px[0] + 0.5) * scale
    cy = (K[1, 2] + offset_px[1] + 0.5) * scale
    return pyrender.IntrinsicsCamera(fx, fy, cx, cy, znear=znear, zfar=zfar)


def _key_light_pose(direction_floor) -> np.ndarray:
    """Node pose whose -z axis is ``direction_floor``."""
    d = np.asarray(direction_floor, dtype=np.float64)
    z = -d / np.linalg.norm(d)
    a = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(a, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2] = x, y, z
    return T


def linear_depth(window_depth: np.ndarray, znear: float = ZNEAR_M, zfar: float = ZFAR_M) -> np.ndarray:
    """Camera z in metres from OpenGL window depth in [0, 1] (0 where the depth is 1: nothing drawn).

    >>> [round(float(z), 4) for z in linear_depth(np.array([0.0, 1.0], np.float32))]
    [0.05, 0.0]
    """
    d = np.asarray(window_depth, np.float32)
    n, f = np.float32(znear), np.float32(zfar)
    ndc = d * np.float32(2) - np.float32(1)
    z = (np.float32(2) * n * f) / (f + n - ndc * (f - n))
    return np.where(d < 1.0, z, np.float32(0)).astype(np.float32, copy=False)


def floor_xy_from_pixels(camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """Where each pixel's ray (pinhole, pixel centre) meets the floor plane z = 0.

    Returns
    -------
    floor_xy_m : ndarray of shape (H, W, 2) and dtype float32
        Floor point per pixel (NaN where the ray misses the floor).
    hits : ndarray of shape (H, W) and dtype bool
        Whether the ray meets the floor in front of the camera.
    """
    w, h = camera.size_wh
    # the ray direction in the floor frame is affine in (u, v): M @ (u, v, 1) with M = R^T K^-1
    M = camera.R.T @ np.linalg.inv(camera.K)
    c = camera.center_floor_m
    u = np.arange(w, dtype=np.float64)[None, :]
    v = np.arange(h, dtype=np.float64)[:, None]
    dz = M[2, 0] * u + M[2, 1] * v + M[2, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (-c[2] / dz).astype(np.float32)
    hits = np.isfinite(t) & (t > 0)
    t[~hits] = np.nan
    x = ((M[0, 0] * u + M[0, 1] * v + M[0, 2]).astype(np.float32) * t) + np.float32(c[0])
    y = ((M[1, 0] * u + M[1, 1] * v + M[1, 2]).astype(np.float32) * t) + np.float32(c[1])
    return np.stack([x, y], axis=-1), hits


def _canvas_crop(camera: Camera, world_verts, left: int, top: int, cw: int, ch: int):
    """Pixel box ``(x0, y0, x1, y1)`` of the pinhole canvas the objects can cover (the whole canvas when
    some vertex is behind the camera; an empty box when they are all off the canvas)."""
    v = np.concatenate(world_verts, 0)
    pc = v @ camera.R.T + camera.t
    if np.any(pc[:, 2] <= ZNEAR_M):
        return 0, 0, cw, ch
    K = camera.K
    u = K[0, 0] * pc[:, 0] / pc[:, 2] + K[0, 1] * pc[:, 1] / pc[:, 2] + K[0, 2] + left
    vv = K[1, 1] * pc[:, 1] / pc[:, 2] + K[1, 2] + top
    x0 = int(np.clip(np.floor(u.min()) - 3, 0, cw))
    x1 = int(np.clip(np.ceil(u.max()) + 4, 0, cw))
    y0 = int(np.clip(np.floor(vv.min()) - 3, 0, ch))
    y1 = int(np.clip(np.ceil(vv.max()) + 4, 0, ch))
    return x0, y0, x1, y1
