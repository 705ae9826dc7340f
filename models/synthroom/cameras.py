"""Random cameras in a synthetic room: one that sees the whole board, or one anywhere in the room."""

from __future__ import annotations

import math

import numpy as np
import shapely.affinity
import shapely.geometry as sg

from models.synthroom.draw import _u
from models.synthroom.spec import RoomSpec, SynthError
from pipeline.scene import Camera, board_object_points


def _look_rotation(heading_rad: float, pitch_down_rad: float, roll_rad: float) -> np.ndarray:
    """``R`` of ``cam_from_floor`` for a camera looking along ``heading``, pitched down, rolled."""
    f = np.array([
        math.cos(heading_rad) * math.cos(pitch_down_rad),
        math.sin(heading_rad) * math.cos(pitch_down_rad),
        -math.sin(pitch_down_rad),
    ])
    x = np.cross(f, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(f, x)
    c, s = math.cos(roll_rad), math.sin(roll_rad)
    x, y = c * x + s * y, -s * x + c * y
    return np.stack([x, y, f])


def random_camera(
    rng: np.random.Generator,
    size_wh=(640, 480),
    *,
    room: RoomSpec | None = None,
    board=None,
    hfov_deg=(50, 75),
    height_m=(1.2, 1.7),
    pitch_down_deg=(25, 50),
    board_distance_m=(1.5, 3.5),
    roll_deg=(0, 0),
    border_frac: float = 0.04,
    min_square_px: float = 6.0,
    max_tries: int = 2000,
) -> Camera:
    """Draw a camera that sees the whole board (with its margin).

    Parameters
    ----------
    rng : numpy Generator
    size_wh : (int, int)
        Image size; the principal point is the image centre, square pixels.
    room : RoomSpec or None
        When given, the camera stands inside the room (0.25 m from walls,
        below the ceiling) with an unobstructed view of the board, and the
        board comes from ``room.board``.
    board : (int, int, float) or None
        Board when ``room`` is None; (9, 6, 0.04) by default.
    hfov_deg, height_m, pitch_down_deg, board_distance_m, roll_deg : (float, float)
        Ranges of the horizontal field of view, camera height, downward
        pitch, distance from the camera centre to the board centre, roll.
    border_frac : float
        The board's margin stays this fraction of the image size inside it.
    min_square_px : float
        Shortest projected edge of a board square, pixels: poses where the
        board is too small or too foreshortened for a corner detector are
        redrawn (0 disables the check).
    max_tries : int
        Poses drawn before giving up.

    Returns
    -------
    Camera

    Raises
    ------
    SynthError
        When no pose in the ranges satisfies the constraints.
    """
    w, h = (int(v) for v in size_wh)
    if w <= 0 or h <= 0:
        raise SynthError(f"`size_wh` must be positive, got {size_wh}")
    bd = room.board if room is not None else (board or (9, 6, 0.04))
    cols, rows, sq = int(bd[0]), int(bd[1]), float(bd[2])
    m = 2 * sq
    margin = np.array([[-m, -m, 0], [(cols - 1) * sq + m, -m, 0],
                       [(cols - 1) * sq + m, (rows - 1) * sq + m, 0], [-m, (rows - 1) * sq + m, 0]])
    if room is not None and room.board_sheet_m is not None:  # the whole sheet in view
        x0, y0, x1, y1 = room.board_sheet_m
        margin = np.array([[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]])
    centre = np.array([(cols - 1) * sq / 2, (rows - 1) * sq / 2, 0.0])
    grid = board_object_points(cols, rows, sq)
    poly = room.polygon if room is not None else None
    inner = _free_floor(room) if room is not None else None
    view_ok = poly.buffer(1e-6) if poly is not None else None
    for _ in range(max_tries):
        hfov = math.radians(_u(rng, hfov_deg))
        f = (w / 2) / math.tan(hfov / 2)
        K = np.array([[f, 0, w / 2], [0, f, h / 2], [0, 0, 1.0]])
        cam_h = _u(rng, height_m)
        dist = _u(rng, board_distance_m)
        if dist <= cam_h * 1.02:
            continue
        dh = math.sqrt(dist**2 - cam_h**2)
        if room is not None and cam_h > room.wall_height_m - 0.3:
            continue
        bearing = rng.uniform(0, 2 * math.pi)
        c_xy = centre[:2] - dh * np.array([math.cos(bearing), math.sin(bearing)])
        if inner is not None and not inner.contains(sg.Point(c_xy)):
            continue
        heading = bearing + math.radians(rng.uniform(-1, 1) * math.degrees(hfov) / 5)
        R = _look_rotation(heading, math.radians(_u(rng, pitch_down_deg)), math.radians(_u(rng, roll_deg)))
        C = np.array([c_xy[0], c_xy[1], cam_h])
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = -R @ C
        cam = Camera(K, np.zeros(5), (w, h), T, "synthetic")
        uv = cam.project(margin)
        if not np.all(np.isfinite(uv)):
            continue
        bx, by = border_frac * w, border_frac * h
        if uv[:, 0].min() < bx or uv[:, 0].max() > w - 1 - bx or uv[:, 1].min() < by or uv[:, 1].max() > h - 1 - by:
            continue
        if min_square_px > 0:
            g = cam.project(grid).reshape(rows, cols, 2)
            edge = min(np.linalg.norm(np.diff(g, axis=1), axis=2).min(), np.linalg.norm(np.diff(g, axis=0), axis=2).min())
            if edge < min_square_px:
                continue
        if view_ok is not None and not all(view_ok.contains(sg.LineString([c_xy, p[:2]])) for p in margin):
            continue
        return cam
    raise SynthError(
        f"no camera pose in the given ranges sees the whole {cols}x{rows} board after {max_tries} tries; "
        "widen `board_distance_m`, `pitch_down_deg` or `hfov_deg`, or use a bigger room"
    )


def _clutter_footprint(item) -> sg.Polygon:
    """Floor-frame footprint of a clutter item (its rotated bounding box)."""
    _, x, y, w, d, _, yaw, _ = item
    fp = shapely.affinity.rotate(sg.box(-w / 2, -d / 2, w / 2, d / 2), yaw, use_radians=True)
    return shapely.affinity.translate(fp, x, y)


def _free_floor(room: RoomSpec):
    """Where a camera may stand: 0.25 m from the walls, 0.3 m from clutter."""
    free = room.polygon.buffer(-0.25)
    for item in room.clutter:
        free = free.difference(_clutter_footprint(item).buffer(0.3))
    return free


def random_room_camera(
    rng: np.random.Generator,
    size_wh,
    room: RoomSpec,
    *,
    hfov_deg=(40, 90),
    height_m=(0.9, 1.9),
    pitch_down_deg=(0, 60),
    roll_deg=(-10, 10),
    max_tries: int = 200,
) -> Camera:
    """Draw a camera standing anywhere in ``room`` and looking anywhere (the board need not be in view).

    Parameters
    ----------
    rng : numpy Generator
    size_wh : (int, int)
    room : RoomSpec
    hfov_deg, height_m, pitch_down_deg, roll_deg : (float, float)
        Ranges of field of view, height, downward pitch and roll.
    max_tries : int

    Returns
    -------
    Camera

    Raises
    ------
    SynthError
        When no free spot for the camera is found.

    >>> from models.synthroom.draw import random_room_spec
    >>> rng = np.random.default_rng(0)
    >>> cam = random_room_camera(rng, (64, 48), random_room_spec(rng))
    >>> 0.9 <= cam.height_m <= 1.9
    True
    """
    w, h = (int(v) for v in size_wh)
    free = _free_floor(room)
    if free.is_empty:
        raise SynthError("the room has no free floor for a camera (0.25 m from walls, 0.3 m from clutter)")
    minx, miny, maxx, maxy = free.bounds
    for _ in range(max_tries):
        c_xy = np.array([rng.uniform(minx, maxx), rng.uniform(miny, maxy)])
        if not free.contains(sg.Point(c_xy)):
            continue
        cam_h = min(_u(rng, height_m), room.wall_height_m - 0.2)
        hfov = math.radians(_u(rng, hfov_deg))
        f = (w / 2) / math.tan(hfov / 2)
        K = np.array([[f, 0, w / 2], [0, f, h / 2], [0, 0, 1.0]])
        R = _look_rotation(rng.uniform(0, 2 * math.pi), math.radians(_u(rng, pitch_down_deg)),
                           math.radians(_u(rng, roll_deg)))
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = -R @ np.array([c_xy[0], c_xy[1], cam_h])
        return Camera(K, np.zeros(5), (w, h), T, "synthetic")
    raise SynthError(f"no free spot for a camera in the room after {max_tries} tries")
