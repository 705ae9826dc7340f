"""Corner coverage of the image frame by the calibration views: counts on a grid of cells, and a picture of it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import cv2
import numpy as np

if TYPE_CHECKING:
    from .multiview import MultiViewCalibration

__all__ = ["COVERAGE_GRID", "Coverage", "coverage_image"]
#: Coverage grid (columns, rows) over the image frame.
COVERAGE_GRID = (4, 4)


@dataclass(frozen=True, eq=False)
class Coverage:
    """Where the used views' corners fall in the image frame.

    Parameters
    ----------
    counts : ndarray of shape (rows, cols) and dtype int64
        Corners per cell of a :data:`COVERAGE_GRID` grid over the frame.
    empty_cells : tuple of str
        Names of the empty cells, e.g. ``"top-left"``, ``"row 2 col 3"`` (from 1, top-left first).
    covered_fraction : float
        Fraction of cells with at least one corner.
    """

    counts: np.ndarray
    empty_cells: tuple
    covered_fraction: float


def _cell_name(r: int, c: int, rows: int, cols: int) -> str:
    vert = {0: "top"}.get(r, "bottom" if r == rows - 1 else None)
    horiz = {0: "left"}.get(c, "right" if c == cols - 1 else None)
    if vert and horiz:
        return f"{vert}-{horiz}"
    return f"row {r + 1} col {c + 1}"


def _coverage(corners: list, size_wh: tuple) -> Coverage:
    cols, rows = COVERAGE_GRID
    w, h = size_wh
    counts = np.zeros((rows, cols), dtype=np.int64)
    if corners:
        pts = np.concatenate(corners, axis=0)
        ci = np.clip((pts[:, 0] / w * cols).astype(int), 0, cols - 1)
        ri = np.clip((pts[:, 1] / h * rows).astype(int), 0, rows - 1)
        np.add.at(counts, (ri, ci), 1)
    empty = tuple(_cell_name(r, c, rows, cols) for r in range(rows) for c in range(cols) if counts[r, c] == 0)
    return Coverage(counts, empty, float(np.mean(counts > 0)))


def coverage_image(calib: MultiViewCalibration, *, max_side_px: int = 800) -> np.ndarray:
    """A picture of every used corner over the image frame.

    Each used view's board outline and corners are drawn in its own colour
    (dropped views in grey), over the :data:`COVERAGE_GRID` grid whose empty
    cells are tinted red.

    Parameters
    ----------
    calib : MultiViewCalibration
    max_side_px : int, optional
        Longest side of the picture.

    Returns
    -------
    ndarray of shape (h, w, 3) and dtype uint8
        RGB; the frame scaled to ``max_side_px``.
    """
    W, H = calib.size_wh
    s = min(1.0, max_side_px / max(W, H))
    w, h = max(1, round(W * s)), max(1, round(H * s))
    img = np.full((h, w, 3), 245, dtype=np.uint8)
    gc, gr = COVERAGE_GRID
    for r in range(gr):
        for c in range(gc):
            if calib.coverage.counts[r, c] == 0:
                x0, x1 = round(c * w / gc), round((c + 1) * w / gc)
                y0, y1 = round(r * h / gr), round((r + 1) * h / gr)
                img[y0:y1, x0:x1] = (250, 215, 215)
    for k in range(1, gc):
        cv2.line(img, (round(k * w / gc), 0), (round(k * w / gc), h - 1), (190, 190, 190), 1)
    for k in range(1, gr):
        cv2.line(img, (0, round(k * h / gr)), (w - 1, round(k * h / gr)), (190, 190, 190), 1)
    cols, rows = calib.spec.pattern_size
    n = max(1, len(calib.used))
    k = 0
    for v in calib.views:
        if v.corners_px is None:
            continue
        if v.status == "used":
            hue = int(180 * k / n)
            k += 1
            col = cv2.cvtColor(np.uint8([[[hue, 220, 200]]]), cv2.COLOR_HSV2RGB)[0, 0].tolist()
        else:
            col = [150, 150, 150]
        p = (v.corners_px + 0.5) * s - 0.5
        if v.ids is None:
            grid = p.reshape(rows, cols, 2)
            quad = np.array([grid[0, 0], grid[0, -1], grid[-1, -1], grid[-1, 0]])
        else:
            quad = cv2.convexHull(p.astype(np.float32)).reshape(-1, 2)
        cv2.polylines(img, [np.round(quad * 16).astype(np.int32)], True, col, 1, cv2.LINE_AA, shift=4)
        for u, vv in p:
            cv2.circle(img, (round(u * 16), round(vv * 16)), 2 * 16, col, -1, cv2.LINE_AA, shift=4)
    cv2.rectangle(img, (0, 0), (w - 1, h - 1), (60, 60, 60), 1)
    label = f"{len(calib.used)} views, RMS {calib.rms_px:.3f} px, {100 * calib.coverage.covered_fraction:.0f} % of cells covered"
    cv2.putText(img, label, (8, h - 10), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (30, 30, 30), 1, cv2.LINE_AA)
    return img
