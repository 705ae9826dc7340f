"""Builders for seats: sofa, armchair, dining chair, office chair, bench, ottoman.

Object frame as everywhere in :mod:`pipeline.meshes`: origin at the base
centre, z up, the front (where one sits) towards +y, the back at -y.
"""

from __future__ import annotations

import numpy as np
import trimesh

from pipeline.meshes import primitives as prim
from pipeline.meshes.kit import BLACK_METAL, DARK_WOOD, STEEL, box, fabric, legs, material, shade, wood
from pipeline.meshes.materials import Part

__all__ = ["BUILDERS"]


def _upholstered(w, d, h, c, *, arm_w: float, seats: int | None = None) -> list[Part]:
    """A sofa or armchair: legs, base, arms, a back frame, seat cushions and back cushions leaning on it."""
    cover = fabric(c)
    leg_h = min(0.1, 0.12 * h)
    seat_top = 0.52 * h
    cushion_t = min(0.16, 0.2 * h)
    base_top = seat_top - cushion_t
    arm_top = 0.7 * h
    back_t = min(0.2, 0.22 * d)
    parts = legs(w, d, 0, leg_h + 0.01, min(0.045, 0.06 * w), 0.05, wood(DARK_WOOD), taper=0.75, square=False)
    # the base starts inside the back frame, so the frame's rounded bottom edge does not bare it from behind
    parts.append(box("base", (-w / 2 + arm_w - 0.01, -d / 2 + 0.6 * back_t, leg_h), (w / 2 - arm_w + 0.01, d / 2 - 0.01,
                     base_top), cover, r=0.02, seg=2))
    for sx in (-1, 1):
        x0, x1 = (-w / 2, -w / 2 + arm_w) if sx < 0 else (w / 2 - arm_w, w / 2)
        parts.append(box("arm", (x0, -d / 2, leg_h), (x1, d / 2, arm_top), cover, r=min(0.06, 0.45 * arm_w), seg=2,
                         inner=2, puff=0.012, puff_faces="x"))
    parts.append(box("back", (-w / 2 + 0.01, -d / 2, leg_h), (w / 2 - 0.01, -d / 2 + back_t, h), cover,
                     r=min(0.07, 0.4 * back_t), seg=2, inner=3, puff=0.01, puff_faces="y"))
    inner_w = w - 2 * arm_w
    n = seats or max(1, int(round(inner_w / 0.62)))
    gap = 0.006
    cw = (inner_w - (n - 1) * gap) / n
    back_d = min(0.22, 0.27 * d)
    for i in range(n):
        x0 = -w / 2 + arm_w + i * (cw + gap)
        parts.append(box("seat_cushion", (x0, -d / 2 + back_t - 0.02, base_top), (x0 + cw, d / 2 + 0.0, seat_top),
                         cover, r=min(0.05, 0.35 * cushion_t), seg=2, inner=2, puff=0.018))
        cush = prim.bevel_box((x0 + 0.005, -back_d / 2, 0), (x0 + cw - 0.005, back_d / 2, 0.895 * h - seat_top),
                              radius=min(0.07, 0.4 * back_d), segments=2, inner=2, puff_m=0.025, puff_faces="y")
        tilt = trimesh.transformations.rotation_matrix(np.radians(-9), (1, 0, 0))  # the top leans back
        cush.apply_transform(tilt)
        cush.apply_translation((0, -d / 2 + back_t - 0.01 - cush.bounds[0, 1], seat_top - 0.01 - cush.bounds[0, 2]))
        parts.append(Part("back_cushion", cush, cover))
    return parts


def sofa(w, d, h, c, rng):
    return _upholstered(w, d, h, c, arm_w=min(0.2, 0.1 * w))


def armchair(w, d, h, c, rng):
    return _upholstered(w, d, h, c, arm_w=min(0.17, 0.19 * w), seats=1)


