"""Simple procedural furniture meshes.

Every mesh is in the object frame: origin at the centre of the base, z up,
front facing +y, width along x, and its axis-aligned bounding box is exactly
``[-w/2, w/2] x [-d/2, d/2] x [0, h]`` for ``size_m = (w, d, h)``. Parts carry
face colours (shades of the object's colour), so a render without a material
override shows the parts apart.

>>> m = furniture_mesh("chair", (0.45, 0.5, 0.9))
>>> np.round(m.bounds, 6).tolist()
[[-0.225, -0.25, 0.0], [0.225, 0.25, 0.9]]
"""

from __future__ import annotations

import zlib

from pathlib import Path

import numpy as np
import trimesh

from pipeline.errors import RenderError

__all__ = ["furniture_mesh", "fit_to_size", "load_user_mesh", "MeshError", "MeshLoadError", "KNOWN_CLASSES",
           "SMALL_OBJECT_CLASSES", "DEFAULT_COLORS", "bookshelf_shelf_tops_m", "bookshelf_shelf_spec"]

DEFAULT_COLORS = {
    "sofa": (0.45, 0.5, 0.58),
    "armchair": (0.6, 0.42, 0.3),
    "chair": (0.55, 0.38, 0.24),
    "table": (0.6, 0.45, 0.3),
    "dining_table": (0.55, 0.4, 0.26),
    "coffee_table": (0.4, 0.3, 0.22),
    "desk": (0.7, 0.62, 0.5),
    "bed": (0.85, 0.84, 0.8),
    "bookshelf": (0.5, 0.36, 0.24),
    "tv_stand": (0.25, 0.25, 0.27),
    "plant": (0.25, 0.5, 0.25),
    "floor_lamp": (0.2, 0.2, 0.2),
    "rug": (0.6, 0.3, 0.28),
    "single_bed": (0.85, 0.84, 0.8),
    "side_table": (0.5, 0.37, 0.25),
    "wardrobe": (0.85, 0.82, 0.76),
    "nightstand": (0.55, 0.4, 0.28),
    "dresser": (0.62, 0.48, 0.34),
    "bench": (0.5, 0.36, 0.24),
    "office_chair": (0.2, 0.22, 0.25),
    "sideboard": (0.45, 0.33, 0.24),
    "ottoman": (0.55, 0.45, 0.4),
    "console_table": (0.42, 0.3, 0.2),
}
SMALL_OBJECT_COLORS = {
    "book": (0.55, 0.15, 0.12),
    "plate": (0.95, 0.95, 0.93),
    "cup": (0.92, 0.92, 0.9),
    "mug": (0.2, 0.35, 0.55),
    "lamp": (0.96, 0.93, 0.84),
    "table_lamp": (0.96, 0.93, 0.84),
    "small_plant": (0.31, 0.49, 0.23),
    "vase": (0.35, 0.5, 0.6),
    "laptop": (0.62, 0.63, 0.66),
    "monitor": (0.08, 0.08, 0.09),
    "cushion": (0.75, 0.55, 0.3),
    "carafe": (0.8, 0.88, 0.9),
    "fork": (0.78, 0.78, 0.8),
    "knife": (0.78, 0.78, 0.8),
}
DEFAULT_COLORS.update(SMALL_OBJECT_COLORS)
KNOWN_CLASSES = tuple(DEFAULT_COLORS)
SMALL_OBJECT_CLASSES = tuple(SMALL_OBJECT_COLORS)


class MeshError(ValueError):
    """A furniture size or colour that cannot make a mesh."""


class MeshLoadError(RenderError):
    """A user mesh file that cannot be read, is empty, or has bad axes; the message names the file."""


AXES = {"+x": (1, 0, 0), "-x": (-1, 0, 0), "+y": (0, 1, 0), "-y": (0, -1, 0), "+z": (0, 0, 1), "-z": (0, 0, -1)}
"""Axis names for :func:`load_user_mesh`'s ``front_axis`` and ``up_axis``."""

MESH_SUFFIXES = (".glb", ".gltf", ".obj", ".ply", ".stl", ".off")


def _shade(rgb, k):
    return tuple(float(np.clip(c * k, 0, 1)) for c in rgb)


