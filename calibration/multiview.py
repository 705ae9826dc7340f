"""Multi-view camera calibration from photos of a checkerboard (``arlayout calibrate``).

The steps, each recorded in the result:

1. Detection (:mod:`calibration.views`; ChArUco boards: :mod:`calibration.charuco`):
   every image goes through :func:`calibration.detect_corners` (search on a downscaled copy, sub-pixel refinement at full resolution).
   Images are read in their stored pixel order (EXIF orientation is ignored:
   the sensor's own frame is what is calibrated). A failed image is listed
   with the reason and left out; it does not stop the run.
2. Image sizes: the most common size is the calibration frame. An image of
   the transposed size (a portrait photo whose pixels really are rotated) has
   its corners rotated back into the calibration frame. The direction is
   decided per image: the views of the calibration frame are calibrated
   first, then each rotated view's board is fitted (``solvePnP``) with those
   intrinsics after rotating its corners back clockwise and counter-clockwise,
   and the rotation with the lower reprojection RMS is kept (on the Learning
   OpenCV 3 set the two differ by a factor of 1.5 to 2). When fewer than 3
   views are in the calibration frame (so at most 2 are turned), every
   combination of directions is calibrated and the lowest RMS wins. An
   image of any other size is refused (:class:`ImageSizeMismatch`): a
   calibration run with a wrong image size gives a bad result silently.
3. Calibration: ``cv2.calibrateCameraExtended`` with the flags asked for,
   which also gives per-parameter standard deviations and per-view RMS.
4. Outliers: while the worst view's RMS exceeds both ``3 x`` the median and
   the median plus ``0.5 px``, it is dropped (and named) and the camera is
   calibrated again; at most until half of the views (and at least 3) remain.
5. Checks: corner coverage of the frame on a 4 x 4 grid of cells
   (:mod:`calibration.coverage`; a warning names the empty cells), and monotonic radial distortion up to the image
   corners (a model that folds back maps part of the image wrongly; with
   ``fix_k3=None`` the camera is then refitted with ``k3`` fixed at 0).
"""

from __future__ import annotations

import itertools
import math
from collections import Counter
from dataclasses import dataclass, field

import cv2
import numpy as np

from .board import BoardSpec, board_ambiguity_warning
from .camera import Camera
from .charuco import CharucoSpec
from .coverage import COVERAGE_GRID, Coverage, _coverage
from .errors import CalibrationError
from .intrinsics import write_camera_file
from .views import detect_views

__all__ = [
    "ImageSizeMismatch",
    "NotEnoughViews",
    "ViewResult",
    "MultiViewCalibration",
    "calibrate_detections",
    "calibrate_views",
    "distortion_fold_radius",
    "write_camera_file",
    "OUTLIER_FACTOR",
    "OUTLIER_MIN_EXCESS_PX",
    "MIN_VIEWS",
    "FEW_VIEWS",
]

#: A view is an outlier when its RMS exceeds this many times the median ...
OUTLIER_FACTOR = 3.0
#: ... and the median by at least this many pixels.
OUTLIER_MIN_EXCESS_PX = 0.5
#: Fewest views a calibration is run with.
MIN_VIEWS = 3
#: Below this many views, fixing k3 is advised.
FEW_VIEWS = 10

STD_NAMES = ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3")

_FLAG_NAMES = (
    "CALIB_FIX_ASPECT_RATIO",
    "CALIB_FIX_PRINCIPAL_POINT",
    "CALIB_ZERO_TANGENT_DIST",
    "CALIB_FIX_K3",
)


class ImageSizeMismatch(CalibrationError):
    """Calibration images of different sizes that are not 90-degree rotations of each other."""


class NotEnoughViews(CalibrationError):
    """Fewer than :data:`MIN_VIEWS` images showed the board."""


