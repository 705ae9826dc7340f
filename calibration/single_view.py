"""One photo, one board: intrinsics, floor pose and corners in one call."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import cv2
import numpy as np

from .board import BoardSpec
from .camera import Camera
from .detect import detect_corners, to_gray
from .errors import IntrinsicsUnreliable, PoseImplausible
from .intrinsics import (
    CameraIntrinsics,
    adapt_intrinsics,
    board_intrinsics,
    focal_from_board_fit,
    focal_from_exif,
    load_camera_file,
    principal_point_focal_std,
)
from .pose import Pose, solve_floor_pose

__all__ = [
    "SingleViewCalibration",
    "calibrate_single_view",
    "EXIF_BOARD_MAX_DISAGREEMENT",
    "BOARD_OVERRIDES_EXIF_SIGMAS",
    "FIT_MAX_DISAGREEMENT_SIGMAS",
    "VAGUE_FOCAL_REL_STD",
]

#: EXIF and board focal estimates further apart than this (relative) are reported.
EXIF_BOARD_MAX_DISAGREEMENT = 0.08
#: ... and when they are also more than this many combined standard deviations apart,
#: the board is used instead of EXIF (the photo was cropped or digitally zoomed, or the tag is wrong).
BOARD_OVERRIDES_EXIF_SIGMAS = 3.0
#: The focal length from the board's pixels (:func:`focal_from_board_fit`) replaces the corners' own
#: only within this many of the corners' standard deviations of it; further off, the fit is distrusted.
FIT_MAX_DISAGREEMENT_SIGMAS = 3.0
#: A board-only focal length whose relative one-sigma uncertainty exceeds this is flagged as vague in the warning.
VAGUE_FOCAL_REL_STD = 0.01


@dataclass(frozen=True, eq=False)
class SingleViewCalibration:
    """Everything the pipeline needs from the board in one photo.

    ``camera`` (a :class:`Camera` posed over the floor: ``cam_from_floor``
    maps floor metres to the OpenCV camera; ``intrinsics_source``
    ``"camera_file"``, ``"exif"`` or ``"board"``; ``focal_std_px`` None for
    camera files), and what only this calibration has: ``corners_px``
    (cols * rows, 2; order of :func:`detect_corners`),
    ``reprojection_rms_px``, ``detector`` and ``warnings``.
    """

    camera: Camera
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
    exif_focal_35mm: float | None = None,
    exif_focal_mm: float | None = None,
    sensor_width_mm: float | None = None,
    detect_time_budget_s: float = 3.0,
    radial: str = "auto",
) -> SingleViewCalibration:
    """Detect the board, get intrinsics, solve the floor pose.

    Intrinsics, in this order of precedence:

    1. ``camera_file`` when given (a path, or intrinsics already read;
       rotated/scaled to the photo, and of two rotation candidates the one
       the board reprojects better is kept).
    2. EXIF focal lengths (:func:`focal_from_exif`: the 35 mm equivalent
       against the 43.27 mm full-frame diagonal, or the true focal length
       with ``sensor_width_mm``), principal point at the image centre, no
       distortion, one-sigma uncertainty 3 % (2 % with a sensor width). The
       board's own estimate is computed too, as a check: when the two differ
       by more than :data:`EXIF_BOARD_MAX_DISAGREEMENT` (8 %) a warning
       says so, and when they are also more than
       :data:`BOARD_OVERRIDES_EXIF_SIGMAS` (3) combined standard deviations
       apart the board is used instead (a cropped or digitally zoomed photo
       may keep the uncropped EXIF focal length). EXIF that does not fit the board at all (pose refused) also
       falls back to the board. Implausible EXIF values are ignored with a
       warning.
    3. The board itself (:func:`board_intrinsics`): the focal length with
       the principal point at the centre and no distortion
       (:func:`focal_from_board`), replaced by a fit of f with radial
       distortion k1 when the board's rows bend as a lens bends them, or by
       a fit of f with the sheet's own bend when they bend as a sheet that
       is not flat does (F tests on the reprojection residuals; a bent
       sheet is never taken for lens distortion). Where neither is adopted,
       the board's homography is also fitted to the photo's pixels
       (:func:`focal_from_board_fit`), which locates the grid more precisely
       than the corners; its focal length and pose are used unless it lies
       more than :data:`FIT_MAX_DISAGREEMENT_SIGMAS` of the corners'
       uncertainty from their estimate. The stated uncertainty
       ``focal_std_px`` includes what not knowing the principal point costs
       in this view (:func:`principal_point_focal_std`), and the warning
       calls the estimate vague when it exceeds :data:`VAGUE_FOCAL_REL_STD` of f.

    Parameters
    ----------
    image : ndarray of shape (H, W) or (H, W, 3)
        Grey or RGB photo, uint8.
    spec : BoardSpec
    camera_file : path or CameraIntrinsics, optional
    name : str, optional
        Image name for messages.
    exif_focal_35mm : float, optional
        EXIF ``FocalLengthIn35mmFilm``, millimetres.
    exif_focal_mm : float, optional
        EXIF ``FocalLength``, millimetres; used only with ``sensor_width_mm``.
    sensor_width_mm : float, optional
        Width of the camera's sensor (its long side), millimetres.
    detect_time_budget_s : float
        Wall time the board search may take (``detect_corners``'s
        ``time_budget_s``).
    radial : {"auto", "never"}
        Board-only intrinsics: ``"never"`` takes the lens as distortion-free
        without trying the k1 fit (:func:`board_intrinsics`).

    Returns
    -------
    SingleViewCalibration

    Raises
    ------
    CheckerboardNotFound, WrongBoardSize, BoardCutOff, NoWhiteBorder,
    MultipleBoards, CameraFileError, IntrinsicsUnreliable (board-only
    intrinsics, or EXIF that is refused and a board that cannot stand in),
    PoseImplausible
    """
    gray = to_gray(image)
    h, w = gray.shape
    det = detect_corners(gray, spec, name=name, time_budget_s=detect_time_budget_s)
    warnings = list(det.warnings)
    if camera_file is not None:
        K, dist, source, fstd, pose = _camera_file_intrinsics(det, spec, camera_file, (w, h), warnings)
    else:
        exif = _exif_focal((w, h), exif_focal_35mm, exif_focal_mm, sensor_width_mm, warnings)
        board_f, board_err, fitted = _board_focal(gray, det, spec, (w, h), radial, exif, warnings)
        K = dist = pose = None
        fstd = None
        if exif is not None:
            K, dist, pose, fstd, source, note = _exif_intrinsics(exif, board_f, fitted, det, spec, (w, h))
            warnings.append(note)
        if pose is None:
            if board_f is None:
                raise board_err
            K, dist, pose, fstd, source = _board_only_intrinsics(board_f, fitted, det, spec, (w, h), exif, warnings)
    return SingleViewCalibration(
        camera=Camera(K, dist, (w, h), pose.cam_from_floor, source, fstd),
        corners_px=np.array(det.corners_px),
        reprojection_rms_px=pose.rms_px,
        detector=det.detector,
        warnings=tuple(warnings),
    )



def _camera_file_intrinsics(det, spec, camera_file, size_wh, warnings):
    """``(K, dist, source, focal_std_px, pose)`` from a camera file: of its rotation candidates, the one that reprojects best."""
    w, h = size_wh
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
    return K, dist, source, fstd, pose


def _exif_focal(size_wh, exif_focal_35mm, exif_focal_mm, sensor_width_mm, warnings):
    """:func:`focal_from_exif`'s ``(f, std, how)``, or None (with a warning) when EXIF gives none that can be used."""
    w, h = size_wh
    exif = None
    if exif_focal_35mm is not None or exif_focal_mm is not None:
        try:
            exif = focal_from_exif((w, h), focal_35mm=exif_focal_35mm, focal_mm=exif_focal_mm, sensor_width_mm=sensor_width_mm)
        except ValueError as e:
            warnings.append(f"EXIF focal length ignored: {e}")
        if exif is None and exif_focal_35mm is None and exif_focal_mm is not None and sensor_width_mm is None:
            warnings.append(
                f"EXIF gives the lens's focal length ({exif_focal_mm:g} mm) but no 35 mm equivalent, and the sensor "
                "size is unknown: it cannot be turned into pixels; the focal length comes from the board"
            )
    return exif