def chair(w, d, h, c, rng):
    """A dining chair: four legs, an apron, a seat with a padded top, rear posts, a top rail and slats."""
    frame = wood(c)
    seat_z = 0.52 * h if h > 0.6 else 0.55 * h
    t = min(0.04, 0.09 * min(w, d))
    seat_t = 0.035
    parts = legs(w, d, 0, seat_z - seat_t, t, 0.0, frame, taper=0.8)
    parts.append(box("apron", (-w / 2 + 0.01, -d / 2 + 0.01, seat_z - seat_t - 0.07), (w / 2 - 0.01, d / 2 - 0.01,
                     seat_z - seat_t), frame, r=0.004))
    parts.append(box("seat", (-w / 2, -d / 2 + 0.005, seat_z - seat_t), (w / 2, d / 2, seat_z), frame, r=0.01, seg=2))
    parts.append(box("seat_pad", (-w / 2 + 0.025, -d / 2 + 0.04, seat_z - 0.002), (w / 2 - 0.025, d / 2 - 0.025,
                     seat_z + 0.03), fabric(shade(c, 0.55)), r=0.012, seg=2, inner=3, puff=0.006))
    lean = 0.05 * (h - seat_z)  # the back posts lean back by this much at the top
    for sx in (-1, 1):
        x = sx * (w / 2 - t / 2)
        post = prim.bevel_box((x - t / 2, -d / 2, seat_z), (x + t / 2, -d / 2 + t, h), radius=0.12 * t)
        v = post.vertices
        v[:, 1] -= lean * (v[:, 2] - seat_z) / (h - seat_z) - lean
        post.vertices = v
        parts.append(Part("back_post", post, frame))
    rail = prim.bevel_box((-w / 2 + t, -d / 2 + 0.004, h - 0.12 * (h - seat_z) - 0.05), (w / 2 - t, -d / 2 + t - 0.004, h - 0.01),
                          radius=0.008, segments=2)
    parts.append(Part("top_rail", rail, frame))
    n = 3
    for k in range(n):
        x = -w / 2 + t + (k + 1) * (w - 2 * t) / (n + 1)
        parts.append(box("slat", (x - 0.012, -d / 2 + 0.012, seat_z + 0.04), (x + 0.012, -d / 2 + t - 0.012,
                         h - 0.12 * (h - seat_z) - 0.05), frame, r=0.003))
    return parts


