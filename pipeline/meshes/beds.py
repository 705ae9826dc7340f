"""Builders for beds: a frame on legs, an upholstered headboard at -y, a mattress, pillows and a duvet.

Object frame: origin at the base centre, z up; the head (headboard,
pillows) at -y, the foot towards +y. The list's colour is the frame's and
headboard's upholstery; the bedding is off-white linen.
"""

from __future__ import annotations

import numpy as np

from pipeline.meshes import primitives as prim
from pipeline.meshes.kit import DARK_WOOD, LINEN, WHITE_LINEN, box, fabric, legs, mix, shade, wood
from pipeline.meshes.materials import Part

__all__ = ["BUILDERS"]


def bed(w, d, h, c, rng):
    cover = fabric(c)
    leg_h = 0.09
    frame_top = min(0.34, 0.34 * h)
    head_d = min(0.09, 0.05 * d)
    matt_top = min(frame_top + 0.2, 0.6 * h)
    inset = 0.03
    parts = legs(w, d, 0, leg_h + 0.01, 0.05, 0.04, wood(DARK_WOOD), taper=0.8, square=False)
    parts.append(box("frame", (-w / 2, -d / 2 + head_d - 0.01, leg_h), (w / 2, d / 2, frame_top), cover, r=0.025,
                     seg=2, inner=2))
    parts.append(box("headboard", (-w / 2, -d / 2, leg_h), (w / 2, -d / 2 + head_d, h), cover, r=min(0.04, 0.45 * head_d),
                     seg=2, inner=3, puff=0.012, puff_faces="y"))
    mattress = box("mattress", (-w / 2 + inset, -d / 2 + head_d, frame_top - 0.02), (w / 2 - inset, d / 2 - inset,
                   matt_top), fabric(LINEN), r=0.04, seg=2, inner=2)
    parts.append(mattress)
    # the duvet: draped over the mattress from a third of the length to the foot, hanging over the sides
    duvet_t = 0.05
    y0 = -d / 2 + head_d + 0.3 * (d - head_d)
    duvet = prim.bevel_box((-w / 2 + inset - 0.025, y0, matt_top - 0.12), (w / 2 - inset + 0.025, d / 2 - inset + 0.02,
                           matt_top + duvet_t), radius=0.035, segments=2, inner=4, puff_m=0.02)
    v = duvet.vertices
    wave = 0.008 * np.sin(v[:, 1] * 9.0 + 1.3) * np.sin(v[:, 0] * 7.0)  # loose folds
    top = v[:, 2] > matt_top
    v[top, 2] += wave[top]
    duvet.vertices = v
    parts.append(Part("duvet", duvet, fabric(mix(c, WHITE_LINEN, 0.3))))
    fold = prim.bevel_box((-w / 2 + inset - 0.028, y0 - 0.02, matt_top - 0.1), (w / 2 - inset + 0.028, y0 + 0.14,
                          matt_top + duvet_t + 0.012), radius=0.03, segments=2, inner=2)
    parts.append(Part("sheet_fold", fold, fabric(shade(LINEN, 1.02))))
    n = 2 if w > 1.1 else 1
    gap = 0.06
    pw = (w - 2 * inset - 0.06 - (n - 1) * gap) / n
    for i in range(n):
        x0 = -w / 2 + inset + 0.03 + i * (pw + gap)
        pillow = prim.bevel_box((x0, -d / 2 + head_d + 0.03, matt_top - 0.01), (x0 + pw, -d / 2 + head_d + 0.03 + 0.45
                                * min(1.0, d / 2.0) + 0.05, matt_top + min(0.14, 0.14 * h)), radius=0.045, segments=2,
                                inner=2, puff_m=0.03)
        v = pillow.vertices
        v[:, 2] -= 0.03 * np.clip(1 - np.abs(v[:, 0] - (x0 + pw / 2)) / (pw / 2), 0, 1) * (v[:, 2] > matt_top + 0.05)
        pillow.vertices = v
        parts.append(Part("pillow", pillow, fabric(WHITE_LINEN)))
    return parts


BUILDERS = {"bed": bed, "single_bed": bed}
