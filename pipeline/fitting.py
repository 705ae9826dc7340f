"""What fits when not everything does: the list's order of importance, and a reason in words for each drop.

The floor solver keeps the most important pieces and drops the others one
at a time (its ``priority``); this module says what "important" means for
a furniture list and drops, before any solve, what cannot fit at all:

- importance: an entry's ``priority:`` (higher first), then list order;
  the extra copies of a ``count`` (the last copy first) are given up before
  the first copy of any entry, so six chairs that do not fit become five
  before another class is dropped;
- a piece whose footprint with its clearance fits in no free rectangle of
  the floor is dropped with the sizes of both;
- pieces whose footprints, added in order of importance, exceed the free
  floor area are dropped with the pieces that took the room.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import shapely.affinity
import shapely.geometry

__all__ = ["importance_order", "solver_priorities", "largest_free_rectangle", "fits_somewhere", "pre_drop",
           "partial_summary"]

#: Grid step of the rasterised free floor for the rectangle tests, metres.
GRID_M = 0.02


def importance_order(items) -> list[str]:
    """Ids of ``items`` (FurnitureItem-like: ``id``, ``priority``, ``entry``, ``copy``), most important first.

    >>> from types import SimpleNamespace as N
    >>> importance_order([N(id="bed-1", priority=0, entry=0, copy=0), N(id="bed-2", priority=0, entry=0, copy=1),
    ...                   N(id="table", priority=0, entry=1, copy=0), N(id="tv", priority=2, entry=2, copy=0)])
    ['tv', 'bed-1', 'table', 'bed-2']
    """
    key = {it.id: (copy_rank(it), -float(it.priority), int(it.entry), int(it.copy)) for it in items}
    return sorted(key, key=lambda i: key[i])


def copy_rank(it) -> int:
    """0 for the first copy of an entry, 1 for the extra copies (given up first)."""
    return 0 if int(it.copy) == 0 else 1


def solver_priorities(items) -> dict[str, float]:
    """``{id: priority}`` for :class:`synth.LayoutItem`: the most important gets the highest number."""
    order = importance_order(items)
    return {iid: float(len(order) - k) for k, iid in enumerate(order)}


def _angles(region) -> list[float]:
    """Directions (radians, mod 90 deg) of the region's longest edges: how rectangles can sit in it."""
    edges = []
    polys = getattr(region, "geoms", [region])
    for poly in polys:
        c = np.asarray(poly.exterior.coords)
        for a, b in zip(c[:-1], c[1:]):
            d = b - a
            edges.append((math.hypot(*d), math.atan2(d[1], d[0]) % (0.5 * math.pi)))
    edges.sort(reverse=True)
    out: list[float] = [0.0]
    for _, ang in edges[:8]:
        if all(min(abs(ang - o), 0.5 * math.pi - abs(ang - o)) > math.radians(3) for o in out):
            out.append(ang)
    return out


def _raster(region, angle_rad: float) -> np.ndarray:
    """The region turned by ``-angle_rad`` as a boolean grid of :data:`GRID_M` cells (True: free)."""
    g = shapely.affinity.rotate(region, -angle_rad, origin=(0.0, 0.0), use_radians=True)
    x0, y0, x1, y1 = g.bounds
    w, h = int(math.ceil((x1 - x0) / GRID_M)) + 2, int(math.ceil((y1 - y0) / GRID_M)) + 2
    img = np.zeros((h, w), dtype=np.uint8)

    def px(coords):
        a = np.asarray(coords)
        return np.round((a - (x0 - GRID_M, y0 - GRID_M)) / GRID_M).astype(np.int32)

    for poly in getattr(g, "geoms", [g]):
        cv2.fillPoly(img, [px(poly.exterior.coords)], 1)
        for hole in poly.interiors:
            cv2.fillPoly(img, [px(hole.coords)], 0)
    return cv2.erode(img, np.ones((2, 2), np.uint8)).astype(bool)  # cells wholly inside, near enough


def _max_rectangle(grid: np.ndarray) -> tuple[int, int]:
    """``(rows, cols)`` of the largest all-True axis-aligned rectangle of ``grid`` (histogram method)."""
    best = (0, 0)
    heights = np.zeros(grid.shape[1] + 1, dtype=np.int64)
    for row in grid:
        heights[:-1] = np.where(row, heights[:-1] + 1, 0)
        stack: list[int] = []
        for j, hj in enumerate(heights):
            while stack and heights[stack[-1]] >= hj:
                k = stack.pop()
                width = j - (stack[-1] + 1 if stack else 0)
                if heights[k] * width > best[0] * best[1]:
                    best = (int(heights[k]), int(width))
            stack.append(j)
    return best