def _board_focal(gray, det, spec, size_wh, radial, exif, warnings):
    """The board's own intrinsics: ``(board_f, board_err, fitted)``.

    ``board_f`` is :func:`board_intrinsics`'s ``(f, std, dist, note)`` (its
    focal length from the pixels' fit where that is trusted, the principal
    point's uncertainty added), or None with ``board_err`` when the board
    cannot give one and EXIF can stand in; ``fitted`` the fitted grid's
    corners, or None.
    """
    w, h = size_wh
    board_f = board_err = None
    try:
        board_f = board_intrinsics(det.corners_px, spec, (w, h), radial=radial)
    except IntrinsicsUnreliable as e:
        if exif is None:
            raise
        board_err = e
    fitted = None  # corners of the board's homography fitted to its pixels, where the corners show no distortion
    if board_f is not None and board_f[3] is None:
        fit = focal_from_board_fit(gray, det.corners_px, spec, (w, h))
        why = None if fit is None else _fit_disagreement(board_f[0], board_f[1], fit[0])
        if why is not None:
            warnings.append(why)
            fit = None
        if fit is not None:
            board_f = (fit[0], fit[1], board_f[2], None)
            fitted = fit[2]
    if board_f is not None:  # the principal point is a guess: its uncertainty is the focal length's too
        pp_std = principal_point_focal_std(det.corners_px if fitted is None else fitted, spec, (w, h))
        board_f = (board_f[0], math.hypot(board_f[1], pp_std), *board_f[2:])
    return board_f, board_err, fitted