def _box(x0, x1, y0, y1, z0, z1, rgb):
    m = trimesh.creation.box(extents=(x1 - x0, y1 - y0, z1 - z0))
    m.apply_translation(((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2))
    m.visual.face_colors = np.array([*(np.asarray(rgb) * 255), 255]).astype(np.uint8)
    return m


def _cyl(cx, cy, r, z0, z1, rgb, sections=20, r_top=None):
    if r_top is None:
        m = trimesh.creation.cylinder(radius=r, height=z1 - z0, sections=sections)
    else:  # frustum: scale the top ring of a cylinder
        m = trimesh.creation.cylinder(radius=r, height=z1 - z0, sections=sections)
        v = m.vertices.copy()
        top = v[:, 2] > 0
        v[top, :2] *= r_top / r
        m.vertices = v
    m.apply_translation((cx, cy, (z0 + z1) / 2))
    m.visual.face_colors = np.array([*(np.asarray(rgb) * 255), 255]).astype(np.uint8)
    return m


def _legs(w, d, z0, z1, t, inset, rgb):
    xs = (-w / 2 + inset, w / 2 - inset - t)
    ys = (-d / 2 + inset, d / 2 - inset - t)
    return [_box(x, x + t, y, y + t, z0, z1, rgb) for x in xs for y in ys]


def _sofa(w, d, h, c, arm_frac=0.12):
    arm = min(arm_frac * w, 0.25 * w)
    seat_h = 0.45 * h
    back_d = min(0.22 * d, 0.25)
    parts = [
        _box(-w / 2, w / 2, -d / 2, d / 2, 0.06 * h, seat_h * 0.75, _shade(c, 0.85)),  # base
        _box(-w / 2, w / 2, -d / 2, -d / 2 + back_d, 0.06 * h, h, c),  # back at -y
        _box(-w / 2, -w / 2 + arm, -d / 2, d / 2, 0.06 * h, 0.68 * h, _shade(c, 0.92)),
        _box(w / 2 - arm, w / 2, -d / 2, d / 2, 0.06 * h, 0.68 * h, _shade(c, 0.92)),
    ]
    inner = w - 2 * arm
    n = max(1, int(round(inner / 0.65)))
    gap = 0.01 * w
    cw = (inner - (n + 1) * gap) / n
    for i in range(n):  # seat cushions
        x0 = -w / 2 + arm + gap + i * (cw + gap)
        parts.append(_box(x0, x0 + cw, -d / 2 + back_d, d / 2 - 0.02 * d, seat_h * 0.75, seat_h, _shade(c, 1.1)))
    foot = min(0.03, 0.2 * arm)
    parts += _legs(w, d, 0, 0.06 * h, foot, 0.02 * w, (0.15, 0.12, 0.1))
    return parts


def _chair(w, d, h, c):
    seat_z = 0.47 * h
    t = max(0.02, 0.07 * min(w, d))
    seat_t = min(0.05, 0.06 * h)
    parts = _legs(w, d, 0, seat_z - seat_t, t, 0.0, _shade(c, 0.8))
    parts.append(_box(-w / 2, w / 2, -d / 2, d / 2, seat_z - seat_t, seat_z, c))
    back_t = min(0.05, 0.1 * d)
    parts.append(_box(-w / 2, -w / 2 + t, -d / 2, -d / 2 + back_t, seat_z, h, _shade(c, 0.8)))  # back posts
    parts.append(_box(w / 2 - t, w / 2, -d / 2, -d / 2 + back_t, seat_z, h, _shade(c, 0.8)))
    parts.append(_box(-w / 2 + t, w / 2 - t, -d / 2, -d / 2 + back_t, seat_z + 0.45 * (h - seat_z), h, c))
    return parts


def _table(w, d, h, c, desk=False):
    top_t = min(0.045, 0.08 * h)
    t = max(0.03, 0.05 * min(w, d))
    t = min(t, 0.1)
    parts = [_box(-w / 2, w / 2, -d / 2, d / 2, h - top_t, h, c)]
    if desk:  # drawer cabinet on the right, legs on the left
        cab = min(0.4 * w, 0.45)
        parts.append(_box(w / 2 - cab, w / 2, -d / 2, d / 2 - 0.005, 0, h - top_t, _shade(c, 0.85)))
        for k in range(3):  # drawer fronts
            z0 = (h - top_t) * (0.04 + 0.32 * k)
            parts.append(_box(w / 2 - cab + 0.02, w / 2 - 0.02, d / 2 - 0.005, d / 2, z0, z0 + (h - top_t) * 0.28, c))
        parts += [_box(-w / 2, -w / 2 + t, y, y + t, 0, h - top_t, _shade(c, 0.7)) for y in (-d / 2, d / 2 - t)]
    else:
        parts += _legs(w, d, 0, h - top_t, t, 0.03 * min(w, d), _shade(c, 0.7))
    return parts


def _bed(w, d, h, c):
    frame_h = 0.3 * h
    matt_h = 0.55 * h
    head_d = min(0.08, 0.05 * d)
    wood = (0.45, 0.32, 0.22)
    parts = [
        _box(-w / 2, w / 2, -d / 2, d / 2, 0, frame_h, wood),
        _box(-w / 2 + 0.02 * w, w / 2 - 0.02 * w, -d / 2 + head_d, d / 2 - 0.01 * d, frame_h, matt_h, c),
        _box(-w / 2, w / 2, -d / 2, -d / 2 + head_d, 0, h, _shade(wood, 0.9)),  # headboard at -y
        _box(-w / 2 + 0.02 * w, w / 2 - 0.02 * w, -d / 2 + head_d + 0.28 * d, d / 2 - 0.005 * d,
             matt_h, matt_h + 0.04 * h, _shade((0.55, 0.6, 0.7), 1.0)),  # duvet
    ]
    n = 2 if w > 1.1 else 1
    pw = (w * 0.9 - (n - 1) * 0.05 * w) / n
    for i in range(n):
        x0 = -w * 0.45 + i * (pw + 0.05 * w)
        parts.append(_box(x0, x0 + pw, -d / 2 + head_d + 0.03 * d, -d / 2 + head_d + 0.22 * d,
                          matt_h, matt_h + 0.12 * h, (0.97, 0.97, 0.95)))
    return parts


_SHELF_DEFAULT = {"count": 5, "bottom_m": 0.08, "board_m": 0.02}
_SHELF_CACHE: dict = {}


def bookshelf_shelf_spec() -> dict:
    """The bookshelf's shelves as the CAPS semantics define them (``pipeline/semantics.yaml``).

    Returns ``{"count", "bottom_m", "board_m"}``; shelf ``i`` (0 lowest) has
    its top at ``bottom_m + i * (h - bottom_m) / count`` and the object's top
    board is at ``h``: the heights where CAPS puts books.
    """
    if not _SHELF_CACHE:
        spec = dict(_SHELF_DEFAULT)
        try:
            from pipeline.semantics_io import load_semantics_db

            for sp in load_semantics_db().info("bookshelf").surfaces:
                if sp.kind == "shelves":
                    spec = {"count": int(sp.count), "bottom_m": float(sp.bottom_m), "board_m": float(sp.board_m)}
        except Exception:  # the mesh still works with the shipped defaults
            pass
        _SHELF_CACHE.update(spec)
    return dict(_SHELF_CACHE)


def bookshelf_shelf_tops_m(h: float) -> np.ndarray:
    """Heights of the shelf tops of a bookshelf of height ``h`` (lowest first, the top board last).

    >>> bookshelf_shelf_tops_m(1.8).round(3).tolist()
    [0.08, 0.424, 0.768, 1.112, 1.456, 1.8]
    """
    sp = bookshelf_shelf_spec()
    pitch = (h - sp["bottom_m"]) / sp["count"]
    return np.array([sp["bottom_m"] + i * pitch for i in range(sp["count"])] + [h])


def _bookshelf(w, d, h, c, rng, books=False):
    t = min(0.025, 0.1 * w)
    sp = bookshelf_shelf_spec()
    board = min(sp["board_m"], 0.3 * sp["bottom_m"]) if sp["bottom_m"] > 0 else sp["board_m"]
    parts = [
        _box(-w / 2, -w / 2 + t, -d / 2, d / 2, 0, h, c),
        _box(w / 2 - t, w / 2, -d / 2, d / 2, 0, h, c),
        _box(-w / 2 + t, w / 2 - t, -d / 2, -d / 2 + 0.01, 0, h, _shade(c, 0.6)),  # back panel at -y
    ]
    tops = bookshelf_shelf_tops_m(h)
    if tops[0] - board > 0.01:  # plinth under the lowest shelf
        parts.append(_box(-w / 2 + t, w / 2 - t, d / 2 - 0.02, d / 2 - 0.005, 0, tops[0] - board, _shade(c, 0.8)))
    book_cols = [(0.6, 0.15, 0.12), (0.15, 0.25, 0.5), (0.2, 0.45, 0.25), (0.85, 0.75, 0.4), (0.3, 0.3, 0.3)]
    # the boards go first: parts are separated by index (see _separate), so they keep their heights best
    parts[:0] = [_box(-w / 2 + t, w / 2 - t, -d / 2 + 0.01, d / 2, z - board, z, _shade(c, 1.08)) for z in tops]
    for k, z in enumerate(tops):
        if books and k < len(tops) - 1:
            x = -w / 2 + t + 0.01
            room = tops[k + 1] - board - z
            while x < w / 2 - t - 0.06:
                bw = rng.uniform(0.02, 0.05)
                bh = room * rng.uniform(0.55, 0.85)
                if rng.random() < 0.85:
                    parts.append(_box(x, min(x + bw, w / 2 - t), -d / 2 + 0.02, -d / 2 + 0.02 + 0.8 * (d - 0.03),
                                      z, z + bh, book_cols[int(rng.integers(len(book_cols)))]))
                x += bw + 0.002
    return parts


def _tv_stand(w, d, h, c):
    cab_h = 0.42 * h
    screen_w = 0.85 * w
    parts = [
        _box(-w / 2, w / 2, -d / 2, d / 2 - 0.005, 0.02 * h, cab_h, c),
        _box(-w / 2 + 0.02, w / 2 - 0.02, d / 2 - 0.005, d / 2, cab_h * 0.15, cab_h * 0.9, _shade(c, 1.3)),  # doors
        _box(-0.08 * w, 0.08 * w, -0.2 * d, 0.1 * d, cab_h, cab_h + 0.03 * h, (0.1, 0.1, 0.1)),  # stand
        _box(-0.02 * w, 0.02 * w, -0.1 * d, 0.0, cab_h, cab_h + 0.12 * h, (0.1, 0.1, 0.1)),  # neck
        _box(-screen_w / 2, screen_w / 2, -0.08 * d, 0.02 * d, cab_h + 0.1 * h, h, (0.05, 0.05, 0.06)),
    ]
    parts += _legs(w, d, 0, 0.02 * h, min(0.04, 0.1 * d), 0.01, (0.1, 0.1, 0.1))
    return parts


def _plant(w, d, h, c):
    r = 0.3 * min(w, d)
    pot_h = 0.28 * h
    parts = [_cyl(0, 0, r, 0, pot_h, (0.6, 0.35, 0.25), r_top=r * 1.15)]
    fol = trimesh.creation.icosphere(subdivisions=2)
    v = fol.vertices
    rng = np.random.default_rng(0)
    v = v * (1 + 0.12 * rng.uniform(-1, 1, (len(v), 1)))
    v = (v - v.min(0)) / (v.max(0) - v.min(0))
    fol.vertices = v * [w, d, h - 0.8 * pot_h] + [-w / 2, -d / 2, 0.8 * pot_h]
    fol.visual.face_colors = np.array([*(np.asarray(c) * 255), 255]).astype(np.uint8)
    return parts + [fol]


def _floor_lamp(w, d, h, c):
    r = 0.5 * min(w, d)
    parts = [
        _cyl(0, 0, 0.7 * r, 0, 0.02 * h, (0.15, 0.15, 0.15)),
        _cyl(0, 0, max(0.01, 0.05 * r), 0.02 * h, 0.8 * h, (0.2, 0.2, 0.2), sections=10),
        _cyl(0, 0, r, 0.72 * h, h, (0.95, 0.92, 0.82), r_top=0.7 * r),  # shade
    ]
    del c
    return parts


def _cabinet(w, d, h, c, *, rows=1, cols=2, leg_h_frac=0.06, handle=True, drawers=False):
    """A carcass on short legs with door or drawer fronts (and handles) on its +y face."""
    leg_h = leg_h_frac * h
    gap = 0.006
    parts = [_box(-w / 2, w / 2, -d / 2, d / 2 - 0.015, leg_h, h, _shade(c, 0.9))]
    parts.append(_box(-w / 2, w / 2, -d / 2, d / 2 - 0.015, h - 0.025, h, c))  # top
    fw = (w - (cols + 1) * gap) / cols
    fh = (h - leg_h - 0.03 - (rows + 1) * gap) / rows
    for i in range(cols):
        for j in range(rows):
            x0 = -w / 2 + gap + i * (fw + gap)
            z0 = leg_h + gap + j * (fh + gap)
            parts.append(_box(x0, x0 + fw, d / 2 - 0.015, d / 2 - 0.003, z0, z0 + fh, _shade(c, 1.05)))
            if handle:
                hw = min(0.12, 0.3 * fw)
                if drawers:
                    hx, hz = x0 + fw / 2, z0 + 0.6 * fh
                    parts.append(_box(hx - hw / 2, hx + hw / 2, d / 2 - 0.003, d / 2, hz - 0.008, hz + 0.008, (0.75, 0.75, 0.72)))
                else:  # vertical handle beside the door's inner edge
                    hx = x0 + fw - 0.04 if i % 2 == 0 else x0 + 0.04
                    hz = z0 + 0.5 * fh
                    hl = min(0.2, 0.3 * fh)
                    parts.append(_box(hx - 0.008, hx + 0.008, d / 2 - 0.003, d / 2, hz - hl / 2, hz + hl / 2, (0.75, 0.75, 0.72)))
    parts += _legs(w, d, 0, leg_h, min(0.04, 0.08 * min(w, d)), 0.02, (0.15, 0.13, 0.12))
    return parts


def _console(w, d, h, c):
    """A narrow table: top, four slim legs and a low shelf."""
    top_t = min(0.03, 0.06 * h)
    t = min(0.035, 0.12 * d)
    parts = [_box(-w / 2, w / 2, -d / 2, d / 2, h - top_t, h, c)]
    parts += _legs(w, d, 0, h - top_t, t, 0.0, _shade(c, 0.7))
    parts.append(_box(-w / 2 + t, w / 2 - t, -d / 2 + t, d / 2 - t, 0.15 * h, 0.15 * h + 0.02, _shade(c, 0.9)))
    parts.append(_box(-w / 2 + t, w / 2 - t, d / 2 - t, d / 2 - 0.005, h - top_t - 0.08, h - top_t, _shade(c, 0.85)))  # apron
    return parts


def _bench(w, d, h, c):
    seat_t = min(0.05, 0.1 * h)
    t = min(0.05, 0.15 * d)
    parts = [_box(-w / 2, w / 2, -d / 2, d / 2, h - seat_t, h, c)]
    for x in (-w / 2 + 0.03, w / 2 - 0.03 - t):  # two slab ends
        parts.append(_box(x, x + t, -d / 2 + 0.02, d / 2 - 0.02, 0, h - seat_t, _shade(c, 0.75)))
    parts.append(_box(-w / 2 + 0.03, w / 2 - 0.03, -0.02, 0.02, 0.2 * h, 0.2 * h + 0.03, _shade(c, 0.75)))  # stretcher
    return parts


def _office_chair(w, d, h, c):
    """Five-star base on castors, gas column, seat and a tilted back at -y."""
    dark = (0.12, 0.12, 0.13)
    r = 0.5 * min(w, d)
    parts = []
    for k in range(5):
        a = 2 * np.pi * k / 5 + np.pi / 2
        arm = trimesh.creation.box(extents=(r, 0.04, 0.035))
        arm.apply_translation((r / 2, 0, 0.06))
        arm.apply_transform(trimesh.transformations.rotation_matrix(a, (0, 0, 1)))
        arm.visual.face_colors = np.array([*(np.asarray(dark) * 255), 255]).astype(np.uint8)
        parts.append(arm)
        cx, cy = 0.95 * r * np.cos(a), 0.95 * r * np.sin(a)
        parts.append(_cyl(cx, cy, 0.025, 0, 0.045, dark, sections=10))  # castor
    seat_z = 0.5 * h
    parts.append(_cyl(0, 0, 0.025, 0.06, seat_z - 0.06, (0.55, 0.55, 0.58), sections=12))  # gas column
    parts.append(_box(-0.45 * w, 0.45 * w, -0.42 * d, 0.45 * d, seat_z - 0.08, seat_z, c))  # seat
    parts.append(_box(-0.05, 0.05, -0.5 * d, -0.4 * d, seat_z - 0.06, seat_z + 0.1, dark))  # back support
    back = _box(-0.42 * w, 0.42 * w, -0.06, 0.0, 0.0, h - seat_z - 0.08, c)
    back.apply_transform(trimesh.transformations.rotation_matrix(np.radians(-10), (1, 0, 0)))
    back.apply_translation((0, -0.42 * d, seat_z + 0.08))
    parts.append(back)
    for sx in (-1, 1):  # arm rests
        x = sx * 0.47 * w
        parts.append(_box(x - 0.02, x + 0.02, -0.1 * d, 0.0, seat_z, seat_z + 0.2, dark))
        parts.append(_box(x - 0.03, x + 0.03, -0.3 * d, 0.2 * d, seat_z + 0.2, seat_z + 0.23, dark))
    return parts


def _ottoman(w, d, h, c):
    foot = min(0.05, 0.15 * h)
    parts = [_box(-w / 2, w / 2, -d / 2, d / 2, foot, h - 0.06 * h, c),
             _box(-0.48 * w, 0.48 * w, -0.48 * d, 0.48 * d, h - 0.06 * h, h, _shade(c, 1.1))]
    parts += _legs(w, d, 0, foot, 0.035, 0.04, (0.2, 0.15, 0.1))
    return parts


def _rug(w, d, h, c):
    b = min(0.08, 0.06 * min(w, d))
    inner = _shade(c, 1.15)
    return [
        _box(-w / 2 + b, w / 2 - b, -d / 2 + b, d / 2 - b, 0, h, inner),
        _box(-w / 2, w / 2, -d / 2, -d / 2 + b, 0, h, c), _box(-w / 2, w / 2, d / 2 - b, d / 2, 0, h, c),
        _box(-w / 2, -w / 2 + b, -d / 2 + b, d / 2 - b, 0, h, c), _box(w / 2 - b, w / 2, -d / 2 + b, d / 2 - b, 0, h, c),
    ]


def _lathe(profile_rz, rgb, sections=24):
    """A solid of revolution about z from a (radius, z) profile (bottom to top)."""
    pr = np.asarray(profile_rz, float)
    pr = np.vstack([[0.0, pr[0, 1]], pr, [0.0, pr[-1, 1]]])  # close the bottom and the top
    m = trimesh.creation.revolve(pr, sections=sections)
    m.visual.face_colors = np.array([*(np.asarray(rgb) * 255), 255]).astype(np.uint8)
    return m


def _book(w, d, h, c):
    cover = 0.004
    return [_box(-w / 2, w / 2, -d / 2, d / 2, 0, cover, c), _box(-w / 2, w / 2, -d / 2, d / 2, h - cover, h, c),
            _box(-w / 2, -w / 2 + 0.006, -d / 2, d / 2, 0, h, _shade(c, 0.8)),  # spine at -x
            _box(-w / 2 + 0.006, w / 2 - 0.003, -d / 2 + 0.003, d / 2 - 0.003, cover, h - cover, (0.95, 0.93, 0.86))]


def _plate(w, d, h, c):
    return [_lathe([(0.35, 0), (0.38, 0.3 * h), (0.42, 0.35 * h), (0.5, h), (0.47, h), (0.4, 0.55 * h), (0.0, 0.55 * h)], c)]


def _cup(w, d, h, c, handle=False):
    body_w = 0.78 if handle else 1.0
    parts = [_lathe([(0.36, 0), (0.42, 0.05), (0.5, h / h), (0.45, 1.0), (0.42, 0.12)], c)]
    v = parts[0].vertices
    parts[0].vertices = v * [body_w * w, body_w * d if not handle else d, h]
    if handle:
        parts[0].vertices[:, 0] -= 0.5 * (1 - body_w) * w
        x0 = 0.5 * w - 0.5 * (1 - body_w) * w - 0.01
        parts += [_box(x0, 0.5 * w, -0.01, 0.01, 0.25 * h, 0.33 * h, c), _box(x0, 0.5 * w, -0.01, 0.01, 0.72 * h, 0.8 * h, c),
                  _box(0.5 * w - 0.018, 0.5 * w, -0.01, 0.01, 0.25 * h, 0.8 * h, c)]
    return parts


def _vase(w, d, h, c):
    return [_lathe([(0.3, 0), (0.45, 0.25), (0.5, 0.45), (0.3, 0.75), (0.2, 0.88), (0.26, 1.0), (0.2, 1.0)], c)]


def _carafe(w, d, h, c):
    glass = tuple(min(1.0, 0.6 + 0.4 * v) for v in c)
    return [_lathe([(0.45, 0), (0.5, 0.1), (0.5, 0.5), (0.22, 0.72), (0.18, 0.92), (0.24, 1.0), (0.17, 1.0)], glass)]


def _table_lamp(w, d, h, c):
    return [_cyl(0, 0, 0.3 * min(w, d), 0, 0.05 * h, (0.2, 0.2, 0.2)),
            _cyl(0, 0, 0.04 * min(w, d), 0.05 * h, 0.62 * h, (0.7, 0.6, 0.35), sections=10),
            _cyl(0, 0, 0.5 * min(w, d), 0.55 * h, h, (0.96, 0.93, 0.84), r_top=0.32 * min(w, d))]


def _laptop(w, d, h, c):
    return [_box(-w / 2, w / 2, -d / 2, d / 2, 0, 0.55 * h, _shade(c, 0.9)),
            _box(-w / 2, w / 2, -d / 2, d / 2, 0.55 * h, h, c),
            _box(-0.06, 0.06, -0.02, d / 2 - 0.01, 0.55 * h, 0.55 * h + 0.0005, (0.5, 0.5, 0.52))]


def _monitor(w, d, h, c):
    dark = (0.08, 0.08, 0.09)
    return [_box(-0.25 * w, 0.25 * w, -d / 2, d / 2, 0, 0.03 * h, dark),
            _box(-0.04 * w, 0.04 * w, -0.3 * d, -0.1 * d, 0.03 * h, 0.45 * h, dark),
            _box(-w / 2, w / 2, -0.1 * d, 0.1 * d, 0.3 * h, h, dark),
            _box(-0.485 * w, 0.485 * w, 0.1 * d, 0.12 * d, 0.32 * h, 0.98 * h, (0.02, 0.03, 0.05))]  # screen glass


def _cushion(w, d, h, c):
    m = trimesh.creation.icosphere(subdivisions=3)
    v = m.vertices
    v = np.sign(v) * np.abs(v) ** 0.5  # a superellipsoid: boxy cushion with round edges
    m.vertices = (v + [0, 0, 1]) / 2 * [1, 1, 1] - [0.5, 0.5, 0]
    m.visual.face_colors = np.array([*(np.asarray(c) * 255), 255]).astype(np.uint8)
    return [m]


def _cutlery(w, d, h, c, knife=False):
    steel = (0.78, 0.78, 0.8)
    head = 0.4 * d
    if knife:
        return [_box(-w / 2, w / 2, -d / 2, -d / 2 + 0.45 * d, 0, h, (0.15, 0.12, 0.1)),
                _box(-0.35 * w, w / 2, -d / 2 + 0.45 * d, d / 2, 0, 0.4 * h, steel)]
    parts = [_box(-0.25 * w, 0.25 * w, -d / 2, d / 2 - head, 0, 0.5 * h, steel),
             _box(-w / 2, w / 2, d / 2 - head, d / 2 - 0.6 * head, 0, 0.5 * h, steel)]
    for k in range(4):  # tines
        x0 = -w / 2 + k * w / 3.5
        parts.append(_box(x0, x0 + w / 7, d / 2 - 0.6 * head, d / 2, 0.3 * h, h, steel))
    return parts


def load_user_mesh(path, size_m, *, front_axis: str | None = None, up_axis: str | None = None,
                   color_rgb=None) -> trimesh.Trimesh:
    """Read a user mesh (glTF/GLB, OBJ, PLY, STL, OFF through trimesh), turn it to the object frame and fit it to ``size_m``.

    Parameters
    ----------
    path : path
        The mesh file.
    size_m : (float, float, float)
        ``(width, depth, height)`` the mesh's bounding box is scaled to (per axis).
    front_axis, up_axis : str or None
        Which of the file's axes (``"+x"``, ``"-x"``, ``"+y"``, ``"-y"``,
        ``"+z"``, ``"-z"``) is the object's front and its up. Defaults:
        glTF's own convention for ``.glb``/``.gltf`` (up ``+y``, front
        ``+z``), else up ``+z``, front ``+y`` (the object frame).
    color_rgb : (float, float, float) or None
        Paint the whole mesh this colour; None keeps the file's colours.

    Returns
    -------
    trimesh.Trimesh
        Object frame (origin at base centre, z up, front +y), bounds exactly
        ``[-w/2, -d/2, 0]`` to ``[w/2, d/2, h]``.

    Raises
    ------
    MeshLoadError
        When the file is missing, cannot be parsed, holds no triangles, or
        the axes are unknown or not perpendicular.
    MeshError
        When ``size_m`` is not 3 positive numbers.
    """
    p = Path(path)
    s = np.asarray(size_m, dtype=np.float64)
    if s.shape != (3,) or not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise MeshError(f"`size_m` must be 3 positive numbers (width, depth, height) in metres, got {size_m}")
    gltf = p.suffix.lower() in (".glb", ".gltf")
    front = front_axis or ("+z" if gltf else "+y")
    up = up_axis or ("+y" if gltf else "+z")
    for name, a in (("front_axis", front), ("up_axis", up)):
        if a not in AXES:
            raise MeshLoadError(f"{p}: `{name}` must be one of {list(AXES)}, got {a!r}")
    f, u = np.array(AXES[front], float), np.array(AXES[up], float)
    if abs(f @ u) > 0:
        raise MeshLoadError(f"{p}: front axis {front} and up axis {up} must be perpendicular; fix the mesh's axes")
    if not p.is_file():
        raise MeshLoadError(f"{p}: mesh file not found; check the `mesh` path in the furniture list")
    try:
        m = trimesh.load(str(p), force="mesh")
    except Exception as e:
        raise MeshLoadError(f"{p}: cannot read the mesh ({type(e).__name__}: {e}); export it again as GLB, OBJ or PLY") from e
    if not isinstance(m, trimesh.Trimesh) or len(m.faces) == 0:
        raise MeshLoadError(f"{p}: the file holds no triangles; export the mesh (not only points or lines)")
    R = np.eye(4)
    R[:3, :3] = np.stack([np.cross(f, u), f, u])  # rows: object x, y (front), z (up) in file axes
    m = m.copy()
    m.apply_transform(R)
    if color_rgb is not None:
        c = np.clip(np.asarray(color_rgb, float) / (255.0 if max(color_rgb) > 1 else 1.0), 0, 1)
        m.visual = trimesh.visual.ColorVisuals(m, face_colors=np.array([*(c * 255), 255]).astype(np.uint8))
    return _fit([m], s)


def turned_furniture_mesh(cls: str, size_m, color_rgb=None, *, front_axis: str | None = None,
                          up_axis: str | None = None) -> trimesh.Trimesh:
    """The procedural mesh of ``cls`` turned so that its own ``front_axis`` faces the object's front and ``up_axis`` points up.

    The mesh is modelled in its own axes (front +y, up +z) at the size those
    axes give it, then turned: a book standing on a shelf, spine (-x) out and
    head (+y) up, is ``front_axis="-x", up_axis="+y"`` with ``size_m`` its
    standing size.

    Parameters
    ----------
    cls, color_rgb
        As for :func:`furniture_mesh`.
    size_m : (float, float, float)
        ``(width, depth, height)`` of the turned object, metres.
    front_axis, up_axis : str or None
        One of :data:`AXES` each, perpendicular (None: ``"+y"`` and ``"+z"``, not turned).

    Returns
    -------
    trimesh.Trimesh
        Object frame, bounds exactly ``[-w/2, -d/2, 0]`` to ``[w/2, d/2, h]``.

    Raises
    ------
    MeshError
        When an axis is unknown, the two are parallel, or a size is not positive.

    >>> turned_furniture_mesh("book", (0.035, 0.15, 0.22), front_axis="-x", up_axis="+y").extents.round(3).tolist()
    [0.035, 0.15, 0.22]
    """
    front, up = front_axis or "+y", up_axis or "+z"
    for name, a in (("front_axis", front), ("up_axis", up)):
        if a not in AXES:
            raise MeshError(f"`{name}` must be one of {list(AXES)}, got {a!r}")
    f, u = np.array(AXES[front], float), np.array(AXES[up], float)
    if abs(f @ u) > 0:
        raise MeshError(f"`front_axis` {front} and `up_axis` {up} are parallel; the front must be perpendicular to the up")
    s = np.asarray(size_m, dtype=np.float64)
    if s.shape != (3,) or not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise MeshError(f"`size_m` must be 3 positive numbers (width, depth, height) in metres, got {size_m}")
    R = np.eye(4)
    R[:3, :3] = np.stack([np.cross(f, u), f, u])  # rows: the object's x, y (front), z (up) in the mesh's own axes
    m = furniture_mesh(cls, np.abs(R[:3, :3]).T @ s, color_rgb)  # modelled at its own size
    m.apply_transform(R)
    return _fit([m], s)


def fit_to_size(mesh: trimesh.Trimesh, size_m) -> trimesh.Trimesh:
    """A copy of ``mesh`` scaled per axis and moved so its bounds are exactly ``[-w/2, -d/2, 0]`` to ``[w/2, d/2, h]``.

    >>> fit_to_size(trimesh.creation.box((2, 2, 2)), (1, 0.5, 0.2)).bounds.tolist()
    [[-0.5, -0.25, 0.0], [0.5, 0.25, 0.2]]
    """
    return _fit([mesh.copy()], size_m)


PART_SEPARATION = 1e-4
"""Part ``k`` of a procedural mesh shrinks by ``(1 + k % 16)`` times this times the object's largest extent on every
side, so touching parts never share a coplanar face (coplanar faces of two colours z-fight: blotchy
semi-transparent rectangles in a render)."""


def _separate(parts):
    """Shrink each part as :data:`PART_SEPARATION` says, in place (the builders' parts are new meshes every call;
    a copy per part cost more than building them: trimesh converts the face colours on every copy)."""
    parts = [p for p in parts if len(p.faces)]
    if not parts:
        return parts
    lo_all = np.min([p.bounds[0] for p in parts], axis=0)
    hi_all = np.max([p.bounds[1] for p in parts], axis=0)
    unit = PART_SEPARATION * float(np.max(hi_all - lo_all))
    out = []
    for k, p in enumerate(parts):
        lo, hi = p.bounds
        ext = hi - lo
        e = np.minimum(unit * (1 + k % 16), 0.1 * ext)
        scale = np.where(ext > 0, (ext - 2 * e) / np.where(ext > 0, ext, 1.0), 1.0)
        c = (lo + hi) / 2
        p.vertices = (p.vertices - c) * scale + c
        out.append(p)
    return out


def _fit(parts, size_m) -> trimesh.Trimesh:
    if len(parts) > 1:
        parts = _separate(parts)
    m = trimesh.util.concatenate(parts) if len(parts) > 1 else parts[0]
    lo, hi = m.bounds
    w, d, h = size_m
    target_lo = np.array([-w / 2, -d / 2, 0.0])
    ext = np.where(hi - lo > 0, hi - lo, 1.0)
    m.vertices = (m.vertices - lo) / ext * [w, d, h] + target_lo
    return m


def furniture_mesh(cls: str, size_m, color_rgb=None) -> trimesh.Trimesh:
    """A simple recognisable mesh of furniture class ``cls``, fitted to ``size_m``.

    Parameters
    ----------
    cls : str
        Furniture class: one of :data:`KNOWN_CLASSES` gives a shaped mesh
        (``sofa``: seat, arms, back at -y; ``chair``: legs, seat, back;
        tables and ``desk``: top and legs; ``bed``: frame, mattress, pillows
        and headboard at -y; ``bookshelf``: sides, back, shelves and books;
        ``tv_stand``: cabinet and screen; ``plant``: pot and foliage;
        ``floor_lamp``: base, pole, shade; ``rug``: thin slab); any other
        class gives a box.
    size_m : (float, float, float)
        ``(width, depth, height)``, metres, all positive.
    color_rgb : (float, float, float) or None
        Main colour in [0, 1] (values above 1 are read as 0..255); the
        class default when None.

    Returns
    -------
    trimesh.Trimesh
        Object frame (origin at base centre, z up, front +y), face colours set,
        bounds exactly ``[-w/2, -d/2, 0]`` to ``[w/2, d/2, h]``.

    Raises
    ------
    MeshError
        When a size is not positive or the colour is not 3 numbers.
    """
    s = np.asarray(size_m, dtype=np.float64)
    if s.shape != (3,) or not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise MeshError(f"`size_m` must be 3 positive numbers (width, depth, height) in metres, got {size_m}")
    w, d, h = (float(v) for v in s)
    if color_rgb is None:
        c = DEFAULT_COLORS.get(cls, (0.6, 0.6, 0.6))
    else:
        cc = np.asarray(color_rgb, dtype=np.float64)
        if cc.shape != (3,) or not np.all(np.isfinite(cc)) or np.any(cc < 0):
            raise MeshError(f"`color_rgb` must be 3 numbers in [0, 1] (or 0..255), got {color_rgb}")
        if cc.max() > 1.0:
            cc = cc / 255.0
        c = tuple(float(v) for v in np.clip(cc, 0, 1))
    rng = np.random.default_rng(zlib.crc32(f"{cls}:{w:.3f}:{d:.3f}:{h:.3f}".encode()))
    builders = {
        "sofa": lambda: _sofa(w, d, h, c),
        "armchair": lambda: _sofa(w, d, h, c, arm_frac=0.2),
        "chair": lambda: _chair(w, d, h, c),
        "table": lambda: _table(w, d, h, c),
        "dining_table": lambda: _table(w, d, h, c),
        "coffee_table": lambda: _table(w, d, h, c),
        "side_table": lambda: _table(w, d, h, c),
        "console_table": lambda: _console(w, d, h, c),
        "desk": lambda: _table(w, d, h, c, desk=True),
        "bed": lambda: _bed(w, d, h, c),
        "single_bed": lambda: _bed(w, d, h, c),
        "bookshelf": lambda: _bookshelf(w, d, h, c, rng),
        "tv_stand": lambda: _tv_stand(w, d, h, c),
        "plant": lambda: _plant(w, d, h, c),
        "small_plant": lambda: _plant(w, d, h, c),
        "floor_lamp": lambda: _floor_lamp(w, d, h, c),
        "rug": lambda: _rug(w, d, h, c),
        "wardrobe": lambda: _cabinet(w, d, h, c, rows=1, cols=2, leg_h_frac=0.03),
        "nightstand": lambda: _cabinet(w, d, h, c, rows=2, cols=1, drawers=True, leg_h_frac=0.12),
        "dresser": lambda: _cabinet(w, d, h, c, rows=4, cols=2, drawers=True, leg_h_frac=0.08),
        "sideboard": lambda: _cabinet(w, d, h, c, rows=1, cols=3, leg_h_frac=0.15),
        "bench": lambda: _bench(w, d, h, c),
        "office_chair": lambda: _office_chair(w, d, h, c),
        "ottoman": lambda: _ottoman(w, d, h, c),
        "book": lambda: _book(w, d, h, c),
        "plate": lambda: _plate(w, d, h, c),
        "cup": lambda: _cup(w, d, h, c),
        "mug": lambda: _cup(w, d, h, c, handle=True),
        "lamp": lambda: _table_lamp(w, d, h, c),
        "table_lamp": lambda: _table_lamp(w, d, h, c),
        "vase": lambda: _vase(w, d, h, c),
        "carafe": lambda: _carafe(w, d, h, c),
        "laptop": lambda: _laptop(w, d, h, c),
        "monitor": lambda: _monitor(w, d, h, c),
        "cushion": lambda: _cushion(w, d, h, c),
        "fork": lambda: _cutlery(w, d, h, c),
        "knife": lambda: _cutlery(w, d, h, c, knife=True),
    }
    build = builders.get(cls)
    parts = build() if build is not None else [_box(-w / 2, w / 2, -d / 2, d / 2, 0, h, c)]  # unknown class: a box
    return _fit(parts, (w, d, h))