@dataclass(frozen=True, eq=False)
class ViewResult:
    """One image's part in the calibration.

    Parameters
    ----------
    name : str
    size_wh : (int, int)
        Size of the image as stored.
    status : str
        ``"used"``, ``"dropped"`` (outlier) or ``"failed"`` (no board).
    rotation : str
        ``"none"``; ``"cw"`` when the stored pixels are the calibration
        frame turned 90 degrees clockwise (the corners were turned back
        counter-clockwise); ``"ccw"`` for the opposite.
    corners_px : ndarray of shape (cols * rows, 2) and dtype float64, or None
        Corners in the calibration frame.
    rms_px : float or None
        Reprojection RMS of this view in the final calibration (for dropped
        views: in the calibration that dropped it).
    detector, error : str or None
        As in :class:`ViewDetection`.
    ids : ndarray of shape (n,) or None
        ChArUco corner ids of ``corners_px`` (None for checkerboards).
    """

    name: str
    size_wh: tuple
    status: str
    rotation: str = "none"
    corners_px: np.ndarray | None = None
    rms_px: float | None = None
    detector: str | None = None
    error: str | None = None
    ids: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class MultiViewCalibration:
    """The result of :func:`calibrate_views`.

    Parameters
    ----------
    K : ndarray of shape (3, 3) and dtype float64
    dist_coeffs : ndarray of shape (5,) and dtype float64
        (k1, k2, p1, p2, k3).
    size_wh : (int, int)
        Image size of the calibration frame.
    rms_px : float
        Overall reprojection RMS of the used views.
    std_dev : dict of str to float
        One-sigma uncertainty of ``fx fy cx cy k1 k2 p1 p2 k3`` (0 for fixed ones).
    flags : int
        The ``cv2.CALIB_*`` flags of the final calibration.
    flag_names : tuple of str
    views : tuple of ViewResult
        Every input image, in input order.
    spec : BoardSpec or CharucoSpec
    coverage : Coverage
    fold_radius_px : float or None
        Distance from the principal point where the radial model folds
        back, when that is inside the image; None when it is monotonic.
    warnings : tuple of str
    """

    K: np.ndarray
    dist_coeffs: np.ndarray
    size_wh: tuple
    rms_px: float
    std_dev: dict
    flags: int
    flag_names: tuple
    views: tuple
    spec: BoardSpec
    coverage: Coverage
    fold_radius_px: float | None
    warnings: tuple = field(default=())

    @property
    def used(self) -> tuple:
        """Views the final calibration used."""
        return tuple(v for v in self.views if v.status == "used")

    @property
    def dropped(self) -> tuple:
        """Names of the views dropped as outliers, in input order."""
        return tuple(v.name for v in self.views if v.status == "dropped")

    @property
    def failed(self) -> tuple:
        """Names of the images where no board was found."""
        return tuple(v.name for v in self.views if v.status == "failed")

    @property
    def per_view_rms(self) -> dict:
        """``{name: rms_px}`` of the used views."""
        return {v.name: float(v.rms_px) for v in self.used}

    def intrinsics(self) -> Camera:
        """The result as a :class:`calibration.Camera` without pose (source ``"calibrate"``)."""
        return Camera(self.K, self.dist_coeffs, self.size_wh, None, "calibrate")

    def camera_file_fields(self) -> dict:
        """What :func:`calibration.write_camera_file` writes after the four standard fields, in order.

        ``rms``, ``per_view_rms`` (Nx1, the used views) with ``view_names``,
        ``std_dev`` (a map ``fx`` ... ``k3``), ``board`` (a map: ``type``,
        ``cols``, ``rows``, ``square_m``; for ChArUco ``squares_x``,
        ``squares_y``, ``square_m``, ``marker_m``, ``dictionary``), ``flags``
        (int) with ``flag_names``, ``dropped_views``, ``rotated_views``,
        ``warnings``.
        """
        sp = self.spec
        if isinstance(sp, CharucoSpec):
            board = {"type": "charuco", "squares_x": int(sp.squares_x), "squares_y": int(sp.squares_y),
                     "square_m": float(sp.square_m), "marker_m": float(sp.marker_m), "dictionary": sp.dictionary}
        else:
            board = {"type": "checkerboard", "cols": int(sp.cols), "rows": int(sp.rows), "square_m": float(sp.square_m)}
        used = self.used
        return {
            "rms": float(self.rms_px),
            "per_view_rms": np.array([v.rms_px for v in used], dtype=np.float64).reshape(-1, 1),
            "view_names": [v.name for v in used],
            "std_dev": {k: float(v) for k, v in self.std_dev.items()},
            "board": board,
            "flags": int(self.flags),
            "flag_names": list(self.flag_names),
            "dropped_views": list(self.dropped),
            "rotated_views": [f"{v.name} {v.rotation}" for v in self.views if v.rotation != "none"],
            "warnings": list(self.warnings),
        }

    def summary_lines(self) -> list[str]:
        """Human-readable result: intrinsics with uncertainties, RMS, views, warnings."""
        K, d, s = self.K, self.dist_coeffs, self.std_dev
        out = [
            f"calibrated {len(self.used)} of {len(self.views)} views ({self.size_wh[0]}x{self.size_wh[1]}, "
            f"{_describe(self.spec)})",
            f"fx = {K[0, 0]:.3f} +- {s['fx']:.3f}  fy = {K[1, 1]:.3f} +- {s['fy']:.3f} px",
            f"cx = {K[0, 2]:.3f} +- {s['cx']:.3f}  cy = {K[1, 2]:.3f} +- {s['cy']:.3f} px",
            "dist (k1 k2 p1 p2 k3) = " + " ".join(f"{v:.5g}" for v in d[:5]),
            f"RMS reprojection error {self.rms_px:.4f} px",
            "flags: " + (" | ".join(self.flag_names) or "none"),
            "per-view RMS: " + ", ".join(f"{v.name} {v.rms_px:.3f}" for v in self.used),
        ]
        rot = [f"{v.name} ({v.rotation})" for v in self.views if v.rotation != "none" and v.status != "failed"]
        if rot:
            out.append("rotated back: " + ", ".join(rot))
        if self.dropped:
            out.append(
                "dropped as outliers: "
                + ", ".join(f"{v.name} ({v.rms_px:.2f} px)" for v in self.views if v.status == "dropped")
            )
        if self.failed:
            out.append("no board found: " + ", ".join(self.failed))
        out += [f"warning: {w}" for w in self.warnings]
        return out


