"""Calibration views: reading the calibration photos and detecting the board in each (step 1 of :mod:`calibration.multiview`).

A failed image is listed with the reason (a :class:`ViewDetection` without
corners); it does not stop the run. Images are read in their stored pixel
order (EXIF orientation is ignored: the sensor's own frame is what is calibrated).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import cv2
import numpy as np

from .board import BoardSpec
from .charuco import CharucoSpec, _detect_charuco
from .detect import detect_corners, to_gray
from .errors import CalibrationError, CheckerboardNotFound

__all__ = ["ImageUnreadable", "ViewDetection", "detect_views", "expand_image_paths"]
_IMAGE_EXTS = (".jpg", ".jpeg", ".png", ".tif", ".tiff", ".bmp", ".webp")


class ImageUnreadable(CalibrationError):
    """A calibration image that cannot be decoded."""


@dataclass(frozen=True, eq=False)
class ViewDetection:
    """One image's detection, in the image's own pixel frame.

    Parameters
    ----------
    name : str
        File name (or ``"image <i>"`` for arrays).
    size_wh : (int, int)
        Width and height of the image as stored.
    corners_px : ndarray of shape (cols * rows, 2) and dtype float64, or None
        Corners ``(u, v)`` in the image's frame; None when detection failed.
    detector : str or None
        ``"sb"`` or ``"classic"`` (see :class:`calibration.Detection`).
    error : str or None
        ``"<ErrorClass>: <message>"`` when detection failed.
    ids : ndarray of shape (n,) and dtype int64, or None
        ChArUco corner ids of ``corners_px`` (indices into the spec's
        ``object_points()``); None for checkerboards (all corners, in order).
    n_board : int
        Corners on the whole ChArUco board (0 for checkerboards).
    """

    name: str
    size_wh: tuple
    corners_px: np.ndarray | None
    detector: str | None = None
    error: str | None = None
    ids: np.ndarray | None = None

    n_board: int = 0

    @property
    def ok(self) -> bool:
        return self.corners_px is not None

    def line(self) -> str:
        """One progress line, e.g. ``left01.jpg 640x480: 54 corners (classic)``."""
        size = f"{self.size_wh[0]}x{self.size_wh[1]}"
        if self.ok:
            of = f" of {self.n_board}" if self.ids is not None else ""
            return f"{self.name} {size}: {len(self.corners_px)}{of} corners ({self.detector})"
        return f"{self.name} {size}: not used: {self.error}"


def _read_gray(item, i: int) -> tuple[np.ndarray, str]:
    if isinstance(item, np.ndarray):
        return to_gray(item), f"image {i}"
    path = os.fspath(item)
    name = os.path.basename(path)
    data = np.fromfile(path, dtype=np.uint8) if os.path.isfile(path) else None
    if data is None:
        raise ImageUnreadable(f"calibration image {path} does not exist or is not a file")
    img = cv2.imdecode(data, cv2.IMREAD_GRAYSCALE | cv2.IMREAD_IGNORE_ORIENTATION) if data.size else None
    if img is None:
        raise ImageUnreadable(f"cannot decode {name} as an image: pass JPEG, PNG, TIFF, BMP or WebP files")
    return img, name


def expand_image_paths(items) -> list[str]:
    """Paths of the images named by ``items``: files as given, folders expanded to their images (sorted).

    Raises
    ------
    ImageUnreadable
        A path that does not exist, or a folder without images.
    """
    out: list[str] = []
    for it in items:
        p = os.fspath(it)
        if os.path.isdir(p):
            found = sorted(os.path.join(p, f) for f in os.listdir(p) if f.lower().endswith(_IMAGE_EXTS))
            if not found:
                raise ImageUnreadable(f"folder {p} holds no images ({', '.join(_IMAGE_EXTS)})")
            out += found
        elif os.path.isfile(p):
            out.append(p)
        else:
            raise ImageUnreadable(f"calibration image {p} does not exist")
    return out


def _resubpix(gray: np.ndarray, corners_px: np.ndarray, half_window_px: int) -> np.ndarray:
    pts = np.ascontiguousarray(corners_px, dtype=np.float32).reshape(-1, 1, 2)
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 30, 0.1)
    w = int(half_window_px)
    return cv2.cornerSubPix(gray, pts, (w, w), (-1, -1), crit).reshape(-1, 2).astype(np.float64)


def detect_views(
    images_or_paths,
    spec: BoardSpec,
    *,
    subpix_window_px: int | None = None,
    max_side_px: int = 1280,
    progress=None,
) -> tuple[ViewDetection, ...]:
    """Detect the board in every image.

    Parameters
    ----------
    images_or_paths : sequence of path or ndarray
        Image files (read in stored pixel order, EXIF orientation ignored),
        or arrays of shape (H, W) or (H, W, 3).
    spec : BoardSpec or CharucoSpec
        A ChArUco board is found with ``cv2.aruco.CharucoDetector`` at full
        resolution; a view needs :data:`calibration.charuco.MIN_CHARUCO_CORNERS` corners.
    subpix_window_px : int, optional
        When given, the detected corners are refined once more with
        ``cv2.cornerSubPix`` at this half-window (30 iterations, epsilon
        0.1), the way OpenCV's calibration sample does with 11; the default
        keeps :func:`calibration.detect_corners`' own refinement (half-window
        0.4 of a square).
    max_side_px : int, optional
        Longest side of the detection's search copy.
    progress : callable, optional
        Called as ``progress(done, total, view)`` after each image.

    Returns
    -------
    tuple of ViewDetection
        One per image, in input order.

    Raises
    ------
    ImageUnreadable
        An image file that does not exist or cannot be decoded.
    """
    items = list(images_or_paths)
    out = []
    detector = None
    for i, item in enumerate(items):
        gray, name = _read_gray(item, i)
        h, w = gray.shape
        if isinstance(spec, CharucoSpec):
            if detector is None:
                detector = cv2.aruco.CharucoDetector(spec.cv_board())
            try:
                c, ids = _detect_charuco(gray, spec, detector, name)
            except CheckerboardNotFound as e:
                view = ViewDetection(name, (w, h), None, None, f"{type(e).__name__}: {e}")
            else:
                if subpix_window_px is not None:
                    c = _resubpix(gray, c, subpix_window_px)
                view = ViewDetection(name, (w, h), c, "charuco", None, ids, spec.n_corners)
            out.append(view)
            if progress is not None:
                progress(i + 1, len(items), view)
            continue
        try:
            det = detect_corners(gray, spec, max_side_px=max_side_px, name=name)
        except CheckerboardNotFound as e:
            view = ViewDetection(name, (w, h), None, None, f"{type(e).__name__}: {e}")
        else:
            c = det.corners_px if subpix_window_px is None else _resubpix(gray, det.corners_px, subpix_window_px)
            view = ViewDetection(name, (w, h), np.array(c, dtype=np.float64), det.detector, None)
        out.append(view)
        if progress is not None:
            progress(i + 1, len(items), view)
    return tuple(out)
