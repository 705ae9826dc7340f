"""Builders for small objects on tables and shelves: plates, cups, mugs, cutlery, books, a laptop, a monitor.

Object frame: origin at the base centre, z up, front +y (a book's spine at
-x, a monitor's screen facing +y, a laptop's hinge at -y).
"""

from __future__ import annotations

import numpy as np

from pipeline.meshes import primitives as prim
from pipeline.meshes.kit import box, material, shade, unit_lathe
from pipeline.meshes.materials import Part

__all__ = ["BUILDERS"]


def plate(w, d, h, c, rng):
    """A dinner plate: a foot ring, a flat well and a raised rim."""
    m = unit_lathe([(0.34, 0.0), (0.36, 0.25), (0.4, 0.3), (0.5, 0.92), (0.49, 1.0), (0.46, 1.0), (0.38, 0.5),
                     (0.0, 0.42)], w, d, h, sections=40)
    return [Part("plate", m, material("ceramic", c))]


def _cup_body(w, d, h):
    """An open cup: outer wall, a rounded lip and an inner wall down to a floor (a closed solid)."""
    return unit_lathe([(0.36, 0.0), (0.42, 0.05), (0.5, 0.95), (0.49, 1.0), (0.45, 1.0), (0.43, 0.93), (0.35, 0.12),
                        (0.0, 0.1)], w, d, h, sections=28)


def cup(w, d, h, c, rng):
    return [Part("cup", _cup_body(w, d, h), material("ceramic", c))]


def mug(w, d, h, c, rng):
    """A mug: a cup body shifted to -x and a handle (a bent tube) on its +x side."""
    body_w = 0.78 * w
    body = _cup_body(body_w, body_w * d / w, h)
    body.apply_translation((-(w - body_w) / 2, 0, 0))
    ceramic = material("ceramic", c)
    x_wall = -(w - body_w) / 2 + 0.47 * body_w
    t = 0.045 * h
    ang = np.linspace(-np.pi / 2, np.pi / 2, 9)
    reach = w / 2 - t - x_wall
    pts = np.c_[x_wall + reach * np.cos(ang) - 0.002, np.zeros_like(ang), 0.52 * h + 0.26 * h * np.sin(ang)]
    return [Part("cup", body, ceramic), Part("handle", prim.tube(pts, t, sections=10), ceramic)]


def _cutlery(w, d, h, c, knife: bool) -> list[Part]:
    steel = material("metal", c, roughness=0.22)
    if knife:
        handle = box("handle", (-w / 2, -d / 2, 0), (w / 2, -d / 2 + 0.45 * d, h), steel, r=0.45 * min(w, h), seg=2)
        blade = box("blade", (-0.4 * w, -d / 2 + 0.44 * d, 0), (0.45 * w, d / 2, 0.35 * h), steel, r=0.3 * 0.35 * h)
        v = blade.mesh.vertices
        tip = (v[:, 1] - (-d / 2 + 0.44 * d)) / (0.56 * d)
        v[:, 0] = np.where(v[:, 0] < 0, v[:, 0] * (1 - 0.6 * tip ** 3), v[:, 0])  # the blade curves to a point
        blade.mesh.vertices = v
        return [handle, blade]
    head = 0.38 * d
    parts = [box("handle", (-0.22 * w, -d / 2, 0), (0.22 * w, d / 2 - head, 0.45 * h), steel, r=0.1 * h),
             box("neck", (-w / 2, d / 2 - head, 0.2 * h), (w / 2, d / 2 - 0.55 * head, 0.55 * h), steel, r=0.1 * h)]
    for k in range(4):  # tines
        x0 = -w / 2 + k * w / 3.6
        parts.append(box("tine", (x0, d / 2 - 0.6 * head, 0.4 * h), (x0 + w / 7.5, d / 2, h), steel, r=0.05 * h))
    return parts


def fork(w, d, h, c, rng):
    return _cutlery(w, d, h, c, knife=False)


def knife(w, d, h, c, rng):
    return _cutlery(w, d, h, c, knife=True)


def book(w, d, h, c, rng):
    """A hardback lying flat: two cover boards, a rounded spine at -x and the page block between them."""
    cover = material("fabric", c, roughness=0.7, tile_m=0.02)
    ct = min(0.003, 0.12 * h)
    return [box("cover", (-w / 2, -d / 2, 0), (w / 2, d / 2, ct), cover, r=0.4 * ct),
            box("cover", (-w / 2, -d / 2, h - ct), (w / 2, d / 2, h), cover, r=0.4 * ct),
            box("spine", (-w / 2, -d / 2, 0), (-w / 2 + 0.006, d / 2, h), cover, r=min(0.004, 0.3 * h), seg=3),
            box("pages", (-w / 2 + 0.005, -d / 2 + 0.004, ct), (w / 2 - 0.004, d / 2 - 0.004, h - ct),
                material("paper", (0.93, 0.91, 0.85), tile_m=max(h, 0.005)))]


def laptop(w, d, h, c, rng):
    """A closed laptop: the base, the lid (with a logo) and rubber feet."""
    alu = material("metal", c, roughness=0.4)
    return [box("base", (-w / 2, -d / 2, 0.0015), (w / 2, d / 2, 0.5 * h), alu, r=0.004, seg=2),
            box("lid", (-w / 2, -d / 2, 0.5 * h), (w / 2, d / 2 - 0.002, h), alu, r=0.004, seg=2),
            Part("logo", prim.cylinder((0, 0), 0.012, h - 0.0004, h + 0.0001, sections=20), material("metal",
                 shade(c, 1.25), roughness=0.15)),
            *[Part("foot", prim.cylinder((sx * (w / 2 - 0.03), sy * (d / 2 - 0.03)), 0.006, 0.0, 0.002, sections=8),
                   material("rubber", (0.05, 0.05, 0.05))) for sx in (-1, 1) for sy in (-1, 1)]]


def monitor(w, d, h, c, rng):
    """A monitor: a flat foot, a neck and a thin panel with a dark screen facing +y."""
    body = material("plastic", c, roughness=0.4)
    return [box("foot", (-0.22 * w, -d / 2, 0), (0.22 * w, d / 2 - 0.1 * d, 0.025 * h), body, r=0.006, seg=2),
            box("neck", (-0.04 * w, -0.35 * d, 0.02 * h), (0.04 * w, -0.2 * d, 0.5 * h), body, r=0.008),
            box("panel", (-w / 2, -0.2 * d, 0.22 * h), (w / 2, 0.0, h), body, r=0.006, seg=2),
            box("screen", (-0.485 * w, -0.01 * d, 0.25 * h), (0.485 * w, 0.02 * d, 0.985 * h),
                material("screen", (0.02, 0.025, 0.035)))]


BUILDERS = {"plate": plate, "cup": cup, "mug": mug, "fork": fork, "knife": knife, "book": book, "laptop": laptop,
            "monitor": monitor}