def _describe(spec) -> str:
    if isinstance(spec, CharucoSpec):
        return (f"ChArUco {spec.squares_x}x{spec.squares_y} squares of {spec.square_m * 1000:g} mm, "
                f"{spec.marker_m * 1000:g} mm {spec.dictionary} markers")
    return f"{spec.name} inner corners, {spec.square_m * 1000:g} mm squares"


# ----------------------------------------------------------------------------- calibration


def _rotate_back(corners_px: np.ndarray, size_wh: tuple, rotation: str) -> np.ndarray:
    """Corners of an image that is the calibration frame ``size_wh`` turned ``rotation``, in that frame."""
    W, H = size_wh
    u, v = corners_px[:, 0], corners_px[:, 1]
    if rotation == "cw":  # stored u' = H - 1 - y, v' = x
        return np.stack([v, (H - 1) - u], axis=1)
    if rotation == "ccw":  # stored u' = y, v' = W - 1 - x
        return np.stack([(W - 1) - v, u], axis=1)
    return np.array(corners_px, dtype=np.float64)


def _flags(fix_aspect_ratio, fix_principal_point, no_tangential, fix_k3) -> int:
    f = 0
    if fix_aspect_ratio:
        f |= cv2.CALIB_FIX_ASPECT_RATIO
    if fix_principal_point:
        f |= cv2.CALIB_FIX_PRINCIPAL_POINT
    if no_tangential:
        f |= cv2.CALIB_ZERO_TANGENT_DIST
    if fix_k3:
        f |= cv2.CALIB_FIX_K3
    return f


