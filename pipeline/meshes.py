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

import numpy as np
import trimesh

__all__ = ["furniture_mesh", "fit_to_size", "MeshError", "KNOWN_CLASSES", "DEFAULT_COLORS"]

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
}
KNOWN_CLASSES = tuple(DEFAULT_COLORS)


class MeshError(ValueError):
    """A furniture size or colour that cannot make a mesh."""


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


def _bookshelf(w, d, h, c, rng):
    t = min(0.025, 0.1 * w)
    parts = [
        _box(-w / 2, -w / 2 + t, -d / 2, d / 2, 0, h, c),
        _box(w / 2 - t, w / 2, -d / 2, d / 2, 0, h, c),
        _box(-w / 2 + t, w / 2 - t, -d / 2, -d / 2 + 0.01, 0, h, _shade(c, 0.7)),  # back at -y
    ]
    n = max(2, int(round(h / 0.35)))
    pitch = (h - t) / n
    book_cols = [(0.6, 0.15, 0.12), (0.15, 0.25, 0.5), (0.2, 0.45, 0.25), (0.85, 0.75, 0.4), (0.3, 0.3, 0.3)]
    for k in range(n + 1):
        z = k * pitch
        parts.append(_box(-w / 2 + t, w / 2 - t, -d / 2 + 0.01, d / 2, z, z + t, c))
        if k < n:
            x = -w / 2 + t + 0.01
            while x < w / 2 - t - 0.06:
                bw = rng.uniform(0.02, 0.05)
                bh = pitch * rng.uniform(0.55, 0.85)
                if rng.random() < 0.85:
                    parts.append(_box(x, min(x + bw, w / 2 - t), -d / 2 + 0.02, -d / 2 + 0.02 + 0.8 * (d - 0.03),
                                      z + t, z + t + bh, book_cols[int(rng.integers(len(book_cols)))]))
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


def fit_to_size(mesh: trimesh.Trimesh, size_m) -> trimesh.Trimesh:
    """A copy of ``mesh`` scaled per axis and moved so its bounds are exactly ``[-w/2, -d/2, 0]`` to ``[w/2, d/2, h]``.

    >>> fit_to_size(trimesh.creation.box((2, 2, 2)), (1, 0.5, 0.2)).bounds.tolist()
    [[-0.5, -0.25, 0.0], [0.5, 0.25, 0.2]]
    """
    return _fit([mesh.copy()], size_m)


def _fit(parts, size_m) -> trimesh.Trimesh:
    m = trimesh.util.concatenate([p for p in parts if len(p.faces)]) if len(parts) > 1 else parts[0]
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
    if cls == "sofa":
        parts = _sofa(w, d, h, c)
    elif cls == "armchair":
        parts = _sofa(w, d, h, c, arm_frac=0.2)
    elif cls == "chair":
        parts = _chair(w, d, h, c)
    elif cls in ("table", "dining_table", "coffee_table"):
        parts = _table(w, d, h, c)
    elif cls == "desk":
        parts = _table(w, d, h, c, desk=True)
    elif cls == "bed":
        parts = _bed(w, d, h, c)
    elif cls == "bookshelf":
        parts = _bookshelf(w, d, h, c, rng)
    elif cls == "tv_stand":
        parts = _tv_stand(w, d, h, c)
    elif cls == "plant":
        parts = _plant(w, d, h, c)
    elif cls == "floor_lamp":
        parts = _floor_lamp(w, d, h, c)
    else:  # rug and unknown classes: a box (a rug is a thin one)
        parts = [_box(-w / 2, w / 2, -d / 2, d / 2, 0, h, c)]
    return _fit(parts, (w, d, h))
