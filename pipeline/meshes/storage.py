"""Builders for storage: wardrobe, nightstand, dresser, sideboard, TV stand (with its TV) and bookshelf.

Object frame: origin at the base centre, z up, front +y: doors, drawer
fronts and handles are on the +y face, back panels at -y. The bookshelf's
boards lie where CAPS puts books (:func:`bookshelf_shelf_tops_m`).
"""

from __future__ import annotations

import numpy as np

from pipeline.meshes.kit import (BLACK_METAL, BRASS, DARK_WOOD, STEEL, bar_pull, box, knob, legs, material, shade,
                                 wood)
from pipeline.meshes.materials import Part

__all__ = ["BUILDERS", "bookshelf_shelf_spec", "bookshelf_shelf_tops_m"]


def _fronts(w, d, z0, z1, rows, cols, mat, handle_mat, *, drawers: bool, gap: float = 0.005, x0=None, x1=None):
    """Door or drawer fronts on the +y face between heights ``z0`` and ``z1``, each with its handle."""
    x0 = -w / 2 if x0 is None else x0
    x1 = w / 2 if x1 is None else x1
    fw = (x1 - x0 - (cols + 1) * gap) / cols
    fh = (z1 - z0 - (rows + 1) * gap) / rows
    y1 = _front_y(d)
    y0 = y1 - 0.018
    parts = []
    for i in range(cols):
        for j in range(rows):
            fx = x0 + gap + i * (fw + gap)
            fz = z0 + gap + j * (fh + gap)
            parts.append(box("drawer" if drawers else "door", (fx, y0, fz), (fx + fw, y1, fz + fh), mat, r=0.004))
            if drawers:
                if fw > 0.5:
                    parts.append(bar_pull(fx + fw / 2, y1 - 0.001, fz + 0.62 * fh, min(0.16, 0.35 * fw), handle_mat))
                else:
                    parts.append(knob(fx + fw / 2, y1 - 0.001, fz + 0.6 * fh, 0.013, handle_mat))
            else:  # a vertical pull beside the door's meeting edge
                hx = fx + fw - 0.04 if (i % 2 == 0 and cols > 1) else fx + 0.04
                parts.append(bar_pull(hx, y1 - 0.001, fz + (0.5 if fh < 1.0 else 0.45) * fh, min(0.25, 0.3 * fh),
                                      handle_mat, vertical=True))
    return parts


def _front_y(d: float) -> float:
    """The y of the doors' and drawers' front faces: the handles (2.5 cm) reach the object's front, y = d / 2."""
    return d / 2 - 0.025


def _carcass(w, d, h, z0, mat, *, top_overhang: float = 0.01) -> list[Part]:
    """Sides flush with the fronts, a body behind them and an overhanging top board, standing at ``z0``."""
    t = 0.018
    fy = _front_y(d)
    return [box("side", (-w / 2 + top_overhang, -d / 2, z0), (-w / 2 + top_overhang + t, fy, h - 0.02), mat, r=0.002),
            box("side", (w / 2 - top_overhang - t, -d / 2, z0), (w / 2 - top_overhang, fy, h - 0.02), mat, r=0.002),
            box("body", (-w / 2 + top_overhang + t, -d / 2, z0), (w / 2 - top_overhang - t, fy - 0.016, h - 0.02),
                mat, r=0.002),
            box("top", (-w / 2, -d / 2, h - 0.022), (w / 2, fy + 0.006, h), mat, r=0.004)]


def wardrobe(w, d, h, c, rng):
    mat = wood(c)
    plinth = 0.06
    parts = [box("plinth", (-w / 2 + 0.02, -d / 2, 0), (w / 2 - 0.02, d / 2 - 0.04, plinth + 0.005), wood(shade(c, 0.8)))]
    parts += _carcass(w, d, h, plinth, mat, top_overhang=0.005)
    parts.append(box("cornice", (-w / 2, -d / 2, h - 0.05), (w / 2, d / 2, h - 0.02), mat, r=0.004))
    parts += _fronts(w - 0.012, d, plinth, h - 0.05, 1, 2, wood(shade(c, 1.03)), material("metal", STEEL), drawers=False)
    return parts


def nightstand(w, d, h, c, rng):
    mat = wood(c)
    leg_h = 0.1 * h
    parts = legs(w - 0.02, d - 0.02, 0, leg_h + 0.005, 0.03, 0.01, mat, taper=0.7)
    parts += _carcass(w, d, h, leg_h, mat)
    parts += _fronts(w - 0.02, d, leg_h, h - 0.022, 2, 1, wood(shade(c, 1.05)), material("metal", BRASS), drawers=True)
    return parts


def dresser(w, d, h, c, rng):
    mat = wood(c)
    leg_h = 0.08 * h
    parts = legs(w - 0.02, d - 0.02, 0, leg_h + 0.005, 0.04, 0.01, mat, taper=0.75)
    parts += _carcass(w, d, h, leg_h, mat)
    parts += _fronts(w - 0.02, d, leg_h, h - 0.022, 4, 2, wood(shade(c, 1.05)), material("metal", BRASS), drawers=True)
    return parts