def _flag_names(flags: int) -> tuple:
    return tuple(n for n in _FLAG_NAMES if flags & getattr(cv2, n))


def _calibrate(corners: list, objs: list, size_wh: tuple, flags: int):
    objs = [np.ascontiguousarray(o, dtype=np.float32).reshape(-1, 1, 3) for o in objs]
    imgs = [np.ascontiguousarray(c, dtype=np.float32).reshape(-1, 1, 2) for c in corners]
    K0 = np.eye(3)  # only its aspect ratio (1) is used, by CALIB_FIX_ASPECT_RATIO
    crit = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-12)
    rms, K, D, _, _, std_i, _, per_view = cv2.calibrateCameraExtended(
        objs, imgs, tuple(int(v) for v in size_wh), K0, np.zeros(5), flags=flags, criteria=crit
    )
    std = {n: float(v) for n, v in zip(STD_NAMES, np.asarray(std_i).ravel())}
    if flags & cv2.CALIB_FIX_ASPECT_RATIO:  # fx = aspect * fy: one parameter
        std["fx"] = std["fy"] * float(K[0, 0] / K[1, 1])
    return float(rms), np.asarray(K, np.float64), np.asarray(D, np.float64).ravel()[:5], std, np.asarray(per_view).ravel()


def _pnp_rms(corners_px, obj, K, D) -> float:
    obj = np.ascontiguousarray(obj, dtype=np.float64).reshape(-1, 3)
    img = np.ascontiguousarray(corners_px, dtype=np.float64).reshape(-1, 1, 2)
    ok, rvec, tvec = cv2.solvePnP(obj, img, K, D, flags=cv2.SOLVEPNP_IPPE)
    if not ok:
        return float("inf")
    rvec, tvec = cv2.solvePnPRefineLM(obj, img, K, D, rvec, tvec)
    p, _ = cv2.projectPoints(obj, rvec, tvec, K, D)
    return float(np.sqrt(np.mean(np.sum((p.reshape(-1, 2) - img.reshape(-1, 2)) ** 2, axis=1))))


def distortion_fold_radius(K: np.ndarray, dist_coeffs: np.ndarray, size_wh: tuple) -> float | None:
    """Where OpenCV's radial distortion model stops increasing, if that is inside the image.

    The distorted radius ``r_d(r) = r (1 + k1 r^2 + k2 r^4 + k3 r^6) /
    (1 + k4 r^2 + k5 r^4 + k6 r^6)`` (normalised coordinates) must increase
    from the principal point out to the farthest image corner; where it
    turns back, two scene directions map to one pixel and undistortion
    beyond it is wrong. Tangential terms are left out.

    Parameters
    ----------
    K : ndarray of shape (3, 3)
    dist_coeffs : ndarray of shape (n,), n >= 4
    size_wh : (int, int)

    Returns
    -------
    float or None
        The fold's distance from the principal point in pixels (along the
        x axis scale ``fx``), or None when the model is monotonic over the image.

    >>> K = np.array([[500.0, 0, 320], [0, 500, 240], [0, 0, 1]])
    >>> distortion_fold_radius(K, np.array([-0.2, 0, 0, 0, 0]), (640, 480)) is None
    True
    >>> round(distortion_fold_radius(K, np.array([-0.9, 0, 0, 0, 0]), (640, 480)))
    203
    """
    K = np.asarray(K, dtype=np.float64)
    d = np.zeros(8)
    dd = np.asarray(dist_coeffs, dtype=np.float64).ravel()[:8]
    d[: dd.size] = dd
    k1, k2, k3, k4, k5, k6 = d[0], d[1], d[4], d[5], d[6], d[7]
    w, h = size_wh
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    corners = np.array([[0, 0], [w - 1, 0], [0, h - 1], [w - 1, h - 1]], dtype=np.float64)
    rd_max = float(np.max(np.hypot((corners[:, 0] - cx) / fx, (corners[:, 1] - cy) / fy)))
    r = np.linspace(0.0, 4.0 * rd_max, 8001)
    r2 = r * r
    rd = r * (1 + k1 * r2 + k2 * r2**2 + k3 * r2**3) / (1 + k4 * r2 + k5 * r2**2 + k6 * r2**3)
    drd = np.diff(rd)
    reached = np.nonzero(rd >= rd_max)[0]
    end = int(reached[0]) if reached.size else len(r) - 1
    fold = np.nonzero(drd[:end] <= 0)[0]
    if fold.size == 0 and reached.size:
        return None
    i = int(fold[0]) if fold.size else end
    return float(rd[i] * fx)


