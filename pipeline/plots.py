"""Pictures for people: the top-down plan and the photo overlay.

``plan.png`` shows the floor polygon in metres seen from above (walls thick,
image-border and occluder edges thin and dashed), the board, and every
placed object's footprint with its label and an arrow for its front.
``overlay.png`` is the photo with the detected board corners, the floor
polygon projected back into it, and the horizon of the floor plane.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import shapely.geometry

from pipeline.floor_priors import horizon_line
from pipeline.scene import Board, Camera, Floor, Placement

__all__ = ["draw_plan", "draw_overlay", "class_color"]

_EDGE_STYLE = {
    "wall": ((40, 40, 40), 5, False),
    "image_border": ((150, 150, 150), 1, True),
    "occluder": ((200, 120, 60), 2, True),
    "door": ((40, 160, 60), 4, False),
    "window": ((70, 140, 230), 4, False),
}


def class_color(cls: str, color_rgb=None) -> tuple[int, int, int]:
    """An RGB colour (0-255) for a class: the item's own colour if given, else a stable hue."""
    if color_rgb is not None:
        return tuple(int(round(255 * c)) for c in color_rgb)
    h = sum(ord(c) * (i + 1) for i, c in enumerate(cls)) % 180
    hsv = np.uint8([[[h, 110, 210]]])
    r, g, b = cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)[0, 0]
    return int(r), int(g), int(b)


