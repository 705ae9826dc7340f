"""The one camera type every stage passes on: intrinsics, lens distortion and, once known, the floor pose.

Calibration makes it (:func:`calibration.calibrate_single_view`, a camera
file, a multi-view calibration), the pipeline keeps it in its scene
(``pipeline.scene.Camera`` is this class) and renders through it.

Frames (see ``../shared/ARCHITECTURE.md``): the camera is an OpenCV pinhole
(x right, y down, z forward); ``cam_from_floor`` maps a floor point
(homogeneous, metres, z up) to a camera point.

Arrays are float64 and read-only, so the frozen dataclass really is
immutable; equality compares array contents.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Camera", "readonly_array", "arrays_equal"]


def readonly_array(a, shape=None, name="array") -> np.ndarray:
    """``a`` as a finite, read-only float64 array of ``shape`` (None for any length along an axis).

    >>> readonly_array([1, 2], (None,)).flags.writeable
    False
    """
    arr = np.array(a, dtype=np.float64)
    if shape is not None:
        if len(shape) != arr.ndim or any(s is not None and s != d for s, d in zip(shape, arr.shape)):
            raise ValueError(f"`{name}` must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"`{name}` must be finite, got {arr}")
    arr.setflags(write=False)
    return arr


def arrays_equal(a: np.ndarray, b: np.ndarray) -> bool:
    """Same shape and same values."""
    return a.shape == b.shape and bool(np.array_equal(a, b))


@dataclass(frozen=True, eq=False)
class Camera:
    """A calibrated pinhole camera, posed over the floor or not yet.

    Parameters
    ----------
    K : ndarray of shape (3, 3)
        Intrinsic matrix in pixels for an image of ``size_wh``.
    dist_coeffs : ndarray of shape (n,), n >= 5
        OpenCV distortion coefficients (k1, k2, p1, p2, k3, ...); fewer than
        five are padded with zeros.
    size_wh : (int, int)
        Width and height in pixels of the image ``K`` belongs to. ``(0, 0)``
        (unknown: a camera file without ``image_width``/``image_height``) only
        for a camera without pose.
    cam_from_floor : ndarray of shape (4, 4) or None
        Rigid transform from the floor frame (metres, z up) to the OpenCV
        camera frame (x right, y down, z forward); None for intrinsics alone
        (a camera file, a multi-view calibration).
    intrinsics_source : str
        Where ``K`` came from: ``"camera_file"``, ``"exif"``, ``"board"``,
        ``"camera_file:intrinsics.xml"``, ``"calibrate"``, ...
    focal_std_px : float or None
        One-sigma uncertainty of the focal length, when it was estimated.
    """

    K: np.ndarray
    dist_coeffs: np.ndarray
    size_wh: tuple[int, int]
    cam_from_floor: np.ndarray | None
    intrinsics_source: str
    focal_std_px: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "K", readonly_array(self.K, (3, 3), "K"))
        d = readonly_array(self.dist_coeffs, (None,), "dist_coeffs")
        if d.size < 5:
            d2 = np.zeros(5)
            d2[: d.size] = d
            d = readonly_array(d2)
        object.__setattr__(self, "dist_coeffs", d)
        w, h = (int(v) for v in self.size_wh)
        if (w <= 0 or h <= 0) and not ((w, h) == (0, 0) and self.cam_from_floor is None):
            raise ValueError(f"`size_wh` must be positive, got {self.size_wh}"
                             + ("" if (w, h) != (0, 0) else "; (0, 0), an unknown size, only for a camera without pose"))
        object.__setattr__(self, "size_wh", (w, h))
        if self.cam_from_floor is not None:
            object.__setattr__(self, "cam_from_floor", readonly_array(self.cam_from_floor, (4, 4), "cam_from_floor"))
        if self.focal_std_px is not None:
            object.__setattr__(self, "focal_std_px", float(self.focal_std_px))

    def __eq__(self, other):
        if not isinstance(other, Camera):
            return NotImplemented
        if (self.cam_from_floor is None) != (other.cam_from_floor is None):
            return False
        return (
            arrays_equal(self.K, other.K)
            and arrays_equal(self.dist_coeffs, other.dist_coeffs)
            and self.size_wh == other.size_wh
            and (self.cam_from_floor is None or arrays_equal(self.cam_from_floor, other.cam_from_floor))
            and self.intrinsics_source == other.intrinsics_source
            and self.focal_std_px == other.focal_std_px
        )

    __hash__ = None

    def _pose(self) -> np.ndarray:
        if self.cam_from_floor is None:
            raise ValueError(f"this camera ({self.intrinsics_source}) has no floor pose: calibrate it against the board "
                             "on the floor first (calibration.calibrate_single_view)")
        return self.cam_from_floor

    @property
    def R(self) -> np.ndarray:
        """Rotation part of ``cam_from_floor``, shape (3, 3)."""
        return self._pose()[:3, :3]

    @property
    def t(self) -> np.ndarray:
        """Translation part of ``cam_from_floor``, shape (3,)."""
        return self._pose()[:3, 3]

    @property
    def center_floor_m(self) -> np.ndarray:
        """Camera centre in the floor frame, metres, shape (3,)."""
        return -self.R.T @ self.t

    @property
    def height_m(self) -> float:
        """Height of the camera centre above the floor plane, metres."""
        return float(self.center_floor_m[2])

    def project(self, floor_xyz_m: np.ndarray, *, distort: bool = True) -> np.ndarray:
        """Project floor-frame points (N, 3) to pixels (N, 2) as ``(u, v)``.

        Points behind the camera give NaN.

        >>> cam = Camera(np.diag([100.0, 100.0, 1.0]) + [[0, 0, 50], [0, 0, 40], [0, 0, 0]],
        ...              np.zeros(5), (100, 80), np.eye(4), "test")
        >>> cam.project(np.array([[0.0, 0.0, 2.0]])).tolist()
        [[50.0, 40.0]]
        """
        p = np.asarray(floor_xyz_m, dtype=np.float64).reshape(-1, 3)
        pc = p @ self.R.T + self.t
        z = pc[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            x = pc[:, 0] / z
            y = pc[:, 1] / z
        if distort and np.any(self.dist_coeffs != 0):
            k1, k2, p1, p2, k3 = self.dist_coeffs[:5]
            r2 = x * x + y * y
            radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2
            xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
            yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
            x, y = xd, yd
        u = self.K[0, 0] * x + self.K[0, 1] * y + self.K[0, 2]
        v = self.K[1, 1] * y + self.K[1, 2]
        out = np.stack([u, v], axis=1)
        out[z <= 1e-9] = np.nan
        return out