def calibrate_detections(
    views,
    spec: BoardSpec,
    *,
    fix_aspect_ratio: bool = False,
    fix_principal_point: bool = False,
    no_tangential: bool = False,
    fix_k3: bool | None = None,
    drop_outliers: bool = True,
) -> MultiViewCalibration:
    """Calibrate from detections made by :func:`detect_views`.

    See the module docstring for the steps, and :func:`calibrate_views` for
    the parameters.

    Raises
    ------
    ImageSizeMismatch
        Images of another size than the majority that are not its 90-degree rotation.
    NotEnoughViews
        Fewer than :data:`MIN_VIEWS` views showed the board.
    """
    views = list(views)
    if not views:
        raise NotEnoughViews(f"no calibration images given: pass at least {MIN_VIEWS} photos of the board")
    frame = _calibration_frame(views)
    W, H = frame
    warnings: list[str] = []
    amb = board_ambiguity_warning(spec) if isinstance(spec, BoardSpec) else None
    if amb:
        warnings.append(amb.split("; arlayout")[0] + " (harmless for calibration)")

    flags = _flags(fix_aspect_ratio, fix_principal_point, no_tangential, fix_k3)
    ok = [i for i, v in enumerate(views) if v.ok]
    if len(ok) < MIN_VIEWS:
        raise NotEnoughViews(
            f"the {spec.name} board was found in {len(ok)} of {len(views)} images; calibration needs at least "
            f"{MIN_VIEWS} (10 to 20 is better): "
            + ("check --charuco (squares), --marker and --dict" if isinstance(spec, CharucoSpec)
               else "check --board (inner corners) and take photos with the whole board in view")
        )
    straight = [i for i in ok if tuple(views[i].size_wh) == frame]
    turned = [i for i in ok if tuple(views[i].size_wh) != frame]
    rotation = {i: "none" for i in range(len(views))}
    corners = {i: np.array(views[i].corners_px, dtype=np.float64) for i in straight}
    board_obj = spec.object_points()
    objs = {i: board_obj if views[i].ids is None else board_obj[views[i].ids] for i in ok}
    if turned:
        _turn_back(views, straight, turned, corners, objs, rotation, frame, flags)
        warnings.append(
            f"{len(turned)} image(s) are {H}x{W}, the 90-degree rotation of the other {len(straight)} ({W}x{H}); "
            "their corners were rotated back: " + ", ".join(f"{views[i].name} ({rotation[i]})" for i in turned)
        )

    used = sorted(corners)
    dropped: dict[int, float] = {}
    keep_at_least = max(MIN_VIEWS, math.ceil(len(used) / 2))

    def fit(flags_):
        nonlocal used
        while True:
            res = _calibrate([corners[i] for i in used], [objs[i] for i in used], frame, flags_)
            per = res[4]
            med = float(np.median(per))
            j = int(np.argmax(per))
            if drop_outliers and len(used) > keep_at_least and per[j] > OUTLIER_FACTOR * med and per[j] > med + OUTLIER_MIN_EXCESS_PX:
                dropped[used[j]] = float(per[j])
                used = used[:j] + used[j + 1:]
                continue
            return res

    rms, K, D, std, per = fit(flags)
    if dropped:
        warnings.append(
            "dropped as outliers (RMS far above the median of the others): "
            + ", ".join(f"{views[i].name} ({e:.2f} px)" for i, e in dropped.items())
        )
    fold = distortion_fold_radius(K, D, frame)
    if fold is not None:
        half_diag = 0.5 * math.hypot(W, H)
        why = (
            f"the radial distortion model turns back {fold:.0f} px from the principal point, inside the image "
            f"(corners up to {half_diag:.0f} px away), so the image's outer part would be undistorted wrongly"
        )
        if fix_k3 is None and not flags & cv2.CALIB_FIX_K3:
            flags2 = flags | cv2.CALIB_FIX_K3
            res2 = fit(flags2)
            fold2 = distortion_fold_radius(res2[1], res2[2], frame)
            if fold2 is None:
                rms, K, D, std, per = res2
                flags, fold = flags2, None
                warnings.append(
                    why + f"; refitted with k3 fixed at 0 (CALIB_FIX_K3): RMS {rms:.3f} px. Pass --fix-k3 to "
                    "do this from the start, or add views whose board reaches the image corners"
                )
            else:
                warnings.append(why + "; fixing k3 does not help: add views whose board reaches the image corners")
        else:
            advice = "fix k3 (--fix-k3, CALIB_FIX_K3)" if not flags & cv2.CALIB_FIX_K3 else "add views"
            warnings.append(why + f"; {advice}, and take views whose board reaches the image corners")
    elif len(used) < FEW_VIEWS and not flags & cv2.CALIB_FIX_K3:
        warnings.append(
            f"only {len(used)} views: k3 is poorly constrained with fewer than {FEW_VIEWS}; consider --fix-k3 "
            "(CALIB_FIX_K3) or more views"
        )

    cov = _coverage([corners[i] for i in used], frame)
    if cov.empty_cells:
        warnings.append(
            f"no corners in {len(cov.empty_cells)} of {cov.counts.size} cells of a "
            f"{COVERAGE_GRID[0]}x{COVERAGE_GRID[1]} grid over the image ({'; '.join(cov.empty_cells)}): the "
            "distortion there is extrapolated; add views with the board near those parts of the frame"
        )

    results = _view_results(views, dict(zip(used, per)), dropped, rotation, corners)
    return MultiViewCalibration(
        K=K, dist_coeffs=D, size_wh=frame, rms_px=rms, std_dev=std, flags=int(flags), flag_names=_flag_names(flags),
        views=tuple(results), spec=spec, coverage=cov, fold_radius_px=fold, warnings=tuple(warnings),
    )


