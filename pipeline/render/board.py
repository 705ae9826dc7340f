"""Board alignment: a virtual copy of the printed board rendered with the recovered camera, its corners
measured in the render against the detected ones."""

from __future__ import annotations

import cv2
import numpy as np
import trimesh

from pipeline.errors import RenderError
from pipeline.render.camera import _canvas_crop, _key_light_pose, gl_camera_pose, intrinsics_camera
from pipeline.render.compose import _unpremultiply, downsample_box
from pipeline.render.gl import Renderer, _pyrender, _scene_add, get_renderer
from pipeline.render.lens import _distortion_maps, _lens_warp
from pipeline.render.materials import _pyrender_mesh
from pipeline.render.objects import Lighting, RenderObject
from pipeline.scene import Camera


class BoardAlignmentError(RenderError):
    """The virtual board cannot be measured in the render (corners off the image)."""


def board_mesh(cols: int, rows: int, square_m: float, margin_squares: float = 1.0) -> trimesh.Trimesh:
    """The printed checkerboard as flat coloured quads in the floor frame (z = 0, normal +z).

    The first inner corner is at the origin, x along the first row; the
    square just below and left of the origin is black; a white margin of
    ``margin_squares`` squares surrounds the squares.

    Returns
    -------
    trimesh.Trimesh
        ``(cols + 3) * (rows + 3)`` quads, face colours black or white.

    >>> m = board_mesh(3, 2, 0.5)
    >>> np.round(m.bounds, 6).tolist()
    [[-1.0, -1.0, 0.0], [2.0, 1.5, 0.0]]
    """
    s, mg = float(square_m), float(margin_squares) * float(square_m)
    xs = np.concatenate([[-s - mg], -s + s * np.arange(cols + 2), [cols * s + mg]])
    ys = np.concatenate([[-s - mg], -s + s * np.arange(rows + 2), [rows * s + mg]])
    verts, faces, cols_rgba = [], [], []
    for j in range(len(ys) - 1):
        for i in range(len(xs) - 1):
            inside = 1 <= i <= cols + 1 and 1 <= j <= rows + 1
            black = inside and (i - 1 + j - 1) % 2 == 0
            k = len(verts)
            verts += [(xs[i], ys[j], 0), (xs[i + 1], ys[j], 0), (xs[i + 1], ys[j + 1], 0), (xs[i], ys[j + 1], 0)]
            faces += [(k, k + 1, k + 2), (k, k + 2, k + 3)]
            c = (0, 0, 0, 255) if black else (255, 255, 255, 255)
            cols_rgba += [c, c]
    return trimesh.Trimesh(np.array(verts, float), np.array(faces), face_colors=np.array(cols_rgba, np.uint8),
                           process=False)


_BOARD_LIGHT = Lighting(key_intensity=0.0, ambient=1.0)
"""The board's light: flat ambient, so the squares render at their printed black and white."""


