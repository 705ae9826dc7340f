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
from dataclasses import dataclass

import cv2
import numpy as np

from pipeline.errors import ArlayoutError
from pipeline.render import DEFAULT_LIGHTING, Lighting
from pipeline.scene import Camera

__all__ = ["LightEstimateError", "estimate_lighting", "estimate_photo_light", "PhotoLight", "CEILING_M", "default_key_dir", "srgb_to_linear", "ASSUMED_FLOOR_ALBEDO"]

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
    regions = _bright_regions(gray, floor_mask, camera, min_fraction=min_fraction)
    return regions[0][:2] if regions else None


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


# --- the photo's light for the linear render (the board as the light meter) ---------

CEILING_M = 2.5
"""Ceiling height assumed where the photo does not tell (metres): ceiling lamps are placed on it."""


@dataclass(frozen=True)
class PhotoLight:
    """The main light and the ambient share read off the photo, as render lights.

    Attributes
    ----------
    lighting : Lighting
        From :func:`pipeline.look.linear_lighting`: white lights normalised to the paper.
    ambient_share : float
        Share of the floor's light that is ambient.
    penumbra_m : float
        Shadow softness for :func:`pipeline.render.render_objects`.
    lamp_m : (float, float, float) or None
        Where the main lamp was placed (floor frame), when one was.
    source : str
        ``"lamp"`` (a bright region above the horizon placed on the ceiling), ``"window"`` (a bright
        region near the horizon), ``"floor falloff"`` (a lamp fitted to the floor's brightness), or ``"default"``.
    """

    lighting: Lighting
    ambient_share: float
    penumbra_m: float
    lamp_m: tuple | None
    source: str

    def to_dict(self) -> dict:
        return {**self.lighting.to_dict(), "ambient_share": round(self.ambient_share, 4),
                "penumbra_m": round(self.penumbra_m, 4),
                "lamp_m": None if self.lamp_m is None else [round(float(v), 3) for v in self.lamp_m],
                "light_source": self.source}


def _small(img: np.ndarray, m: np.ndarray, camera: Camera, max_side_px: int):
    s = min(1.0, max_side_px / max(img.shape[:2]))
    if s >= 1.0:
        return img, m, camera
    size = (max(1, round(img.shape[1] * s)), max(1, round(img.shape[0] * s)))
    small = cv2.resize(img, size, interpolation=cv2.INTER_AREA)
    ms = cv2.resize(m.astype(np.uint8), size, interpolation=cv2.INTER_NEAREST).astype(bool)
    K = camera.K.copy()
    K[:2] *= [[size[0] / img.shape[1]], [size[1] / img.shape[0]]]
    return small, ms, Camera(K, np.zeros(5), size, camera.cam_from_floor, camera.intrinsics_source)


def _bright_regions(gray: np.ndarray, floor_mask: np.ndarray, camera: Camera, *, min_fraction: float):
    """The near-saturated regions off the floor and above the horizon: [(u, v, area_px)], largest first."""
    h, w = gray.shape
    thr = max(0.92, float(np.percentile(gray, 99.5)))
    cand = (gray >= thr) & ~floor_mask
    M = camera.R.T @ np.linalg.inv(camera.K)
    v, u = np.mgrid[0:h, 0:w]
    cand &= (M[2, 0] * u + M[2, 1] * v + M[2, 2]) > 0
    n, lab, stats, cent = cv2.connectedComponentsWithStats(cand.astype(np.uint8), connectivity=8)
    out = [(float(cent[k][0]), float(cent[k][1]), int(stats[k, cv2.CC_STAT_AREA])) for k in range(1, n)
           if stats[k, cv2.CC_STAT_AREA] >= min_fraction * h * w]
    return sorted(out, key=lambda r: -r[2])