def _calibration_frame(views) -> tuple:
    """The most common image size ``(W, H)`` of ``views``; ImageSizeMismatch for sizes that are not it turned."""
    sizes = Counter(tuple(v.size_wh) for v in views)
    # most common size; among equally common ones the first in input order
    top = max(sizes.values())
    frame = next(tuple(v.size_wh) for v in views if sizes[tuple(v.size_wh)] == top)
    W, H = frame
    bad = [v for v in views if tuple(v.size_wh) not in (frame, (H, W))]
    if bad:
        listed = ", ".join(f"{v.name} ({v.size_wh[0]}x{v.size_wh[1]})" for v in bad[:5]) + (" ..." if len(bad) > 5 else "")
        raise ImageSizeMismatch(
            f"{len(bad)} image(s) differ in size from the other {top} ({W}x{H}) and are not their 90-degree "
            f"rotation: {listed}. Calibrate one camera mode at a time with unresized photos: remove these, "
            "or calibrate them separately"
        )
    return frame


def _turn_back(views, straight, turned, corners, objs, rotation, frame, flags):
    """Rotate the ``turned`` views' corners back into ``frame``, each the way that fits best; fills ``corners`` and ``rotation``."""
    if len(straight) >= MIN_VIEWS:
        _, K, D, _, _ = _calibrate([corners[i] for i in straight], [objs[i] for i in straight], frame, flags)
        for i in turned:
            cand = {r: _rotate_back(views[i].corners_px, frame, r) for r in ("cw", "ccw")}
            err = {r: _pnp_rms(c, objs[i], K, D) for r, c in cand.items()}
            best = min(err, key=err.get)
            rotation[i], corners[i] = best, cand[best]
    else:
        # the frame is the most common size, so here at most 2 views are turned: try every combination
        order = straight + turned
        best = None
        for combo in itertools.product(("cw", "ccw"), repeat=len(turned)):
            pts = [corners[i] for i in straight] + [_rotate_back(views[i].corners_px, frame, r) for i, r in zip(turned, combo)]
            rms0 = _calibrate(pts, [objs[i] for i in order], frame, flags)[0]
            if best is None or rms0 < best[0]:
                best = (rms0, combo, pts)
        for i, r, c in zip(turned, best[1], best[2][len(straight):]):
            rotation[i], corners[i] = r, c