def sideboard(w, d, h, c, rng):
    mat = wood(c)
    leg_h = 0.16 * h
    parts = legs(w - 0.04, d - 0.04, 0, leg_h + 0.005, 0.035, 0.02, wood(DARK_WOOD), taper=0.6, square=False)
    parts += _carcass(w, d, h, leg_h, mat)
    parts += _fronts(w - 0.02, d, leg_h, h - 0.022, 1, 3, wood(shade(c, 1.05)), material("metal", BLACK_METAL),
                     drawers=False)
    return parts


def tv_stand(w, d, h, c, rng):
    """A low media unit; when there is height to spare (over 0.8 m) a flat TV on a foot stands on it."""
    mat = material("wood", c, roughness=0.45)
    cab_h = min(0.5, 0.42 * h) if h > 0.8 else h
    leg_h = 0.1 * cab_h
    parts = legs(w - 0.04, d - 0.04, 0, leg_h + 0.005, 0.03, 0.02, material("metal", BLACK_METAL), taper=1.0)
    parts += _carcass(w, d, cab_h, leg_h, mat)
    dark = material("plastic", (0.04, 0.04, 0.045), roughness=0.3)
    # two drawers either side of an open middle bay
    bay = 0.36 * w
    parts += _fronts(w - 0.02, d, leg_h, cab_h - 0.022, 1, 1, wood(shade(c, 1.12)), material("metal", STEEL),
                     drawers=True, x0=-w / 2 + 0.01, x1=-bay / 2)
    parts += _fronts(w - 0.02, d, leg_h, cab_h - 0.022, 1, 1, wood(shade(c, 1.12)), material("metal", STEEL),
                     drawers=True, x0=bay / 2, x1=w / 2 - 0.01)
    parts.append(box("bay_shelf", (-bay / 2 + 0.01, -d / 2 + 0.02, (leg_h + cab_h) / 2 - 0.01),
                     (bay / 2 - 0.01, d / 2 - 0.03, (leg_h + cab_h) / 2 + 0.01), mat, r=0.002))
    if cab_h >= h - 1e-9:
        return parts
    screen_w = min(0.9 * w, 1.6 * (h - cab_h))
    screen_h = min(screen_w * 9 / 16, h - cab_h - 0.08)
    screen_w = screen_h * 16 / 9
    z0 = h - screen_h
    parts.append(box("tv_foot", (-0.18 * screen_w, -0.12, cab_h), (0.18 * screen_w, 0.06, cab_h + 0.012), dark, r=0.004))
    parts.append(box("tv_neck", (-0.03, -0.06, cab_h + 0.01), (0.03, -0.03, z0 + 0.1), dark, r=0.006))
    parts.append(box("tv_body", (-screen_w / 2, -0.035, z0), (screen_w / 2, 0.0, h), dark, r=0.006, seg=2))
    glass = material("screen", (0.02, 0.022, 0.03))
    parts.append(box("tv_screen", (-screen_w / 2 + 0.008, -0.002, z0 + 0.02), (screen_w / 2 - 0.008, 0.003, h - 0.008),
                     glass))
    return parts


# --- bookshelf ------------------------------------------------------------------------------------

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


def bookshelf(w, d, h, c, rng):
    """An open bookcase: two sides, a back panel, a plinth and boards at the CAPS shelf heights."""
    mat = wood(c)
    t = min(0.022, 0.1 * w)
    sp = bookshelf_shelf_spec()
    board = min(sp["board_m"], 0.3 * sp["bottom_m"]) if sp["bottom_m"] > 0 else sp["board_m"]
    tops = bookshelf_shelf_tops_m(h)
    # the boards go first: parts are kept apart by index (see pipeline.meshes.assembly), so they keep their heights best
    parts = [box("shelf", (-w / 2 + t, -d / 2 + 0.008, z - board), (w / 2 - t, d / 2, z), mat, r=0.002) for z in tops]
    parts += [box("side", (-w / 2, -d / 2, 0), (-w / 2 + t, d / 2, h), mat, r=0.003),
              box("side", (w / 2 - t, -d / 2, 0), (w / 2, d / 2, h), mat, r=0.003),
              box("back_panel", (-w / 2 + t, -d / 2, 0), (w / 2 - t, -d / 2 + 0.008, h), wood(shade(c, 0.82)))]
    if tops[0] - board > 0.01:  # plinth under the lowest shelf, set back a little
        parts.append(box("plinth", (-w / 2 + t, d / 2 - 0.03, 0), (w / 2 - t, d / 2 - 0.012, tops[0] - board),
                         wood(shade(c, 0.85))))
    return parts


BUILDERS = {"wardrobe": wardrobe, "nightstand": nightstand, "dresser": dresser, "sideboard": sideboard,
            "tv_stand": tv_stand, "bookshelf": bookshelf}