def office_chair(w, d, h, c, rng):
    """Five-star base on castors, gas column, a seat and a curved back cushion, arm rests."""
    plastic = material("plastic", BLACK_METAL)
    steel = material("metal", STEEL, roughness=0.25)
    cover = fabric(c)
    r = 0.5 * min(w, d)
    parts = []
    for k in range(5):
        a = 2 * np.pi * k / 5 + np.pi / 2
        arm = prim.bevel_box((0.03, -0.02, 0.06), (0.93 * r, 0.02, 0.095), radius=0.008)
        v = arm.vertices
        v[:, 2] -= 0.02 * (v[:, 0] / r)  # the spokes slope down to the castors
        arm.vertices = v
        arm.apply_transform(trimesh.transformations.rotation_matrix(a, (0, 0, 1)))
        parts.append(Part("star_arm", arm, plastic))
        cx, cy = 0.9 * r * np.cos(a), 0.9 * r * np.sin(a)
        wheel = prim.cylinder((0, 0), 0.025, -0.012, 0.012, sections=10, bevel_m=0.004)
        wheel.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (np.cos(a), np.sin(a), 0)))
        wheel.apply_translation((cx, cy, 0.025))
        parts.append(Part("castor", wheel, material("rubber", (0.05, 0.05, 0.05))))
    seat_z = 0.47 * h
    parts.append(Part("hub", prim.cylinder((0, 0), 0.045, 0.05, 0.11, sections=16, bevel_m=0.005), plastic))
    parts.append(Part("gas_column", prim.cylinder((0, 0), 0.022, 0.11, seat_z - 0.07, sections=14), steel))
    parts.append(Part("seat_shell", prim.bevel_box((-0.18, -0.18, seat_z - 0.08), (0.18, 0.18, seat_z - 0.055),
                                                   radius=0.01), plastic))
    parts.append(box("seat_cushion", (-0.45 * w, -0.4 * d, seat_z - 0.06), (0.45 * w, 0.45 * d, seat_z), cover,
                     r=0.03, seg=2, inner=3, puff=0.01))
    parts.append(box("back_spine", (-0.03, -0.47 * d, seat_z - 0.06), (0.03, -0.4 * d, seat_z + 0.18), plastic, r=0.01))
    back = prim.bevel_box((-0.4 * w, -0.035, 0.0), (0.4 * w, 0.035, h - seat_z - 0.14), radius=0.03, segments=2, inner=4,
                          puff_m=0.01, puff_faces="y")
    v = back.vertices
    v[:, 1] -= 0.18 * (v[:, 0] / (0.4 * w)) ** 2 * 0.4 * w * 0.5  # curved round the sitter
    back.vertices = v
    back.apply_transform(trimesh.transformations.rotation_matrix(np.radians(-8), (1, 0, 0)))
    back.apply_translation((0, -0.43 * d, seat_z + 0.12))
    parts.append(Part("back_cushion", back, cover))
    for sx in (-1, 1):  # arm rests
        x = sx * 0.44 * w
        parts.append(box("arm_post", (x - 0.015, -0.12 * d, seat_z - 0.04), (x + 0.015, -0.05 * d, seat_z + 0.2), plastic,
                         r=0.006))
        parts.append(box("arm_pad", (x - 0.035, -0.3 * d, seat_z + 0.2), (x + 0.035, 0.2 * d, seat_z + 0.23), plastic,
                         r=0.012))
    return parts


def bench(w, d, h, c, rng):
    """A wooden bench: a thick top, four splayed-looking legs and stretchers."""
    frame = wood(c)
    top_t = min(0.05, 0.12 * h)
    t = min(0.05, 0.14 * d)
    parts = [box("top", (-w / 2, -d / 2, h - top_t), (w / 2, d / 2, h), frame, r=0.008)]
    parts += legs(w, d, 0, h - top_t, t, 0.04, frame, taper=0.75)
    for sy in (-1, 1):
        y = sy * (d / 2 - 0.04 - t / 2)
        parts.append(box("stretcher", (-w / 2 + 0.05, y - 0.012, 0.22 * h), (w / 2 - 0.05, y + 0.012, 0.22 * h + 0.04),
                         frame, r=0.004))
    parts.append(box("apron", (-w / 2 + 0.05, -d / 2 + 0.05, h - top_t - 0.06), (w / 2 - 0.05, d / 2 - 0.05, h - top_t),
                     frame, r=0.004))
    return parts


def ottoman(w, d, h, c, rng):
    """An upholstered footstool: a padded body with a puffed top on four short legs."""
    cover = fabric(c)
    foot = min(0.06, 0.15 * h)
    parts = [box("body", (-w / 2, -d / 2, foot), (w / 2, d / 2, h - 0.07 * h), cover, r=0.03, seg=2, inner=2,
                 puff=0.01, puff_faces="xy"),
             box("top_cushion", (-w / 2 + 0.005, -d / 2 + 0.005, h - 0.09 * h), (w / 2 - 0.005, d / 2 - 0.005, h), cover,
                 r=0.035, seg=2, inner=3, puff=0.012)]
    parts += legs(w, d, 0, foot + 0.01, 0.035, 0.04, wood(DARK_WOOD), square=False)
    return parts


BUILDERS = {"sofa": sofa, "armchair": armchair, "chair": chair, "office_chair": office_chair, "bench": bench,
            "ottoman": ottoman}
