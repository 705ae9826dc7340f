"""The paper sheet around a detected board: its outline in the board's plane, and which standard sheet it is.

A board is printed on a sheet of paper, and the sheet is usually lighter
than the floor it lies on. Its outline, measured in the board's own plane
and in units of the board's squares, gives the square's size in metres once
the sheet is known: an A4 sheet 14.85 squares wide has 20 mm squares.

:func:`measure_sheet` warps a region around the board to a top view of the
board's plane (the homography of the detected corners; one square is
``px_per_square`` pixels), finds on every row and column of that view where
the paper ends (the first lasting drop below the paper's brightness, going
outwards from the board), and takes each side's median. The sheet's edges
are parallel to the board's rows, as printed. :func:`match_sheet` compares
the outline with standard sheets in both orientations and, when the printer
of the board is known (``expected_margins_sq``), with where that printer
puts the board on the sheet.

Board coordinates are in squares: inner corner ``i`` (row-major, as
detected) is at ``(i % cols, i // cols)``, so the printed squares span
``[-1, cols] x [-1, rows]``.

>>> import numpy as np
>>> img = np.full((200, 300), 60, np.uint8)
>>> img[40:160, 50:250] = 235                        # a sheet of 20 x 12 squares at 10 px a square
>>> j, i = np.mgrid[0:4, 0:6]
>>> corners = np.c_[100 + 10 * i.ravel(), 80 + 10 * j.ravel()].astype(float)
>>> out = measure_sheet(img, corners, 6, 4, reach_squares=10)
>>> [round(v, 2) for v in out.bounds_sq]                # pixel centres: the sheet's first column spans 49.5 to 50.5
[-5.05, 14.96, -4.05, 7.96]
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

__all__ = ["SheetOutline", "SheetMatch", "SHEETS_MM", "measure_sheet", "match_sheet"]

#: Standard sheets (width, height) in millimetres, portrait.
SHEETS_MM = {"a4": (210.0, 297.0), "letter": (215.9, 279.4), "a3": (297.0, 420.0)}


@dataclass(frozen=True)
class SheetOutline:
    """The sheet's outline in the board's plane.

    Attributes
    ----------
    bounds_sq : (float, float, float, float)
        ``(x_min, x_max, y_min, y_max)`` of the sheet in board coordinates
        (squares; the printed squares span ``[-1, cols] x [-1, rows]``).
    spread_sq : (float, float, float, float)
        Median absolute deviation of each side's edge positions, squares.
    contrast : float
        Paper brightness minus the floor's just outside it, over the paper's (0 to 1).
    """

    bounds_sq: tuple
    spread_sq: tuple
    contrast: float

    @property
    def size_sq(self) -> tuple[float, float]:
        """Sheet width (along the board's rows) and height, squares."""
        x0, x1, y0, y1 = self.bounds_sq
        return x1 - x0, y1 - y0

    def margins_sq(self, cols: int, rows: int) -> tuple[float, float, float, float]:
        """Paper beyond the printed squares on each side, ``(x_min side, x_max side, y_min side, y_max side)``, squares."""
        x0, x1, y0, y1 = self.bounds_sq
        return -1.0 - x0, x1 - cols, -1.0 - y0, y1 - rows


@dataclass(frozen=True)
class SheetMatch:
    """A standard sheet that fits a measured outline.

    Attributes
    ----------
    paper : str
        Key of the sheet (``"a4"``, ...).
    landscape : bool
        The sheet's long side runs along the board's rows.
    square_m : float
        The square's side this sheet implies, metres.
    size_error : float
        Relative disagreement of the two sides' square sizes (0 for a perfect fit).
    layout_error_sq : float or None
        How far the board sits from where the printer puts it, squares
        (largest of the four margins' errors); None when not known.
    ambiguous_with : tuple of str
        Other sheets that fit as well (same shape, no layout to tell them apart).
    """

    paper: str
    landscape: bool
    square_m: float
    size_error: float
    layout_error_sq: float | None = None
    ambiguous_with: tuple = field(default=())

    @property
    def layout_matches(self) -> bool:
        """The board sits on the sheet where the known printer puts it."""
        return self.layout_error_sq is not None and self.layout_error_sq <= LAYOUT_TOLERANCE_SQ


#: A printer's layout matches when every margin is within this many squares.
LAYOUT_TOLERANCE_SQ = 0.3


def _min_channel(image: np.ndarray) -> np.ndarray:
    """White paper is bright in every channel; a coloured floor is dark in at least one."""
    img = np.asarray(image)
    if img.ndim == 3:
        img = img.min(axis=2)
    return img.astype(np.float32)


def _edge_along(profile: np.ndarray, paper: float, px_per_square: int, min_drop: float):
    """Where one outward profile leaves the paper: fractional index, or None.

    The edge is the first place the (valid, NaN-free) profile drops more than
    ``min_drop`` below ``paper`` and stays down for half a square; its
    position is refined to where the profile crosses the midpoint between the
    paper just before and the floor just after.
    """
    n = profile.size
    hold = max(2, px_per_square // 2)
    low = profile < paper - min_drop
    for k in np.flatnonzero(low):
        if k + hold > n:
            return None
        after = profile[k:k + hold]
        if np.isnan(after).any() or np.mean(after < paper - 0.5 * min_drop) < 0.8:
            continue
        before = profile[max(0, k - hold):k]
        before = before[~np.isnan(before)]
        hi = float(np.median(before)) if before.size else paper
        lo = float(np.median(after))
        mid = 0.5 * (hi + lo)
        j = k
        while j > 0 and profile[j - 1] < mid:
            j -= 1
        if j == 0:
            return None
        a, b = profile[j - 1], profile[j]  # a >= mid > b
        return (j - 1) + float((a - mid) / (a - b)) if a != b else float(j)
    return None


def _side_edge(top, side, box_px, paper, p, min_drop, *, start):
    """One side of the sheet in the top view: ``(edge position in pixels, spread in squares, floor level)`` or None.

    ``side`` 0 to 3 is the x_min, x_max, y_min, y_max side; ``box_px`` the
    printed squares' bounds in the view. One outward profile per row (or
    column) over the board's middle 80 %; the side holds when most of them
    find an edge and those agree.
    """
    x_lo, x_hi, y_lo, y_hi = box_px
    if side < 2:
        lines = np.arange(int(y_lo + 0.1 * (y_hi - y_lo)), int(y_hi - 0.1 * (y_hi - y_lo)))
    else:
        lines = np.arange(int(x_lo + 0.1 * (x_hi - x_lo)), int(x_hi - 0.1 * (x_hi - x_lo)))
    found, lows = [], []
    for ln in lines:
        if side == 0:
            base = int(x_lo) - start
            prof = top[ln, base::-1]
        elif side == 1:
            base = int(x_hi) + start
            prof = top[ln, base:]
        elif side == 2:
            base = int(y_lo) - start
            prof = top[base::-1, ln]
        else:
            base = int(y_hi) + start
            prof = top[base:, ln]
        e = _edge_along(prof, paper, p, min_drop)
        if e is None:
            continue
        found.append(base - e if side in (0, 2) else base + e)
        tail = prof[int(e) + 1:int(e) + 1 + p]
        lows.append(float(np.nanmedian(tail)) if np.isfinite(tail).any() else np.nan)
    if len(found) < max(4, 0.5 * len(lines)):
        return None
    found = np.asarray(found)
    med = float(np.median(found))
    mad = float(np.median(np.abs(found - med)))
    inliers = np.abs(found - med) <= max(0.15 * p, 3 * mad)
    if inliers.mean() < 0.6:
        return None
    return float(np.mean(found[inliers])), mad / p, float(np.nanmedian(lows))


def measure_sheet(
    image: np.ndarray,
    corners_px: np.ndarray,
    cols: int,
    rows: int,
    *,
    px_per_square: int = 16,
    reach_squares: float | None = None,
    min_contrast: float = 0.06,
) -> SheetOutline | None:
    """Outline of the light sheet around a detected board, in the board's plane.

    Parameters
    ----------
    image : ndarray of shape (H, W, 3) or (H, W), dtype uint8
        The photo the corners were detected in.
    corners_px : ndarray of shape (cols * rows, 2)
        Inner corners ``(u, v)``, row-major (corner ``i`` at board point
        ``(i % cols, i // cols)`` squares).
    cols, rows : int
        Inner corners along the board's rows and columns.
    px_per_square : int, optional
        Resolution of the top view.
    reach_squares : float, optional
        How far beyond the printed squares to look; default three quarters
        of the board's longer side, at least 3 squares.
    min_contrast : float, optional
        The floor must be darker than the paper by this fraction of the
        paper's brightness.

    Returns
    -------
    SheetOutline or None
        None when a side of the sheet is not found: out of the picture,
        hidden, or no darker than the paper.
    """
    cols, rows = int(cols), int(rows)
    uv = np.asarray(corners_px, np.float64).reshape(-1, 2)
    if uv.shape[0] != cols * rows:
        raise ValueError(f"`corners_px` must have {cols * rows} rows (cols * rows), got {uv.shape[0]}")
    j, i = np.mgrid[0:rows, 0:cols]
    board_xy = np.c_[i.ravel(), j.ravel()].astype(np.float64)
    H, _ = cv2.findHomography(board_xy, uv, 0)
    if H is None:
        return None
    R = float(reach_squares) if reach_squares is not None else max(3.0, 0.75 * (max(cols, rows) + 1))
    p = int(px_per_square)
    x_org, y_org = -1.0 - R, -1.0 - R  # board point of the top view's pixel (0, 0)
    w_top = int(np.ceil((cols + 1 + 2 * R) * p))
    h_top = int(np.ceil((rows + 1 + 2 * R) * p))
    top_from_board = np.array([[p, 0, -x_org * p], [0, p, -y_org * p], [0, 0, 1.0]])
    img_from_top = H @ np.linalg.inv(top_from_board)
    gray = _min_channel(image)
    top = cv2.warpPerspective(gray, img_from_top, (w_top, h_top), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=-1.0)
    # points of the plane behind the camera (beyond the horizon) map into the picture too: drop them
    X, Y = np.meshgrid(np.arange(w_top, dtype=np.float64), np.arange(h_top, dtype=np.float64))
    w_h = img_from_top[2, 0] * X + img_from_top[2, 1] * Y + img_from_top[2, 2]
    w_board = (H @ [cols / 2, rows / 2, 1.0])[2]
    top[(top < 0) | (np.sign(w_h) != np.sign(w_board))] = np.nan

    def to_px(bx, by):
        return (bx - x_org) * p, (by - y_org) * p

    # the paper's brightness: a band just outside the printed squares, which must be white for a detector
    x_lo, y_lo = to_px(-1.0, -1.0)
    x_hi, y_hi = to_px(cols, rows)
    a, b = int(round(0.15 * p)), int(round(0.45 * p))
    band = np.concatenate([
        top[int(y_lo):int(y_hi), int(x_lo) - b:int(x_lo) - a].ravel(),
        top[int(y_lo):int(y_hi), int(x_hi) + a:int(x_hi) + b].ravel(),
        top[int(y_lo) - b:int(y_lo) - a, int(x_lo):int(x_hi)].ravel(),
        top[int(y_hi) + a:int(y_hi) + b, int(x_lo):int(x_hi)].ravel(),
    ])
    band = band[~np.isnan(band)]
    if band.size < 4 * p:
        return None
    paper = float(np.median(band))
    min_drop = min_contrast * paper
    box_px = (x_lo, x_hi, y_lo, y_hi)
    sides = [_side_edge(top, side, box_px, paper, p, min_drop, start=a) for side in range(4)]
    if any(sd is None for sd in sides):
        return None
    x_min = sides[0][0] / p + x_org
    x_max = sides[1][0] / p + x_org
    y_min = sides[2][0] / p + y_org
    y_max = sides[3][0] / p + y_org
    floor = float(np.nanmedian([s[2] for s in sides]))
    return SheetOutline(
        bounds_sq=(x_min, x_max, y_min, y_max),
        spread_sq=tuple(s[1] for s in sides),
        contrast=(paper - floor) / paper if paper > 0 else 0.0,
    )


def match_sheet(
    outline: SheetOutline,
    cols: int,
    rows: int,
    *,
    sheets_mm: dict | None = None,
    expected_margins_sq=None,
    tolerance: float = 0.025,
) -> list[SheetMatch]:
    """Standard sheets that fit ``outline``, best first.

    Parameters
    ----------
    outline : SheetOutline
    cols, rows : int
        The board's inner corners.
    sheets_mm : dict, optional
        Name to (width, height) in millimetres; default :data:`SHEETS_MM`.
    expected_margins_sq : callable, optional
        ``expected_margins_sq(paper, square_m) -> (x_min, x_max, y_min, y_max)``
        margins in squares where a known printer puts a board of that square
        on that paper, or None when it would not print it; checked in the
        board's four flips (the detected origin may be any black corner).
    tolerance : float, optional
        Largest relative disagreement between the square sizes the sheet's
        two sides give.

    Returns
    -------
    list of SheetMatch
        Sheets whose shape fits within ``tolerance``: those where the board
        sits as the printer puts it first, then by ``size_error``. Sheets of
        the same shape (A4 and A3) that nothing tells apart name each other
        in ``ambiguous_with`` (a printer that scales its margins with the
        square may put the board alike on both).

    >>> out = SheetOutline((-3.425, 11.425, -3.5, 7.0), (0, 0, 0, 0), 0.5)
    >>> m = match_sheet(out, 9, 6)[0]
    >>> m.paper, m.landscape, round(m.square_m, 4)
    ('a4', True, 0.02)
    """
    sheets = SHEETS_MM if sheets_mm is None else sheets_mm
    w_sq, h_sq = outline.size_sq
    if not (w_sq > 0 and h_sq > 0):
        return []
    measured = np.asarray(outline.margins_sq(cols, rows))
    flips = [measured, measured[[1, 0, 2, 3]], measured[[0, 1, 3, 2]], measured[[1, 0, 3, 2]]]
    found = []
    for name, (pw, ph) in sheets.items():
        for landscape in (False, True):
            a_mm, b_mm = (ph, pw) if landscape else (pw, ph)  # along the board's rows, along its columns
            sx, sy = a_mm / w_sq, b_mm / h_sq
            err = abs(sx / sy - 1.0)
            if err > tolerance:
                continue
            square_m = float(np.sqrt(sx * sy)) / 1000.0
            lay_err = None
            if expected_margins_sq is not None:
                want = expected_margins_sq(name, square_m)
                if want is not None:
                    lay_err = float(min(np.max(np.abs(f - np.asarray(want))) for f in flips))
            found.append(SheetMatch(name, landscape, square_m, float(err), lay_err))
    order = {name: k for k, name in enumerate(sheets)}
    # a layout that matches first; then the shape's fit, to a quarter of the tolerance; then the sheets' order
    found.sort(key=lambda m: (not m.layout_matches, round(m.size_error / (0.25 * tolerance)), order[m.paper]))
    out = []
    for m in found:
        same = tuple(o.paper for o in found if o.paper != m.paper and o.layout_matches == m.layout_matches
                     and abs(o.size_error - m.size_error) < 0.25 * tolerance)
        out.append(SheetMatch(m.paper, m.landscape, m.square_m, m.size_error, m.layout_error_sq, same))
    return out