def _fit_floor_lamp(t_lum: np.ndarray, floor_mask: np.ndarray, camera: Camera, height_m: float,
                    exclude: np.ndarray | None = None):
    """A lamp at ``height_m`` fitted to the floor's linear brightness: ``L = A h / (r^2 + h^2)^1.5 + B``.

    The height is searched within 0.3 m of ``height_m``. Returns ``(x_m, y_m, h_m, A, B, r2_gain)`` (``r2_gain``: the share of the brightness variance the lamp explains
    beyond a constant), or None when too little floor is seen.
    """
    from pipeline.render import floor_xy_from_pixels

    m = floor_mask.copy()
    if exclude is not None:
        m &= ~exclude
    xy, hits = floor_xy_from_pixels(camera)
    m &= hits
    if m.sum() < 300:
        return None
    pts, L = xy[m].astype(np.float64), t_lum[m].astype(np.float64)
    keep = np.isfinite(pts).all(1) & (np.linalg.norm(pts - np.median(pts, 0), axis=1) < 6.0)
    pts, L = pts[keep], L[keep]
    if len(L) > 1000:
        idx = np.random.default_rng(0).choice(len(L), 1000, replace=False)
        pts, L = pts[idx], L[idx]
    lo, hi = pts.min(0) - 1.5, pts.max(0) + 1.5
    var0 = float(np.var(L))
    if var0 <= 0:
        return None
    Lc = L - L.mean()

    def fit_grid(xs, ys, hs):
        """Least squares of L = A f + B at every grid lamp at once: (residual, x, y, h, A, B) of the best."""
        gx, gy, gh = (g.ravel() for g in np.meshgrid(xs, ys, hs, indexing="ij"))
        r2 = (pts[None, :, 0] - gx[:, None]) ** 2 + (pts[None, :, 1] - gy[:, None]) ** 2
        f = gh[:, None] / (r2 + gh[:, None] ** 2) ** 1.5
        fc = f - f.mean(1, keepdims=True)
        sff = np.einsum("gn,gn->g", fc, fc)
        A = (fc @ Lc) / np.maximum(sff, 1e-12)
        res = var0 - A * (fc @ Lc) / len(L)
        res[A <= 0] = np.inf
        k = int(np.argmin(res))
        B = L.mean() - A[k] * f[k].mean()
        return float(res[k]), float(gx[k]), float(gy[k]), float(gh[k]), float(A[k]), float(B)

    hs = np.array([height_m - 0.3, height_m, height_m + 0.3])
    best = fit_grid(np.arange(lo[0], hi[0] + 1e-9, 0.3), np.arange(lo[1], hi[1] + 1e-9, 0.3), hs)
    if not np.isfinite(best[0]):
        return None
    _, bx, by, bh, _, _ = best
    # a best lamp on the search's edge (beyond the floor in view) still says which side the light comes from
    fine = np.arange(-0.25, 0.2501, 0.05)
    best = fit_grid(bx + fine, by + fine, np.array([bh - 0.1, bh, bh + 0.1]))
    res, x0, y0, h0, A, B = best
    return x0, y0, h0, A, B, 1.0 - res / var0


