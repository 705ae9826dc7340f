"""Random rooms from a seeded generator: :func:`random_room_spec`, :func:`random_photo_spec` (a lamp and a
known camera look) and :func:`randomize_room_spec` (domain randomisation for training a segmenter)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import shapely
import shapely.affinity
import shapely.geometry as sg

from models.synthroom.geometry import printed_sheet_m
from models.synthroom.spec import CLUTTER_KINDS, FLOOR_KINDS, PHOTO_TEXTURES, CameraLook, RoomSpec, SynthError


_PAINTS = [
    (0.93, 0.92, 0.88), (0.90, 0.86, 0.78), (0.82, 0.84, 0.85), (0.75, 0.82, 0.88), (0.78, 0.84, 0.74),
    (0.92, 0.85, 0.80), (0.70, 0.70, 0.72), (0.95, 0.95, 0.95), (0.86, 0.80, 0.66), (0.66, 0.74, 0.78),
]


_FLOOR_BASE = {
    "wood": [(0.55, 0.36, 0.20), (0.70, 0.52, 0.34), (0.42, 0.27, 0.16), (0.78, 0.64, 0.46), (0.35, 0.24, 0.17)],
    "tiles": [(0.85, 0.84, 0.80), (0.60, 0.60, 0.60), (0.78, 0.70, 0.58), (0.68, 0.40, 0.28), (0.35, 0.35, 0.37)],
    "carpet": [(0.55, 0.53, 0.50), (0.45, 0.47, 0.55), (0.62, 0.56, 0.46), (0.40, 0.30, 0.28), (0.30, 0.38, 0.32)],
    "concrete": [(0.58, 0.58, 0.56), (0.50, 0.50, 0.52), (0.66, 0.64, 0.60)],
}


def _u(rng, lo_hi):
    lo, hi = lo_hi
    return float(lo) if lo == hi else float(rng.uniform(lo, hi))


def _jitter(rng, rgb, amount=0.04):
    return tuple(float(np.clip(c + rng.uniform(-amount, amount), 0, 1)) for c in rgb)


def random_room_spec(
    rng: np.random.Generator,
    *,
    board=(9, 6, 0.04),
    shape: str | None = None,
    size_m=(3.2, 6.5),
    paper: str | None = None,
) -> RoomSpec:
    """Draw a random room around the board.

    Parameters
    ----------
    rng : numpy Generator
    board : (int, int, float)
        ``(cols, rows, square_m)`` of the printed board.
    shape : {"rect", "L", "irregular", None}
        Room outline; None picks rect or L (rectangles twice as often).
        ``"irregular"`` cuts one or two corners of a rectangle diagonally
        and may add an alcove.
    size_m : (float, float)
        Range of the room's side lengths, metres.
    paper : {"a4", "letter", "a3"} or None
        The board lies on the sheet ``arlayout board --paper PAPER`` prints
        (:func:`printed_sheet_m`); None: a white margin of one square.

    Returns
    -------
    RoomSpec

    >>> spec = random_room_spec(np.random.default_rng(0), shape="L")
    >>> len(spec.floor_polygon_m)
    6
    """
    if shape is None:
        shape = "L" if rng.random() < 1 / 3 else "rect"
    if shape not in ("rect", "L", "irregular"):
        raise SynthError(f"`shape` must be 'rect', 'L', 'irregular' or None, got {shape!r}")
    cols, rows, sq = int(board[0]), int(board[1]), float(board[2])
    W, D = _u(rng, size_m), _u(rng, size_m)
    if shape == "rect":
        room = [(0, 0), (W, 0), (W, D), (0, D)]
    elif shape == "irregular":
        room = _irregular_outline(rng, W, D)
    else:
        W, D = max(W, 4.0), max(D, 4.0)
        a, b = W * rng.uniform(0.3, 0.5), D * rng.uniform(0.3, 0.5)
        room = [(0, 0), (W, 0), (W, D - b), (W - a, D - b), (W - a, D), (0, D)]
    room_poly = sg.Polygon(room)
    half_diag = 0.5 * math.hypot((cols + 3) * sq, (rows + 3) * sq)
    sheet = None if paper is None else printed_sheet_m(cols, rows, sq, paper)
    if sheet is not None:  # the sheet's farthest corner from the board's centre
        half_diag = max(math.hypot(x - (cols - 1) * sq / 2, y - (rows - 1) * sq / 2)
                        for x in sheet[::2] for y in sheet[1::2])
    inner = room_poly.buffer(-(half_diag + 0.4))
    if inner.is_empty:
        raise SynthError(f"a {W:.1f} x {D:.1f} m room is too small for the board; raise `size_m`")
    minx, miny, maxx, maxy = inner.bounds
    while True:  # board centre: a uniform random point far enough from the walls
        q = np.array([rng.uniform(minx, maxx), rng.uniform(miny, maxy)])
        if inner.contains(sg.Point(q)):
            break
    phi = rng.uniform(0, 2 * math.pi)
    c, s = math.cos(phi), math.sin(phi)
    Rz = np.array([[c, -s], [s, c]])
    b_centre = np.array([(cols - 1) * sq / 2, (rows - 1) * sq / 2])
    poly_floor = [tuple(Rz @ (np.array(p, float) - q) + b_centre) for p in room]
    # room axes in the floor frame: room x = Rz @ (1, 0)
    floor_angle = phi

    wall_h = _u(rng, (2.4, 3.0))
    n = len(poly_floor)
    door = None
    if rng.random() < 0.85:
        lengths = [math.dist(poly_floor[i], poly_floor[(i + 1) % n]) for i in range(n)]
        ok = [i for i, L in enumerate(lengths) if L >= 1.8]
        if ok:
            e = int(rng.choice(ok))
            dw = _u(rng, (0.75, 0.95))
            off = _u(rng, (0.3, lengths[e] - dw - 0.3))
            door = (e, off, dw, _u(rng, (1.95, min(2.15, wall_h - 0.15))))
    kind = str(rng.choice(FLOOR_KINDS[:4], p=[0.4, 0.3, 0.15, 0.15]))
    base = _FLOOR_BASE[kind][int(rng.integers(len(_FLOOR_BASE[kind])))]
    scale = {"wood": (0.09, 0.22), "tiles": (0.2, 0.6), "carpet": (0.01, 0.03), "concrete": (0.3, 1.0)}[kind]
    paint = _jitter(rng, _PAINTS[int(rng.integers(len(_PAINTS)))])
    wall_kind = "stripes" if rng.random() < 0.2 else "paint"
    paint2 = tuple(float(np.clip(c * rng.uniform(0.82, 0.95), 0, 1)) for c in paint)
    bb_rgb = _jitter(rng, [(0.95, 0.95, 0.93), (0.35, 0.25, 0.18), (0.6, 0.6, 0.6), paint2][int(rng.integers(4))])
    centroid = np.asarray(sg.Polygon(poly_floor).centroid.coords[0])
    warm = rng.uniform(-1, 1)  # > 0: warm (tungsten-like) light, < 0: cool (daylight-like)
    if warm >= 0:
        light_rgb = (1.0, 1.0 - 0.06 * warm, 1.0 - 0.18 * warm)
    else:
        light_rgb = (1.0 + 0.1 * warm, 1.0 + 0.03 * warm, 1.0)
    light_rgb = tuple(float(c) for c in light_rgb)
    return RoomSpec(
        floor_polygon_m=tuple(poly_floor),
        wall_height_m=wall_h,
        baseboard_height_m=_u(rng, (0.08, 0.12)),
        baseboard_rgb=bb_rgb,
        wall_kind=wall_kind,
        wall_rgb=paint,
        wall_rgb2=paint2,
        stripe_m=_u(rng, (0.08, 0.25)),
        floor_kind=kind,
        floor_rgb=_jitter(rng, base, 0.05),
        floor_scale_m=_u(rng, scale),
        floor_angle_rad=floor_angle + (math.pi / 2 if rng.random() < 0.5 else 0.0),
        texture_seed=int(rng.integers(2**31)),
        door=door,
        ambient=_u(rng, (0.25, 0.5)),
        key_dir_floor=(float(rng.uniform(-0.6, 0.6)), float(rng.uniform(-0.6, 0.6)), -1.0),
        key_intensity=_u(rng, (1.0, 2.5)),
        point_light_m=(float(centroid[0]), float(centroid[1]), wall_h - 0.3),
        point_intensity=_u(rng, (2.0, 10.0)),
        light_rgb=light_rgb,
        board=(cols, rows, sq),
        board_sheet_m=sheet,
        noise_std=_u(rng, (0.5, 3.0)),
        vignette=_u(rng, (0.0, 0.35)),
    )


def random_photo_spec(rng: np.random.Generator, *, board=(9, 6, 0.04)) -> RoomSpec:
    """A room lit by one ceiling lamp plus ambient light, photographed through a random known :class:`CameraLook`.

    The lamp hangs 5 cm under the ceiling, 0.6 to 2.5 m (horizontally) from
    the board's centre; the sun (directional key) is off, so the lamp is the
    main light (see :func:`light_truth`).
    """
    spec = random_room_spec(rng, board=board)
    cols, rows, sq = spec.board
    centre = np.array([(cols - 1) * sq / 2, (rows - 1) * sq / 2])
    inner = spec.polygon.buffer(-0.3)
    for _ in range(200):
        ang, r = rng.uniform(0, 2 * math.pi), rng.uniform(0.6, 2.5)
        lamp = centre + r * np.array([math.cos(ang), math.sin(ang)])
        if inner.contains(sg.Point(lamp)):
            break
    else:
        lamp = np.asarray(spec.polygon.centroid.coords[0])
    look = CameraLook(
        gamma=_u(rng, (1.8, 2.6)), offset=_u(rng, (0.0, 4.0)), gain=_u(rng, (1.0, 1.8)),
        wb_rgb=(_u(rng, (0.85, 1.15)), 1.0, _u(rng, (0.8, 1.2))), blur_sigma_px=_u(rng, (0.5, 1.8)),
        noise_std=_u(rng, (0.8, 3.0)), jpeg_quality=None if rng.random() < 0.4 else int(rng.integers(80, 96)),
    )
    return replace(spec, key_intensity=0.0, ambient=_u(rng, (0.08, 0.2)),
                   point_light_m=(float(lamp[0]), float(lamp[1]), spec.wall_height_m - 0.05),
                   point_intensity=_u(rng, (6.0, 12.0)), vignette=0.0, noise_std=0.0, look=look)


def light_truth(spec: RoomSpec) -> dict:
    """What the generator knows of a :func:`random_photo_spec` room's light at the board.

    Returns ``direction_floor`` (unit 3-vector the lamp's light travels at the
    board's centre), ``lamp_m`` (the lamp's position) and ``illuminant_rgb``
    (the paper's colour as the camera records it, mean 1; needs ``spec.look``).
    """
    cols, rows, sq = spec.board
    centre = np.array([(cols - 1) * sq / 2, (rows - 1) * sq / 2, 0.0])
    out = {}
    if spec.point_light_m is not None:
        d = centre - np.asarray(spec.point_light_m, float)
        out["direction_floor"] = tuple(float(v) for v in d / np.linalg.norm(d))
        out["lamp_m"] = tuple(float(v) for v in spec.point_light_m)
    if spec.look is not None:
        out["illuminant_rgb"] = spec.look.illuminant_rgb(spec.light_rgb)
    return out


def _irregular_outline(rng, W, D):
    """A rectangle W x D with one or two corners cut diagonally and maybe an alcove; CCW vertices."""
    W, D = max(W, 3.6), max(D, 3.6)
    corners = [(0.0, 0.0), (W, 0.0), (W, D), (0.0, D)]
    cut = set(rng.choice(4, size=int(rng.integers(1, 3)), replace=False).tolist())
    out = []
    for i, (x, y) in enumerate(corners):
        if i not in cut:
            out.append((x, y))
            continue
        c = rng.uniform(0.5, 1.3)
        prev, nxt = np.array(corners[i - 1]), np.array(corners[(i + 1) % 4])
        p = np.array([x, y])
        out.append(tuple(p + (prev - p) / np.linalg.norm(prev - p) * c))
        out.append(tuple(p + (nxt - p) / np.linalg.norm(nxt - p) * c))
    poly = sg.Polygon(out)
    aw, ad = rng.uniform(0.9, 1.6), rng.uniform(0.5, 1.0)
    if rng.random() < 0.5 and W - aw - 2.6 > 0:  # an alcove on the top wall, clear of cut corners
        x0 = rng.uniform(1.3, W - aw - 1.3)
        poly = poly.union(sg.box(x0, D - 0.01, x0 + aw, D + ad)).simplify(1e-6)
        if not isinstance(poly, sg.Polygon):
            poly = sg.Polygon(out)
    poly = shapely.geometry.polygon.orient(poly, 1.0)
    return [tuple(map(float, c)) for c in poly.exterior.coords[:-1]]


def randomize_room_spec(rng: np.random.Generator, spec: RoomSpec, *, p_photo_floor=0.2, p_photo_wall=0.2,
                        p_glossy=0.3, p_window=0.5, max_clutter=6, p_no_board=0.15,
                        texture_max_px: int = 512, p_tiled_wall: float = 0.0,
                        p_mirror_floor: float = 0.0, p_pale_floor: float = 0.0, p_dark_wall: float = 0.0) -> RoomSpec:
    """Widen a room for segmenter training: photo textures, gloss, windows, clutter, sometimes no board.

    Parameters
    ----------
    rng : numpy Generator
    spec : RoomSpec
        A room from :func:`random_room_spec`.
    p_photo_floor, p_photo_wall : float
        Probability of a floor / wall texture cut from :data:`PHOTO_TEXTURES`.
    p_glossy : float
        Probability of a glossy floor (roughness 0.1 to 0.3).
    p_window : float
        Probability of each of up to two windows.
    max_clutter : int
        Up to this many clutter objects, clear of the board.
    p_no_board : float
        Probability that the board is not rendered.
    p_tiled_wall : float
        Probability of tiled walls (glossy or matt, full height or up to
        1.0 to 2.2 m), drawn after everything else; 0 (default) draws nothing,
        so a seed gives the room it gave before tiled walls existed.
    p_mirror_floor : float
        Probability of a polished floor that mirrors the room (roughness
        0.05 to 0.3, ``floor_reflectance`` 0.05 to 0.4), drawn after the
        tiled walls; 0 (default) draws nothing, as for ``p_tiled_wall``.
    p_pale_floor : float
        Probability of a pale floor (white or light grey tiles, speckled
        vinyl or terrazzo, grey levels 0.72 to 0.97), drawn after the
        mirror: real floors are often as light as the walls, which the other
        draws rarely make.
    p_dark_wall : float
        Probability of walls painted darker than most floors (grey levels
        0.2 to 0.55), drawn last.
    texture_max_px : int
        Floor texture size (training renders are small).

    Returns
    -------
    RoomSpec

    >>> rng = np.random.default_rng(0)
    >>> spec = randomize_room_spec(rng, random_room_spec(rng), max_clutter=3, p_no_board=0.0)
    >>> spec.board_visible, len(spec.clutter) <= 3
    (True, True)
    """
    poly = spec.polygon
    kw = {"texture_max_px": int(texture_max_px)}
    if rng.random() < p_photo_floor:
        kw["floor_kind"] = "photo"
        kw["floor_photo"] = str(rng.choice(PHOTO_TEXTURES))
        kw["floor_scale_m"] = _u(rng, (0.5, 2.5))
    if rng.random() < p_photo_wall:
        kw["wall_kind"] = "photo"
        kw["wall_photo"] = str(rng.choice(PHOTO_TEXTURES))
    if rng.random() < p_glossy:
        kw["floor_roughness"] = _u(rng, (0.1, 0.3))
    kw["windows"] = _random_windows(rng, spec, p_window)
    kw["window_intensity"] = _u(rng, (3.0, 15.0))
    kw["clutter"] = _random_clutter(rng, spec, max_clutter)
    kw["board_visible"] = bool(rng.random() >= p_no_board)
    if p_tiled_wall > 0 and rng.random() < p_tiled_wall:
        kw.update(_random_tiled_wall(rng, spec))
    if p_mirror_floor > 0 and rng.random() < p_mirror_floor:
        kw.update(_random_mirror_floor(rng, poly))
    if p_pale_floor > 0 and rng.random() < p_pale_floor:
        v = _u(rng, (0.72, 0.97))
        tint = rng.uniform(-0.04, 0.04, 3)
        kw["floor_rgb"] = tuple(float(c) for c in np.clip(v * (1 + tint), 0, 1))
        if rng.random() < 0.5:
            kw["floor_kind"], kw["floor_scale_m"] = "tiles", _u(rng, (0.25, 0.6))
        else:
            kw["floor_kind"], kw["floor_scale_m"] = "concrete", _u(rng, (0.05, 0.4))
    if p_dark_wall > 0 and rng.random() < p_dark_wall:
        v = _u(rng, (0.2, 0.55))
        kw["wall_kind"] = "paint"
        kw["wall_rgb"] = tuple(float(c) for c in np.clip(v * (1 + rng.uniform(-0.25, 0.25, 3)), 0, 1))
    return replace(spec, **kw)


def _random_windows(rng, spec: RoomSpec, p_window: float) -> tuple:
    """Up to two windows (each drawn with probability ``p_window``) on walls without the door, or beside it."""
    pts = np.asarray(spec.floor_polygon_m)
    n = len(pts)
    windows = []
    used = {}
    if spec.door is not None:
        used[int(spec.door[0])] = [(spec.door[1] - 0.2, spec.door[1] + spec.door[2] + 0.2)]
    for _ in range(2):
        if rng.random() >= p_window:
            continue
        e = int(rng.integers(n))
        L = float(np.linalg.norm(pts[(e + 1) % n] - pts[e]))
        ww = _u(rng, (0.6, 1.8))
        if L < ww + 0.6:
            continue
        off = _u(rng, (0.3, L - ww - 0.3))
        if any(off < b and off + ww > a for a, b in used.get(e, [])):
            continue
        sill = _u(rng, (0.3, 1.0))
        top = _u(rng, (min(sill + 0.8, spec.wall_height_m - 0.1), spec.wall_height_m - 0.1))
        if top <= sill:
            continue
        windows.append((e, off, ww, sill, top))
        used.setdefault(e, []).append((off - 0.2, off + ww + 0.2))
    return tuple(windows)


def _random_clutter(rng, spec: RoomSpec, max_clutter: int) -> tuple:
    """Up to ``max_clutter`` clutter items inside the room, clear of the board and of each other."""
    poly = spec.polygon
    keep_out = spec.board_footprint_m().buffer(0.15)
    items = []
    for _ in range(int(rng.integers(0, max_clutter + 1))):
        kind = str(rng.choice(CLUTTER_KINDS, p=[0.4, 0.2, 0.25, 0.15]))
        if kind == "box":
            size = (_u(rng, (0.2, 1.2)), _u(rng, (0.2, 1.0)), _u(rng, (0.1, 1.2)))
        elif kind == "cylinder":
            r = _u(rng, (0.08, 0.4))
            size = (2 * r, 2 * r, _u(rng, (0.2, 1.1)))
        elif kind == "table":
            size = (_u(rng, (0.6, 1.6)), _u(rng, (0.5, 1.0)), _u(rng, (0.4, 0.8)))
        else:
            size = (_u(rng, (1.2, 2.2)), _u(rng, (0.7, 1.0)), _u(rng, (0.7, 0.95)))
        minx, miny, maxx, maxy = poly.bounds
        for _try in range(10):
            x, y = rng.uniform(minx, maxx), rng.uniform(miny, maxy)
            yaw = rng.uniform(0, 2 * math.pi)
            fp = shapely.affinity.rotate(sg.box(-size[0] / 2, -size[1] / 2, size[0] / 2, size[1] / 2), yaw,
                                         use_radians=True)
            fp = shapely.affinity.translate(fp, x, y)
            if poly.buffer(-0.02).contains(fp) and not fp.intersects(keep_out) and not any(
                    fp.intersects(o) for o in (it[1] for it in items)):
                rgb = tuple(float(c) for c in rng.uniform(0.05, 0.95, 3))
                items.append(((kind, float(x), float(y), *map(float, size), float(yaw), rgb), fp))
                break
    return tuple(it[0] for it in items)


def _random_tiled_wall(rng, spec: RoomSpec) -> dict:
    """RoomSpec fields of tiled walls (glossy or matt, full height or up to 1.0 to 2.2 m)."""
    out = {}
    out["wall_kind"] = "tiles"
    out["wall_rgb"] = _jitter(rng, [(0.95, 0.95, 0.95), (0.85, 0.88, 0.9), (0.7, 0.8, 0.85), (0.85, 0.82, 0.75),
                                   (0.45, 0.55, 0.6), (0.3, 0.3, 0.32)][int(rng.integers(6))])
    out["wall_rgb2"] = _jitter(rng, [(0.9, 0.9, 0.88), (0.6, 0.6, 0.6), (0.35, 0.35, 0.35)][int(rng.integers(3))])
    out["wall_tile_m"] = _u(rng, (0.1, 0.4))
    out["wall_tile_top_m"] = None if rng.random() < 0.5 else _u(rng, (1.0, min(2.2, spec.wall_height_m)))
    out["wall_roughness"] = _u(rng, (0.15, 0.6))
    return out


def _random_mirror_floor(rng, poly) -> dict:
    """RoomSpec fields of a polished floor that mirrors the room, with up to six ceiling light panels."""
    out = {}
    out["floor_roughness"] = _u(rng, (0.05, 0.3))
    out["floor_reflectance"] = _u(rng, (0.05, 0.4))
    minx, miny, maxx, maxy = poly.bounds
    lights = []
    for _ in range(int(rng.integers(0, 7))):
        x, y = rng.uniform(minx, maxx), rng.uniform(miny, maxy)
        if poly.contains(sg.Point(x, y)):
            lights.append((float(x), float(y), _u(rng, (0.3, 1.2)), _u(rng, (0.15, 0.6)),
                           float(rng.uniform(0, math.pi))))
    out["ceiling_lights"] = tuple(lights)
    return out
