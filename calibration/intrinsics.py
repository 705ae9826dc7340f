"""Camera intrinsics: from an OpenCV camera file, from EXIF focal lengths, or estimated from the board.

Camera files are OpenCV FileStorage YAML or XML with ``camera_matrix`` and
``distortion_coefficients`` (``M1``/``D1``, ``cameraMatrix``/``distCoeffs``
and ``K``/``D`` are accepted too) and optionally ``image_width`` and
``image_height``. A photo taken at another resolution with the same aspect
scales ``K``; a photo that is the portrait rotation of the calibration
(width and height swapped) rotates ``K`` and the tangential distortion.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import cv2
import numpy as np

from .board import BoardSpec
from .camera import Camera
from .errors import CameraFileError, IntrinsicsUnreliable
from .view_fit import fit_view, sheet_height_range_m

__all__ = [
    "CameraIntrinsics",
    "load_camera_file",
    "adapt_intrinsics",
    "read_camera_file",
    "write_camera_file",
    "focal_from_board",
    "focal_from_board_fit",
    "board_intrinsics",
    "focal_from_exif",
    "FULL_FRAME_DIAGONAL_MM",
    "EXIF_35MM_REL_STD",
    "EXIF_SENSOR_REL_STD",
    "MIN_TILT_DEG",
    "MAX_REL_FOCAL_STD",
    "PRINCIPAL_POINT_REL_STD",
    "principal_point_focal_std",
]

_K_KEYS = ("camera_matrix", "cameraMatrix", "M1", "K")
_D_KEYS = ("distortion_coefficients", "distCoeffs", "dist_coeffs", "D1", "D")
#: Single-view focal estimates need the board tilted at least this much from fronto-parallel.
MIN_TILT_DEG = 12.0
#: ... and a relative one-sigma focal uncertainty below this.
MAX_REL_FOCAL_STD = 0.10
#: A one-view fit of f with radial distortion k1 replaces the fit of f alone when its F statistic
#: ((RSS_f - RSS_fk1) / (RSS_fk1 / (2n - 8))) exceeds this: the rows and columns of the board bend
#: more than corner noise explains. On 50 renders without distortion the statistic stays under 14;
#: on the Learning OpenCV 3 phone's calibration views it is 41 to 558 on 18 of 23 (0 to 22 on the
#: others), and 61 and 158 on the two birdseye photos.
RADIAL_MIN_F = 25.0
#: ... and |k1| below this (a normalised radius of 1 is about 45 degrees off axis).
RADIAL_MAX_ABS_K1 = 0.5
#: ... and k1 must also explain the corners better than a sheet that is not flat: its F statistic over
#: the fit of f with the sheet's bend (a quadric height over the board, :func:`calibration.view_fit.fit_view`) must exceed
#: this. A sheet bowed or curled by 3 mm gives 1 to 9 where the F test alone gives 120 to 140; OpenCV's
#: left views (a lens with k1 = -0.27) give 390 to 6400.
RADIAL_MIN_F_OVER_BEND = 25.0
#: Where k1 is not adopted, f is fitted with the sheet's bend when that explains the corners better than a
#: flat sheet with an F statistic (3 degrees of freedom) above this: flat renders give 0 to 5, renders of a
#: sheet bent by 2 mm 100 to 580, real photos of sheets lying on a floor or a table up to 160.
SHEET_MIN_F = 50.0
#: One-sigma offset of a camera's principal point from the image centre, per axis, as a fraction of the
#: image's size along it. Single-view estimates put the principal point at the centre; calibrated cameras
#: put it 1.8 % and 3.3 % off (Learning OpenCV 3's phone), 3.6 % and 0.8 % (OpenCV's left views).
PRINCIPAL_POINT_REL_STD = 0.025
#: Diagonal of the 36 x 24 mm frame that 35 mm equivalent focal lengths refer to.
FULL_FRAME_DIAGONAL_MM = math.hypot(36.0, 24.0)
#: One-sigma relative error assumed for a focal length from ``FocalLengthIn35mmFilm``:
#: the tag is a whole number of millimetres (26 mm +- 0.5 mm is already +-1.9 %), makers
#: differ on whether it matches the diagonal or the width, and lens distortion
#: correction crops the frame a little.
EXIF_35MM_REL_STD = 0.03
#: One-sigma relative error assumed for ``FocalLength`` with a stated sensor width
#: (nominal sensor sizes and focal lengths are rounded by their makers).
EXIF_SENSOR_REL_STD = 0.02
#: Plausible 35 mm equivalent focal lengths (fisheye to long telephoto); outside, EXIF is ignored.
EXIF_35MM_RANGE_MM = (8.0, 1200.0)


@dataclass(frozen=True, eq=False)
class CameraIntrinsics:
    """A camera file's intrinsics (or a photo's fit of them): a :class:`Camera` without pose, and its notes.

    Parameters
    ----------
    camera : Camera
        ``cam_from_floor`` None; ``intrinsics_source`` says where it came
        from, e.g. ``"camera_file:intrinsics.xml"``; ``size_wh`` ``(0, 0)``
        when the file has no image size.
    notes : tuple of str
        What was assumed or changed (scaling, rotation, missing size).

    ``K``, ``dist_coeffs``, ``size_wh`` and ``source`` are the camera's.
    """

    camera: Camera
    notes: tuple = ()

    def __post_init__(self):
        if not isinstance(self.camera, Camera) or self.camera.cam_from_floor is not None:
            raise TypeError(f"`camera` must be a calibration.Camera without pose, got {self.camera!r}")
        object.__setattr__(self, "notes", tuple(self.notes))

    @property
    def K(self) -> np.ndarray:
        return self.camera.K

    @property
    def dist_coeffs(self) -> np.ndarray:
        return self.camera.dist_coeffs

    @property
    def size_wh(self) -> tuple[int, int]:
        return self.camera.size_wh

    @property
    def source(self) -> str:
        return self.camera.intrinsics_source


def _intrinsics(K, D, size_wh, source: str, notes=()) -> CameraIntrinsics:
    return CameraIntrinsics(Camera(K, D, size_wh, None, source), tuple(notes))


def _read_mat(fs, keys):
    for k in keys:
        node = fs.getNode(k)
        if not node.empty():
            m = node.mat()
            if m is not None:
                return k, np.asarray(m, dtype=np.float64)
    return None, None


def _read_int(fs, key):
    node = fs.getNode(key)
    if node.empty():
        return None
    v = node.real()
    return int(round(v)) if v > 0 else None


def load_camera_file(path: str | os.PathLike) -> CameraIntrinsics:
    """Read a camera file as stored (size from the file, or None-size notes).

    Returns
    -------
    CameraIntrinsics
        ``size_wh`` is ``(0, 0)`` when the file has no image size.

    Raises
    ------
    CameraFileError
        Unreadable or unparsable file, missing or malformed camera matrix.
    """
    path = str(path)
    base = os.path.basename(path)
    if not os.path.isfile(path):
        raise CameraFileError(f"camera file {path} does not exist: pass the YAML/XML written by `arlayout calibrate` or OpenCV")
    try:
        fs = cv2.FileStorage(path, cv2.FILE_STORAGE_READ)
        if not fs.isOpened():
            raise CameraFileError(f"cannot open camera file {base} as OpenCV YAML or XML")
        try:
            kk, K = _read_mat(fs, _K_KEYS)
            dk, D = _read_mat(fs, _D_KEYS)
            w, h = _read_int(fs, "image_width"), _read_int(fs, "image_height")
        finally:
            fs.release()
    except (cv2.error, SystemError) as e:  # the bindings raise SystemError for some parse errors
        why = str(e.__cause__ or e).strip().splitlines()
        raise CameraFileError(
            f"camera file {base} is not OpenCV FileStorage YAML or XML ({why[-1] if why else 'parse error'}); "
            "it must hold camera_matrix and distortion_coefficients"
        ) from e
    if K is None or K.shape != (3, 3):
        raise CameraFileError(
            f"camera file {base} has no 3x3 camera matrix (looked for {', '.join(_K_KEYS)})"
        )
    if not np.all(np.isfinite(K)) or K[0, 0] <= 0 or K[1, 1] <= 0 or abs(K[2, 2] - 1) > 1e-9:
        raise CameraFileError(f"camera file {base}: camera matrix {K.tolist()} is not a valid intrinsic matrix")
    if D is None:
        D = np.zeros(5)
        notes = [f"{base} has no distortion coefficients; assumed none"]
    else:
        notes = []
    D = D.ravel()
    if D.size not in (4, 5, 8, 12, 14) or not np.all(np.isfinite(D)):
        raise CameraFileError(f"camera file {base}: {dk} must hold 4, 5, 8, 12 or 14 finite numbers, got {D.size}")
    size = (w, h) if w and h else (0, 0)
    return _intrinsics(K, D, size, f"camera_file:{base}", notes)


def _rotate(K, D, size_wh, clockwise: bool):
    """Intrinsics of the image rotated by 90 degrees (clockwise in the image's view when ``clockwise``)."""
    W, H = size_wh
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    K2 = np.eye(3)
    K2[0, 0], K2[1, 1] = fy, fx
    D2 = D.copy()
    p1, p2 = D[2], D[3]
    if clockwise:  # u' = H - 1 - v, v' = u
        K2[0, 2], K2[1, 2] = (H - 1) - cy, cx
        D2[2], D2[3] = p2, -p1
    else:  # u' = v, v' = W - 1 - u
        K2[0, 2], K2[1, 2] = cy, (W - 1) - cx
        D2[2], D2[3] = -p2, p1
    return K2, D2


def adapt_intrinsics(intr: CameraIntrinsics, image_size_wh: tuple[int, int]) -> tuple[CameraIntrinsics, ...]:
    """Fit stored intrinsics to a photo of ``image_size_wh``.

    Same size: returned as is. Same aspect, other resolution: ``K`` scaled.
    Width and height swapped (portrait photo of a landscape calibration or
    back): two candidates, rotated clockwise and counter-clockwise (the
    caller keeps the one the board fits better). No size in the file: the
    file is assumed to be for this photo when its principal point lies inside it.

    Returns
    -------
    tuple of CameraIntrinsics
        One or two candidates, each for ``image_size_wh``.

    Raises
    ------
    CameraFileError
        Other aspect ratios, or a file without size whose principal point is outside the photo.
    """
    w, h = (int(v) for v in image_size_wh)
    K, D = intr.K.copy(), intr.dist_coeffs.copy()
    W, H = intr.size_wh
    notes = list(intr.notes)
    name = intr.source.split(":", 1)[-1]
    if (W, H) == (0, 0):
        if not (0 < K[0, 2] < w and 0 < K[1, 2] < h):
            raise CameraFileError(
                f"camera file {name} has no image_width/image_height and its principal point "
                f"({K[0, 2]:.0f}, {K[1, 2]:.0f}) is outside the {w}x{h} photo: add image_width and image_height to it"
            )
        notes.append(f"{name} has no image size; assumed it is for the {w}x{h} photo")
        return (_intrinsics(K, D, (w, h), intr.source, notes),)
    cands = []
    if abs(W / H - w / h) < 0.01 * (w / h):
        cands.append((K, D, (W, H), None))
    elif abs(H / W - w / h) < 0.01 * (w / h):
        if D.size > 8 and np.any(D[8:] != 0):
            raise CameraFileError(f"camera file {name}: cannot rotate thin-prism/tilt distortion terms for a {w}x{h} photo")
        for cw in (True, False):
            K2, D2 = _rotate(K, D, (W, H), cw)
            cands.append((K2, D2, (H, W), "clockwise" if cw else "counter-clockwise"))
    else:
        raise CameraFileError(
            f"camera file {name} is for {W}x{H} images but the photo is {w}x{h} (another aspect ratio): "
            "use the camera file made for this camera mode, or calibrate it with `arlayout calibrate`"
        )
    out = []
    for K2, D2, (W2, H2), rot in cands:
        n = list(notes)
        if rot:
            n.append(f"{name} is for {W}x{H}; rotated 90 degrees {rot} for the {w}x{h} photo")
        s = w / W2
        if abs(s - 1) > 1e-9:
            K2 = K2.copy()
            K2[0, 0] *= s
            K2[1, 1] *= h / H2
            K2[0, 2] = (K2[0, 2] + 0.5) * s - 0.5
            K2[1, 2] = (K2[1, 2] + 0.5) * (h / H2) - 0.5
            n.append(f"scaled K by {s:.4g} from {W2}x{H2} to {w}x{h}")
        src = intr.source + (f"+rot90{'cw' if rot == 'clockwise' else 'ccw'}" if rot else "")
        out.append(_intrinsics(K2, D2, (w, h), src, n))
    return tuple(out)


def read_camera_file(path: str | os.PathLike, image_size_wh: tuple[int, int], *, rotation: str = "clockwise") -> CameraIntrinsics:
    """Read a camera file and fit it to a photo of ``image_size_wh``.

    When the photo is the 90-degree rotation of the calibration, ``rotation``
    (``"clockwise"`` or ``"counter-clockwise"``) picks the direction;
    :func:`calibration.calibrate_single_view` instead tries both and keeps
    the one the board fits better.

    Raises
    ------
    CameraFileError
    """
    cands = adapt_intrinsics(load_camera_file(path), image_size_wh)
    if rotation not in ("clockwise", "counter-clockwise"):
        raise ValueError(f"`rotation` must be 'clockwise' or 'counter-clockwise', got {rotation!r}")
    return cands[0] if len(cands) == 1 or rotation == "clockwise" else cands[1]


def write_camera_file(path: str | os.PathLike, camera, *, extra: dict | None = None) -> str:
    """Write a camera as OpenCV FileStorage (YAML, or XML for a ``.xml`` path).

    The one camera-file writer. It always writes ``image_width``,
    ``image_height``, ``camera_matrix`` (3x3) and ``distortion_coefficients``
    (1xN), in that order; then, for a multi-view calibration, the fields of
    its ``camera_file_fields()`` (see
    :meth:`calibration.multiview.MultiViewCalibration.camera_file_fields`);
    then ``extra``. :func:`load_camera_file` reads the file back. It is
    written under a temporary name and renamed, so a reader never sees half
    a file.

    Parameters
    ----------
    path : str or PathLike
    camera : Camera, CameraIntrinsics or MultiViewCalibration
        Anything with ``intrinsics()`` and ``camera_file_fields()`` counts
        as a multi-view calibration.
    extra : dict, optional
        More top-level fields, in order. Values: int, float, str, ndarray
        (written as a matrix), list or tuple of str (a sequence), or dict of
        these (a map).

    Returns
    -------
    str
        The path written.

    Raises
    ------
    TypeError
        A field value of another type.
    """
    fields = {}
    if isinstance(camera, CameraIntrinsics):
        camera = camera.camera
    elif not isinstance(camera, Camera):
        fields.update(camera.camera_file_fields())
        camera = camera.intrinsics()
    fields.update(extra or {})
    path = os.fspath(path)
    root, ext = os.path.splitext(path)
    tmp = f"{root}.tmp{os.getpid()}{ext or '.yaml'}"
    fs = cv2.FileStorage(tmp, cv2.FILE_STORAGE_WRITE)
    try:
        fs.write("image_width", int(camera.size_wh[0]))
        fs.write("image_height", int(camera.size_wh[1]))
        fs.write("camera_matrix", np.asarray(camera.K, dtype=np.float64))
        fs.write("distortion_coefficients", np.asarray(camera.dist_coeffs, dtype=np.float64).reshape(1, -1))
        for k, v in fields.items():
            _write_field(fs, k, v)
    except BaseException:
        fs.release()
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
    fs.release()
    os.replace(tmp, path)
    return path


def _write_field(fs, name: str, value) -> None:
    """One FileStorage field: a scalar, a matrix, a sequence of strings or a map of these."""
    if isinstance(value, (bool, np.bool_)) or isinstance(value, (int, np.integer)):
        fs.write(name, int(value))
    elif isinstance(value, (float, np.floating)):
        fs.write(name, float(value))
    elif isinstance(value, str):
        fs.write(name, value)
    elif isinstance(value, np.ndarray):
        fs.write(name, value)
    elif isinstance(value, (list, tuple)):
        fs.startWriteStruct(name, cv2.FileNode_SEQ)
        for v in value:
            fs.write("", str(v))
        fs.endWriteStruct()
    elif isinstance(value, dict):
        fs.startWriteStruct(name, cv2.FileNode_MAP)
        for k, v in value.items():
            _write_field(fs, k, v)
        fs.endWriteStruct()
    else:
        raise TypeError(f"camera file field `{name}` must be a number, str, ndarray, list of str or dict, got {type(value).__name__}")


def focal_from_exif(
    size_wh: tuple[int, int],
    *,
    focal_35mm: float | None = None,
    focal_mm: float | None = None,
    sensor_width_mm: float | None = None,
) -> tuple[float, float, str] | None:
    """Focal length in pixels from EXIF focal lengths.

    With a 35 mm equivalent focal length ``F`` the photo's diagonal is
    matched to the 36 x 24 mm frame's (:data:`FULL_FRAME_DIAGONAL_MM`,
    43.27 mm): ``f_px = F * hypot(w, h) / 43.27``. This holds for a photo of
    the whole sensor in any orientation (the diagonal does not rotate); a
    photo cropped to another aspect ratio after the fact is off by the crop.
    With the lens's true focal length and the sensor's width (its long
    side), ``f_px = focal_mm * max(w, h) / sensor_width_mm``. The 35 mm
    equivalent wins when both are given (it needs no sensor size).

    Parameters
    ----------
    size_wh : (int, int)
        Photo size, pixels.
    focal_35mm, focal_mm, sensor_width_mm : float, optional
        Millimetres; None when unknown.

    Returns
    -------
    (float, float, str) or None
        ``(f_px, f_std_px, how)`` with ``how`` saying which tags were used,
        or None when the values given are not enough (``focal_mm`` without
        a sensor width).

    Raises
    ------
    ValueError
        A value that is not a positive finite number, or a 35 mm equivalent
        outside 8 to 1200 mm (not a camera's).

    >>> f, std, how = focal_from_exif((4032, 3024), focal_35mm=26)
    >>> round(f), round(std)
    (3029, 91)
    """
    w, h = (int(v) for v in size_wh)
    for name, v in (("focal_35mm", focal_35mm), ("focal_mm", focal_mm), ("sensor_width_mm", sensor_width_mm)):
        if v is not None and not (math.isfinite(float(v)) and float(v) > 0):
            raise ValueError(f"`{name}` must be a positive number of millimetres or None, got {v!r}")
    if focal_35mm is not None:
        lo, hi = EXIF_35MM_RANGE_MM
        if not lo <= float(focal_35mm) <= hi:
            raise ValueError(
                f"`focal_35mm` = {float(focal_35mm):g} mm is not a 35 mm equivalent focal length of a camera "
                f"({lo:g} to {hi:g} mm); the EXIF tag is wrong: leave it out"
            )
        f = float(focal_35mm) * math.hypot(w, h) / FULL_FRAME_DIAGONAL_MM
        return f, EXIF_35MM_REL_STD * f, f"EXIF 35 mm equivalent focal length {float(focal_35mm):g} mm"
    if focal_mm is not None and sensor_width_mm is not None:
        f = float(focal_mm) * max(w, h) / float(sensor_width_mm)
        return f, EXIF_SENSOR_REL_STD * f, f"EXIF focal length {float(focal_mm):g} mm on a {float(sensor_width_mm):g} mm wide sensor"
    return None


def _closed_form_f(H: np.ndarray, cx: float, cy: float) -> float | None:
    """Focal from one plane homography, principal point known, square pixels (Zhang's two constraints)."""
    T = np.array([[1, 0, -cx], [0, 1, -cy], [0, 0, 1.0]])
    Hc = T @ H
    Hc = Hc / np.linalg.norm(Hc[:, :2])
    h1, h2 = Hc[:, 0], Hc[:, 1]
    # a * w + b = 0 with w = 1 / f^2
    a = np.array([h1[0] * h2[0] + h1[1] * h2[1], h1[0] ** 2 + h1[1] ** 2 - h2[0] ** 2 - h2[1] ** 2])
    b = np.array([h1[2] * h2[2], h1[2] ** 2 - h2[2] ** 2])
    den = float(a @ a)
    if den <= 0:
        return None
    w = -float(a @ b) / den
    return 1.0 / math.sqrt(w) if w > 0 else None


def _pnp_sse(obj, img, f, cx, cy):
    K = np.array([[f, 0, cx], [0, f, cy], [0, 0, 1.0]])
    ok, rvec, tvec = cv2.solvePnP(obj, img, K, None, flags=cv2.SOLVEPNP_IPPE)
    if not ok:
        return float("inf"), None
    rvec, tvec = cv2.solvePnPRefineLM(obj, img, K, None, rvec, tvec)
    proj, _ = cv2.projectPoints(obj, rvec, tvec, K, None)
    return float(np.sum((proj.reshape(-1, 2) - img.reshape(-1, 2)) ** 2)), rvec


def _refine_focal(obj, img, cx, cy, diag):
    """Closed-form seed, then golden-section search on f; returns (f, f_closed_or_None, bracket)."""
    H, _ = cv2.findHomography(obj[:, 0, :2], img[:, 0], 0)
    f0 = _closed_form_f(H, cx, cy) if H is not None else None
    lo, hi = (0.7 * f0, 1.4 * f0) if f0 else (0.2 * diag, 5.0 * diag)
    g = (math.sqrt(5) - 1) / 2
    a, b = lo, hi
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = _pnp_sse(obj, img, c, cx, cy)[0], _pnp_sse(obj, img, d, cx, cy)[0]
    while (b - a) > 1e-5 * (a + b):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = _pnp_sse(obj, img, c, cx, cy)[0]
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = _pnp_sse(obj, img, d, cx, cy)[0]
    return 0.5 * (a + b), f0, (lo, hi)


def _half_boards(spec: BoardSpec) -> list:
    """The board's four halves (left, right, top, bottom) as ``(cols, rows)`` corner ranges; a side under 4 corners is not split."""
    hc, hr = spec.cols // 2 + 1, spec.rows // 2 + 1
    out = []
    if spec.cols >= 4:
        out += [((0, hc), (0, spec.rows)), ((spec.cols - hc, spec.cols), (0, spec.rows))]
    if spec.rows >= 4:
        out += [((0, spec.cols), (0, hr)), ((0, spec.cols), (spec.rows - hr, spec.rows))]
    return out


def _grid_focal(corners_px, n_cols, n_rows, square_m, cx, cy, diag):
    """``_refine_focal`` of an ``n_cols`` x ``n_rows`` grid of corners (row-major); returns (f, f_closed_or_None)."""
    i = np.arange(n_cols * n_rows)
    obj = np.zeros((n_cols * n_rows, 1, 3))
    obj[:, 0, 0], obj[:, 0, 1] = (i % n_cols) * square_m, (i // n_cols) * square_m
    img = np.ascontiguousarray(np.asarray(corners_px, dtype=np.float64).reshape(-1, 1, 2))
    return _refine_focal(obj, img, cx, cy, diag)[:2]


def _half_board_spread(corners_px, spec, cx, cy, diag):
    """Sample std of the focal refined on the board's four halves (left, right, top, bottom); 0 if too small."""
    g = np.asarray(corners_px, dtype=np.float64).reshape(spec.rows, spec.cols, 2)
    fs = [_grid_focal(g[r0:r1, c0:c1], c1 - c0, r1 - r0, spec.square_m, cx, cy, diag)[0]
          for (c0, c1), (r0, r1) in _half_boards(spec)]
    return float(np.std(fs, ddof=1)) if len(fs) >= 2 else 0.0


def focal_from_board(corners_px: np.ndarray, spec: BoardSpec, size_wh: tuple[int, int]) -> tuple[float, float]:
    """Focal length in pixels from one view of the board.

    Principal point at the image centre, square pixels, no distortion.
    A closed form from the board homography (Zhang's orthogonality and
    equal-norm constraints, solved together by least squares in 1/f^2)
    seeds a golden-section search on f that minimises the PnP reprojection
    error. The one-sigma uncertainty is the largest of: the noise propagated
    through the curvature of that error (sigma^2 / (J^T J)); the spread of
    the estimates from the board's four halves (model error, such as lens
    distortion, shows up there); half the gap between closed form and
    refined value.

    Parameters
    ----------
    corners_px : ndarray of shape (cols * rows, 2)
    spec : BoardSpec
    size_wh : (int, int)

    Returns
    -------
    (float, float)
        ``(f_px, f_std_px)``.

    Raises
    ------
    IntrinsicsUnreliable
        The board is within :data:`MIN_TILT_DEG` of fronto-parallel, or the
        relative uncertainty exceeds :data:`MAX_REL_FOCAL_STD`.
    """
    w, h = size_wh
    cx, cy = (w - 1) / 2.0, (h - 1) / 2.0
    img = np.ascontiguousarray(np.asarray(corners_px, dtype=np.float64).reshape(-1, 1, 2))
    obj = np.ascontiguousarray(spec.object_points().reshape(-1, 1, 3))
    diag = math.hypot(w, h)
    f, f0, (lo, hi) = _refine_focal(obj, img, cx, cy, diag)
    e0, rvec = _pnp_sse(obj, img, f, cx, cy)
    tilt = float("nan")
    if rvec is not None:
        n_cam = cv2.Rodrigues(rvec)[0][:, 2]
        tilt = math.degrees(math.acos(min(1.0, abs(float(n_cam[2])))))
    if not (tilt >= MIN_TILT_DEG):
        raise IntrinsicsUnreliable(
            f"the board is tilted only {tilt:.1f} degrees from facing the camera (need {MIN_TILT_DEG:g}): "
            "one view cannot give the focal length; photograph the board from lower down and further away, "
            "or calibrate the camera with `arlayout calibrate` and pass --camera"
        )
    step = 0.005 * f
    ep, em = _pnp_sse(obj, img, f + step, cx, cy)[0], _pnp_sse(obj, img, f - step, cx, cy)[0]
    jtj = (ep + em - 2 * e0) / (2 * step * step)
    n = img.shape[0]
    sigma2 = max(e0 / max(2 * n - 7, 1), 1e-6)
    std_noise = math.sqrt(sigma2 / jtj) if jtj > 0 else float("inf")
    std = max(std_noise, _half_board_spread(corners_px, spec, cx, cy, diag), 0.5 * abs(f - f0) if f0 else 0.0)
    if not (std / f <= MAX_REL_FOCAL_STD) or f0 is None and (f <= lo * 1.001 or f >= hi * 0.999):
        raise IntrinsicsUnreliable(
            f"the single-view focal estimate {f:.0f} px is too uncertain (+-{std:.0f} px, limit "
            f"{100 * MAX_REL_FOCAL_STD:g} %): calibrate the camera with `arlayout calibrate` and pass --camera"
        )
    return float(f), float(std)


def principal_point_focal_std(corners_px: np.ndarray, spec: BoardSpec, size_wh: tuple[int, int]) -> float:
    """One-sigma focal uncertainty, pixels, from not knowing the principal point.

    The single-view estimates take the principal point at the image
    centre; a real camera's lies up to a few per cent of the frame off it
    (:data:`PRINCIPAL_POINT_REL_STD`), and how much that moves the focal
    length depends on the view: little for a board at the centre tilted
    along one axis, several per cent for one in a corner of the frame. The
    focal length is refined again with the principal point moved by one
    sigma along each axis; the two shifts add in quadrature.

    Parameters
    ----------
    corners_px : ndarray of shape (cols * rows, 2)
    spec : BoardSpec
    size_wh : (int, int)

    Returns
    -------
    float
    """
    w, h = size_wh
    cx, cy = (w - 1) / 2.0, (h - 1) / 2.0
    diag = math.hypot(w, h)
    f = _grid_focal(corners_px, spec.cols, spec.rows, spec.square_m, cx, cy, diag)[0]
    dx, dy = PRINCIPAL_POINT_REL_STD * w, PRINCIPAL_POINT_REL_STD * h
    fx = _grid_focal(corners_px, spec.cols, spec.rows, spec.square_m, cx + dx, cy, diag)[0]
    fy = _grid_focal(corners_px, spec.cols, spec.rows, spec.square_m, cx, cy + dy, diag)[0]
    return float(math.hypot(fx - f, fy - f))


def focal_from_board_fit(gray: np.ndarray, corners_px: np.ndarray, spec: BoardSpec, size_wh: tuple[int, int]):
    """Focal length from the board's homography fitted to the photo's pixels (:mod:`calibration.photometric`).

    The same model as :func:`focal_from_board` (principal point at the
    centre, square pixels, no distortion), on the grid of
    :func:`~calibration.photometric.fit_board_homography` instead of the
    detected corners: on the 50 calibration renders the focal error goes
    from median 0.30 %, max 4.1 % to median 0.07 %, max 0.5 %. The
    one-sigma uncertainty is the larger of the spread of the estimates from
    the board's four halves, each fitted to the pixels on its own, and half
    the gap between the closed form and the refined value. Meant for views
    whose corners show no lens distortion.

    Returns
    -------
    (float, float, ndarray of shape (cols * rows, 2)) or None
        ``(f_px, f_std_px, fitted_corners_px)``; None when the whole board
        or one of its halves cannot be fitted.
    """
    from .photometric import fit_board_homography

    w, h = size_wh
    cx, cy = (w - 1) / 2.0, (h - 1) / 2.0
    diag = math.hypot(w, h)
    fit = fit_board_homography(gray, corners_px, spec)
    if fit is None:
        return None
    f, f0 = _grid_focal(fit.corners_px, spec.cols, spec.rows, spec.square_m, cx, cy, diag)
    fs = []
    for cols, rows in _half_boards(spec):
        half = fit_board_homography(gray, corners_px, spec, cols=cols, rows=rows)
        if half is None:
            return None
        fs.append(_grid_focal(half.corners_px, cols[1] - cols[0], rows[1] - rows[0], spec.square_m, cx, cy, diag)[0])
    if len(fs) < 2:
        return None
    std = max(float(np.std(fs, ddof=1)), 0.5 * abs(f - f0) if f0 else 0.0)
    return float(f), std, fit.corners_px


def _radial_fit(obj, img, f0, cx, cy, size_wh):
    """One view, principal point fixed at ``(cx, cy)``, square pixels: fit f and k1 from ``f0``.

    Returns ``(f, f_std, k1, rss)`` (``f_std`` from the fit's covariance, the
    pose and k1 marginalised) or None when OpenCV's solver fails.
    """
    K = np.array([[f0, 0, cx], [0, f0, cy], [0, 0, 1.0]])
    flags = (cv2.CALIB_USE_INTRINSIC_GUESS | cv2.CALIB_FIX_PRINCIPAL_POINT | cv2.CALIB_FIX_ASPECT_RATIO
             | cv2.CALIB_ZERO_TANGENT_DIST | cv2.CALIB_FIX_K2 | cv2.CALIB_FIX_K3)
    try:
        out = cv2.calibrateCameraExtended([obj.astype(np.float32)], [img.astype(np.float32)], tuple(size_wh), K,
                                          np.zeros(5), flags=flags)
    except cv2.error:
        return None
    _, K1, D1, rvecs, tvecs, std_in = out[:6]
    proj, _ = cv2.projectPoints(obj, rvecs[0], tvecs[0], K1, D1)
    rss = float(np.sum((proj.reshape(-1, 2) - img.reshape(-1, 2)) ** 2))
    f_std = float(np.asarray(std_in).ravel()[0])
    return float(K1[0, 0]), f_std, float(np.asarray(D1).ravel()[0]), rss


def board_intrinsics(corners_px: np.ndarray, spec: BoardSpec, size_wh: tuple[int, int], *, radial: str = "auto"):
    """Focal length and, where the view shows it, radial distortion or the sheet's bend from one view of the board.

    :func:`focal_from_board` first (principal point at the image centre,
    square pixels, no distortion, a flat board). Two things bend the
    board's straight rows in the photo: lens distortion, and a sheet that
    does not lie flat (bowed, curled, sagging by a few millimetres). Both
    are fitted (:func:`calibration.view_fit.fit_view`): f with the first radial coefficient k1,
    and f with a quadric height over the board. k1 is adopted when it
    explains the corners significantly better than the flat board (F above
    :data:`RADIAL_MIN_F`, |k1| below :data:`RADIAL_MAX_ABS_K1`) and also
    better than the bent sheet (F of k1 over the bend above
    :data:`RADIAL_MIN_F_OVER_BEND`); k1 here is an effective one-term model
    over the part of the frame the board covers, not a lens calibration.
    Otherwise the bend is adopted when it explains the corners better than
    the flat board (F above :data:`SHEET_MIN_F`): a bent sheet biases the
    flat estimate by several per cent, and fitting k1 to it pulls f further
    off. A board small in the frame keeps the first estimate. The
    uncertainty with k1 is the largest of its own (pose and k1
    marginalised), the first model's and half the gap between the two; with
    the bend, its own.

    Parameters
    ----------
    corners_px : ndarray of shape (cols * rows, 2)
    spec : BoardSpec
    size_wh : (int, int)
    radial : {"auto", "never"}
        ``"never"`` never adopts k1 (the bend may still be).

    Returns
    -------
    (float, float, ndarray of shape (5,), str or None)
        ``(f_px, f_std_px, dist_coeffs, note)``; ``note`` says why k1 or
        the bend was adopted (None when neither was).

    Raises
    ------
    IntrinsicsUnreliable
        As :func:`focal_from_board`.
    """
    if radial not in ("auto", "never"):
        raise ValueError(f"`radial` must be 'auto' or 'never', got {radial!r}")
    f0, s0 = focal_from_board(corners_px, spec, size_wh)
    w, h = size_wh
    cx, cy = (w - 1) / 2.0, (h - 1) / 2.0
    img = np.ascontiguousarray(np.asarray(corners_px, dtype=np.float64).reshape(-1, 1, 2))
    obj = np.ascontiguousarray(spec.object_points().reshape(-1, 1, 3))
    n = img.shape[0]
    none = (f0, s0, np.zeros(5), None)
    if n < 8:
        return none
    flat = fit_view(obj, img, f0, cx, cy, k1=False, bend=False)
    bent = fit_view(obj, img, f0, cx, cy, k1=False, bend=True)
    if flat is None or bent is None or not (bent[1] > 0 and math.isfinite(flat[1])):
        return none
    if radial == "auto":
        lens = _lens_model(obj, img, f0, s0, cx, cy, size_wh, bent[1])
        if lens is not None:
            return lens
    F_sheet = (flat[1] - bent[1]) / 3 / (bent[1] / (2 * n - 10))
    fb, sb = float(bent[0][0]), bent[2]
    if not (F_sheet > SHEET_MIN_F and 0.8 * f0 < fb < 1.25 * f0 and sb / fb <= MAX_REL_FOCAL_STD):
        return none
    mm = 1000 * sheet_height_range_m(bent[0], obj)
    note = (f"the sheet is not flat (its corners lie on a surface {mm:.1f} mm high, F = {F_sheet:.0f}): f fitted "
            f"with its bend, f = {fb:.0f} px against {f0:.0f} px for a flat sheet; lay the board flat for a better estimate")
    return fb, sb, np.zeros(5), note


def _lens_model(obj, img, f0, s0, cx, cy, size_wh, rss_bent):
    """:func:`board_intrinsics`'s k1 model, or None when it is not adopted (module constants ``RADIAL_*``)."""
    n = img.shape[0]
    rss0 = _pnp_sse(obj, img, f0, cx, cy)[0]
    fit = _radial_fit(obj, img, f0, cx, cy, size_wh)
    if fit is None or not all(math.isfinite(v) for v in fit):
        return None
    f1, s1, k1, rss1 = fit
    if not (rss1 > 0 and math.isfinite(rss0)):
        return None
    F = (rss0 - rss1) / (rss1 / max(2 * n - 8, 1))
    if not (F > RADIAL_MIN_F and abs(k1) < RADIAL_MAX_ABS_K1 and 0.8 * f0 < f1 < 1.25 * f0):
        return None
    both = fit_view(obj, img, f0, cx, cy, k1=True, bend=True)
    if both is None or not both[1] > 0 or 2 * n <= 11:
        return None
    F_bend = (rss_bent - both[1]) / (both[1] / (2 * n - 11))
    if not F_bend > RADIAL_MIN_F_OVER_BEND:
        return None
    std = max(s1, s0, 0.5 * abs(f1 - f0))
    if not std / f1 <= MAX_REL_FOCAL_STD:
        return None
    dist = np.zeros(5)
    dist[0] = k1
    note = (f"the board's rows bend (radial distortion k1 = {k1:+.3f}, F = {F:.0f}, {F_bend:.0f} over a sheet that "
            f"is not flat): f and k1 fitted together, f = {f1:.0f} px against {f0:.0f} px without distortion")
    return f1, std, dist, note