def largest_free_rectangle(region) -> tuple[float, float]:
    """``(long, short)`` sides in metres of the largest free rectangle in ``region`` (on its edge directions)."""
    best = (0.0, 0.0)
    for ang in _angles(region):
        r, c = _max_rectangle(_raster(region, ang))
        a, b = max(r, c) * GRID_M, min(r, c) * GRID_M
        if a * b > best[0] * best[1]:
            best = (a, b)
    return best


_LAST_GRIDS: list = [None]


def _grids(region) -> list[np.ndarray]:
    """:func:`_raster` of ``region`` on each of its edge directions; the last region's are kept (the rank
    retries of one run ask for the same free floor again)."""
    key = region.wkb
    last = _LAST_GRIDS[0]
    if last is None or last[0] != key:
        last = (key, [_raster(region, a) for a in _angles(region)])
        _LAST_GRIDS[0] = last  # one assignment: a thread never sees a key with another region's grids
    return last[1]


def _window_free(grid: np.ndarray, rows: int, cols: int) -> bool:
    """Whether some ``rows x cols`` window of ``grid`` is all True (integral image)."""
    if rows > grid.shape[0] or cols > grid.shape[1]:
        return False
    s = np.pad(grid.astype(np.int32).cumsum(0).cumsum(1), ((1, 0), (1, 0)))
    tot = s[rows:, cols:] - s[:-rows, cols:] - s[rows:, :-cols] + s[:-rows, :-cols]
    return bool((tot == rows * cols).any())


def fits_somewhere(region, wd_m, grids=None) -> bool:
    """Whether a ``wd_m = (width, depth)`` rectangle fits in ``region`` on one of its edge directions."""
    grids = grids if grids is not None else [_raster(region, a) for a in _angles(region)]
    w, d = (max(1, int(math.ceil(v / GRID_M))) for v in wd_m)
    return any(_window_free(g, d, w) or _window_free(g, w, d) for g in grids)


def _need(it) -> tuple[float, float]:
    """Width and depth an item needs: its footprint with its front and back clearance."""
    return float(it.size_m[0]), float(it.size_m[1] + it.min_clearance_front_m + it.min_clearance_back_m)


def pre_drop(items, region, *, placeable=None) -> dict[str, str]:
    """``{id: reason}`` for the floor items that cannot be placed whatever the solver does.

    Parameters
    ----------
    items : sequence of FurnitureItem
        The floor solver's items (not rugs, not CAPS objects).
    region : shapely Polygon or MultiPolygon
        The free floor (forbidden zones and kept-clear areas removed).
    placeable : set of str, optional
        Ids the checks apply to (default all); others (pinned, grouped,
        stacked pieces) are only counted in the area budget.
    """
    if region.is_empty or region.area <= 0:
        return {it.id: "there is no free floor to stand on" for it in items}
    by_id = {it.id: it for it in items}
    grids = _grids(region)
    out: dict[str, str] = {}
    rect = None
    for it in items:
        if placeable is not None and it.id not in placeable:
            continue
        # the clearance is the catalogue's default and gives way; the footprint itself does not
        if not fits_somewhere(region, it.size_m[:2], grids):
            rect = rect or largest_free_rectangle(region)
            w, d = _need(it)
            bare = sorted(it.size_m[:2], reverse=True)
            extra = f" ({max(w, d):.1f} x {min(w, d):.1f} m with its clearance)" if d > it.size_m[1] + 1e-9 else ""
            out[it.id] = (f"too big for any free region: the largest free rectangle is {rect[0]:.1f} x {rect[1]:.1f} m "
                          f"and the {it.cls} needs {bare[0]:.1f} x {bare[1]:.1f} m{extra}")
    free = float(region.area)
    used = 0.0
    kept: list[str] = []
    for iid in importance_order(items):
        if iid in out:
            continue
        it = by_id[iid]
        a = float(it.size_m[0] * it.size_m[1])
        if used + a > free and (placeable is None or iid in placeable):
            took = ", ".join(kept[:6]) + (f" and {len(kept) - 6} more" if len(kept) > 6 else "")
            out[iid] = (f"no floor left: the {free:.1f} m2 of free floor holds {used:.1f} m2 of the more important "
                        f"{took}, and its {a:.1f} m2 footprint does not fit beside them")
            continue
        used += a
        kept.append(iid)
    return out


def partial_summary(report) -> str:
    """``"partial: 2 of 11 dropped (bed-5, bed-6)"`` from a layout report, or ``""`` when all was placed."""
    dropped = list(report.get("unplaced", []))
    if not dropped:
        return ""
    total = int(report.get("placed", 0)) + len(dropped)
    return f"partial: {len(dropped)} of {total} dropped ({', '.join(dropped)})"