def estimate_photo_light(rgb: np.ndarray, floor_mask: np.ndarray, camera: Camera, look, *, board=None,
                         target_xy_m=None, ceiling_m: float = CEILING_M, min_source_fraction: float = 0.0005,
                         min_falloff_gain: float = 0.25, max_side_px: int = 400) -> PhotoLight:
    """The photo's main light and ambient share, as lights for the linear render.

    In order of preference the main light is:

    1. a **lamp**: the largest near-saturated region off the floor and above
       the horizon, placed where its ray meets the ceiling (``ceiling_m``);
       a region whose ray meets the ceiling more than 8 m away is a
       **window** (light from its side, 50 degrees down);
    2. a lamp fitted to the **floor's falloff** of brightness (linear light,
       through ``look.response``): a lamp at the ceiling whose
       ``h / (r^2 + h^2)^1.5`` explains at least ``min_falloff_gain`` of the
       floor's brightness variance;
    3. the **default** direction (:func:`default_key_dir`).

    The light travels from the lamp to ``target_xy_m`` (the furniture's
    centre; the board's by default). The ambient share is the fitted
    constant's share at the target where the floor was fitted, otherwise
    the photo's mean radiance relative to the paper times the paper's
    albedo (a room of uniform radiance ``L`` lights a surface with ``pi L``).

    Parameters
    ----------
    rgb : ndarray of shape (H, W, 3) and dtype uint8
    floor_mask : ndarray of shape (H, W) and dtype bool
    camera : Camera
    look : pipeline.look.PhotoLook
    board : pipeline.scene.Board or None
        Its area is left out of the floor fit.
    target_xy_m : (float, float) or None

    Returns
    -------
    PhotoLight

    Raises
    ------
    LightEstimateError
        When the shapes do not match.
    """
    from calibration.board_photometry import PAPER_ALBEDO
    from pipeline.look import linear_lighting

    img, m = np.asarray(rgb), np.asarray(floor_mask)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise LightEstimateError(f"`rgb` must be a (H, W, 3) uint8 image, got {img.shape} {img.dtype}")
    if m.shape != img.shape[:2] or m.dtype != bool:
        raise LightEstimateError(f"`floor_mask` must be a {img.shape[:2]} bool array, got {m.shape} {m.dtype}")
    if tuple(camera.size_wh) != (img.shape[1], img.shape[0]):
        raise LightEstimateError(f"the camera is {camera.size_wh[0]}x{camera.size_wh[1]} but the photo is "
                                 f"{img.shape[1]}x{img.shape[0]}; estimate with the photo's own camera")
    small, ms, cam_s = _small(img, m, camera, max_side_px)
    t = look.response.to_linear(small.astype(np.float64))
    t_lum = np.clip(t @ np.array([0.2126, 0.7152, 0.0722]), 0, None)
    if board is not None:
        sq = board.square_m
        target_default = ((board.cols - 1) * sq / 2, (board.rows - 1) * sq / 2)
    else:
        target_default = tuple(camera.center_floor_m[:2] + 2.0 * _horizontal(camera.R[2]))
    target = np.array([*(target_xy_m if target_xy_m is not None else target_default), 0.0], np.float64)
    ambient = float(np.clip(np.mean(np.clip(t_lum, 0, 4)) * PAPER_ALBEDO, 0.2, 0.85))
    c = camera.center_floor_m
    lamp, source, penumbra = None, "default", 0.015
    key_dir = np.asarray(default_key_dir(camera), np.float64)
    regions = _bright_regions(small.astype(np.float64).mean(-1) / 255.0, ms, cam_s, min_fraction=min_source_fraction)
    if regions:
        u, v, area = regions[0]
        ray = cam_s.R.T @ np.linalg.inv(cam_s.K) @ np.array([u, v, 1.0])
        reach = (ceiling_m - c[2]) / ray[2] if ray[2] > 1e-6 else np.inf
        if 0 < reach and np.linalg.norm(ray[:2] * reach) < 8.0:
            lamp = c + reach * ray
            lamp[2] = ceiling_m
            key_dir, source = target - lamp, "lamp"
            alpha = 2.0 * math.sqrt(area / math.pi) / cam_s.K[0, 0]  # the region's angular diameter
            penumbra = float(np.clip(0.5 * alpha * 1.0, 0.01, 0.08))
        else:
            hor = -_horizontal(ray)
            key_dir = np.array([hor[0], hor[1], -math.tan(math.radians(KEY_ELEVATION_DEG))])
            source, penumbra = "window", 0.04
    if lamp is None and source == "default":
        excl = None
        if board is not None:
            excl = np.zeros(ms.shape, np.uint8)
            ring = np.asarray(board.object_points_m())[[0, board.cols - 1, -1, -board.cols]]
            pad = 2.0 * board.square_m
            ring = ring + np.array([[-pad, -pad, 0], [pad, -pad, 0], [pad, pad, 0], [-pad, pad, 0]])
            uv = cam_s.project(ring, distort=False)
            if np.all(np.isfinite(uv)):
                cv2.fillConvexPoly(excl, np.round(uv).astype(np.int32), 1)
            excl = excl.astype(bool)
        smooth = cv2.medianBlur(np.clip(t_lum * 64, 0, 255).astype(np.uint8), 5).astype(np.float64) / 64
        fit = _fit_floor_lamp(smooth, ms, cam_s, ceiling_m, excl)
        if fit is not None and fit[5] >= min_falloff_gain:
            x0, y0, h0, A, B, _ = fit
            lamp = np.array([x0, y0, h0])
            key_dir, source, penumbra = target - lamp, "floor falloff", 0.03
            r2 = float(np.sum((target[:2] - lamp[:2]) ** 2))
            direct = A * h0 / (r2 + h0**2) ** 1.5
            ambient = float(np.clip(B / max(direct + B, 1e-9), 0.05, 0.9))
    if key_dir[2] > -0.05 * np.linalg.norm(key_dir):  # a lamp below the target's height: light from above
        key_dir[2] = -0.05 * np.linalg.norm(key_dir)
    lighting = linear_lighting(key_dir, ambient, source=source)
    return PhotoLight(lighting, ambient, penumbra, None if lamp is None else tuple(float(v) for v in lamp), source)
