"""The corner order every caller can rely on.

The corners come back row-major, ``cols`` per row, so corner ``i`` is the
board point ``(i % cols, i // cols)`` in squares, and the floor frame has x
along the first row and y along the first column. The order is fixed by:

1. Handedness: z = x cross y points up, towards the camera (the camera centre
   has positive z in the floor frame). In the image (v down) this means the
   quadrilateral corner 0 -> end of first row -> last corner -> start of last
   row has a negative signed (shoelace) area.
2. Origin, for boards with one odd and one even count: the outer square
   diagonally beyond corner 0 is black (darker than the one beyond the last
   corner, which is white on such boards). This holds in every rotation of
   the photo.
3. Origin, for ambiguous boards (both counts even, or equal): the candidate
   corner nearest the bottom of the image (largest v, i.e. usually nearest the
   camera) becomes corner 0; ties go to the smaller u. Square boards with odd
   counts first keep the two corners with a black outer square, then apply
   this rule. ``Detection.origin_rule`` says which rule decided.
"""

from __future__ import annotations

import cv2
import numpy as np

from .board import BoardSpec

__all__ = ["orient_corners"]


def _signed_area(grid: np.ndarray) -> float:
    q = np.array([grid[0, 0], grid[0, -1], grid[-1, -1], grid[-1, 0]])
    x, y = q[:, 0], q[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _outer_square_darkness(gray: np.ndarray, grid: np.ndarray) -> float | None:
    """Mean grey level of the outer square diagonally beyond ``grid[0, 0]``; None if outside the image."""
    rows, cols = grid.shape[:2]
    gx, gy = np.meshgrid(np.arange(cols, dtype=np.float64), np.arange(rows, dtype=np.float64))
    H, _ = cv2.findHomography(np.stack([gx.ravel(), gy.ravel()], 1), grid.reshape(-1, 2), 0)
    if H is None:
        return None
    o = np.array([-0.35, -0.27, -0.2, -0.13])
    sx, sy = np.meshgrid(o, o)
    pts = cv2.perspectiveTransform(np.stack([sx.ravel(), sy.ravel()], 1).reshape(-1, 1, 2), H).reshape(-1, 2)
    h, w = gray.shape
    u = np.round(pts[:, 0]).astype(int)
    v = np.round(pts[:, 1]).astype(int)
    if np.any((u < 0) | (u >= w) | (v < 0) | (v >= h)):
        return None
    return float(np.median(gray[v, u]))


def orient_corners(corners_px: np.ndarray, spec: BoardSpec, gray: np.ndarray) -> tuple[np.ndarray, str, tuple]:
    """Reorder detected corners to the package's corner-order rule.

    Parameters
    ----------
    corners_px : ndarray of shape (cols * rows, 2)
        Corners in any of the grid orders OpenCV returns (``cols`` per row).
    spec : BoardSpec
    gray : ndarray of shape (H, W) and dtype uint8
        The image, used to read the colour of the outer squares.

    Returns
    -------
    corners_px : ndarray of shape (cols * rows, 2) and dtype float64
    origin_rule : str
        ``"colour"``, ``"colour+bottom"`` or ``"bottom"``.
    warnings : tuple of str
    """
    grid = np.asarray(corners_px, dtype=np.float64).reshape(spec.rows, spec.cols, 2)
    if _signed_area(grid) > 0:  # z would point away from the camera: mirror x
        grid = grid[:, ::-1]
    if spec.cols == spec.rows:
        cands = [np.rot90(grid, k, axes=(0, 1)) for k in range(4)]
    else:
        cands = [grid, grid[::-1, ::-1]]
    warnings: list[str] = []
    odd_even = (spec.cols + spec.rows) % 2 == 1
    both_odd_square = spec.cols == spec.rows and spec.cols % 2 == 1
    rule = "bottom"
    if odd_even or both_odd_square:
        dark = [_outer_square_darkness(gray, c) for c in cands]
        if all(d is not None for d in dark):
            order = np.argsort(dark)
            k = 1 if odd_even else 2
            contrast = dark[order[-1]] - dark[order[k - 1]]
            if contrast >= 20:
                cands = [cands[i] for i in order[:k]]
                rule = "colour" if odd_even else "colour+bottom"
            else:
                warnings.append(
                    f"the outer squares of the {spec.name} board are not clearly black and white "
                    f"(contrast {contrast:.0f} grey levels); origin put at the corner nearest the bottom of the image"
                )
        else:
            warnings.append(
                f"the outer squares of the {spec.name} board are outside the image; "
                "origin put at the corner nearest the bottom of the image"
            )
    if len(cands) > 1:
        cands.sort(key=lambda c: (-c[0, 0, 1], c[0, 0, 0]))
    return np.ascontiguousarray(cands[0].reshape(-1, 2)), rule, tuple(warnings)
