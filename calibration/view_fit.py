"""One view of the board fitted with a lens's radial distortion and the printed sheet's bend.

Both bend the board's straight rows in the photo: a lens about the
principal point, a sheet that does not lie flat (bowed, curled, sagging by
a few millimetres) over the board itself. :func:`fit_view` fits the focal
length and the pose with either, both or neither, so that
:func:`calibration.intrinsics.board_intrinsics` can tell them apart by F
tests on the residuals.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

__all__ = ["project_view", "fit_view", "sheet_height_range_m"]


def project_view(params, board_xy, cx, cy, k1: bool, bend: bool, scale_m: float) -> np.ndarray:
    """Pixels (n, 2) of board points ``board_xy`` (n, 2; metres) for :func:`fit_view`'s ``params``.

    ``params``: f, rvec (3), tvec (3), then k1 when ``k1``, then the bend's
    three quadric coefficients when ``bend`` (height ``scale_m * (a u^2 + b v^2
    + c u v)`` with ``(u, v) = board_xy / scale_m``).
    """
    f, R, t = params[0], cv2.Rodrigues(params[1:4])[0], params[4:7]
    z = np.zeros(len(board_xy))
    if bend:
        u, v = board_xy[:, 0] / scale_m, board_xy[:, 1] / scale_m
        a, b, c = params[-3:]
        z = scale_m * (a * u * u + b * v * v + c * u * v)
    X = np.column_stack([board_xy, z]) @ R.T + t
    x, y = X[:, 0] / X[:, 2], X[:, 1] / X[:, 2]
    radial = 1.0 + params[7] * (x * x + y * y) if k1 else 1.0
    return np.column_stack([f * x * radial + cx, f * y * radial + cy])


def fit_view(obj, img, f0, cx, cy, *, k1: bool, bend: bool, max_iter: int = 60):
    """One view, principal point at ``(cx, cy)``, square pixels: least-squares f and pose, with k1 and/or the sheet's bend.

    The bend is a quadric height over the board (centred on it), the shape
    of a sheet bowed, curled or sagging by a few millimetres; a sheet that
    is not flat bends the board's rows in the photo as lens distortion
    does, and this model lets the two be told apart. Levenberg-Marquardt
    with a numerical Jacobian, started from ``f0`` and the pose of the flat
    board.

    Parameters
    ----------
    obj : ndarray of shape (n, 1, 3) or (n, 3)
        Board points, metres (z = 0).
    img : ndarray of shape (n, 1, 2) or (n, 2)
        Their pixels.

    Returns
    -------
    (ndarray, float, float) or None
        The parameters (see :func:`project_view`; ``board_xy`` centred on
        the board), the residual sum of squares (px^2) and the one-sigma
        uncertainty of f from the fit's covariance (the other parameters
        marginalised), px; None when the pose cannot be started.
    """
    obj = np.asarray(obj, np.float64).reshape(-1, 3)
    img = np.asarray(img, np.float64).reshape(-1, 2)
    xy = obj[:, :2] - obj[:, :2].mean(axis=0)
    scale = float(np.abs(xy).max()) or 1.0
    K = np.array([[f0, 0, cx], [0, f0, cy], [0, 0, 1.0]])
    ok, rvec, tvec = cv2.solvePnP(np.column_stack([xy, np.zeros(len(xy))]), img, K, None, flags=cv2.SOLVEPNP_IPPE)
    if not ok:
        return None
    p = np.concatenate([[f0], rvec.ravel(), tvec.ravel(), [0.0] * k1, [0.0] * (3 * bend)])
    step = np.concatenate([[1e-6 * f0], [1e-7] * 3, [1e-7 * float(np.linalg.norm(tvec))] * 3, [1e-7] * (k1 + 3 * bend)])

    def residual(q):
        return (project_view(q, xy, cx, cy, k1, bend, scale) - img).ravel()

    def jacobian(q):
        return np.column_stack([(residual(q + d) - residual(q - d)) / (2 * s) for d, s in zip(np.eye(q.size) * step, step)])

    r, damping = residual(p), 1e-3
    for _ in range(max_iter):
        J = jacobian(p)
        A, g = J.T @ J, J.T @ r
        while damping < 1e8:
            dp = np.linalg.solve(A + damping * np.diag(np.diag(A) + 1e-12), -g)
            r2 = residual(p + dp)
            if r2 @ r2 < r @ r:
                p, r, damping = p + dp, r2, damping * 0.3
                break
            damping *= 10
        if damping >= 1e8 or abs(dp[0]) < 1e-9 * f0:
            break
    rss = float(r @ r)
    J = jacobian(p)
    try:
        cov = np.linalg.inv(J.T @ J) * rss / max(r.size - p.size, 1)
        f_std = math.sqrt(cov[0, 0]) if cov[0, 0] > 0 else float("inf")
    except np.linalg.LinAlgError:
        f_std = float("inf")
    return p, rss, f_std


def sheet_height_range_m(params, obj) -> float:
    """Height range (max - min) over the board's corners of :func:`fit_view`'s fitted bend, metres."""
    xy = np.asarray(obj, np.float64).reshape(-1, 3)[:, :2]
    xy = xy - xy.mean(axis=0)
    scale = float(np.abs(xy).max()) or 1.0
    u, v = xy[:, 0] / scale, xy[:, 1] / scale
    a, b, c = params[-3:]
    z = scale * (a * u * u + b * v * v + c * u * v)
    return float(z.max() - z.min())
