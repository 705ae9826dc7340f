"""The board's homography fitted to the photo's pixels, not only to its corners.

A corner detector locates each inner corner from the gradients in a small
window around it; on a board that spans a few per cent of a 12 MP frame
that is good to about 0.05 px, and a single-view focal length built from
those corners inherits percent-level errors (the board's foreshortening is
a small signal). Every edge between two squares, along its whole length,
says where the grid lies too. :func:`fit_board_homography` aligns an ideal,
antialiased picture of the squares with the photo by enhanced correlation
(``cv2.findTransformECC`` with a homography: gain and offset free, so
exposure and print contrast do not matter), starting from the homography
of the detected corners. On the 50 synthetic renders of the calibration
tests the fitted grid lies 0.003 to 0.015 px from the true corners where
the detected ones lie 0.03 to 0.3 px off.

The fit assumes a pinhole view of a flat board: callers use it only where
the corners show no lens distortion (the F test of
:func:`calibration.intrinsics.board_intrinsics`), and it is refused when
the fitted grid explains the detected corners clearly worse than their
own least-squares homography does (a shadow across the board, a fold in
the print, a wrong start).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from .board import BoardSpec

__all__ = ["BoardFit", "fit_board_homography", "MIN_CORRELATION", "PX_PER_SQUARE"]

#: Template resolution: pixels per board square in the ideal picture the photo is aligned with.
PX_PER_SQUARE = 32
#: The fit is kept only when the aligned photo correlates with the ideal squares at least this well.
MIN_CORRELATION = 0.7
#: ... and when the fitted grid lies no further from the detected corners (RMS) than
#: this factor times their own homography's residual, plus :data:`_SLACK_PX`.
_MAX_RESIDUAL_RATIO = 1.5
_SLACK_PX = 0.25
_SUPERSAMPLE = 4


@dataclass(frozen=True, eq=False)
class BoardFit:
    """A homography fitted to the board's pixels.

    ``corners_px`` (n, 2): the fitted grid's corners, in the order of the
    corners it was started from; ``homography`` (3, 3): board squares
    (corner ``(i, j)`` at ``(i, j)``, the sub-board's own first corner at
    ``(c0, r0)``) to image pixels; ``correlation``: the final enhanced
    correlation coefficient (1 is a perfect match); ``corner_rms_px``: RMS
    distance from the detected corners to the fitted ones;
    ``homography_rms_px``: the detected corners' own least-squares
    homography residual, for comparison.
    """

    corners_px: np.ndarray
    homography: np.ndarray
    correlation: float
    corner_rms_px: float
    homography_rms_px: float


def _template(n_cols: int, n_rows: int, c0: int, r0: int, P: int) -> np.ndarray:
    """Antialiased ideal squares (float32, 0 or 255) over corners ``c0..c0+n_cols-1`` x ``r0..r0+n_rows-1``.

    The picture reaches half a square beyond the outer corners, so it never
    includes the board's margin. Square (i, j) (corner (i, j) at its
    top-left) is white when i + j is odd.
    """
    q = _SUPERSAMPLE
    W, H = n_cols * P, n_rows * P
    s_u = (np.arange(W * q) + 0.5) / (q * P) - 0.5 + c0
    s_v = (np.arange(H * q) + 0.5) / (q * P) - 0.5 + r0
    par = (np.floor(s_u)[None, :].astype(np.int64) + np.floor(s_v)[:, None].astype(np.int64)) % 2
    return cv2.resize((255.0 * par).astype(np.float32), (W, H), interpolation=cv2.INTER_AREA)


def fit_board_homography(
    gray: np.ndarray,
    corners_px: np.ndarray,
    spec: BoardSpec,
    *,
    cols: tuple[int, int] | None = None,
    rows: tuple[int, int] | None = None,
    px_per_square: int = PX_PER_SQUARE,
    max_iters: int = 100,
) -> BoardFit | None:
    """Fit the homography of the board's squares to the photo's pixels.

    Parameters
    ----------
    gray : ndarray of shape (H, W) and dtype uint8
        The photo, full resolution.
    corners_px : ndarray of shape (spec.cols * spec.rows, 2)
        Detected corners in :func:`calibration.detect_corners` order (the start).
    spec : BoardSpec
    cols, rows : (int, int), optional
        Fit only the sub-board of corner columns ``cols[0] <= i < cols[1]``
        and rows ``rows[0] <= j < rows[1]`` (at least 2 x 2); the whole board
        by default.
    px_per_square : int
        Template resolution.
    max_iters : int
        ECC iterations at most.

    Returns
    -------
    BoardFit or None
        None when the alignment does not converge, correlates below
        :data:`MIN_CORRELATION`, or explains the detected corners clearly
        worse than their own homography (module docstring). ``corners_px``
        covers the sub-board only, row-major.

    Examples
    --------
    >>> import numpy as np
    >>> from calibration.board import BoardSpec
    >>> spec = BoardSpec(5, 4, 0.03)
    >>> P = 20
    >>> u, v = np.meshgrid(np.arange(200), np.arange(180))
    >>> i, j = np.floor((u + 0.5 - 40) / P), np.floor((v + 0.5 - 40) / P)
    >>> gray = np.where((i + j) % 2 == 1, 220, 30).astype(np.uint8)
    >>> true = np.array([(40 + P * (k % 5) - 0.5, 40 + P * (k // 5) - 0.5) for k in range(20)])
    >>> fit = fit_board_homography(gray, true + 0.1, spec)
    >>> bool(np.abs(fit.corners_px - true).max() < 0.05)
    True
    """
    c_lo, c_hi = cols if cols is not None else (0, spec.cols)
    r_lo, r_hi = rows if rows is not None else (0, spec.rows)
    if not (0 <= c_lo and c_lo + 2 <= c_hi <= spec.cols and 0 <= r_lo and r_lo + 2 <= r_hi <= spec.rows):
        raise ValueError(f"`cols` {cols} and `rows` {rows} must select at least 2 x 2 corners of the {spec.name} board")
    if gray.ndim != 2:
        raise ValueError(f"`gray` must have shape (H, W), got {gray.shape}")
    grid_all = np.asarray(corners_px, dtype=np.float64).reshape(spec.rows, spec.cols, 2)
    sub = grid_all[r_lo:r_hi, c_lo:c_hi].reshape(-1, 2)
    jj, ii = np.mgrid[r_lo:r_hi, c_lo:c_hi]
    squares = np.c_[ii.ravel(), jj.ravel()].astype(np.float64)
    H_lsq, _ = cv2.findHomography(squares, sub, 0)
    if H_lsq is None:
        return None
    lsq_rms = _rms(_apply(H_lsq, squares) - sub)
    P = int(px_per_square)
    n_cols, n_rows = c_hi - c_lo, r_hi - r_lo
    tpl = _template(n_cols, n_rows, c_lo, r_lo, P)
    # template pixel (x, y), centres at integers -> board squares
    A = np.array([[1.0 / P, 0, 0.5 / P - 0.5 + c_lo], [0, 1.0 / P, 0.5 / P - 0.5 + r_lo], [0, 0, 1.0]])
    M = H_lsq @ A
    # the photo around the sub-board only (ECC filters its whole input)
    outline = _apply(M, np.array([[0, 0], [tpl.shape[1], 0], [tpl.shape[1], tpl.shape[0]], [0, tpl.shape[0]]], float))
    pad = 8
    h, w = gray.shape
    x0, y0 = (int(max(0, math.floor(v - pad))) for v in outline.min(axis=0))
    x1, y1 = (int(min(n, math.ceil(v + pad))) for v, n in zip(outline.max(axis=0), (w, h)))
    if x1 - x0 < 8 or y1 - y0 < 8:
        return None
    crop = np.ascontiguousarray(gray[y0:y1, x0:x1], dtype=np.float32)
    T = np.array([[1.0, 0, -x0], [0, 1.0, -y0], [0, 0, 1.0]])
    warp0 = T @ M
    warp0 /= warp0[2, 2]
    seen = cv2.warpPerspective(crop, warp0, tpl.shape[::-1], flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
    if not seen.std() > 0:  # nothing but one grey level where the board should be
        return None
    if np.corrcoef(seen.ravel(), tpl.ravel())[0, 1] < 0:  # the other colouring: corner 0's square is white
        tpl = 255.0 - tpl
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, int(max_iters), 1e-7)
    try:
        cc, warp = cv2.findTransformECC(tpl, crop, warp0.astype(np.float32), cv2.MOTION_HOMOGRAPHY, crit, None, 1)
    except cv2.error:  # did not converge
        return None
    H_fit = np.linalg.inv(T) @ warp.astype(np.float64) @ np.linalg.inv(A)
    H_fit /= H_fit[2, 2]
    fitted = _apply(H_fit, squares)
    rms = _rms(fitted - sub)
    if not (np.isfinite(cc) and cc >= MIN_CORRELATION and np.isfinite(rms)) or rms > _MAX_RESIDUAL_RATIO * lsq_rms + _SLACK_PX:
        return None
    return BoardFit(fitted, H_fit, float(cc), rms, lsq_rms)


def _apply(H: np.ndarray, xy: np.ndarray) -> np.ndarray:
    X = np.c_[xy, np.ones(len(xy))] @ H.T
    return X[:, :2] / X[:, 2:]


def _rms(d: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum(d * d, axis=1))))
