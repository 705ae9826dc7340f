"""Checkerboard corner detection with a consistent corner order.

Detection runs both of OpenCV's detectors on a downscaled copy of the photo,
refines their corners to sub-pixel at full resolution and keeps the set that
a plane homography fits best.

Corner order (the rule every caller can rely on)
------------------------------------------------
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

import os
import time
from dataclasses import dataclass

import cv2
import numpy as np

from .board import BoardSpec, board_ambiguity_warning
from .errors import BoardCutOff, CheckerboardNotFound, MultipleBoards, NoWhiteBorder, WrongBoardSize

__all__ = ["Detection", "detect_corners", "orient_corners", "homography_residual_px", "to_gray"]

#: The detectors :func:`detect_corners` can run.
DETECTORS = ("sb", "classic")
_SB_FLAGS = cv2.CALIB_CB_NORMALIZE_IMAGE
_SB_FLAGS_EXHAUSTIVE = cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_EXHAUSTIVE
_CLASSIC_FLAGS = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_FAST_CHECK
# histogram normalisation makes the classic detector much slower on flat, noisy
# floors (seconds), so it only runs as a last try, on a small copy
_CLASSIC_FLAGS_NORMALIZE = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_FAST_CHECK
_CLASSIC_NORMALIZE_SIDE_PX = 800
#: Longest side of the copy the size search for error messages runs on, and
#: the time it may take (on top of ``time_budget_s``; calls already started finish).
_DIAGNOSE_SIDE_PX = 800
_DIAGNOSE_BUDGET_S = 1.5
#: Corners closer to the image edge than the larger of these count as cut off
#: (the outer squares, and the sub-pixel window, would run off the image).
_BORDER_PX = 2.0
_BORDER_SQUARES = 0.25
#: Vertical stretches of the search copy tried when the board is not found as is.
_STRETCH_V = (2.0, 3.0)
#: ``cv2.checkChessboard`` misses boards whose squares are smaller than this on
#: the copy it looks at; the second-board check then also looks at a copy
#: enlarged by ``_GATE_UPSCALE``.
_GATE_MIN_SQUARE_PX = 20.0
_GATE_UPSCALE = 2.0
#: ``cv2.cornerSubPix``'s window stays this many pixels short of the nearest neighbouring corner
#: (edge-on boards: otherwise the window holds a neighbour and the corners run together)
_REFINE_CLEAR_PX = 4.0
#: A partial grid of the size search whose corners a homography misses by more
#: than this many squares (RMS) is a lattice of unrelated corners, not a board.
_MAX_PART_RESIDUAL_SQUARES = 0.1
#: Seeds of the SB ``CALIB_CB_LARGER`` search besides the board's own size:
#: a 4x4 seed grows into the visible part of a cut-off board where 3x3 may not.
_LARGER_SEEDS = ((4, 4), (3, 3))


@dataclass(frozen=True, eq=False)
class Detection:
    """Detected inner corners of a checkerboard.

    Parameters
    ----------
    corners_px : ndarray of shape (cols * rows, 2) and dtype float64
        Corners ``(u, v)`` at full resolution, row-major, in the order
        described in the module docstring.
    detector : str
        ``"sb"`` (``findChessboardCornersSB``) or ``"classic"``
        (``findChessboardCorners``): the one whose refined corners fit a
        homography best.
    homography_residual_px : float
        RMS distance between the corners and a board-plane-to-image
        homography fitted to all of them (lens distortion adds to it).
    residuals_px : tuple of (str, float)
        Homography residual of every detector that found the board.
    origin_rule : str
        ``"colour"``, ``"colour+bottom"`` or ``"bottom"``: what fixed corner 0.
    search_scale : float
        Scale of the downscaled copy the board was found on (1 = full size).
    size_wh : (int, int)
        Width and height of the image.
    warnings : tuple of str
        Things the caller should pass on to the user.
    search_stretch_v : float
        Vertical stretch of the search copy the board was found on (1 = none;
        2 for boards seen at grazing angles, see :func:`detect_corners`).
    """

    corners_px: np.ndarray
    detector: str
    homography_residual_px: float
    residuals_px: tuple
    origin_rule: str
    search_scale: float
    size_wh: tuple
    warnings: tuple = ()
    search_stretch_v: float = 1.0

    def __post_init__(self):
        c = np.array(self.corners_px, dtype=np.float64)
        c.setflags(write=False)
        object.__setattr__(self, "corners_px", c)


def to_gray(image: np.ndarray) -> np.ndarray:
    """An 8-bit single-channel copy of ``image``.

    Parameters
    ----------
    image : ndarray of shape (H, W), (H, W, 1), (H, W, 3) or (H, W, 4)
        Grey, RGB or RGBA; dtype uint8, uint16 (scaled down) or float in [0, 1].

    Returns
    -------
    ndarray of shape (H, W) and dtype uint8
    """
    img = np.asarray(image)
    if img.ndim == 3 and img.shape[2] == 1:
        img = img[:, :, 0]
    if img.ndim not in (2, 3) or (img.ndim == 3 and img.shape[2] not in (3, 4)) or min(img.shape[:2]) < 8:
        raise ValueError(f"`image` must have shape (H, W), (H, W, 3) or (H, W, 4) with H, W >= 8, got {img.shape}")
    if img.dtype == np.uint16:
        img = (img >> 8).astype(np.uint8)
    elif img.dtype.kind == "f":
        img = np.clip(np.nan_to_num(img) * 255.0 + 0.5, 0, 255).astype(np.uint8)
    elif img.dtype != np.uint8:
        raise ValueError(f"`image` must have dtype uint8, uint16 or float, got {img.dtype}")
    if img.ndim == 3:
        code = cv2.COLOR_RGB2GRAY if img.shape[2] == 3 else cv2.COLOR_RGBA2GRAY
        img = cv2.cvtColor(np.ascontiguousarray(img), code)
    return np.ascontiguousarray(img)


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


def _refine(gray: np.ndarray, corners_px: np.ndarray, spec: BoardSpec) -> np.ndarray:
    grid = corners_px.reshape(spec.rows, spec.cols, 2)
    # 0.4 of a square, and the nearest neighbour (in the window's own, axis-aligned sense) kept clear of the window
    half = int(np.clip(round(min(0.4 * _square_px(grid), _neighbour_chebyshev_px(grid) - _REFINE_CLEAR_PX)), 2, 25))
    pts = corners_px.astype(np.float32).reshape(-1, 1, 2).copy()
    crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 40, 0.001)
    ref = cv2.cornerSubPix(gray, pts, (half, half), (-1, -1), crit).reshape(-1, 2).astype(np.float64)
    moved = np.linalg.norm(ref - corners_px, axis=1)
    bad = moved > half  # a corner that ran off: keep the detector's own estimate
    ref[bad] = corners_px[bad]
    return ref


def _resize(gray: np.ndarray, max_side_px: int) -> tuple[np.ndarray, float]:
    h, w = gray.shape
    s = min(1.0, float(max_side_px) / max(h, w))
    if s >= 1.0:
        return gray, 1.0
    small = cv2.resize(gray, (max(8, round(w * s)), max(8, round(h * s))), interpolation=cv2.INTER_AREA)
    return small, small.shape[1] / w


def _to_full(c: np.ndarray, s) -> np.ndarray:
    """Search-copy pixels to full-resolution pixels; ``s`` is one scale or ``(sx, sy)``."""
    c = np.asarray(c, dtype=np.float64).reshape(-1, 2)
    return (c + 0.5) / np.asarray(s, dtype=np.float64).reshape(-1)[None, :] - 0.5


def _stretch(small: np.ndarray, s: float, stretch_v: float) -> tuple[np.ndarray, tuple[float, float]]:
    """``small`` stretched vertically by ``stretch_v``; returns the copy and its (sx, sy) scale to full size."""
    h, w = small.shape
    hs = max(8, round(h * stretch_v))
    big = cv2.resize(small, (w, hs), interpolation=cv2.INTER_LINEAR)
    return big, (s, s * hs / h)


def _stretched_copy(gray: np.ndarray, s: float, stretch_v: float) -> tuple[np.ndarray, tuple[float, float]]:
    """Search copy of the full-resolution ``gray`` at scale ``s``, stretched vertically by ``stretch_v``.

    Made from the full-resolution photo (area-averaged where it shrinks), so
    the stretch brings back vertical detail the plain search copy lost.
    Returns the copy and its (sx, sy) scale to full size.
    """
    h, w = gray.shape
    ws, hs = max(8, round(w * s)), max(8, round(h * s * stretch_v))
    big = cv2.resize(gray, (ws, hs), interpolation=cv2.INTER_AREA if hs <= h else cv2.INTER_LINEAR)
    return big, (ws / w, hs / h)


def _board_window(corners_full: np.ndarray, s, spec, shape_hw) -> tuple[int, int, int, int]:
    """Bounding window ``(x0, y0, x1, y1)`` on a search copy of scale ``s`` around a found board, white margin included.

    The board's outer squares and two more squares of margin on each side
    (what the classic detector needs around the pattern to close its quads).
    """
    s_xy = np.asarray(s, dtype=np.float64).reshape(-1)
    grid = (np.asarray(corners_full, np.float64).reshape(spec.rows, spec.cols, 2) + 0.5) * s_xy - 0.5
    quad = _board_quad_px(grid, 3.0)
    h, w = shape_hw
    x0, y0 = np.floor(quad.min(axis=0)).astype(int)
    x1, y1 = np.ceil(quad.max(axis=0)).astype(int) + 1
    return max(0, int(x0)), max(0, int(y0)), min(w, int(x1)), min(h, int(y1))


def _run_detectors(small, s, spec, deadline, detectors, *, mode="quick"):
    """Run the detectors on ``small`` (corners returned at full resolution via scale ``s``).

    When SB finds the board, the classic detector searches only the window of
    that board (:func:`_board_window`), and the whole copy if it fails there.
    ``mode`` is ``"quick"`` (plain SB and the fast classic search; when only
    the classic one finds the board, exhaustive SB as well, so that both can
    be compared), ``"stretched"`` (plain SB and fast classic only: exhaustive SB
    on a failing stretched copy takes seconds), ``"thorough"`` (exhaustive SB, classic with histogram
    normalisation on a copy of at most 800 px) or ``"sb"`` (plain SB only: a
    failing classic search on a 2500 px image can take over ten seconds).
    """
    found = []
    pattern = spec.pattern_size
    sb, classic = "sb" in detectors, "classic" in detectors and mode != "sb"
    if sb and mode != "thorough":
        ok, c = cv2.findChessboardCornersSB(small, pattern, flags=_SB_FLAGS)
        if ok:
            found.append(("sb", _to_full(c, s)))
    if classic and mode != "thorough":
        ok, c = False, None
        if found:  # SB found the board: the classic detector looks at that board's window only (same board, less image)
            x0, y0, x1, y1 = _board_window(found[0][1], s, spec, small.shape)
            ok, c = cv2.findChessboardCorners(small[y0:y1, x0:x1], pattern, flags=_CLASSIC_FLAGS)
            if ok:
                c = np.asarray(c, np.float64).reshape(-1, 2) + (x0, y0)
        if not ok:
            ok, c = cv2.findChessboardCorners(small, pattern, flags=_CLASSIC_FLAGS)
        if ok:
            found.append(("classic", _to_full(c, s)))
    sb_exhaustive = mode == "thorough" or (mode == "quick" and found and found[0][0] == "classic")
    if sb and sb_exhaustive and time.perf_counter() < deadline:
        ok, c = cv2.findChessboardCornersSB(small, pattern, flags=_SB_FLAGS_EXHAUSTIVE)
        if ok:
            found.insert(0, ("sb", _to_full(c, s)))
    if "classic" in detectors and mode == "thorough" and not found and time.perf_counter() < deadline:
        tiny, st = _resize(small, _CLASSIC_NORMALIZE_SIDE_PX)
        ok, c = cv2.findChessboardCorners(tiny, pattern, flags=_CLASSIC_FLAGS_NORMALIZE)
        if ok:
            found.append(("classic", _to_full(c, s * st)))
    return found


def _name_part(name):
    return f" in {os.path.basename(str(name))}" if name else ""


def detect_corners(
    image: np.ndarray,
    spec: BoardSpec,
    *,
    max_side_px: int = 1280,
    time_budget_s: float = 3.0,
    name: str | None = None,
    detectors: tuple[str, ...] = DETECTORS,
) -> Detection:
    """Find the board's inner corners, refined to sub-pixel at full resolution.

    Both ``cv2.findChessboardCornersSB`` and ``cv2.findChessboardCorners``
    (adaptive threshold, fast check) search a copy whose longest side is
    ``max_side_px``. When neither finds the board, further tries run while
    time is left, cheapest first: both on a copy of the same width made from
    the full photo but stretched vertically by 2, then by 3 (a board seen at a grazing angle, far away from an upright camera, is
    squashed vertically into slanted slivers that neither detector takes for
    squares, and the stretch undoes most of that); exhaustive SB and the
    classic detector with histogram normalisation on a copy of at most
    800 px; when the photo is larger than the copy, SB at twice its size. Corners
    are refined with ``cv2.cornerSubPix`` (half-window 0.4 of the smallest
    square side in pixels, 2 to 25 px, and short of the nearest neighbouring
    corner by ``_REFINE_CLEAR_PX`` on an edge-on board) and ordered by the rule in the module
    docstring; the detector whose corners a homography fits best wins. A
    candidate grid with a folded cell (not a board's image) is no detection.

    Parameters
    ----------
    image : ndarray of shape (H, W) or (H, W, 3)
        Grey or RGB photo, uint8.
    spec : BoardSpec
    max_side_px : int, optional
        Longest side of the search copy.
    time_budget_s : float, optional
        Soft bound on the time spent on further tries (the exhaustive SB
        search, histogram normalisation, a second scale); a single OpenCV
        call is not interrupted. When the board is not found, the size
        search behind the error message gets 1.5 s more.
    name : str, optional
        Image name for error messages.
    detectors : tuple of str, optional
        Which of ``"sb"`` and ``"classic"`` to run (both by default).

    Returns
    -------
    Detection

    Raises
    ------
    MultipleBoards
        A second board of the same size is in view (checked on the search
        copy with the found board painted over).
    NoWhiteBorder
        The board is found only with its grey levels inverted, and the ring
        around it is dark: its outer squares touch a dark floor.
    BoardCutOff
        Corners touch the image edge, or only a part of the board was found.
    WrongBoardSize
        No board of ``spec``'s size, but a board of another size was found.
    CheckerboardNotFound
        No board at all.
    """
    bad = [d for d in detectors if d not in DETECTORS] if not isinstance(detectors, str) else [detectors]
    if bad or not detectors:
        raise ValueError(f"`detectors` must be a non-empty tuple drawn from {DETECTORS}, got {detectors!r}")
    t0 = time.perf_counter()
    deadline = t0 + float(time_budget_s)
    gray = to_gray(image)
    h, w = gray.shape
    small, s = _resize(gray, max_side_px)

    def valid(cands):
        return [f for f in cands if _is_board_grid(gray, f[1].reshape(spec.rows, spec.cols, 2))]

    # tries in order of cost; each runs only while nothing has been found and time is left
    tries = [("quick", lambda: (small, s), 1.0)]
    # a board seen at a grazing angle (far away, an upright camera) is squashed vertically into
    # slanted slivers that neither detector takes for squares; a vertically stretched copy undoes most of it
    tries += [("stretched", lambda sv=sv: _stretched_copy(gray, s, sv), sv) for sv in _STRETCH_V]
    tries.append(("thorough", lambda: (small, s), 1.0))
    if s < 1.0 and "sb" in detectors:
        tries.append(("sb", lambda: _resize(gray, 2 * max_side_px), 1.0))
    found, stretch_v = [], 1.0
    for i, (mode, make, sv) in enumerate(tries):
        if i > 0 and time.perf_counter() > deadline - (1.0 if mode == "sb" else 0.0):
            break
        img_i, s_i = make()
        if mode == "sb" and s_i <= s:
            continue
        found = valid(_run_detectors(img_i, s_i, spec, deadline, detectors, mode=mode))
        if found:
            stretch_v = sv
            if mode == "sb":
                s = s_i
            break
    if not found:
        _check_white_border(small, s, gray, spec, name)
        _diagnose(small, s, spec, name, time.perf_counter() + _DIAGNOSE_BUDGET_S)

    results = []
    for det, c in found:
        c = _refine(gray, c, spec)
        c, rule, warns = orient_corners(c, spec, gray)
        res = homography_residual_px(c, spec.grid_points())
        results.append((res, det, c, rule, warns))
    results.sort(key=lambda r: r[0])
    res, det, corners, rule, warns = results[0]

    ext = _pattern_continues(gray, corners.reshape(spec.rows, spec.cols, 2))
    if ext is not None and any(ext):
        _raise_larger(small, s, spec, name, ext, time.perf_counter() + _DIAGNOSE_BUDGET_S)

    margin = np.minimum.reduce([corners[:, 0], corners[:, 1], w - 1 - corners[:, 0], h - 1 - corners[:, 1]])
    limit = max(_BORDER_PX, _BORDER_SQUARES * _square_px(corners.reshape(spec.rows, spec.cols, 2)))
    if np.any(margin < limit):
        raise BoardCutOff(
            f"the {spec.name} board's corners reach the image edge{_name_part(name)} "
            f"({int(np.sum(margin < limit))} closer than {limit:.0f} px, a quarter square or 2 px): re-frame so the whole "
            "board, with its white border, is in view"
        )
    _check_single_board(small, small.shape[1] / w, gray, spec, corners, name, deadline, stretch_v)
    amb = board_ambiguity_warning(spec)
    if amb:
        warns = tuple(warns) + (amb,)
    return Detection(
        corners_px=corners,
        detector=det,
        homography_residual_px=res,
        residuals_px=tuple((r[1], r[0]) for r in results),
        origin_rule=rule,
        search_scale=s,
        size_wh=(w, h),
        warnings=warns,
        search_stretch_v=stretch_v,
    )


def _board_quad_px(grid: np.ndarray, out_squares: float) -> np.ndarray:
    """Image corners (4, 2) of the board grown by ``out_squares`` squares beyond its outermost inner corners."""
    rows, cols = grid.shape[:2]
    gx, gy = np.meshgrid(np.arange(cols, dtype=np.float64), np.arange(rows, dtype=np.float64))
    H, _ = cv2.findHomography(np.stack([gx.ravel(), gy.ravel()], 1), grid.reshape(-1, 2), 0)
    m = out_squares
    q = np.array([[-m, -m], [cols - 1 + m, -m], [cols - 1 + m, rows - 1 + m], [-m, rows - 1 + m]])
    return cv2.perspectiveTransform(q.reshape(-1, 1, 2), H).reshape(-1, 2)


def _check_single_board(small, s, gray, spec, corners, name, deadline, stretch_v=1.0):
    """Raise MultipleBoards when a second board of the same size is in view.

    The found board, with its margin, is painted over on the search copy.
    ``cv2.checkChessboard`` (milliseconds) then says whether another board may
    be there; it misses boards of small squares, so when the found board's
    squares are under 20 px on the search copy it also looks at a copy
    enlarged twice (and, for a board found on a vertically stretched copy, at
    that stretch). Only where it says yes do the detectors look for the
    second board, on that copy.
    """
    grid = (corners.reshape(spec.rows, spec.cols, 2) + 0.5) * s - 0.5
    masked = small.copy()
    quad = _board_quad_px(grid, 2.2)
    cv2.fillConvexPoly(masked, np.round(quad).astype(np.int32), int(np.median(small)))
    h, w = masked.shape
    variants = [(1.0, 1.0)]
    if stretch_v > 1.0:
        variants.append((1.0, float(stretch_v)))
    if _square_px(grid) < _GATE_MIN_SQUARE_PX:
        variants += [(_GATE_UPSCALE, _GATE_UPSCALE * sv) for _, sv in list(variants)]
    others, searched = [], set()
    for fx, fy in variants:
        if (fx, fy) != (1.0, 1.0) and time.perf_counter() > deadline + 1.0:
            break
        img = masked if (fx, fy) == (1.0, 1.0) else cv2.resize(
            masked, (round(w * fx), round(h * fy)), interpolation=cv2.INTER_LINEAR)
        if not cv2.checkChessboard(img, spec.pattern_size):
            continue
        # the detectors find small squares the gate misses: try the copy without the enlargement first
        tries = [(1.0, fy / fx)] + ([(fx, fy)] if fx != 1.0 else [])
        for j, (tx, ty) in enumerate(tries):
            if (tx, ty) in searched or (j > 0 and time.perf_counter() > deadline + 1.0):
                continue
            searched.add((tx, ty))
            im = img if (tx, ty) == (fx, fy) else masked if ty == 1.0 else _stretch(masked, 1.0, ty)[0]
            scale = (s * im.shape[1] / w, s * im.shape[0] / h)
            budget = max(deadline, time.perf_counter() + 1.0)
            if tx == 1.0:
                cands = _run_detectors(im, scale, spec, budget, DETECTORS, mode="stretched")
            else:  # the enlarged copy: only its windows where the gate says yes (a whole tiled floor takes seconds)
                cands = _detect_in_windows(im, scale, spec, budget, (w, h), _GATE_MIN_SQUARE_PX * tx)
            others = [c for _, c in cands if _is_board_grid(gray, c.reshape(spec.rows, spec.cols, 2))]
            if others:
                break
        if others:
            break
    if not others:
        return
    centres = [corners.mean(axis=0), others[0].mean(axis=0)]
    raise MultipleBoards(
        f"found two {spec.name} boards{_name_part(name)}, centred near ({centres[0][0]:.0f}, {centres[0][1]:.0f}) and "
        f"({centres[1][0]:.0f}, {centres[1][1]:.0f}) px: the floor frame would be ambiguous; leave one board in view "
        "(remove or cover the others) and take the photo again",
        centres,
    )


def _detect_in_windows(img, scale, spec, deadline, window_wh, square_px):
    """Run the detectors on the windows of ``img`` where ``cv2.checkChessboard`` says a board may be.

    The caller has passed the whole of ``img`` through that gate.

    The windows are at least ``window_wh`` (the plain search copy's size) and
    twice the size of a board of squares of ``square_px`` with four squares of
    margin, at half-window steps, so any such board lies wholly inside one of
    them (a second board of larger squares passes the gate on the plain copy).
    Detectors on a few windows cost a fraction of a search of the whole
    enlarged copy, which a tiled floor makes slow; and a tiled floor's quads,
    spread over the whole copy, pass the gate there when no window holds a
    board. Corners come back at full resolution, as from :func:`_run_detectors`.
    """
    H, W = img.shape
    side = 2.0 * (max(spec.cols, spec.rows) + 1 + 4) * square_px
    tw, th = min(W, max(int(window_wh[0]), int(side))), min(H, max(int(window_wh[1]), int(side)))
    if (tw, th) == (W, H):  # one window, the whole copy, which the caller's gate has passed
        return _run_detectors(img, scale, spec, deadline, DETECTORS, mode="stretched")
    xs = sorted({*range(0, W - tw + 1, max(1, tw // 2)), W - tw})
    ys = sorted({*range(0, H - th + 1, max(1, th // 2)), H - th})
    fired = [(x, y) for y in ys for x in xs if cv2.checkChessboard(img[y:y + th, x:x + tw], spec.pattern_size)]
    sxy = np.asarray(scale, dtype=np.float64).reshape(-1)
    for k, (x, y) in enumerate(fired):
        if k > 0 and time.perf_counter() > deadline:
            break
        found = _run_detectors(np.ascontiguousarray(img[y:y + th, x:x + tw]), scale, spec, deadline, DETECTORS,
                               mode="stretched")
        if found:
            return [(d, c + np.array([x, y], np.float64) / sxy) for d, c in found]
    return []


def _check_white_border(small, s, gray, spec, name):
    """Raise NoWhiteBorder when the board is found only with its grey levels inverted.

    A board whose outer squares touch a dark floor has no edge the detectors
    can find; inverted, the dark floor becomes the white margin such a board
    lacks, and the classic detector finds it. The ring of the margin, in the
    photo, must then be dark (as dark as the black squares) to confirm.
    """
    inv = 255 - small
    ok, c = cv2.findChessboardCorners(inv, spec.pattern_size, flags=_CLASSIC_FLAGS)
    if not ok:
        return
    c = _to_full(c, s)
    grid = c.reshape(spec.rows, spec.cols, 2)
    if not _is_checker_grid(255 - gray, grid):
        return
    rows, cols = grid.shape[:2]
    gx, gy = np.meshgrid(np.arange(cols, dtype=np.float64), np.arange(rows, dtype=np.float64))
    H, _ = cv2.findHomography(np.stack([gx.ravel(), gy.ravel()], 1), grid.reshape(-1, 2), 0)
    cx, cy = np.meshgrid(np.arange(cols - 1) + 0.5, np.arange(rows - 1) + 0.5)
    cells = _sample(gray, H, np.stack([cx.ravel(), cy.ravel()], 1))
    dark, light = np.percentile(cells, 25), np.percentile(cells, 75)
    ring = np.concatenate([
        np.stack([np.arange(-1, cols + 1, dtype=np.float64), np.full(cols + 2, y)], 1) for y in (-1.5, rows + 0.5)
    ] + [np.stack([np.full(rows + 2, x), np.arange(-1, rows + 1, dtype=np.float64)], 1) for x in (-1.5, cols + 0.5)])
    margin = _sample(gray, H, ring)
    if np.all(np.isnan(margin)) or np.nanmedian(margin) > 0.5 * (dark + light):
        return
    raise NoWhiteBorder(
        f"the {spec.name} board{_name_part(name)} has no white border: its outer squares touch a dark floor "
        f"(grey {np.nanmedian(margin):.0f} around it, its white squares {light:.0f}), so its edge cannot be found; "
        "print it with a white margin of at least one square (`arlayout board` does) or lay it on white paper"
    )


def _sb_size(img, pattern, flags=_SB_FLAGS | cv2.CALIB_CB_LARGER):
    """Size (cols, rows) and corners of the board SB finds with ``CALIB_CB_LARGER``, or None."""
    try:
        ok, c, meta = cv2.findChessboardCornersSBWithMeta(img, pattern, flags)
    except cv2.error:
        return None
    if not ok or c is None or meta is None:
        return None
    rows, cols = meta.shape[:2]
    c = np.asarray(c, dtype=np.float64).reshape(-1, 2)
    if c.shape[0] != rows * cols:
        return None
    return (cols, rows), c


def _grow(img, size, c):
    """Grow a partial board ``size``/``c`` by the checker rings that continue beyond it; verify with the classic detector."""
    grid = c.reshape(size[1], size[0], 2)
    ext = _pattern_continues(img, grid)
    if ext is None or not any(ext):
        return None
    guess = (size[0] + ext[0] + ext[1], size[1] + ext[2] + ext[3])
    for g in (guess, (guess[1], guess[0])):
        ok, c2 = cv2.findChessboardCorners(img, g, flags=_CLASSIC_FLAGS)
        if ok:
            c2 = np.asarray(c2, dtype=np.float64).reshape(-1, 2)
            if _is_board_part(img, g, c2):
                return g, c2
    return None


def _is_board_part(img, size, c) -> bool:
    """True when corners ``c`` of a ``size`` (cols, rows) grid alternate like a checker and fit a plane homography.

    The homography test (RMS residual at most 0.1 square) rejects lattices of
    unrelated corners (window frames, cars, railings) that the SB detector
    can return as small grids and whose few cells happen to alternate.
    """
    cols, rows = size
    grid = np.asarray(c, dtype=np.float64).reshape(rows, cols, 2)
    if not _is_checker_grid(img, grid):
        return False
    gx, gy = np.meshgrid(np.arange(cols, dtype=np.float64), np.arange(rows, dtype=np.float64))
    res = homography_residual_px(grid.reshape(-1, 2), np.stack([gx.ravel(), gy.ravel()], 1))
    return bool(res <= _MAX_PART_RESIDUAL_SQUARES * max(_square_px(grid), 1.0))


def _search_sizes(img, spec, deadline):
    """Boards of any size on ``img``: (size, corners) pairs, validated as checker grids.

    Order: the classic detector on the four sizes one off ``spec`` (cheap and
    exact), then SB with ``CALIB_CB_LARGER`` seeded with ``spec``, a 4x4 and
    a 3x3 pattern (finds larger boards and parts of cut-off ones; a part is
    grown by the checker rings that continue beyond it), then the classic detector
    on sizes up to two off. Stops once a board at least as large as ``spec``
    is found or ``deadline`` has passed.
    """
    found: list[tuple[tuple[int, int], np.ndarray]] = []

    def covers():
        return any(f[0][0] * f[0][1] >= spec.n_corners for f in found)

    def classic(deltas):
        for dc, dr in deltas:
            if time.perf_counter() > deadline:
                return
            size = (spec.cols + dc, spec.rows + dr)
            if min(size) < 3:
                continue
            ok, c = cv2.findChessboardCorners(img, size, flags=_CLASSIC_FLAGS)
            if ok:
                c = np.asarray(c, dtype=np.float64).reshape(-1, 2)
                if _is_board_part(img, size, c):
                    found.append((size, c))
                    return

    near = [(1, 0), (-1, 0), (0, 1), (0, -1)]
    classic(near)
    if covers():
        return found
    for seed in (spec.pattern_size, *_LARGER_SEEDS):
        if time.perf_counter() > deadline:
            break
        r = _sb_size(img, seed)
        if r is not None and _is_board_part(img, *r):
            found.append(r)
            g = _grow(img, *r)
            if g is not None:
                found.append(g)
            if covers():
                return found
    far = sorted(
        ((dc, dr) for dc in range(-2, 3) for dr in range(-2, 3) if (dc, dr) != (0, 0) and (dc, dr) not in near),
        key=lambda d: (abs(d[0]) + abs(d[1]), d),
    )
    classic(far)
    return found


def _as_given(size, spec):
    """``size`` or its transpose, whichever is closer to the counts the user gave."""
    a, b = size
    return (a, b) if abs(a - spec.cols) + abs(b - spec.rows) <= abs(b - spec.cols) + abs(a - spec.rows) else (b, a)


def _diagnose(small, s, spec, name, deadline):
    """Work out why the board was not found and raise the matching error.

    The size search runs on an 800 px copy first, then on the search copy
    itself when that is larger (small boards in large photos).
    """
    img, _ = _resize(small, _DIAGNOSE_SIDE_PX)
    found = _search_sizes(img, spec, deadline)
    if not found and img.shape != small.shape:
        img = small
        found = _search_sizes(img, spec, deadline)
    h, w = img.shape
    where = _name_part(name)
    if not found:
        raise CheckerboardNotFound(
            f"found 0 of {spec.name} inner corners{where}; is the whole board in view, with a white border? "
            "(a board of COLSxROWS inner corners has COLS+1 by ROWS+1 squares)"
        )
    (fc, fr), c = max(found, key=lambda f: f[0][0] * f[0][1])
    grid = c.reshape(fr, fc, 2)
    sq = max(_square_px(grid), 1.0)
    margin = float(np.min([c[:, 0].min(), c[:, 1].min(), w - 1 - c[:, 0].max(), h - 1 - c[:, 1].max()]))
    covers = (fc >= spec.cols and fr >= spec.rows) or (fc >= spec.rows and fr >= spec.cols)
    if not covers and margin >= 2.0 * sq:
        # a part whose checker pattern goes on up to the image edge is cut off, however far its corners are from it
        cont = _pattern_continues(img, grid, with_edges=True)
        if cont is not None and any(cont[1]):
            margin = 0.0
    if not covers and margin >= 2.0 * sq and fc * fr < 0.5 * spec.n_corners:
        raise CheckerboardNotFound(
            f"found 0 of {spec.name} inner corners{where} (only a {fc}x{fr} patch of squares was recognised); "
            "is the whole board in view, evenly lit, with a white border, and is --board right?"
        )
    if not covers and margin < 2.0 * sq:
        pc, pr = _as_given((fc, fr), spec)
        raise BoardCutOff(
            f"found {fc * fr} of {spec.name} inner corners{where} (a {pc}x{pr} part of the board) running off "
            "the image edge: re-frame so the whole board, with its white border, is in view"
        )
    fc, fr = _as_given((fc, fr), spec)
    raise WrongBoardSize(
        f"no {spec.name} board{where}, but a {fc}x{fr} board was found: pass --board {fc}x{fr}",
        (fc, fr),
    )


def _raise_larger(small, s, spec, name, ext, deadline):
    """The detected corners are part of a larger board: find its size and raise WrongBoardSize."""
    img, _ = _resize(small, _DIAGNOSE_SIDE_PX)
    found = [f for f in _search_sizes(img, spec, deadline) if f[0][0] * f[0][1] > spec.n_corners]
    where = _name_part(name)
    if found:
        fc, fr = _as_given(max(found, key=lambda f: f[0][0] * f[0][1])[0], spec)
        msg = f"no {spec.name} board{where}, but a {fc}x{fr} board was found: pass --board {fc}x{fr}"
    else:  # the larger board could not be confirmed: give the estimate from the rings
        fc, fr = _as_given((spec.cols + ext[0] + ext[1], spec.rows + ext[2] + ext[3]), spec)
        msg = (
            f"no {spec.name} board{where}, but the checker pattern continues beyond the {spec.name} corners "
            f"found (a board of about {fc}x{fr}): count the inner corners and pass --board COLSxROWS"
        )
    raise WrongBoardSize(msg, (fc, fr))