def _exif_intrinsics(exif, board_f, fitted, det, spec, size_wh):
    """EXIF intrinsics checked against the board: ``(K, dist, pose, focal_std_px, source, note)``.

    ``source`` is ``"board"`` (and ``K``, ``dist``, ``pose`` None) when the
    board overrides EXIF; ``note`` says what was decided and why.
    """
    w, h = size_wh
    K = dist = pose = None
    f, fstd, how = exif
    source = "exif"
    note = f"intrinsics from the {how}: f = {f:.0f} +- {fstd:.0f} px, principal point at the image centre, no lens distortion"
    if board_f is None:
        note += "; the board could not check it (its own estimate is unreliable in this view)"
    else:
        fb, sb = board_f[:2]
        gap = (f - fb) / fb
        sigmas = abs(f - fb) / math.hypot(fstd, sb)
        if abs(gap) > EXIF_BOARD_MAX_DISAGREEMENT:
            if sigmas > BOARD_OVERRIDES_EXIF_SIGMAS:
                note = (
                    f"the {how} gives f = {f:.0f} px but the board gives {fb:.0f} +- {sb:.0f} px "
                    f"({100 * gap:+.0f} %, {sigmas:.0f} sigma): used the board's (is the photo cropped or digitally zoomed, or its EXIF wrong?)"
                )
                source = "board"
            else:
                note += (
                    f"; the board's estimate {fb:.0f} +- {sb:.0f} px disagrees by {100 * gap:+.0f} % "
                    f"(only {sigmas:.1f} sigma, within the uncertainties): "
                    "used EXIF; if the photo was cropped or zoomed, pass --camera"
                )
        else:
            note += f"; the board's estimate {fb:.0f} +- {sb:.0f} px agrees ({100 * gap:+.1f} %)"
    if source == "exif":
        K = np.array([[f, 0, (w - 1) / 2.0], [0, f, (h - 1) / 2.0], [0, 0, 1.0]])
        dist = np.zeros(5)
        try:
            pose = _floor_pose(det.corners_px, fitted, spec, K, dist)
        except PoseImplausible as e:
            if board_f is None:
                raise
            note = f"the {how} gives f = {f:.0f} px, which does not fit the board ({e}); used the board's focal length"
            source = "board"
    return K, dist, pose, fstd, source, note


def _board_only_intrinsics(board_f, fitted, det, spec, size_wh, exif, warnings):
    """``(K, dist, pose, focal_std_px, "board")`` from the board's own estimate, with the warning that says so."""
    w, h = size_wh
    f, fstd, dist, model_note = board_f
    K = np.array([[f, 0, (w - 1) / 2.0], [0, f, (h - 1) / 2.0], [0, 0, 1.0]])
    pose = _floor_pose(det.corners_px, fitted, spec, K, dist)
    source = "board"
    if model_note is not None:
        warnings.append(model_note)
    if exif is None:
        lens = "no lens distortion" if dist[0] == 0 else f"radial distortion k1 = {dist[0]:+.3f}"
        how = "" if fitted is None else " (its homography fitted to the photo's pixels)"
        vague = ""
        if fstd > VAGUE_FOCAL_REL_STD * f:
            vague = (f" (+-{100 * fstd / f:.1f} %: this view of the board cannot pin the focal length down to "
                     f"{100 * VAGUE_FOCAL_REL_STD:g} %, so sizes and distances may be off by as much)")
        warnings.append(
            f"intrinsics estimated from the board alone{how}: f = {f:.0f} +- {fstd:.0f} px{vague}, principal "
            f"point at the image centre, {lens}; pass --camera for a calibrated camera"
        )
    return K, dist, pose, fstd, source

def _fit_disagreement(f_corners: float, std_corners: float, f_fit: float) -> str | None:
    """Why the pixels' focal length ``f_fit`` is distrusted, or None when it lies within :data:`FIT_MAX_DISAGREEMENT_SIGMAS`."""
    if abs(f_fit - f_corners) <= FIT_MAX_DISAGREEMENT_SIGMAS * std_corners:
        return None
    return (f"the board's pixels give f = {f_fit:.0f} px, the corners {f_corners:.0f} +- {std_corners:.0f} px: too far "
            "apart, kept the corners' estimate (is part of the board shaded, creased or covered?)")


def _floor_pose(corners_px: np.ndarray, fitted_px: np.ndarray | None, spec: BoardSpec, K, dist) -> Pose:
    """The floor pose from the detected corners or, when given, from the fitted grid ``fitted_px``.

    The detected corners are solved first either way, so an implausible
    reprojection is refused as before; the RMS reported is always against
    the detected corners (the fitted grid reprojects almost exactly by
    construction).
    """
    pose = solve_floor_pose(corners_px, spec, K, dist)
    if fitted_px is None:
        return pose
    fine = solve_floor_pose(fitted_px, spec, K, dist)
    T = fine.cam_from_floor
    rvec = cv2.Rodrigues(T[:3, :3])[0]
    proj, _ = cv2.projectPoints(spec.object_points().reshape(-1, 1, 3), rvec, T[:3, 3], K, np.asarray(dist, np.float64))
    d = proj.reshape(-1, 2) - np.asarray(corners_px, np.float64).reshape(-1, 2)
    return Pose(T, float(np.sqrt(np.mean(np.sum(d * d, axis=1)))))
