"""Builders for tables: dining, coffee, side and console tables, and the desk.

Object frame: origin at the base centre, z up, front +y. Every table's top
is at exactly its height (CAPS puts small objects there).
"""

from __future__ import annotations

from pipeline.meshes.kit import BLACK_METAL, BRASS, box, knob, legs, material, shade, wood
from pipeline.meshes.materials import Part

__all__ = ["BUILDERS"]


def _top(w, d, h, mat, t):
    return box("top", (-w / 2, -d / 2, h - t), (w / 2, d / 2, h), mat, r=min(0.006, 0.3 * t))


def _aprons(w, d, z0, z1, inset, t, mat) -> list[Part]:
    """Rails under a table top between the legs: two long, two short."""
    x, y = w / 2 - inset, d / 2 - inset
    return [box("apron", (-x, sy * y - t / 2, z0), (x, sy * y + t / 2, z1), mat) for sy in (-1, 1)] + \
           [box("apron", (sx * x - t / 2, -y, z0), (sx * x + t / 2, y, z1), mat) for sx in (-1, 1)]


def dining_table(w, d, h, c, rng):
    """A top, an apron under it and four tapered legs."""
    mat = wood(c)
    top_t = min(0.035, 0.06 * h)
    t = min(0.07, max(0.045, 0.05 * min(w, d)))
    inset = 0.04 * min(w, d)
    parts = [_top(w, d, h, mat, top_t)]
    parts += legs(w, d, 0, h - top_t, t, inset, mat, taper=0.65)
    parts += _aprons(w, d, h - top_t - 0.09, h - top_t, inset + t / 2, 0.022, mat)
    return parts


def coffee_table(w, d, h, c, rng):
    """A low table: a thick top, short legs and a shelf between them."""
    mat = wood(c)
    top_t = min(0.04, 0.1 * h)
    t = min(0.05, 0.08 * min(w, d))
    parts = [_top(w, d, h, mat, top_t)]
    parts += legs(w, d, 0, h - top_t, t, 0.02, mat, taper=0.8)
    parts.append(box("shelf", (-w / 2 + 0.02 + t * 0.8, -d / 2 + 0.03, 0.1 * h), (w / 2 - 0.02 - t * 0.8, d / 2 - 0.03,
                     0.1 * h + 0.02), mat, r=0.004))
    parts += _aprons(w, d, h - top_t - 0.05, h - top_t, 0.02 + t / 2, 0.02, mat)
    return parts


def side_table(w, d, h, c, rng):
    """A small table: a square top (CAPS uses all of it), four legs and a low shelf."""
    mat = wood(c)
    top_t = min(0.03, 0.06 * h)
    t = min(0.04, 0.08 * min(w, d))
    parts = [_top(w, d, h, mat, top_t)] + legs(w, d, 0, h - top_t, t, 0.01, mat, taper=0.8)
    parts.append(box("shelf", (-w / 2 + 0.01 + t, -d / 2 + 0.01 + t, 0.25 * h), (w / 2 - 0.01 - t, d / 2 - 0.01 - t,
                     0.25 * h + 0.018), mat, r=0.003))
    return parts


def console_table(w, d, h, c, rng):
    """A narrow table: slim legs, a drawer with a knob under the top, a low shelf."""
    mat = wood(c)
    top_t = min(0.03, 0.05 * h)
    t = min(0.035, 0.12 * d)
    parts = [_top(w, d, h, mat, top_t)]
    parts += legs(w, d, 0, h - top_t, t, 0.0, mat, taper=0.7)
    parts.append(box("shelf", (-w / 2 + t, -d / 2 + t * 0.6, 0.15 * h), (w / 2 - t, d / 2 - t * 0.6, 0.15 * h + 0.02),
                     mat, r=0.003))
    z0, z1 = h - top_t - 0.1, h - top_t
    parts.append(box("apron", (-w / 2 + t, -d / 2 + t / 2, z0), (w / 2 - t, d / 2 - 0.012, z1), mat, r=0.003))
    dw = min(0.5, 0.4 * w)
    parts.append(box("drawer", (-dw / 2, d / 2 - 0.014, z0 + 0.01), (dw / 2, d / 2 - 0.002, z1 - 0.01), shade_wood(c),
                     r=0.003))
    parts.append(knob(0.0, d / 2 - 0.003, (z0 + z1) / 2, 0.012, material("metal", BRASS)))
    return parts


def shade_wood(c):
    """Wood a little lighter than ``c`` (drawer fronts, doors)."""
    return wood(shade(c, 1.06))


def desk(w, d, h, c, rng):
    """A writing desk: top, a drawer pedestal on the right (three drawers with pulls), legs on the left, a modesty panel."""
    mat = wood(c)
    front = shade_wood(c)
    metal = material("metal", BLACK_METAL, roughness=0.4)
    top_t = min(0.03, 0.05 * h)
    cab = min(0.42, 0.35 * w)
    parts = [_top(w, d, h, mat, top_t)]
    z_top = h - top_t
    parts.append(box("pedestal", (w / 2 - cab, -d / 2 + 0.02, 0.0), (w / 2 - 0.01, d / 2 - 0.025, z_top), mat, r=0.002))
    gap = 0.006
    fh = (z_top - 0.04 - 4 * gap) / 3
    for k in range(3):
        z0 = 0.04 + gap + k * (fh + gap)
        parts.append(box("drawer", (w / 2 - cab + 0.008, d / 2 - 0.026, z0), (w / 2 - 0.018, d / 2 - 0.006, z0 + fh),
                         front, r=0.004))
        hx = w / 2 - cab / 2 - 0.005
        parts.append(box("pull", (hx - 0.05, d / 2 - 0.007, z0 + 0.75 * fh - 0.006), (hx + 0.05, d / 2, z0 + 0.75 * fh + 0.006),
                         metal, r=0.003))
    t = 0.045
    for sy in (-1, 1):
        y = sy * (d / 2 - 0.03 - t / 2)
        parts.append(box("leg", (-w / 2 + 0.02, y - t / 2, 0), (-w / 2 + 0.02 + t, y + t / 2, z_top), mat, r=0.002))
    parts.append(box("foot_rail", (-w / 2 + 0.02, -d / 2 + 0.05, 0.08), (-w / 2 + 0.02 + t, d / 2 - 0.05, 0.12), mat,
                     r=0.004))
    parts.append(box("modesty_panel", (-w / 2 + 0.07, -d / 2 + 0.03, 0.3 * h), (w / 2 - cab, -d / 2 + 0.048, z_top), mat,
                     r=0.003))
    return parts


BUILDERS = {"table": dining_table, "dining_table": dining_table, "coffee_table": coffee_table,
            "side_table": side_table, "console_table": console_table, "desk": desk}
