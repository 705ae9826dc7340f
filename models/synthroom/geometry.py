"""The room as surfaces: the printed board (one flat-coloured quad per cell, flat in a hole in the floor
or bent on it), the floor, walls with baseboards and openings, the ceiling, windows, the space behind the
door, and clutter."""

from __future__ import annotations

import math

import cv2
import numpy as np
import shapely
import shapely.geometry as sg

from calibration.board_photometry import PAPER_ALBEDO, TONER_ALBEDO
from models.synthroom.spec import BENT_SHEET_LIFT_M, BOARD_Z_M, RoomSpec
from models.synthroom.textures import _floor_texture, _noise, _photo_texture
from pipeline.render import Surface


def board_cells(cols: int, rows: int, square_m: float, margin_squares: float = 1.0):
    """The printed board as a regular grid of cells, floor frame.

    Returns
    -------
    xs : ndarray of shape (cols + 4,)
        Cell boundaries along x, metres (margin, squares, margin).
    ys : ndarray of shape (rows + 4,)
        Cell boundaries along y.
    black : ndarray of shape (rows + 3, cols + 3) and dtype bool
        Whether cell (row j, column i) is printed black.

    The squares' first inner corner is at the origin; the square whose
    corner it is (just below and left of it) is black.

    >>> xs, ys, black = board_cells(3, 2, 0.5)
    >>> xs.tolist(), black.astype(int).tolist()[1]
    ([-1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0], [0, 1, 0, 1, 0, 0])
    """
    s, m = float(square_m), float(margin_squares) * float(square_m)
    xs = np.concatenate([[-s - m], -s + s * np.arange(cols + 2), [cols * s + m]])
    ys = np.concatenate([[-s - m], -s + s * np.arange(rows + 2), [rows * s + m]])
    j, i = np.mgrid[0 : rows + 3, 0 : cols + 3]
    inside = (i >= 1) & (i <= cols + 1) & (j >= 1) & (j <= rows + 1)
    black = inside & ((i - 1 + j - 1) % 2 == 0)
    return xs, ys, black


def _quad_surface(corners, normal, **kw) -> Surface:
    """One quad (4, 3) as a Surface, vertices counter-clockwise seen from ``normal``."""
    P = np.asarray(corners, np.float64)
    N = np.tile(np.asarray(normal, np.float64), (4, 1))
    return Surface(P, N, np.array([[0, 1, 2], [0, 2, 3]]), **kw)


def _merge(quads, normal_list, uvs=None, **kw) -> Surface:
    """Many quads (k, 4, 3) sharing one material into one Surface."""
    P = np.asarray(quads, np.float64).reshape(-1, 3)
    N = np.repeat(np.asarray(normal_list, np.float64), 4, axis=0)
    k = len(quads)
    base = (np.arange(k) * 4)[:, None]
    idx = np.concatenate([base + [0, 1, 2], base + [0, 2, 3]], 0)
    extra = {}
    if uvs is not None:
        extra["texcoord"] = np.asarray(uvs, np.float64).reshape(-1, 2)
    return Surface(P, N, idx, **extra, **kw)


def printed_sheet_m(cols: int, rows: int, square_m: float, paper: str = "a4") -> tuple:
    """The sheet ``arlayout board`` prints the board on, as ``(x_min, y_min, x_max, y_max)`` in the floor frame, metres.

    The page lies face up: its bottom-left inner corner (the black outer
    square's, as printed) is the floor origin, x to the page's right, y to
    its top, so the text strip below the board is at negative y.

    >>> [round(v, 3) for v in printed_sheet_m(9, 6, 0.02, "a4")]
    [-0.069, -0.07, 0.228, 0.14]
    """
    from calibration import BoardSpec
    from pipeline.boardprint import layout_board

    lay = layout_board(BoardSpec(int(cols), int(rows), float(square_m)), paper)
    W, H = (v / 1000.0 for v in lay.page_mm)
    bx, by = (v / 1000.0 for v in lay.board_origin_mm)
    s = float(square_m)
    bottom = by + (int(rows) + 1) * s  # page y (down) of the board's lower edge: floor y = -s
    return (-s - bx, -s - (H - bottom), -s - bx + W, -s + bottom)