def _board_gray(camera: Camera, board, *, ssaa: int, renderer: Renderer | None = None) -> np.ndarray:
    """Grey render (colour mean times coverage, (H, W) float32) of the virtual board, 0 off the board.

    The same pixels as ``render_objects(..., split=False)`` of :func:`board_mesh` under ``_BOARD_LIGHT``
    (bit for bit: the same pinhole crop is rendered, and the lens warp runs on the same remap tables),
    but only the window of output pixels the board can reach is computed; the rest of the frame is a
    zero page the measurement never reads. At 12 Mpx that is a few hundred thousand pixels instead of
    twelve million.
    """
    pyrender = _pyrender()
    r = renderer if renderer is not None else get_renderer()
    w, h = camera.size_wh
    obj = RenderObject(board_mesh(board.cols, board.rows, board.square_m), np.eye(4))
    verts = np.asarray(obj.mesh.vertices, dtype=np.float64) @ obj.floor_from_object[:3, :3].T + obj.floor_from_object[:3, 3]
    dist = _distortion_maps(camera)
    left, top, cw, ch = (0, 0, w, h) if dist is None else dist[2]
    x0c, y0c, x1c, y1c = _canvas_crop(camera, [verts], left, top, cw, ch)
    crop_w, crop_h = x1c - x0c, y1c - y0c
    gray = np.zeros((h, w), np.float32)
    if crop_w <= 0 or crop_h <= 0:
        return gray
    light = _BOARD_LIGHT
    scene = pyrender.Scene(bg_color=[0.0, 0.0, 0.0, 0.0],
                           ambient_light=list(light.ambient * np.asarray(light.ambient_rgb, float)))
    _scene_add(scene, intrinsics_camera(camera.K, scale=ssaa, offset_px=(left - x0c, top - y0c)),
               pose=gl_camera_pose(camera.cam_from_floor))
    _scene_add(scene, pyrender.DirectionalLight(color=np.asarray(light.key_rgb, float), intensity=light.key_intensity),
               pose=_key_light_pose(light.key_dir_floor))
    _scene_add(scene, _pyrender_mesh(pyrender, obj), pose=obj.floor_from_object)
    # flat shading: under an ambient light of 1 and no key light the lit shader's output is the print's own
    # black and white, which the flat shader writes at half the cost (the tests hold the two equal)
    col, _ = r.render_raw(scene, (crop_w * ssaa, crop_h * ssaa), pyrender.RenderFlags.RGBA | pyrender.RenderFlags.FLAT,
                          msaa=4, depth=False)
    col = np.ascontiguousarray(col)
    a_c = downsample_box(col[..., 3], ssaa) * np.float32(1 / 255)
    pm_c = downsample_box(col[..., :3], ssaa) * np.float32(1 / 255)
    del col
    if dist is None:  # the canvas is the image: the crop is the window
        win = (slice(y0c, y1c), slice(x0c, x1c))
        color, alpha = _unpremultiply(pm_c, a_c), a_c
    else:
        warped = _lens_warp(dist, x0c, y0c, crop_w, crop_h, (w, h), pm_c, a_c)
        if warped is None:
            return gray
        win, color, alpha, _ = warped
    np.clip(color, 0, 1, out=color)
    np.clip(alpha, 0, 1, out=alpha)
    gray[win] = (color.mean(-1) * alpha).astype(np.float32)
    return gray


def board_alignment_px(camera: Camera, board, *, ssaa: int | None = None, renderer: Renderer | None = None,
                       return_errors: bool = False):
    """How well a virtual copy of the board, rendered with ``camera``, lines up with the detected corners.

    The board is rendered (through the same path as the furniture: pinhole
    render, supersampling, warp with the camera's distortion) as flat black
    and white squares at the recovered pose; its inner corners are measured
    in the render with ``cv2.cornerSubPix`` (started from the camera's own
    projection of the corners, not from the detection) and compared with
    ``board.corners_px``.

    Parameters
    ----------
    camera : Camera
        The recovered camera (distortion included).
    board : pipeline.scene.Board
        The detected board (``corners_px`` row-major, see ``Board``).
    ssaa : int or None
        Supersampling of the render; None picks 2 up to 4 Mpx, else 1.
    return_errors : bool
        Also return the per-corner error vectors.

    Returns
    -------
    float
        RMS distance in pixels between the corners measured in the render
        and the detected corners. With ``return_errors``:
        ``(rms_px, errors_px)`` with ``errors_px`` of shape (n, 2).

    Raises
    ------
    BoardAlignmentError
        When some board corner projects outside the image or behind the camera.
    """
    w, h = camera.size_wh
    obj = board.object_points_m()
    start = camera.project(obj)
    if not np.all(np.isfinite(start)) or np.any(start < 2) or np.any(start[:, 0] > w - 3) or np.any(start[:, 1] > h - 3):
        raise BoardAlignmentError(
            "the board's corners project outside the image with this camera; the camera does not fit the board "
            "(check the camera file and --board)"
        )
    if ssaa is None:
        ssaa = 2 if w * h <= 4_000_000 else 1
    gray = _board_gray(camera, board, ssaa=ssaa, renderer=renderer)
    # the smallest projected square edge bounds the search window
    g = start.reshape(board.rows, board.cols, 2)
    edge = min(np.linalg.norm(np.diff(g, axis=0), axis=-1).min() if board.rows > 1 else np.inf,
               np.linalg.norm(np.diff(g, axis=1), axis=-1).min() if board.cols > 1 else np.inf)
    win = int(np.clip(0.35 * edge, 2, 12))
    pts = np.ascontiguousarray(start, np.float32).reshape(-1, 1, 2)
    measured = cv2.cornerSubPix(gray, pts.copy(), (win, win), (-1, -1),
                                (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 60, 1e-4)).reshape(-1, 2)
    err = measured.astype(np.float64) - np.asarray(board.corners_px, np.float64)
    rms = float(np.sqrt(np.mean(np.sum(err**2, axis=1))))
    return (rms, err) if return_errors else rms
