"""Shared vocabulary of the builders: part constructors, secondary colours, legs.

Every builder takes ``(w, d, h, c, rng)``: the size in metres (width along x,
depth along y with the front at +y, height along z), the main part's albedo
``c`` (sRGB in [0, 1]) and a seeded generator, and returns a list of
:class:`~pipeline.meshes.materials.Part` at nominal size (the caller fits
them to the size exactly).
"""

from __future__ import annotations

import numpy as np

from pipeline.meshes import primitives as prim
from pipeline.meshes.materials import Part, material

__all__ = ["shade", "mix", "box", "legs", "round_leg", "DARK_WOOD", "BLACK_METAL", "STEEL", "BRASS", "LINEN",
           "WHITE_LINEN", "wood", "fabric", "material", "knob", "bar_pull", "unit_lathe"]

DARK_WOOD = (0.30, 0.21, 0.14)
BLACK_METAL = (0.09, 0.09, 0.10)
STEEL = (0.72, 0.72, 0.74)
BRASS = (0.78, 0.62, 0.36)
LINEN = (0.90, 0.89, 0.86)
WHITE_LINEN = (0.97, 0.97, 0.955)


def shade(c, k: float) -> tuple[float, float, float]:
    """Colour ``c`` scaled by ``k`` (darker below 1), clipped to [0, 1]."""
    return tuple(float(np.clip(v * k, 0, 1)) for v in c)


def mix(a, b, t: float) -> tuple[float, float, float]:
    """``(1 - t) * a + t * b``, per channel."""
    return tuple(float((1 - t) * x + t * y) for x, y in zip(a, b))


def box(name: str, lo, hi, mat, *, r: float = 0.0, seg: int = 1, inner: int = 1, puff: float = 0.0,
        puff_faces: str = "z") -> Part:
    """A bevelled box part from corner ``lo`` to ``hi`` (see :func:`pipeline.meshes.primitives.bevel_box`)."""
    return Part(name, prim.bevel_box(lo, hi, radius=r, segments=seg, inner=inner, puff_m=puff,
                                     puff_faces=puff_faces), mat)


def round_leg(name: str, x: float, y: float, z0: float, z1: float, r0: float, r1: float, mat, sections: int = 12) -> Part:
    """A turned leg: a frustum of radius ``r1`` at ``z1`` tapering to ``r0`` at ``z0``, its rims bevelled."""
    return Part(name, prim.cylinder((x, y), r0, z0, z1, radius_top=r1, sections=sections,
                                    bevel_m=0.15 * min(r0, r1)), mat)


def legs(w: float, d: float, z0: float, z1: float, t: float, inset: float, mat, *, taper: float = 0.7,
         square: bool = True) -> list[Part]:
    """Four legs of side (or diameter) ``t`` at the corners of ``w x d``, ``inset`` from the edges, z0..z1."""
    out = []
    for sx in (-1, 1):
        for sy in (-1, 1):
            cx, cy = sx * (w / 2 - inset - t / 2), sy * (d / 2 - inset - t / 2)
            if square:
                m = prim.bevel_box((cx - t / 2, cy - t / 2, z0), (cx + t / 2, cy + t / 2, z1))  # sharp: thin, and 12 triangles
                if taper < 1:  # narrow the foot towards the leg's centre
                    v = m.vertices
                    f = taper + (1 - taper) * (v[:, 2] - z0) / max(z1 - z0, 1e-9)
                    v[:, 0] = cx + (v[:, 0] - cx) * f
                    v[:, 1] = cy + (v[:, 1] - cy) * f
                    m.vertices = v
                out.append(Part("leg", m, mat))
            else:
                out.append(round_leg("leg", cx, cy, z0, z1, taper * t / 2, t / 2, mat))
    return out


def wood(c, **kw):
    """Wood in colour ``c``."""
    return material("wood", c, **kw)


def fabric(c, **kw):
    """Upholstery fabric in colour ``c``."""
    return material("fabric", c, **kw)


def knob(x: float, y_front: float, z: float, r: float, mat, length: float = 0.022) -> Part:
    """A round knob on a front face: its base at ``y_front``, sticking out along +y."""
    import trimesh

    m = prim.lathe([(0.55 * r, 0.0), (0.45 * r, 0.45 * length), (r, 0.8 * length), (0.85 * r, length)], sections=14)
    m.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, (1, 0, 0)))
    m.apply_translation((x, y_front, z))
    return Part("knob", m, mat)


def bar_pull(x: float, y_front: float, z: float, length: float, mat, *, vertical: bool = False) -> Part:
    """A bar handle on a front face (horizontal, or vertical for doors), sticking out 2.5 cm along +y."""
    t = 0.006
    if vertical:
        lo, hi = (x - t, y_front, z - length / 2), (x + t, y_front + 0.025, z + length / 2)
    else:
        lo, hi = (x - length / 2, y_front, z - t), (x + length / 2, y_front + 0.025, z + t)
    return box("pull", lo, hi, mat)


def unit_lathe(profile, w: float, d: float, h: float, sections: int = 28):
    """A solid of revolution from a ``(radius, z)`` profile in units of the width and the height, stretched to
    ``w x d x h`` (a radius of 0.5 reaches the bounding box's sides)."""
    m = prim.lathe(profile, sections=sections)
    m.vertices = m.vertices * [w, d, h]
    return m