def bent_sheet_xz(x_m: np.ndarray, x0_m: float, x1_m: float, bend_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Where points printed at ``x_m`` on a sheet spanning ``x0_m..x1_m`` lie when it is bent by ``bend_m``.

    The sheet is a circular arc about an axis parallel to y (``RoomSpec.board_bend_m``:
    positive raises the middle, negative the ends), of the same length as the
    flat sheet. Returns ``(x_m, z_m)``, each of the shape of ``x_m``; z is 0
    where the sheet touches the floor.

    >>> x, z = bent_sheet_xz(np.array([0.0, 0.5, 1.0]), 0.0, 1.0, 0.01)
    >>> np.round(z, 4).tolist(), round(float(x[2] - x[0]), 4)
    ([0.0, 0.01, 0.0], 0.9997)
    """
    x = np.asarray(x_m, np.float64)
    if bend_m == 0:
        return x.copy(), np.zeros_like(x)
    half, mid, sag = 0.5 * (x1_m - x0_m), 0.5 * (x0_m + x1_m), abs(float(bend_m))
    radius = half * half / (2 * sag)
    for _ in range(30):  # sag = radius (1 - cos(half / radius)), solved for the radius by Newton's method
        th = half / radius
        g = radius * (1 - math.cos(th)) - sag
        dg = (1 - math.cos(th)) - th * math.sin(th)
        radius -= g / dg
    th = (x - mid) / radius
    z = radius * (np.cos(th) - math.cos(half / radius)) if bend_m > 0 else radius * (1 - np.cos(th))
    return mid + radius * np.sin(th), z


def _spec_cells(spec: RoomSpec):
    """:func:`board_cells` of the spec's board, the outer cells stretched to its sheet when it has one."""
    cols, rows, sq = spec.board
    xs, ys, black = board_cells(cols, rows, sq, spec.board_margin_squares)
    if spec.board_sheet_m is not None:
        xs[0], ys[0], xs[-1], ys[-1] = spec.board_sheet_m
    return xs, ys, black


def _board_surface(spec: RoomSpec) -> Surface:
    xs, ys, black = _spec_cells(spec)
    ny, nx = black.shape
    quads = []
    colors = []
    paper, ink = 0.92, 0.004  # vertex colours multiply the lit colour (linear): 0.004 -> about 8 % grey
    bx, bz = bent_sheet_xz(xs, xs[0], xs[-1], spec.board_bend_m)
    if spec.board_bend_m != 0:
        bz = bz + BENT_SHEET_LIFT_M
    if spec.look is not None:  # a photometric render: the printed board's own reflectances
        paper, ink = PAPER_ALBEDO, TONER_ALBEDO
    for j in range(ny):
        for i in range(nx):
            a, b, c, d = bx[i], bx[i + 1], ys[j], ys[j + 1]
            za, zb = BOARD_Z_M + bz[i], BOARD_Z_M + bz[i + 1]
            quads.append([[a, c, za], [b, c, zb], [b, d, zb], [a, d, za]])
            colors.append(ink if black[j, i] else paper)
    quads = np.array(quads)
    e1, e2 = quads[:, 1] - quads[:, 0], quads[:, 3] - quads[:, 0]
    normals = np.cross(e1, e2)
    surf = _merge(quads, normals / np.linalg.norm(normals, axis=1, keepdims=True))
    vrgb = np.repeat(np.array(colors, np.float64), 4)[:, None] * np.ones(3)
    return Surface(surf.positions_m, surf.normals, surf.indices, vertex_rgb=vrgb, in_mask=True, roughness=0.95)


def _board_outline(spec: RoomSpec) -> list:
    """The board's outer boundary with every grid vertex on it, counter-clockwise."""
    xs, ys, _ = _spec_cells(spec)
    ring = [(x, ys[0]) for x in xs[:-1]] + [(xs[-1], y) for y in ys[:-1]]
    ring += [(x, ys[-1]) for x in xs[::-1][:-1]] + [(xs[0], y) for y in ys[::-1][:-1]]
    return [(float(x), float(y)) for x, y in ring]


def _floor_surface(spec: RoomSpec, rng) -> Surface:
    hole = spec.board_visible and spec.board_bend_m == 0  # a bent sheet lies on the floor, above it
    poly = sg.Polygon(spec.floor_polygon_m, [_board_outline(spec)] if hole else None)
    tris = shapely.constrained_delaunay_triangles(poly)
    P = []
    for t in tris.geoms:
        c = np.asarray(t.exterior.coords)[:3]
        if (c[1, 0] - c[0, 0]) * (c[2, 1] - c[0, 1]) - (c[1, 1] - c[0, 1]) * (c[2, 0] - c[0, 0]) < 0:
            c = c[[0, 2, 1]]
        P.append(c)
    P = np.concatenate(P, 0)
    pos = np.column_stack([P, np.zeros(len(P))])
    # texture in the material's frame (aligned with the walls)
    a = spec.floor_angle_rad
    ca, sa = math.cos(a), math.sin(a)
    local = P @ np.array([[ca, -sa], [sa, ca]])  # rotate by -a
    lo = local.min(0)
    ext = local.max(0) - lo
    px_per_m = min(200.0, float(spec.texture_max_px) / float(ext.max()))
    tex = _floor_texture(spec, rng, ext, px_per_m)
    uv = (local - lo) / ext
    uv[:, 1] = 1 - uv[:, 1]  # texture rows go down; our texture row 0 is at local y = lo
    rough = {"wood": 0.6, "tiles": 0.45, "carpet": 1.0, "concrete": 0.85, "photo": 0.8}[spec.floor_kind]
    if spec.floor_roughness is not None:
        rough = float(spec.floor_roughness)
    return Surface(
        pos, np.tile([0, 0, 1.0], (len(pos), 1)), np.arange(len(pos)).reshape(-1, 3),
        texcoord=uv, texture_rgb=tex, in_mask=True, roughness=rough,
    )


def _wall_surfaces(spec: RoomSpec, rng) -> list:
    pts = np.asarray(spec.floor_polygon_m, np.float64)
    n = len(pts)
    H, hb = spec.wall_height_m, spec.baseboard_height_m
    wall_q, wall_n, wall_uv, bb_q, bb_n, dark, outside, window_lights = [], [], [], [], [], [], [], []
    upper_q, upper_n = [], []  # painted wall above tiles that stop below the ceiling
    dist0 = 0.0
    for e in range(n):
        a, b = pts[e], pts[(e + 1) % n]
        L = float(np.linalg.norm(b - a))
        d = (b - a) / L
        inward = np.array([-d[1], d[0], 0.0])  # CCW polygon: interior on the left
        openings = []  # (s0, s1, z0, z1) holes in this wall
        if spec.door is not None and int(spec.door[0]) == e:
            _, off, dw, dh = spec.door
            openings.append((off, off + dw, 0.0, dh))
            dark.extend(_door_space(a, d, inward, off, dw, dh))
        for we, off, ww, sill, top in spec.windows:
            if int(we) == e:
                openings.append((off, off + ww, sill, top))
                outside.append(_window_pane(a, d, inward, off, ww, sill, top))
                c = a + d * (off + ww / 2) + inward[:2] * 0.35
                window_lights.append(((float(c[0]), float(c[1]), (sill + top) / 2), spec.window_intensity))
        pieces = _wall_pieces(L, H, openings)
        for s0, s1, z0, z1 in pieces:
            if s1 - s0 <= 1e-6:
                continue
            p0, p1 = a + d * s0, a + d * s1
            zb = max(z0, hb) if (z0 == 0.0 and hb > 0) else z0
            if z0 == 0.0 and hb > 0:
                bb_q.append([[*p0, 0.0], [*p0, hb], [*p1, hb], [*p1, 0.0]])
                bb_n.append(inward)
            if z1 - zb <= 1e-6:
                continue
            cuts = [zb, z1]
            top = spec.wall_tile_top_m
            if spec.wall_kind == "tiles" and top is not None and zb < top < z1:
                cuts = [zb, top, z1]
            for za, zc in zip(cuts[:-1], cuts[1:]):
                painted = spec.wall_kind == "tiles" and top is not None and za >= top
                q = [[*p0, za], [*p0, zc], [*p1, zc], [*p1, za]]
                if painted:
                    upper_q.append(q)
                    upper_n.append(inward)
                    continue
                wall_q.append(q)
                wall_n.append(inward)
                if spec.wall_kind == "tiles":
                    t = spec.wall_tile_m
                    u0, u1, v0, v1 = (dist0 + s0) / t, (dist0 + s1) / t, za / t, zc / t
                else:
                    u0, u1, v0, v1 = (dist0 + s0) / spec.stripe_m / 2, (dist0 + s1) / spec.stripe_m / 2, za, zc
                wall_uv.append([[u0, v0], [u0, v1], [u1, v1], [u1, v0]])
        dist0 += L
    if spec.wall_kind == "stripes":
        tex = np.zeros((2, 64, 3), np.uint8)
        tex[:, :32] = np.round(np.asarray(spec.wall_rgb) * 255)
        tex[:, 32:] = np.round(np.asarray(spec.wall_rgb2) * 255)
        walls = _merge(wall_q, wall_n, wall_uv, texture_rgb=tex, roughness=spec.wall_roughness)
    elif spec.wall_kind == "photo":
        src = _photo_texture(spec.wall_photo)
        tex = cv2.resize(src, (256, max(16, int(256 * src.shape[0] / src.shape[1]))), interpolation=cv2.INTER_AREA)
        tex = np.clip(tex * np.asarray(spec.wall_rgb, np.float32) * 255 + 0.5, 0, 255).astype(np.uint8)
        walls = _merge(wall_q, wall_n, wall_uv, texture_rgb=tex, roughness=spec.wall_roughness)
    elif spec.wall_kind == "tiles":
        px = 64
        g = max(2, int(round(px * rng.uniform(0.03, 0.07))))
        tile = np.ones((px, px), np.float32) + 0.02 * _noise(rng, (px, px), 6)
        tex = np.clip(tile[..., None] * np.asarray(spec.wall_rgb, np.float32), 0, 1)
        tex[:g], tex[:, :g] = np.asarray(spec.wall_rgb2, np.float32), np.asarray(spec.wall_rgb2, np.float32)
        walls = _merge(wall_q, wall_n, wall_uv, texture_rgb=(tex * 255 + 0.5).astype(np.uint8),
                       roughness=spec.wall_roughness)
    else:
        walls = _merge(wall_q, wall_n, wall_uv, base_rgb=spec.wall_rgb, roughness=spec.wall_roughness)
    out = [walls]
    if upper_q:
        out.append(_merge(upper_q, upper_n, base_rgb=spec.wall_rgb2, roughness=0.95))
    if bb_q:
        out.append(_merge(bb_q, bb_n, base_rgb=spec.baseboard_rgb, roughness=0.7))
    # ceiling
    poly = sg.Polygon(spec.floor_polygon_m)
    tris = shapely.constrained_delaunay_triangles(poly)
    P = np.concatenate([np.asarray(t.exterior.coords)[:3] for t in tris.geoms], 0)
    out.append(Surface(np.column_stack([P, np.full(len(P), H)]), np.tile([0, 0, -1.0], (len(P), 1)),
                       np.arange(len(P)).reshape(-1, 3), base_rgb=(0.96, 0.96, 0.95), roughness=1.0))
    if dark:
        q, nn, col = zip(*dark)
        for qq, nv, cc in zip(q, nn, col):
            out.append(_quad_surface(qq, nv, base_rgb=cc, roughness=1.0))
    for qq, nv in outside:
        out.append(_quad_surface(qq, nv, base_rgb=(1.0, 1.0, 1.0), roughness=1.0))
    return out, window_lights


def _wall_pieces(L, H, openings):
    """Split a wall of length L and height H into rectangles (s0, s1, z0, z1) around non-overlapping openings."""
    openings = sorted(openings)
    pieces, s = [], 0.0
    for o0, o1, z0, z1 in openings:
        pieces.append((s, o0, 0.0, H))
        if z0 > 0:
            pieces.append((o0, o1, 0.0, z0))
        if z1 < H:
            pieces.append((o0, o1, z1, H))
        s = o1
    pieces.append((s, L, 0.0, H))
    return pieces


def _window_pane(a, d, inward, off, ww, sill, top, depth=0.6):
    """The bright outside seen through a window: a quad ``depth`` behind the wall, facing the room."""
    out_dir = -inward[:2]
    p0, p1 = a + d * (off - 0.5) + out_dir * depth, a + d * (off + ww + 0.5) + out_dir * depth
    z0, z1 = max(0.0, sill - 0.5), top + 0.5
    return [[*p0, z0], [*p1, z0], [*p1, z1], [*p0, z1]], np.array([*inward[:2], 0.0])


def _clutter_surfaces(spec: RoomSpec) -> list:
    """Boxes, cylinders, tables and sofa-like blocks standing on the floor (not floor: ``in_mask=False``)."""
    out = []
    for kind, x, y, w, d, h, yaw, rgb in spec.clutter:
        c, s = math.cos(yaw), math.sin(yaw)
        R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
        t = np.array([x, y, 0.0])
        parts = []
        if kind == "box":
            parts.append(((0, 0, h / 2), (w, d, h)))
        elif kind == "table":
            top_t = 0.04
            parts.append(((0, 0, h - top_t / 2), (w, d, top_t)))
            lw = 0.05
            for sx in (-1, 1):
                for sy in (-1, 1):
                    parts.append(((sx * (w / 2 - lw), sy * (d / 2 - lw), (h - top_t) / 2), (lw, lw, h - top_t)))
        elif kind == "sofa":
            seat_h = 0.45
            parts.append(((0, 0.1 * d, seat_h / 2), (w, 0.8 * d, seat_h)))
            parts.append(((0, -0.4 * d, h / 2), (w, 0.2 * d, h)))
        if kind == "cylinder":
            import trimesh

            m = trimesh.creation.cylinder(radius=w / 2, height=h, sections=24)
            P = np.asarray(m.vertices) + [0, 0, h / 2]
            out.append(Surface(P @ R.T + t, np.asarray(m.vertex_normals) @ R.T, np.asarray(m.faces),
                               base_rgb=rgb, roughness=0.7))
            continue
        for centre, size in parts:
            P, N, I = _box_mesh(np.asarray(centre, float), np.asarray(size, float))
            out.append(Surface(P @ R.T + t, N @ R.T, I, base_rgb=rgb, roughness=0.7))
    return out


def _box_mesh(centre, size):
    """An axis-aligned box as 24 vertices (flat normals) and 12 triangles."""
    hx, hy, hz = size / 2
    faces = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            n = np.zeros(3)
            n[axis] = sign
            u, v = [i for i in range(3) if i != axis]
            quad = []
            for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = np.zeros(3)
                p[axis] = sign
                p[u], p[v] = du, dv
                quad.append(p * [hx, hy, hz] + centre)
            quad = np.array(quad)
            if np.dot(np.cross(quad[1] - quad[0], quad[2] - quad[0]), n) < 0:
                quad = quad[::-1]
            faces.append((quad, n))
    P = np.concatenate([f[0] for f in faces])
    N = np.repeat(np.array([f[1] for f in faces]), 4, axis=0)
    base = (np.arange(6) * 4)[:, None]
    I = np.concatenate([base + [0, 1, 2], base + [0, 2, 3]])
    return P, N, I


def _door_space(a, d, inward, off, dw, dh, depth=1.3):
    """The darker space behind a door: floor, back wall, side walls, top (quads with colour)."""
    out_dir = -inward[:2]
    p0, p1 = a + d * (off - 0.4), a + d * (off + dw + 0.4)
    q0, q1 = p0 + out_dir * depth, p1 + out_dir * depth
    top = dh + 0.3
    fl, wl = (0.22, 0.2, 0.18), (0.32, 0.31, 0.3)
    return [
        ([[*p0, 0], [*p1, 0], [*q1, 0], [*q0, 0]], np.array([0, 0, 1.0]), fl),
        ([[*q0, 0], [*q1, 0], [*q1, top], [*q0, top]], np.array([*inward[:2], 0.0]), wl),
        ([[*p0, 0], [*q0, 0], [*q0, top], [*p0, top]], np.array([*d, 0.0]), wl),
        ([[*p1, 0], [*p1, top], [*q1, top], [*q1, 0]], np.array([*(-d), 0.0]), wl),
        ([[*p0, top], [*q0, top], [*q1, top], [*p1, top]], np.array([0, 0, -1.0]), wl),
    ]