def _dashed_line(img, p0, p1, color, thickness, dash=10):
    p0 = np.asarray(p0, float)
    p1 = np.asarray(p1, float)
    length = float(np.linalg.norm(p1 - p0))
    if length < 1e-6:
        return
    n = max(1, int(length // dash))
    for k in range(0, n, 2):
        a = p0 + (p1 - p0) * (k / n)
        b = p0 + (p1 - p0) * (min(k + 1, n) / n)
        cv2.line(img, tuple(int(round(v)) for v in a), tuple(int(round(v)) for v in b), color, thickness, cv2.LINE_AA)


def draw_plan(
    floor: Floor,
    placements: tuple[Placement, ...] | list[Placement],
    *,
    board: Board | None = None,
    camera: Camera | None = None,
    size_px: int = 900,
    margin_px: int = 40,
) -> np.ndarray:
    """Top-down plan of the floor and the placed furniture.

    Returns
    -------
    ndarray of shape (H, W, 3) and dtype uint8
        RGB picture; +x to the right, +y up, 1 m grid.
    """
    geoms = [floor.polygon] + [p.footprint_m() for p in placements]
    if board is not None:
        geoms.append(board.footprint_m())
    minx, miny, maxx, maxy = shapely.geometry.GeometryCollection(geoms).bounds
    span = max(maxx - minx, maxy - miny, 1e-3)
    scale = (size_px - 2 * margin_px) / span
    w = int(math.ceil((maxx - minx) * scale)) + 2 * margin_px
    h = int(math.ceil((maxy - miny) * scale)) + 2 * margin_px + 30

    def px(xy):
        xy = np.asarray(xy, float).reshape(-1, 2)
        u = (xy[:, 0] - minx) * scale + margin_px
        v = h - 30 - ((xy[:, 1] - miny) * scale + margin_px)
        return np.stack([u, v], 1)

    img = np.full((h, w, 3), 255, np.uint8)
    # floor fill, holes white
    ext = px(floor.polygon.exterior.coords).astype(np.int32)
    cv2.fillPoly(img, [ext], (236, 232, 222), cv2.LINE_AA)
    for ring in floor.polygon.interiors:
        cv2.fillPoly(img, [px(ring.coords).astype(np.int32)], (255, 255, 255), cv2.LINE_AA)
    # 1 m grid
    for gx in range(int(math.floor(minx)), int(math.ceil(maxx)) + 1):
        u = int(round(px([[gx, 0]])[0, 0]))
        cv2.line(img, (u, 0), (u, h - 30), (225, 225, 225), 1)
    for gy in range(int(math.floor(miny)), int(math.ceil(maxy)) + 1):
        v = int(round(px([[0, gy]])[0, 1]))
        cv2.line(img, (0, v), (w, v), (225, 225, 225), 1)
    for ring in floor.polygon.interiors:
        cv2.polylines(img, [px(ring.coords).astype(np.int32)], True, (120, 120, 120), 1, cv2.LINE_AA)
    # typed edges
    xy = np.asarray(floor.polygon.exterior.coords)
    for i, et in enumerate(floor.edge_types):
        color, thick, dashed = _EDGE_STYLE[et]
        a, b = px(xy[i])[0], px(xy[i + 1])[0]
        if dashed:
            _dashed_line(img, a, b, color, thick)
        else:
            cv2.line(img, tuple(np.round(a).astype(int)), tuple(np.round(b).astype(int)), color, thick, cv2.LINE_AA)
    if board is not None:
        fp = px(board.footprint_m(margin_squares=0.0).exterior.coords).astype(np.int32)
        cv2.fillPoly(img, [fp], (60, 60, 60))
        cv2.circle(img, tuple(px([[0, 0]])[0].astype(int)), 4, (220, 30, 30), -1, cv2.LINE_AA)
    if camera is not None:
        c = camera.center_floor_m
        cu = px(c[:2])[0]
        fwd = camera.R.T @ np.array([0.0, 0.0, 1.0])
        f2 = fwd[:2] / max(np.linalg.norm(fwd[:2]), 1e-9)
        tip = px(c[:2] + 0.5 * f2)[0]
        if 0 <= cu[0] < w and 0 <= cu[1] < h:
            cv2.circle(img, tuple(cu.astype(int)), 6, (30, 90, 200), -1, cv2.LINE_AA)
            cv2.arrowedLine(img, tuple(cu.astype(int)), tuple(tip.astype(int)), (30, 90, 200), 2, cv2.LINE_AA, tipLength=0.3)
    for p in placements:
        fp = px(p.footprint_m().exterior.coords).astype(np.int32)
        col = class_color(p.cls, p.color_rgb)
        overlay = img.copy()
        cv2.fillPoly(overlay, [fp], col, cv2.LINE_AA)
        img = cv2.addWeighted(overlay, 0.75, img, 0.25, 0)
        cv2.polylines(img, [fp], True, (30, 30, 30), 2, cv2.LINE_AA)
        c = p.pos_m[:2]
        front = np.array([-math.sin(p.yaw_rad), math.cos(p.yaw_rad)])
        a = px(c)[0]
        b = px(c + front * (0.5 * p.size_m[1] + 0.15))[0]
        cv2.arrowedLine(img, tuple(a.astype(int)), tuple(b.astype(int)), (20, 20, 20), 2, cv2.LINE_AA, tipLength=0.3)
        label = p.id
        (tw, th), _ = cv2.getTextSize(label, cv2.FONT_HERSHEY_SIMPLEX, 0.45, 1)
        org = (int(a[0] - tw / 2), int(a[1] + th + 6))
        cv2.putText(img, label, org, cv2.FONT_HERSHEY_SIMPLEX, 0.45, (255, 255, 255), 3, cv2.LINE_AA)
        cv2.putText(img, label, org, cv2.FONT_HERSHEY_SIMPLEX, 0.45, (20, 20, 20), 1, cv2.LINE_AA)
    # scale bar and legend
    bar = int(round(scale))
    cv2.line(img, (margin_px, h - 15), (margin_px + bar, h - 15), (0, 0, 0), 3)
    cv2.putText(img, "1 m", (margin_px + bar + 8, h - 10), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (0, 0, 0), 1, cv2.LINE_AA)
    legend = f"floor {floor.polygon.area:.1f} m2   walls: thick   image border: dashed   {len(placements)} objects"
    cv2.putText(img, legend, (margin_px + bar + 60, h - 10), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (60, 60, 60), 1, cv2.LINE_AA)
    return img


def draw_overlay(
    photo_rgb: np.ndarray,
    camera: Camera,
    *,
    board: Board | None = None,
    floor: Floor | None = None,
    mask: np.ndarray | None = None,
    room=None,
) -> np.ndarray:
    """The photo with the floor mask tinted, floor polygon, board corners and horizon drawn on it.

    With ``room`` (a :class:`pipeline.room.RoomReport`, and ``floor``), also the
    standing things' pixels tinted and their footprints, the door clearances
    and the window zones outlined on the floor, with a legend.
    """
    photo = np.ascontiguousarray(photo_rgb)
    h, w = photo.shape[:2]
    lw = max(1, int(round(max(w, h) / 600)))
    if room is not None and room.standing_mask is not None and room.standing_mask.any():
        tint = np.empty_like(photo)
        tint[:] = (230, 90, 200)
        tinted = cv2.addWeighted(photo, 0.55, tint, 0.45, 0.0)
        photo = photo.copy()
        cv2.copyTo(tinted, room.standing_mask.view(np.uint8), photo)
    if mask is not None:
        green = np.empty_like(photo)
        green[:] = (60, 200, 90)
        # the whole photo tinted, then the photo copied back off the floor (cv2.copyTo: one pass, no temporaries)
        img = cv2.addWeighted(photo, 0.55, green, 0.45, 0.0)
        cv2.copyTo(photo, np.logical_not(np.asarray(mask, bool)).view(np.uint8), img)
    else:
        img = photo.copy()
    if floor is not None:
        rings = [(floor.polygon.exterior, floor.edge_types)] + [(r, None) for r in floor.polygon.interiors]
        for ring, types in rings:
            xy = np.asarray(ring.coords)
            for i in range(len(xy) - 1):
                seg = np.linspace(xy[i], xy[i + 1], 24)
                uv = camera.project(np.c_[seg, np.zeros(len(seg))])
                uv = uv[np.all(np.isfinite(uv), axis=1)]
                if len(uv) < 2:
                    continue
                et = types[i] if types is not None else "occluder"
                color = {"wall": (255, 220, 0), "image_border": (200, 200, 200), "occluder": (255, 140, 0),
                         "door": (60, 220, 90), "window": (80, 170, 255)}[et]
                cv2.polylines(img, [np.round(uv).astype(np.int32)], False, color, 2 * lw if et == "wall" else lw, cv2.LINE_AA)
    l = horizon_line(camera)
    if abs(l[1]) > 1e-9:
        v0 = -(l[2] + l[0] * 0) / l[1]
        v1 = -(l[2] + l[0] * (w - 1)) / l[1]
        if np.isfinite(v0) and np.isfinite(v1) and max(abs(v0), abs(v1)) < 1e6:
            cv2.line(img, (0, int(round(v0))), (w - 1, int(round(v1))), (255, 60, 60), lw, cv2.LINE_AA)
            cv2.putText(img, "horizon", (10, int(round(v0)) - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.5 * lw, (255, 60, 60), lw, cv2.LINE_AA)
    if board is not None:
        pts = board.corners_px
        cv2.polylines(img, [np.round(pts.reshape(board.rows, board.cols, 2)[:, [0, -1]][[0, -1]].reshape(-1, 2)[[0, 1, 3, 2]]).astype(np.int32)], True, (255, 0, 255), lw, cv2.LINE_AA)
        for i, (u, v) in enumerate(pts):
            cv2.circle(img, (int(round(u)), int(round(v))), 2 * lw, (255, 0, 255) if i else (255, 0, 0), -1, cv2.LINE_AA)
        o = pts[0]
        ax = pts[1] - o
        ay = pts[board.cols] - o
        for vec, name, col in ((ax, "x", (255, 0, 0)), (ay, "y", (0, 160, 0))):
            tip = o + 2.5 * vec
            cv2.arrowedLine(img, tuple(np.round(o).astype(int)), tuple(np.round(tip).astype(int)), col, 2 * lw, cv2.LINE_AA, tipLength=0.25)
            cv2.putText(img, name, tuple(np.round(tip + 4).astype(int)), cv2.FONT_HERSHEY_SIMPLEX, 0.6 * lw, col, lw, cv2.LINE_AA)
    if room is not None:
        _draw_room(img, camera, room, lw)
    return img


_ROOM_COLORS = {"standing": (230, 90, 200), "door clearance": (60, 220, 90), "window zone": (80, 170, 255)}


def _floor_ring_px(camera: Camera, poly) -> np.ndarray | None:
    xy = np.asarray(poly.exterior.coords)
    dense = np.concatenate([np.linspace(xy[i], xy[i + 1], 12) for i in range(len(xy) - 1)])
    uv = camera.project(np.c_[dense, np.zeros(len(dense))])
    uv = uv[np.all(np.isfinite(uv), axis=1)]
    return np.round(uv).astype(np.int32) if len(uv) >= 3 else None


def _draw_room(img: np.ndarray, camera: Camera, room, lw: int) -> None:
    """Outline the room report's zones on the floor and write a legend (classes seen, largest first)."""
    zones = [("standing", p, c) for c, p in room.standing] + [("door clearance", p, "door") for p in room.door_zones] \
        + [("window zone", p, "window") for p in room.window_zones]
    for kind, poly, label in zones:
        uv = _floor_ring_px(camera, poly)
        if uv is None:
            continue
        cv2.polylines(img, [uv], True, _ROOM_COLORS[kind], 2 * lw, cv2.LINE_AA)
        cv2.putText(img, label, tuple(int(v) for v in uv.min(axis=0)), cv2.FONT_HERSHEY_SIMPLEX, 0.5 * lw,
                    _ROOM_COLORS[kind], lw, cv2.LINE_AA)
    lines = [(f"{k} {100 * v:.0f} %", (255, 255, 255)) for k, v in list(room.shares.items())[:6] if v >= 0.005]
    lines += [(k, c) for k, c in _ROOM_COLORS.items()] + [(f"ground: {room.ground}", (255, 255, 255))]
    scale, step = 0.45 * lw, int(16 * lw)
    x0, y0 = 8 * lw, 8 * lw
    cv2.rectangle(img, (x0 - 4 * lw, y0 - 4 * lw), (x0 + 170 * lw, y0 + step * len(lines)), (0, 0, 0), -1)
    for i, (text, col) in enumerate(lines):
        cv2.putText(img, text, (x0, y0 + step * i + int(11 * lw)), cv2.FONT_HERSHEY_SIMPLEX, scale, col, lw, cv2.LINE_AA)
