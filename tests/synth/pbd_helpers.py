"""Shared problems for the PBD solver's tests."""

import numpy as np
import shapely.geometry

from synth import Distance, LayoutItem


def rope_of_chairs(n=20, gap_m=0.6):
    """``n`` chairs ``gap_m`` apart in a chain between two pinned ones 11.4 m apart, in a 16 x 8 m room.

    Returns ``(items, room, walls, constraints)``; the one layout is a straight row.
    """
    room = shapely.geometry.box(0, 0, 16, 8)
    walls = np.array([[[0, 0], [16, 0]], [[16, 0], [16, 8]], [[16, 8], [0, 8]], [[0, 8], [0, 0]]], dtype=float)
    ids = [f"c{i}" for i in range(n)]
    pins = {ids[0]: (2.0, 4.0, 0.0), ids[-1]: (2.0 + gap_m * (n - 1), 4.0, 0.0)}
    items = [LayoutItem(i, "chair", (0.5, 0.5, 0.9), pinned=pins.get(i)) for i in ids]
    cons = [Distance(a, b, gap_m, gap_m) for a, b in zip(ids, ids[1:])]
    return items, room, walls, cons
