"""Floor pose from the board: ``cam_from_floor`` by PnP."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .board import BoardSpec
from .errors import PoseImplausible

__all__ = ["Pose", "solve_floor_pose", "max_plausible_rms_px"]


@dataclass(frozen=True, eq=False)
class Pose:
    """Camera pose over the floor.

    Parameters
    ----------
    cam_from_floor : ndarray of shape (4, 4) and dtype float64
        Floor point (metres, z up) to OpenCV camera point.
    rms_px : float
        RMS reprojection error of the board corners in pixels.
    """

    cam_from_floor: np.ndarray
    rms_px: float

    @property
    def height_m(self) -> float:
        """Camera centre height above the floor, metres."""
        R, t = self.cam_from_floor[:3, :3], self.cam_from_floor[:3, 3]
        return float((-R.T @ t)[2])


def max_plausible_rms_px(corners_px: np.ndarray, spec: BoardSpec) -> float:
    """Highest reprojection RMS accepted: 10 % of the median square side in pixels, clamped to 0.5 .. 3 px."""
    g = np.asarray(corners_px, dtype=np.float64).reshape(spec.rows, spec.cols, 2)
    d = np.concatenate([np.linalg.norm(np.diff(g, axis=1), axis=2).ravel(), np.linalg.norm(np.diff(g, axis=0), axis=2).ravel()])
    return float(np.clip(0.1 * np.median(d), 0.5, 3.0))


def _pnp(obj, img, K, dist):
    ok, rvec, tvec = cv2.solvePnP(obj, img, K, dist, flags=cv2.SOLVEPNP_IPPE)
    if not ok:
        return None
    rvec, tvec = cv2.solvePnPRefineLM(obj, img, K, dist, rvec, tvec)
    proj, _ = cv2.projectPoints(obj, rvec, tvec, K, dist)
    rms = float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - img.reshape(-1, 2)) ** 2, axis=1))))
    T = np.eye(4)
    T[:3, :3] = cv2.Rodrigues(rvec)[0]
    T[:3, 3] = tvec.ravel()
    return T, rms


def solve_floor_pose(
    corners_px: np.ndarray,
    spec: BoardSpec,
    K: np.ndarray,
    dist_coeffs: np.ndarray,
    *,
    max_rms_px: float | None = None,
) -> Pose:
    """Solve ``cam_from_floor`` from the board's corners.

    ``cv2.solvePnP`` with ``SOLVEPNP_IPPE`` (planar), refined by
    ``cv2.solvePnPRefineLM``; distortion is handled by OpenCV.

    Parameters
    ----------
    corners_px : ndarray of shape (cols * rows, 2)
        Corners in the order of :func:`calibration.detect.detect_corners`.
    spec : BoardSpec
    K : ndarray of shape (3, 3)
    dist_coeffs : ndarray of shape (n,)
    max_rms_px : float, optional
        Reject above this RMS; default :func:`max_plausible_rms_px`.

    Returns
    -------
    Pose

    Raises
    ------
    PoseImplausible
        The RMS exceeds ``max_rms_px`` (wrong intrinsics, a bent board, or
        corners of another board), or the camera would be below the floor
        (corners not in the package's order).
    """
    img = np.ascontiguousarray(np.asarray(corners_px, dtype=np.float64).reshape(-1, 1, 2))
    if img.shape[0] != spec.n_corners:
        raise ValueError(f"`corners_px` must have shape ({spec.n_corners}, 2) for a {spec.name} board, got {np.shape(corners_px)}")
    obj = np.ascontiguousarray(spec.object_points().reshape(-1, 1, 3))
    K = np.asarray(K, dtype=np.float64)
    dist = np.asarray(dist_coeffs, dtype=np.float64).ravel()
    r = _pnp(obj, img, K, dist)
    T, rms = r if r is not None else (np.eye(4), float("inf"))
    limit = max_plausible_rms_px(corners_px, spec) if max_rms_px is None else float(max_rms_px)
    if rms > limit:
        raise PoseImplausible(
            f"the {spec.name} board reprojects with RMS {rms:.2f} px (limit {limit:.2f} px): the camera intrinsics "
            "do not fit this photo (wrong camera file or resolution?) or the board is not flat; "
            "calibrate this camera with `arlayout calibrate` or lay the board flat"
        )
    pose = Pose(T, rms)
    if pose.height_m <= 0:
        raise PoseImplausible(
            "the camera comes out below the floor: the corners are not in detect_corners' order "
            "(z = x cross y must point towards the camera)"
        )
    T.setflags(write=False)
    return pose
