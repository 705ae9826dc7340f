"""Corner grids: whether a candidate grid is a board's image, and how far its checker pattern goes on.

A grid is the detected corners as an array of shape (rows, cols, 2) in
pixels. The checks fit a board-plane homography to it and read the grey
levels of the squares between its corners: a board's image has convex cells
of one orientation whose colours alternate, and beyond a board of the given
size lies its white margin.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["homography_residual_px"]


def homography_residual_px(corners_px: np.ndarray, grid_xy: np.ndarray) -> float:
    """RMS residual in pixels of a least-squares homography from ``grid_xy`` to ``corners_px``.

    Parameters
    ----------
    corners_px : ndarray of shape (N, 2)
        Image points ``(u, v)``.
    grid_xy : ndarray of shape (N, 2)
        Matching board-plane points (any unit).

    Returns
    -------
    float

    >>> g = np.array([[0, 0], [1, 0], [0, 1], [1, 1], [2, 1.0]])
    >>> round(homography_residual_px(g * 10 + 5, g), 6)
    0.0
    """
    c = np.asarray(corners_px, dtype=np.float64).reshape(-1, 2)
    g = np.asarray(grid_xy, dtype=np.float64).reshape(-1, 2)
    H, _ = cv2.findHomography(g, c, 0)
    if H is None:
        return float("inf")
    p = cv2.perspectiveTransform(g.reshape(-1, 1, 2), H).reshape(-1, 2)
    return float(np.sqrt(np.mean(np.sum((p - c) ** 2, axis=1))))


def _square_px(grid: np.ndarray) -> float:
    """A small-side estimate of the square size in pixels from a (rows, cols, 2) grid."""
    dx = np.linalg.norm(np.diff(grid, axis=1), axis=2).ravel()
    dy = np.linalg.norm(np.diff(grid, axis=0), axis=2).ravel()
    return float(np.percentile(np.concatenate([dx, dy]), 5))


def _sample(gray: np.ndarray, H: np.ndarray, centres_xy: np.ndarray, half: float = 0.15) -> np.ndarray:
    """Median grey level around board points ``centres_xy`` (n, 2, square units); NaN outside the image."""
    o = np.linspace(-half, half, 3)
    ox, oy = np.meshgrid(o, o)
    offs = np.stack([ox.ravel(), oy.ravel()], 1)
    pts = (centres_xy[:, None, :] + offs[None]).reshape(-1, 1, 2)
    uv = cv2.perspectiveTransform(pts, H).reshape(len(centres_xy), -1, 2)
    h, w = gray.shape
    u = np.round(uv[..., 0]).astype(np.int64)
    v = np.round(uv[..., 1]).astype(np.int64)
    inside = np.all((u >= 0) & (u < w) & (v >= 0) & (v < h), axis=1)
    out = np.full(len(centres_xy), np.nan)
    if np.any(inside):
        out[inside] = np.median(gray[v[inside], u[inside]], axis=1)
    return out


def _is_checker_grid(gray: np.ndarray, grid: np.ndarray) -> bool:
    """True when the cells between neighbouring corners alternate dark/light like a checkerboard.

    Rejects lattices of real corners that skip along a diagonal (the SB
    detector can return those on large, strongly foreshortened boards).
    """
    rows, cols = grid.shape[:2]
    gx, gy = np.meshgrid(np.arange(cols, dtype=np.float64), np.arange(rows, dtype=np.float64))
    H, _ = cv2.findHomography(np.stack([gx.ravel(), gy.ravel()], 1), grid.reshape(-1, 2), 0)
    if H is None:
        return False
    cx, cy = np.meshgrid(np.arange(cols - 1) + 0.5, np.arange(rows - 1) + 0.5)
    vals = _sample(gray, H, np.stack([cx.ravel(), cy.ravel()], 1))
    par = ((np.floor(cx) + np.floor(cy)).ravel() % 2).astype(bool)
    if np.any(np.isnan(vals)):
        return False
    a, b = np.median(vals[par]), np.median(vals[~par])
    if abs(a - b) < 15:
        return False
    agree = np.mean((vals > 0.5 * (a + b)) == (par if a > b else ~par))
    return bool(agree >= 0.9)


def _is_convex_grid(grid: np.ndarray) -> bool:
    """True when every cell of the corner grid (rows, cols, 2) is a convex quad turning the same way.

    A board's image, however foreshortened or distorted, keeps its cells
    convex and of one orientation; a lattice whose rows cross or whose
    corners are assigned out of order (SB can return one on a strongly
    foreshortened board) folds some cells over.
    """
    a, b, c, d = grid[:-1, :-1], grid[:-1, 1:], grid[1:, 1:], grid[1:, :-1]

    def turn(p, q, r):
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])

    t = np.stack([turn(a, b, c), turn(b, c, d), turn(c, d, a), turn(d, a, b)])
    return bool(np.all(t > 0) or np.all(t < 0))


def _is_board_grid(gray: np.ndarray, grid: np.ndarray) -> bool:
    """A candidate grid (rows, cols, 2) is a board's image: unfolded cells, checker colours between its corners."""
    return _is_convex_grid(grid) and _is_checker_grid(gray, grid)


