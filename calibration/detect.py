"""Checkerboard corner detection with a consistent corner order.

Detection runs both of OpenCV's detectors on a downscaled copy of the photo,
refines their corners to sub-pixel at full resolution and keeps the set that
a plane homography fits best.

The corners come back in the order of :mod:`calibration.corner_order`
(row-major, z up towards the camera, the origin fixed by the outer squares'
colour or by the bottom of the image). The detectors and their search copies
are in :mod:`calibration.detectors`, the checks that a grid is a board's
image in :mod:`calibration.grid_checks`, and the errors that say why no board
(or a second one) was found in :mod:`calibration.diagnosis`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import cv2
import numpy as np

from .board import BoardSpec, board_ambiguity_warning
from .corner_order import orient_corners
from .detectors import DETECTORS, _resize, _run_detectors, _stretched_copy
from .diagnosis import _DIAGNOSE_BUDGET_S, _check_single_board, _check_white_border, _diagnose, _name_part, _raise_larger
from .errors import BoardCutOff
from .grid_checks import _is_board_grid, _neighbour_chebyshev_px, _pattern_continues, _square_px, homography_residual_px

__all__ = ["Detection", "detect_corners", "to_gray"]

#: Corners closer to the image edge than the larger of these count as cut off
#: (the outer squares, and the sub-pixel window, would run off the image).
_BORDER_PX = 2.0
_BORDER_SQUARES = 0.25
#: Vertical stretches of the search copy tried when the board is not found as is.
_STRETCH_V = (2.0, 3.0)
#: ``cv2.cornerSubPix``'s window stays this many pixels short of the nearest neighbouring corner
#: (edge-on boards: otherwise the window holds a neighbour and the corners run together)
_REFINE_CLEAR_PX = 4.0


@dataclass(frozen=True, eq=False)
class Detection:
    """Detected inner corners of a checkerboard.

    Parameters
    ----------
    corners_px : ndarray of shape (cols * rows, 2) and dtype float64
        Corners ``(u, v)`` at full resolution, row-major, in the order
        described in :mod:`calibration.corner_order`.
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
    corner by ``_REFINE_CLEAR_PX`` on an edge-on board) and ordered by the rule of
    :mod:`calibration.corner_order`; the detector whose corners a homography fits best wins. A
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
    found, s, stretch_v = _search(gray, small, s, spec, deadline, detectors, max_side_px)
    if not found:
        _check_white_border(small, s, gray, spec, name)
        _diagnose(small, s, spec, name, time.perf_counter() + _DIAGNOSE_BUDGET_S)

    results = _ranked(gray, found, spec)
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


def _search(gray, small, s, spec, deadline, detectors, max_side_px):
    """The tries of :func:`detect_corners`, cheapest first: ``(found, s, stretch_v)`` of the first that finds the board.

    ``found`` is a list of ``(detector, corners_px)`` whose grids are a board's
    image (empty when no try found one); ``s`` the scale of the copy it was
    found on, ``stretch_v`` that copy's vertical stretch.
    """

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
    return found, s, stretch_v


def _ranked(gray, found, spec):
    """Each detector's corners refined and ordered, as ``(residual_px, detector, corners_px, rule, warnings)``, best first."""
    results = []
    for det, c in found:
        c = _refine(gray, c, spec)
        c, rule, warns = orient_corners(c, spec, gray)
        res = homography_residual_px(c, spec.grid_points())
        results.append((res, det, c, rule, warns))
    results.sort(key=lambda r: r[0])
    return results
