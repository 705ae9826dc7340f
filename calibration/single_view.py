"""One photo, one board: intrinsics, floor pose and corners in one call."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from .board import BoardSpec
from .detect import detect_corners, to_gray
from .errors import PoseImplausible
from .intrinsics import CameraIntrinsics, adapt_intrinsics, focal_from_board, load_camera_file
from .pose import solve_floor_pose

__all__ = ["SingleViewCalibration", "calibrate_single_view"]


@dataclass(frozen=True, eq=False)
class SingleViewCalibration:
    """Everything the pipeline needs from the board in one photo.

    ``K`` (3, 3), ``dist_coeffs`` (n,), ``size_wh`` (w, h),
    ``cam_from_floor`` (4, 4; floor metres to OpenCV camera),
    ``intrinsics_source`` (``"camera_file"`` or ``"board"``),
    ``focal_std_px`` (None for camera files), ``corners_px``
    (cols * rows, 2; order of :func:`detect_corners`),
    ``reprojection_rms_px``, ``detector`` and ``warnings``.
    """

    K: np.ndarray
    dist_coeffs: np.ndarray
    size_wh: tuple
    cam_from_floor: np.ndarray
    intrinsics_source: str
    focal_std_px: float | None
    corners_px: np.ndarray
    reprojection_rms_px: float
    detector: str
    warnings: tuple = ()


def calibrate_single_view(
    image: np.ndarray,
    spec: BoardSpec,
    *,
    camera_file: str | os.PathLike | CameraIntrinsics | None = None,
    name: str | None = None,
) -> SingleViewCalibration:
    """Detect the board, get intrinsics, solve the floor pose.

    Intrinsics come from ``camera_file`` when given (a path, or intrinsics
    already read; rotated/scaled to the photo, and of two rotation
    candidates the one the board reprojects better is kept), otherwise from
    the board itself (:func:`focal_from_board`: principal point at the centre,
    no distortion).

    Parameters
    ----------
    image : ndarray of shape (H, W) or (H, W, 3)
        Grey or RGB photo, uint8.
    spec : BoardSpec
    camera_file : path or CameraIntrinsics, optional
    name : str, optional
        Image name for messages.

    Returns
    -------
    SingleViewCalibration

    Raises
    ------
    CheckerboardNotFound, WrongBoardSize, BoardCutOff, CameraFileError,
    IntrinsicsUnreliable, PoseImplausible
    """
    gray = to_gray(image)
    h, w = gray.shape
    det = detect_corners(gray, spec, name=name)
    warnings = list(det.warnings)
    if camera_file is not None:
        intr = camera_file if isinstance(camera_file, CameraIntrinsics) else load_camera_file(camera_file)
        cands = adapt_intrinsics(intr, (w, h)) if intr.size_wh != (w, h) else (intr,)
        best, err = None, None
        for c in cands:
            try:
                pose = solve_floor_pose(det.corners_px, spec, c.K, c.dist_coeffs)
            except PoseImplausible as e:
                err = err or e
                continue
            if best is None or pose.rms_px < best[1].rms_px:
                best = (c, pose)
        if best is None:
            raise err
        c, pose = best
        warnings.extend(c.notes)
        K, dist, source, fstd = c.K, c.dist_coeffs, "camera_file", None
    else:
        f, fstd = focal_from_board(det.corners_px, spec, (w, h))
        K = np.array([[f, 0, (w - 1) / 2.0], [0, f, (h - 1) / 2.0], [0, 0, 1.0]])
        dist = np.zeros(5)
        pose = solve_floor_pose(det.corners_px, spec, K, dist)
        source = "board"
        warnings.append(
            f"intrinsics estimated from the board alone: f = {f:.0f} +- {fstd:.0f} px, principal point at the "
            "image centre, no lens distortion; pass --camera for a calibrated camera"
        )
    return SingleViewCalibration(
        K=np.array(K, dtype=np.float64),
        dist_coeffs=np.array(dist, dtype=np.float64),
        size_wh=(w, h),
        cam_from_floor=np.array(pose.cam_from_floor),
        intrinsics_source=source,
        focal_std_px=fstd,
        corners_px=np.array(det.corners_px),
        reprojection_rms_px=pose.rms_px,
        detector=det.detector,
        warnings=tuple(warnings),
    )
