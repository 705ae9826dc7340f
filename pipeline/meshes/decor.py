"""Builders for decor: plants, lamps, rugs, cushions, vases and carafes.

Object frame: origin at the base centre, z up, front +y. Round things are
solids of revolution (:func:`pipeline.meshes.primitives.lathe`) in a unit
profile scaled to the size.
"""

from __future__ import annotations

import numpy as np

from pipeline.meshes import primitives as prim
from pipeline.meshes.kit import BLACK_METAL, BRASS, box, fabric, material, mix, shade, unit_lathe
from pipeline.meshes.materials import Part

__all__ = ["BUILDERS"]

TERRACOTTA = (0.66, 0.40, 0.28)


def plant(w, d, h, c, rng):
    """A potted plant: a tapered pot with a rim, soil, a few stems and clumps of foliage."""
    leaf = material("foliage", c)
    pot_h = 0.3 * h if h > 0.6 else 0.38 * h
    r = 0.3 * min(w, d)
    parts = [Part("pot", prim.lathe([(0.78 * r, 0), (0.82 * r, 0.02 * pot_h), (r, 0.88 * pot_h), (1.08 * r, 0.9 * pot_h),
                                     (1.08 * r, pot_h), (0.96 * r, pot_h), (0.94 * r, 0.95 * pot_h)], sections=28),
                  material("terracotta", TERRACOTTA)),
             Part("soil", prim.cylinder((0, 0), 0.95 * r, 0.9 * pot_h, 0.94 * pot_h, sections=24),
                  material("terracotta", (0.16, 0.12, 0.09), roughness=1.0))]
    n = 5 if h > 0.6 else 4
    crown = h - pot_h
    for k in range(n):
        a = 2 * np.pi * (k / n) + rng.uniform(-0.3, 0.3)
        lift = rng.uniform(0.35, 0.95)
        spread = rng.uniform(0.25, 0.42) * (0.5 + 0.5 * (1 - lift))
        cx, cy = spread * w * np.cos(a) * 0.9, spread * d * np.sin(a) * 0.9
        cz = pot_h + lift * crown * 0.78
        rad = (rng.uniform(0.16, 0.22) * w, rng.uniform(0.16, 0.22) * d, rng.uniform(0.14, 0.2) * crown)
        parts.append(Part("stem", prim.tube([[0, 0, 0.9 * pot_h], [0.5 * cx, 0.5 * cy, 0.5 * (pot_h + cz)], [cx, cy, cz]],
                                            0.006, sections=6), material("foliage", shade(c, 0.6))))
        parts.append(Part("foliage", prim.blob((cx, cy, cz), rad, subdivisions=2, roughness=0.22,
                                               seed=int(rng.integers(1 << 30))), leaf))
    parts.append(Part("foliage", prim.blob((0, 0, pot_h + 0.8 * crown), (0.22 * w, 0.22 * d, 0.2 * crown), subdivisions=2,
                                           roughness=0.2, seed=int(rng.integers(1 << 30))), leaf))
    return parts


def floor_lamp(w, d, h, c, rng):
    """A standing lamp: a weighted round base, a thin pole and a drum shade (the list's colour) at the top."""
    metal = material("metal", BLACK_METAL, roughness=0.4)
    r = 0.5 * min(w, d)
    parts = [Part("base", prim.cylinder((0, 0), 0.6 * r, 0, 0.025, sections=32, radius_top=0.55 * r, bevel_m=0.006), metal),
             Part("pole", prim.cylinder((0, 0), 0.011, 0.02, 0.76 * h, sections=12), metal),
             Part("socket", prim.cylinder((0, 0), 0.022, 0.72 * h, 0.78 * h, sections=14, bevel_m=0.003),
                  material("metal", BRASS, roughness=0.3))]
    shade_m = prim.lathe([(r, 0.0), (0.75 * r, 0.25 * h), (0.72 * r, 0.25 * h - 0.004), (0.97 * r, 0.004)], sections=36)
    shade_m.apply_translation((0, 0, h - 0.25 * h))
    parts.append(Part("shade", shade_m, fabric(c, texture="weave", tile_m=0.03)))
    return parts


def table_lamp(w, d, h, c, rng):
    """A lamp for a table: a turned ceramic base, a brass neck and a tapered shade in the list's colour."""
    base = unit_lathe([(0.2, 0), (0.26, 0.04), (0.33, 0.2), (0.3, 0.38), (0.12, 0.48), (0.08, 0.5)], w, d, h)
    parts = [Part("base", base, material("ceramic", mix((0.35, 0.45, 0.5), (0.2, 0.2, 0.22), 0.3))),
             Part("neck", prim.cylinder((0, 0), 0.01, 0.49 * h, 0.62 * h, sections=10), material("metal", BRASS))]
    shade_m = unit_lathe([(0.5, 0.0), (0.32, 0.42), (0.31, 0.41), (0.48, 0.005)], w, d, h, sections=36)
    shade_m.apply_translation((0, 0, 0.58 * h))
    parts.append(Part("shade", shade_m, fabric(c, tile_m=0.03)))
    return parts


def rug(w, d, h, c, rng):
    """A flat rug: a field in the list's colour, a darker border band, fringes on the short ends."""
    b = min(0.09, 0.06 * min(w, d))
    pile = fabric(c, tile_m=0.06)
    edge = fabric(shade(c, 0.72), tile_m=0.06)
    parts = [box("field", (-w / 2 + b, -d / 2 + b, 0), (w / 2 - b, d / 2 - b, h), pile, r=0.3 * h)]
    parts += [box("border", (-w / 2, sy * d / 2 - (b if sy > 0 else 0), 0), (w / 2, sy * d / 2 + (b if sy < 0 else 0), h),
                  edge, r=0.3 * h) for sy in (-1, 1)]
    parts += [box("border", (sx * w / 2 - (b if sx > 0 else 0), -d / 2 + b, 0), (sx * w / 2 + (b if sx < 0 else 0),
                  d / 2 - b, h), edge, r=0.3 * h) for sx in (-1, 1)]
    return parts


def cushion(w, d, h, c, rng):
    """A scatter cushion: a puffed square with rounded seams, lying flat."""
    m = prim.bevel_box((-w / 2, -d / 2, 0), (w / 2, d / 2, h), radius=0.45 * h, segments=3, inner=4, puff_m=0.35 * h)
    return [Part("cushion", m, fabric(c))]


def vase(w, d, h, c, rng):
    """A glazed vase with a belly, a neck, a lip and a dark opening."""
    body = unit_lathe([(0.3, 0), (0.38, 0.04), (0.48, 0.3), (0.5, 0.45), (0.38, 0.68), (0.2, 0.84), (0.19, 0.93),
                        (0.26, 0.99), (0.25, 1.0), (0.17, 1.0), (0.15, 0.96)], w, d, h, sections=32)
    return [Part("body", body, material("ceramic", c))]


def carafe(w, d, h, c, rng):
    """A glass carafe with a narrow neck and a lip."""
    body = unit_lathe([(0.44, 0), (0.5, 0.06), (0.5, 0.5), (0.3, 0.68), (0.18, 0.8), (0.17, 0.94), (0.24, 1.0),
                        (0.2, 1.0), (0.14, 0.93)], w, d, h, sections=32)
    return [Part("glass", body, material("glass", c))]


BUILDERS = {"plant": plant, "small_plant": plant, "floor_lamp": floor_lamp, "lamp": table_lamp, "table_lamp": table_lamp,
            "rug": rug, "cushion": cushion, "vase": vase, "carafe": carafe}
