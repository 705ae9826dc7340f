"""The photo's light, estimated for the furniture render.

Three things are estimated from one photo, each recorded with where it came
from (``Lighting.source``):

- **Ambient colour and level** from the floor pixels: the median floor
  colour (linearised sRGB) gives the tint (normalised to a mean of 1, kept
  within +-35 %) and its luminance the exposure, which scales both the
  ambient and the key light (a dark photo gets darker furniture).
- **Key light direction**: where the photo shows a bright region above the
  floor (a window or a lamp: near-saturated pixels off the floor mask, above
  the horizon), the light comes from that direction, tilted down 50 degrees;
  otherwise a default from above and behind the camera's left shoulder, so
  shadows fall away from the camera and to the right.
- Any of the values can be **overridden** (``override``), which wins.

>>> import numpy as np
>>> np.round(srgb_to_linear(np.array([0.0, 0.5, 1.0])), 3).tolist()
[0.0, 0.214, 1.0]
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from pipeline.errors import ArlayoutError
from pipeline.render import DEFAULT_LIGHTING, Lighting
from pipeline.scene import Camera

__all__ = ["LightEstimateError", "estimate_lighting", "default_key_dir", "srgb_to_linear", "ASSUMED_FLOOR_ALBEDO"]

ASSUMED_FLOOR_ALBEDO = 0.4
"""Linear albedo a typical floor is assumed to have when reading exposure from its brightness."""

KEY_ELEVATION_DEG = 50.0
"""Elevation of an estimated key light above the horizontal."""

_OVERRIDABLE = ("key_dir_floor", "key_intensity", "ambient", "ambient_rgb", "key_rgb")


class LightEstimateError(ArlayoutError):
    """Inputs of :func:`estimate_lighting` that do not fit together, or a bad override."""


def srgb_to_linear(x: np.ndarray) -> np.ndarray:
    """sRGB values in [0, 1] to linear light (the IEC 61966-2-1 curve)."""
    x = np.asarray(x, dtype=np.float64)
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4)


def default_key_dir(camera: Camera) -> tuple[float, float, float]:
    """Direction a default key light travels (floor frame): down, away from the camera and to its right.

    >>> from pipeline.scene import Camera
    >>> T = np.eye(4); T[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]; T[2, 3] = 3.0  # looks along +y
    >>> cam = Camera(np.diag([500.0, 500, 1]), np.zeros(5), (640, 480), T, "test")
    >>> [round(v, 3) for v in default_key_dir(cam)]
    [0.35, 0.5, -1.0]
    """
    f = _horizontal(camera.R[2])
    r = _horizontal(camera.R[0])
    d = 0.5 * f + 0.35 * r
    return (float(d[0]), float(d[1]), -1.0)


def _horizontal(v) -> np.ndarray:
    h = np.array([v[0], v[1]], dtype=np.float64)
    n = np.linalg.norm(h)
    return h / n if n > 1e-9 else np.array([0.0, 1.0])


def _bright_source(gray: np.ndarray, floor_mask: np.ndarray, camera: Camera, *, min_fraction: float):
    """Centroid (u, v) of the largest near-saturated region off the floor and above the horizon, or None."""
    h, w = gray.shape
    thr = max(0.92, float(np.percentile(gray, 99.5)))
    cand = (gray >= thr) & ~floor_mask
    # above the horizon: the pixel's ray goes up (positive floor z)
    M = camera.R.T @ np.linalg.inv(camera.K)
    v, u = np.mgrid[0:h, 0:w]
    cand &= (M[2, 0] * u + M[2, 1] * v + M[2, 2]) > 0
    if cand.sum() < min_fraction * h * w:
        return None
    n, lab, stats, cent = cv2.connectedComponentsWithStats(cand.astype(np.uint8), connectivity=8)
    if n <= 1:
        return None
    k = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    if stats[k, cv2.CC_STAT_AREA] < min_fraction * h * w:
        return None
    return tuple(float(c) for c in cent[k])


def estimate_lighting(
    rgb: np.ndarray,
    floor_mask: np.ndarray,
    camera: Camera,
    *,
    override: dict | None = None,
    min_source_fraction: float = 0.002,
    max_side_px: int = 800,
) -> Lighting:
    """Estimate the photo's light for the furniture render.

    Parameters
    ----------
    rgb : ndarray of shape (H, W, 3) and dtype uint8
        The photo.
    floor_mask : ndarray of shape (H, W) and dtype bool
        Floor pixels (the ambient estimate reads only these).
    camera : Camera
        The photo's camera (for the horizon and the light's direction).
    override : dict, optional
        Values that win over the estimate: any of ``key_dir_floor``,
        ``key_intensity``, ``ambient``, ``ambient_rgb``, ``key_rgb``.
    min_source_fraction : float
        Smallest bright region, as a fraction of the image, read as a light source.
    max_side_px : int
        The photo is downscaled to this longest side first (speed).

    Returns
    -------
    Lighting
        ``source`` is ``"estimated"`` when a bright source set the key
        direction, ``"floor"`` when only the ambient came from the photo
        (key direction default), ``"override"`` when ``override`` was given.

    Raises
    ------
    LightEstimateError
        When the shapes do not match, or an override key or value is bad.
    """
    img = np.asarray(rgb)
    m = np.asarray(floor_mask)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise LightEstimateError(f"`rgb` must be a (H, W, 3) uint8 image, got {img.shape} {img.dtype}")
    if m.shape != img.shape[:2] or m.dtype != bool:
        raise LightEstimateError(f"`floor_mask` must be a {img.shape[:2]} bool array, got {m.shape} {m.dtype}")
    if tuple(camera.size_wh) != (img.shape[1], img.shape[0]):
        raise LightEstimateError(f"the camera is {camera.size_wh[0]}x{camera.size_wh[1]} but the photo is "
                                 f"{img.shape[1]}x{img.shape[0]}; estimate with the photo's own camera")
    override = dict(override or {})
    bad = sorted(set(override) - set(_OVERRIDABLE))
    if bad:
        raise LightEstimateError(f"unknown light override {bad}; use any of {list(_OVERRIDABLE)}")

    s = min(1.0, max_side_px / max(img.shape[:2]))
    if s < 1.0:
        size = (max(1, round(img.shape[1] * s)), max(1, round(img.shape[0] * s)))
        small = cv2.resize(img, size, interpolation=cv2.INTER_AREA)
        ms = cv2.resize(m.astype(np.uint8), size, interpolation=cv2.INTER_NEAREST).astype(bool)
        K = camera.K.copy()
        K[:2] *= [[size[0] / img.shape[1]], [size[1] / img.shape[0]]]
        cam_s = Camera(K, np.zeros(5), size, camera.cam_from_floor, camera.intrinsics_source)
    else:
        small, ms, cam_s = img, m, camera
    f = small.astype(np.float64) / 255.0

    base = DEFAULT_LIGHTING
    ambient, key, ambient_rgb, source = base.ambient, base.key_intensity, (1.0, 1.0, 1.0), "default"
    if ms.sum() >= 50:
        floor_lin = srgb_to_linear(np.median(f[ms], axis=0))
        tint = floor_lin / max(float(floor_lin.mean()), 1e-6)
        ambient_rgb = tuple(float(c) for c in np.clip(tint, 0.65, 1.35))
        lum = float(floor_lin @ [0.2126, 0.7152, 0.0722])
        exposure = float(np.clip(lum / ASSUMED_FLOOR_ALBEDO, 0.5, 1.2))
        ambient, key, source = base.ambient * exposure, base.key_intensity * exposure, "floor"

    key_dir = default_key_dir(camera)
    src = _bright_source(f.mean(-1), ms, cam_s, min_fraction=min_source_fraction)
    if src is not None:
        ray = cam_s.R.T @ np.linalg.inv(cam_s.K) @ np.array([src[0], src[1], 1.0])
        hor = -_horizontal(ray)  # light travels from the source towards the camera side of the room
        tz = -math.tan(math.radians(KEY_ELEVATION_DEG))
        key_dir = (float(hor[0]), float(hor[1]), tz)
        source = "estimated"

    values = dict(key_dir_floor=key_dir, key_intensity=key, ambient=ambient, ambient_rgb=ambient_rgb)
    if override:
        values.update(override)
        source = "override"
    try:
        return Lighting(**values, source=source)
    except (TypeError, ValueError) as e:
        raise LightEstimateError(f"bad light override {override}: {e}") from e
