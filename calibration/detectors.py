"""OpenCV's two checkerboard detectors, run on downscaled and stretched search copies of a photo.

Corners found on a search copy come back at full resolution (``_to_full``);
the copies are made by ``_resize`` (downscaled), ``_stretch`` and
``_stretched_copy`` (stretched vertically, for boards seen at grazing angles).
"""

from __future__ import annotations

import time

import cv2
import numpy as np

from .grid_checks import _board_quad_px

#: The detectors :func:`detect_corners` can run.
DETECTORS = ("sb", "classic")
_SB_FLAGS = cv2.CALIB_CB_NORMALIZE_IMAGE
_SB_FLAGS_EXHAUSTIVE = cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_EXHAUSTIVE
_CLASSIC_FLAGS = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_FAST_CHECK
# histogram normalisation makes the classic detector much slower on flat, noisy
# floors (seconds), so it only runs as a last try, on a small copy
_CLASSIC_FLAGS_NORMALIZE = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE | cv2.CALIB_CB_FAST_CHECK
_CLASSIC_NORMALIZE_SIDE_PX = 800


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