def _view_results(views, rms_of, dropped, rotation, corners) -> list:
    """One ViewResult per view: used (RMS in ``rms_of``), dropped (RMS in ``dropped``) or failed."""
    results = []
    for i, v in enumerate(views):
        if not v.ok:
            results.append(ViewResult(v.name, tuple(v.size_wh), "failed", error=v.error))
            continue
        status = "used" if i in rms_of else "dropped"
        e = rms_of.get(i, dropped.get(i))
        results.append(
            ViewResult(v.name, tuple(v.size_wh), status, rotation[i], corners[i], float(e), v.detector, None, v.ids)
        )
    return results


def calibrate_views(
    images_or_paths,
    spec: BoardSpec,
    *,
    fix_aspect_ratio: bool = False,
    fix_principal_point: bool = False,
    no_tangential: bool = False,
    fix_k3: bool | None = None,
    subpix_window_px: int | None = None,
    drop_outliers: bool = True,
    progress=None,
) -> MultiViewCalibration:
    """Calibrate a camera from several photos of a checkerboard.

    Parameters
    ----------
    images_or_paths : sequence of path or ndarray
        The photos (files are read in stored pixel order, EXIF orientation
        ignored), or arrays of shape (H, W) or (H, W, 3), uint8.
    spec : BoardSpec or CharucoSpec
    fix_aspect_ratio : bool, optional
        Keep ``fx = fy`` (``CALIB_FIX_ASPECT_RATIO``).
    fix_principal_point : bool, optional
        Keep the principal point at the image centre (``CALIB_FIX_PRINCIPAL_POINT``).
    no_tangential : bool, optional
        Tangential terms p1 = p2 = 0 (``CALIB_ZERO_TANGENT_DIST``).
    fix_k3 : bool or None, optional
        True: k3 = 0 (``CALIB_FIX_K3``). False: k3 free. None (default): k3
        free unless the fitted model folds back inside the image, in which
        case it is refitted with k3 fixed (and a warning says so).
    subpix_window_px : int, optional
        See :func:`detect_views`.
    drop_outliers : bool, optional
        Drop outlier views (module docstring, step 4); False keeps every view.
    progress : callable, optional
        ``progress(done, total, view)`` after each image's detection.

    Returns
    -------
    MultiViewCalibration

    Raises
    ------
    ImageUnreadable, ImageSizeMismatch, NotEnoughViews
    """
    views = detect_views(images_or_paths, spec, subpix_window_px=subpix_window_px, progress=progress)
    return calibrate_detections(
        views, spec, fix_aspect_ratio=fix_aspect_ratio, fix_principal_point=fix_principal_point,
        no_tangential=no_tangential, fix_k3=fix_k3, drop_outliers=drop_outliers,
    )