def _pattern_continues(gray: np.ndarray, grid: np.ndarray, *, with_edges: bool = False):
    """How many extra rings of squares alternate like a checker beyond each side of ``grid``.

    Returns ``(left, right, top, bottom)`` counts of extra inner-corner lines
    (in grid directions -x, +x, -y, +y), or None when the board's interior
    contrast cannot be read. A board of exactly the detected size gives zeros:
    beyond its outer squares lies the white margin. With ``with_edges``,
    returns ``(counts, off_image)`` instead, where ``off_image`` (4 bools)
    says on which sides the alternation was still going when the next ring
    ran off the image (the board goes on past the image edge there).
    """
    rows, cols = grid.shape[:2]
    gx, gy = np.meshgrid(np.arange(cols, dtype=np.float64), np.arange(rows, dtype=np.float64))
    G = np.stack([gx, gy], -1)
    Hall, _ = cv2.findHomography(G.reshape(-1, 2), grid.reshape(-1, 2), 0)
    if Hall is None:
        return None
    cx, cy = np.meshgrid(np.arange(cols - 1) + 0.5, np.arange(rows - 1) + 0.5)
    inner = _sample(gray, Hall, np.stack([cx.ravel(), cy.ravel()], 1))
    par = ((np.floor(cx) + np.floor(cy)).ravel() % 2).astype(bool)
    contrast = abs(np.nanmedian(inner[par]) - np.nanmedian(inner[~par]))
    if not np.isfinite(contrast) or contrast < 20:
        return None
    n = min(3, rows, cols)
    sides, off_image = [], []
    for axis, sign in ((0, -1), (0, 1), (1, -1), (1, 1)):
        # local homography from the n corner lines nearest this side
        if axis == 0:
            sel = slice(0, n) if sign < 0 else slice(cols - n, cols)
            H, _ = cv2.findHomography(G[:, sel].reshape(-1, 2), grid[:, sel].reshape(-1, 2), 0)
            edge, along = (0.0 if sign < 0 else cols - 1.0), np.arange(rows + 1) - 0.5
        else:
            sel = slice(0, n) if sign < 0 else slice(rows - n, rows)
            H, _ = cv2.findHomography(G[sel].reshape(-1, 2), grid[sel].reshape(-1, 2), 0)
            edge, along = (0.0 if sign < 0 else rows - 1.0), np.arange(cols + 1) - 0.5
        extra, ran_off = 0, False
        for k in range(1, 40):
            off = edge + sign * (k + 0.5)
            pts = np.stack([np.full_like(along, off), along], 1) if axis == 0 else np.stack([along, np.full_like(along, off)], 1)
            vals = _sample(gray, H, pts)
            if np.any(np.isnan(vals)):
                ran_off = True
                break
            alt = np.abs(np.diff(vals))
            if np.median(alt) < 0.5 * contrast:
                break
            extra = k
        sides.append(extra)
        off_image.append(ran_off)
    return (tuple(sides), tuple(off_image)) if with_edges else tuple(sides)


def _neighbour_chebyshev_px(grid: np.ndarray) -> float:
    """A small-side estimate (5th percentile) of the Chebyshev distance between neighbouring corners, diagonals included.

    ``cv2.cornerSubPix``'s window is an axis-aligned square: a neighbour
    whose offset is under its half-size in both axes lies inside it. On a
    board seen edge-on, squares become flat diamonds whose diagonal
    neighbours are much closer in this sense than the square's side.
    """
    steps = (grid[:, 1:] - grid[:, :-1], grid[1:] - grid[:-1], grid[1:, 1:] - grid[:-1, :-1], grid[1:, :-1] - grid[:-1, 1:])
    return float(np.percentile(np.concatenate([np.abs(d).max(axis=-1).ravel() for d in steps]), 5))


def _board_quad_px(grid: np.ndarray, out_squares: float) -> np.ndarray:
    """Image corners (4, 2) of the board grown by ``out_squares`` squares beyond its outermost inner corners."""
    rows, cols = grid.shape[:2]
    gx, gy = np.meshgrid(np.arange(cols, dtype=np.float64), np.arange(rows, dtype=np.float64))
    H, _ = cv2.findHomography(np.stack([gx.ravel(), gy.ravel()], 1), grid.reshape(-1, 2), 0)
    m = out_squares
    q = np.array([[-m, -m], [cols - 1 + m, -m], [cols - 1 + m, rows - 1 + m], [-m, rows - 1 + m]])
    return cv2.perspectiveTransform(q.reshape(-1, 1, 2), H).reshape(-1, 2)
