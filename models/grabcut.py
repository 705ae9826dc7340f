"""Floor segmentation by GrabCut, seeded by geometric priors.

GrabCut (``cv2.grabCut``) always runs on a copy of the photo at most
``work_max_side`` pixels on its long side (it costs 13 s at 1280x960 and
0.4 s at 320x240 on one core). It is initialised from :class:`~models.segment.Priors`:

- sure floor (``GC_FGD``): the board polygons (they include the white margin);
  GrabCut sees the board inpainted with the floor around it, so that its
  black and white do not enter the floor's colour model;
- sure background (``GC_BGD``): the far side of the horizon, beyond a margin
  of ``horizon_margin_frac`` of the image height;
- probable floor (``GC_PR_FGD``): below the horizon, pixels whose colour is
  close (Mahalanobis distance in Lab, ``colour_chi2``) to a ring of floor
  just around the board, and, in the band between the board's far edge and
  the image's near edge (the floor a user stood on to lay the board down),
  pixels that are loosely close (``band_chi2_factor`` times further);
- probable background (``GC_PR_BGD``): everything else below the horizon.

With a horizon but no board, everything below the horizon is probable
floor. With neither, the bottom-centre of the image (below
``default_floor_top_frac``, central 80 %) is probable floor and the rest
probable background. The label map GrabCut returns is brought back to full
resolution by a fast colour guided filter (He & Sun 2015): its linear
coefficients are computed at a reduced resolution (at most
``refine_max_side``) and applied to the full-resolution photo, so the cost
stays proportional to the downscaled size plus a few per-pixel operations.
Then: threshold at 0.5, the board's polygons and the horizon are enforced,
and holes smaller than ``hole_max_frac`` of the image are filled (decided
at the refinement resolution, applied at full resolution). With priors the
mask keeps all the floor it finds (choosing the region that holds the board
is the floor polygon's job, :mod:`pipeline.floor`); without any, only its
largest connected region (``keep="auto"``, :func:`resolve_keep`; ``"all"``
and ``"component"`` force either).
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, replace

import cv2
import numpy as np

from models.errors import PriorsError
from models.segment import Priors, Segmentation, check_image

__all__ = [
    "GrabCutConfig",
    "PRESETS",
    "GrabCutSegmenter",
    "initial_labels",
    "guided_filter",
    "postprocess_mask",
    "refine_full_resolution",
    "postprocess_mask_coarse",
    "KEEP_MODES",
    "check_keep",
    "resolve_keep",
    "labels_from_probability",
]

#: What a floor mask keeps (see :func:`resolve_keep`).
KEEP_MODES = ("auto", "all", "component")


def check_keep(keep: str) -> str:
    """``keep`` itself when it is one of :data:`KEEP_MODES`; a ValueError naming them otherwise."""
    if keep not in KEEP_MODES:
        raise ValueError(f"`keep` must be one of {KEEP_MODES}, got {keep!r}")
    return keep


def resolve_keep(keep: str, priors: Priors | None) -> str:
    """``"all"`` or ``"component"`` for a segmenter's ``keep`` setting and the photo's priors.

    ``"auto"`` keeps all the floor found when there are priors (a board or
    a horizon: they have already cut what cannot be floor, and the floor
    polygon picks the region holding the board), and only the largest
    connected region when there are none. On the 450 validation renders
    (seeds 1,500,000 on, every one with a horizon) all the floor scores
    IoU 0.937 against 0.931 for the board's region alone; with no priors
    the synthetic renders also prefer all of it (0.930 against 0.923), but
    the one real photo with a floor label (Hypersim's bathroom) does not
    (auto 0.30 against 0.37), and on the photos with no floor all of it is
    0.1 points more false floor.
    """
    if check_keep(keep) != "auto":
        return keep
    has = priors is not None and (bool(priors.sure_floor_px) or priors.horizon is not None)
    return "all" if has else "component"


@dataclass(frozen=True)
class GrabCutConfig:
    """Settings of :class:`GrabCutSegmenter`."""

    work_max_side: int = 400
    """Long side in pixels of the copy GrabCut runs on."""
    iterations: int = 4
    """GrabCut iterations on the small copy (3 to 5 is enough)."""
    horizon_margin_frac: float = 0.02
    """Sure background starts this fraction of the image height beyond the horizon."""
    colour_chi2: float = 7.81
    """Squared Mahalanobis distance (Lab) to the board's surroundings below which a pixel is probable floor (chi2, 3 dof, 95 %)."""
    colour_floor_std_lab: tuple = (8.0, 2.0, 2.0)
    """Standard deviations (L, a, b) added to the ring's colour spread: lighting and gloss change lightness far more than hue."""
    band_chi2_factor: float = 4.0
    """Between the board's far edge and the image's near edge, a pixel is probable floor up to this many times ``colour_chi2``."""
    ring_frac: float = 0.5
    """Width of the colour-sampling ring around the board, as a fraction of the board's equivalent diameter."""
    default_floor_top_frac: float = 0.6
    """Without a board: rows below this fraction of the height (and in the central 80 %) start as probable floor."""
    refine_max_side: int = 1024
    """Long side of the resolution at which the guided filter's coefficients are computed."""
    refine_radius_work_px: float = 1.5
    """Guided-filter radius in pixels of the GrabCut copy."""
    refine_eps: float = 1e-3
    """Guided-filter regulariser (guide in [0, 1]); larger smooths more, smaller follows edges more."""
    hole_max_frac: float = 0.002
    """Holes in the floor mask smaller than this fraction of the image are filled."""
    keep: str = "auto"
    """Which floor the mask keeps: ``"all"`` of it, ``"component"``: the connected region holding the board (the
    largest without one), or ``"auto"`` (:func:`resolve_keep`): all of it with priors, the largest region without."""
    prob_sure_erode_frac: float = 0.03
    """With an initial probability (from a model): its floor and non-floor, eroded by this fraction of the
    work image's long side, become sure floor and sure background; GrabCut decides the band between."""

    def __post_init__(self):
        if self.work_max_side < 32:
            raise ValueError(f"`work_max_side` must be >= 32 px, got {self.work_max_side}")
        if not 1 <= self.iterations <= 20:
            raise ValueError(f"`iterations` must be in 1..20, got {self.iterations}")
        check_keep(self.keep)
        if self.refine_max_side < self.work_max_side:
            raise ValueError(
                f"`refine_max_side` ({self.refine_max_side}) must be >= `work_max_side` ({self.work_max_side})"
            )


PRESETS: dict[str, GrabCutConfig] = {
    "default": GrabCutConfig(),
    "fast": GrabCutConfig(work_max_side=320, iterations=3, refine_max_side=800),
    "fine": GrabCutConfig(work_max_side=480, iterations=5, refine_max_side=1600),
}


def _fill_polys(shape_hw: tuple[int, int], polys, value: int = 1) -> np.ndarray:
    """Rasterise polygons (u, v) with sub-pixel vertex precision into a uint8 mask."""
    out = np.zeros(shape_hw, np.uint8)
    if polys:
        shift = 4
        pts = [np.round(np.asarray(p) * (1 << shift)).astype(np.int32).reshape(-1, 1, 2) for p in polys]
        cv2.fillPoly(out, pts, value, lineType=cv2.LINE_8, shift=shift)
    return out


def _pixel_grid(shape_hw: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    h, w = shape_hw
    return np.arange(w, dtype=np.float64)[None, :], np.arange(h, dtype=np.float64)[:, None]


def _floor_distance_map(shape_hw: tuple[int, int], priors: Priors | None) -> np.ndarray | None:
    """Signed distance (px) from the horizon, positive on the floor side, float32 (H, W); None without a horizon."""
    if priors is None or priors.horizon is None:
        return None
    a, b, c = priors.horizon * priors.floor_side_sign
    u, v = _pixel_grid(shape_hw)
    return (a * u + (b * v + c)).astype(np.float32)


def initial_labels(image_rgb: np.ndarray, priors: Priors | None, config: GrabCutConfig = GrabCutConfig()) -> np.ndarray:
    """GrabCut's initial label map from the priors.

    Parameters
    ----------
    image_rgb : ndarray of shape (h, w, 3), uint8
        The (downscaled) image GrabCut will run on.
    priors : Priors or None
        Priors in the pixel coordinates of ``image_rgb``.
    config : GrabCutConfig

    Returns
    -------
    ndarray of shape (h, w), uint8
        Values among ``cv2.GC_BGD``, ``cv2.GC_FGD``, ``cv2.GC_PR_BGD``, ``cv2.GC_PR_FGD``.

    Examples
    --------
    >>> img = np.zeros((40, 60, 3), np.uint8)
    >>> lab = initial_labels(img, Priors(horizon=[0, 1, -10]))   # horizon at v = 10, floor below
    >>> int(lab[0, 30]) == cv2.GC_BGD, int(lab[30, 30]) == cv2.GC_PR_FGD
    (True, True)
    """
    h, w = image_rgb.shape[:2]
    labels = np.full((h, w), cv2.GC_PR_BGD, np.uint8)
    dist = _floor_distance_map((h, w), priors)
    below = np.ones((h, w), bool) if dist is None else dist > 0
    if dist is not None:
        labels[dist < -config.horizon_margin_frac * h] = cv2.GC_BGD

    board = _fill_polys((h, w), priors.sure_floor_px if priors is not None else ()).astype(bool)
    if board.any():
        area = float(board.sum())
        ring_px = max(2, int(round(config.ring_frac * np.sqrt(4.0 * area / np.pi))))
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * ring_px + 1, 2 * ring_px + 1))
        ring = cv2.dilate(board.astype(np.uint8), kernel).astype(bool) & ~board & below
        lab = cv2.cvtColor(image_rgb.astype(np.float32) / 255.0, cv2.COLOR_RGB2Lab).reshape(-1, 3)
        samples = lab[ring.reshape(-1)]
        similar = np.zeros((h, w), bool)
        loosely = np.ones((h, w), bool)
        if len(samples) >= 10:
            mean = samples.mean(axis=0)
            cov = np.cov(samples, rowvar=False) + np.diag(np.square(config.colour_floor_std_lab))
            d = lab - mean
            d2 = np.einsum("ni,ij,nj->n", d, np.linalg.inv(cov), d)
            similar = (d2 < config.colour_chi2).reshape(h, w)
            loosely = (d2 < config.band_chi2_factor * config.colour_chi2).reshape(h, w)
        # the band from the board's far edge to the near edge of the image
        if dist is not None:
            band = dist >= dist[board].min()
        else:
            band = np.arange(h)[:, None] >= np.nonzero(board.any(axis=1))[0].min()
            band = np.broadcast_to(band, (h, w))
        labels[below & (similar | (band & loosely)) & (labels != cv2.GC_BGD)] = cv2.GC_PR_FGD
        labels[board] = cv2.GC_FGD
    elif dist is not None:
        labels[below] = cv2.GC_PR_FGD
    else:
        r0 = int(round(config.default_floor_top_frac * h))
        c0, c1 = int(round(0.1 * w)), int(round(0.9 * w))
        labels[r0:, c0:c1] = cv2.GC_PR_FGD
    return labels


def labels_from_probability(prob: np.ndarray, priors: Priors | None,
                            config: GrabCutConfig = GrabCutConfig()) -> np.ndarray:
    """GrabCut's initial label map from a floor probability (a model's), with the priors on top.

    Parameters
    ----------
    prob : ndarray of shape (h, w), float
        Floor probability at GrabCut's working resolution.
    priors : Priors or None
        In the same pixel coordinates.
    config : GrabCutConfig

    Returns
    -------
    ndarray of shape (h, w), uint8
        ``GC_PR_FGD`` where ``prob > 0.5``, ``GC_PR_BGD`` elsewhere; the
        interiors (eroded by ``prob_sure_erode_frac``) of confident floor
        (``prob > 0.9``) and non-floor (``prob < 0.1``) sure; the board sure
        floor and the far side of the horizon sure background.

    Examples
    --------
    >>> p = np.zeros((40, 60), np.float32); p[20:] = 1.0
    >>> lab = labels_from_probability(p, None)
    >>> [int(lab[v, 30]) for v in (2, 19, 21, 38)] == [cv2.GC_BGD, cv2.GC_PR_BGD, cv2.GC_PR_FGD, cv2.GC_FGD]
    True
    """
    h, w = prob.shape
    labels = np.where(prob > 0.5, cv2.GC_PR_FGD, cv2.GC_PR_BGD).astype(np.uint8)
    r = max(1, int(round(config.prob_sure_erode_frac * max(h, w))))
    k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
    sure_fg = cv2.erode((prob > 0.9).astype(np.uint8), k, borderType=cv2.BORDER_REPLICATE).astype(bool)
    sure_bg = cv2.erode((prob < 0.1).astype(np.uint8), k, borderType=cv2.BORDER_REPLICATE).astype(bool)
    labels[sure_fg] = cv2.GC_FGD
    labels[sure_bg] = cv2.GC_BGD
    dist = _floor_distance_map((h, w), priors)
    if dist is not None:
        labels[dist < -config.horizon_margin_frac * h] = cv2.GC_BGD
    board = _fill_polys((h, w), priors.sure_floor_px if priors is not None else ()).astype(bool)
    labels[board] = cv2.GC_FGD
    return labels


def _box(x: np.ndarray, r: int) -> np.ndarray:
    return cv2.boxFilter(x, cv2.CV_32F, (2 * r + 1, 2 * r + 1), normalize=True, borderType=cv2.BORDER_REFLECT)


def guided_filter_coefficients(guide: np.ndarray, src: np.ndarray, radius: int, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """Linear coefficients of the colour guided filter: ``q = sum_c a[..., c] * guide[..., c] + b``.

    Parameters
    ----------
    guide : ndarray of shape (h, w, 3), float32 in [0, 1]
    src : ndarray of shape (h, w), float32
    radius : int
        Box radius in pixels.
    eps : float
        Regulariser.

    Returns
    -------
    a : ndarray of shape (h, w, 3), float32
        Box-averaged coefficients.
    b : ndarray of shape (h, w), float32
    """
    I = np.asarray(guide, dtype=np.float32)
    p = np.asarray(src, dtype=np.float32)
    mI = _box(I, radius)
    mp = _box(p, radius)
    a = np.zeros(mI.shape, np.float32)
    # where ``src`` is constant over the whole window (most of a label map: deep inside the floor or outside it)
    # the covariance of guide and source is 0 and so is ``a``; the 3x3 solve runs only on the other pixels
    k = np.ones((2 * radius + 1, 2 * radius + 1), np.uint8)
    live = np.flatnonzero(cv2.dilate(p, k, borderType=cv2.BORDER_REFLECT) != cv2.erode(p, k, borderType=cv2.BORDER_REFLECT))
    if live.size:
        cov_Ip = _box(I * p[..., None], radius)
        cov_Ip -= mI * mp[..., None]
        # the symmetric 3x3 covariance per pixel as two 3-channel images, entries (00, 01, 02) and (11, 12, 22)
        lo, hi = [1, 1, 2], [1, 2, 2]
        s_a = _box(I * I[..., :1], radius)
        s_a -= mI * mI[..., :1]
        s_b = _box(I[..., lo] * I[..., hi], radius)
        s_b -= mI[..., lo] * mI[..., hi]
        # float64: with near-grey guides the covariance is nearly singular and float32 cancels badly
        # (channel rows of the live pixels, contiguous; every operation in place where a temporary would only be copied)
        s00, s01, s02 = s_a.reshape(-1, 3)[live].T.astype(np.float64)
        s11, s12, s22 = s_b.reshape(-1, 3)[live].T.astype(np.float64)
        s00 += eps
        s11 += eps
        s22 += eps

        def minus(x, y):
            x -= y
            return x

        # inverse through the adjugate
        i00 = minus(s11 * s22, s12 * s12)
        i01 = minus(s02 * s12, s01 * s22)
        i02 = minus(s01 * s12, s02 * s11)
        i11 = minus(s00 * s22, s02 * s02)
        i12 = minus(s01 * s02, s00 * s12)
        i22 = minus(s00 * s11, s01 * s01)
        det = s00 * i00
        det += s01 * i01
        det += s02 * i02
        c0, c1, c2 = cov_Ip.reshape(-1, 3)[live].T.astype(np.float64)
        a_flat = a.reshape(-1, 3)  # a view: writes land in a
        for j, (x0, x1, x2) in enumerate(((i00, i01, i02), (i01, i11, i12), (i02, i12, i22))):
            num = x0 * c0
            num += x1 * c1
            num += x2 * c2
            num /= det
            a_flat[live, j] = num
    b = mp - np.einsum("hwc,hwc->hw", a, mI)
    return _box(a, radius), _box(b.astype(np.float32), radius)


def guided_filter(guide: np.ndarray, src: np.ndarray, radius: int, eps: float) -> np.ndarray:
    """Colour guided filter (He, Sun and Tang) of ``src`` guided by ``guide``.

    Parameters
    ----------
    guide : ndarray of shape (h, w, 3), float32 in [0, 1]
    src : ndarray of shape (h, w), float32
    radius : int
    eps : float

    Returns
    -------
    ndarray of shape (h, w), float32

    Examples
    --------
    >>> g = np.zeros((20, 20, 3), np.float32); g[:, 10:] = 1.0
    >>> q = guided_filter(g, g[..., 0].copy(), 3, 1e-4)
    >>> bool(np.abs(q - g[..., 0]).max() < 1e-2)
    True
    """
    a, b = guided_filter_coefficients(guide, src, radius, eps)
    return np.einsum("hwc,hwc->hw", a, guide.astype(np.float32)) + b


def postprocess_mask(mask: np.ndarray, seed: np.ndarray | None = None, *, max_hole_px: int = 0,
                     keep: str = "component") -> np.ndarray:
    """Keep the connected component holding ``seed`` (the largest without one) and fill small holes.

    Parameters
    ----------
    mask : ndarray of shape (H, W), bool
    seed : ndarray of shape (H, W), bool, optional
        Pixels that must be floor (the board); the kept component is the one
        with most seed pixels.
    max_hole_px : int
        Holes (background components not touching the image border) with
        fewer pixels than this are filled.
    keep : {"component", "all"}
        ``"all"`` keeps every component (``seed`` set), only filling holes
        (see :func:`resolve_keep`).

    Returns
    -------
    ndarray of shape (H, W), bool

    Examples
    --------
    >>> m = np.zeros((9, 9), bool); m[1:8, 1:5] = True; m[4, 2] = False; m[1:3, 7:9] = True
    >>> out = postprocess_mask(m, max_hole_px=4)
    >>> int(out.sum()), bool(out[4, 2]), bool(out[1, 8])
    (28, True, False)
    """
    if keep not in ("component", "all"):
        raise ValueError(f"`keep` must be 'component' or 'all', got {keep!r}")
    m = mask.astype(np.uint8)
    if seed is not None and seed.any():
        m[seed] = 1
    if keep == "all":
        out = m.astype(bool)
    else:
        n, lab, stats, _ = cv2.connectedComponentsWithStats(m, connectivity=8)
        if n <= 1:
            return np.zeros(mask.shape, bool)
        if seed is not None and seed.any():
            counts = np.bincount(lab[seed], minlength=n)
            counts[0] = 0
            k = int(np.argmax(counts))
        else:
            k = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
        out = lab == k
    if max_hole_px > 0:
        inv = (~out).astype(np.uint8)
        n2, lab2, stats2, _ = cv2.connectedComponentsWithStats(inv, connectivity=4)
        x, y, w, h, area = (stats2[:, k] for k in range(5))
        H, W = mask.shape
        touches = (x == 0) | (y == 0) | (x + w == W) | (y + h == H)
        fill = (~touches) & (area < max_hole_px)
        fill[0] = False
        if fill.any():
            out |= fill[lab2]
    return out


def _bilinear(img: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Sample ``img`` (h, w, c) bilinearly at float pixel coordinates (N,), clamped at the edges; (N, c)."""
    h, w = img.shape[:2]
    x = np.clip(x, 0.0, w - 1.0)
    y = np.clip(y, 0.0, h - 1.0)
    x0 = np.minimum(x.astype(np.int64), w - 2) if w > 1 else np.zeros(len(x), np.int64)
    y0 = np.minimum(y.astype(np.int64), h - 2) if h > 1 else np.zeros(len(y), np.int64)
    fx = (x - x0)[:, None].astype(np.float32)
    fy = (y - y0)[:, None].astype(np.float32)
    x1 = np.minimum(x0 + 1, w - 1)
    y1 = np.minimum(y0 + 1, h - 1)
    top = img[y0, x0] * (1 - fx) + img[y0, x1] * fx
    bot = img[y1, x0] * (1 - fx) + img[y1, x1] * fx
    return top * (1 - fy) + bot * fy


def refine_full_resolution(image_rgb: np.ndarray, fg_small: np.ndarray, priors: Priors | None,
                           config: GrabCutConfig = GrabCutConfig(), *, band_only: bool = True):
    """Bring a small floor label map back to the photo's resolution with a fast colour guided filter.

    The guided filter's coefficients ``(a, b)`` are computed at a resolution
    of at most ``config.refine_max_side`` and interpolated to full resolution,
    where ``q = a . I + b`` is evaluated (He & Sun, "Fast guided filter").
    With ``band_only`` the exact evaluation is done only in the band where
    the reduced-resolution result is neither ~0 nor ~1; elsewhere ``a`` is ~0
    (the label map is flat) and the interpolated result is used. Pixels
    beyond the horizon margin are set to 0.

    Parameters
    ----------
    image_rgb : ndarray of shape (H, W, 3), uint8
    fg_small : ndarray of shape (h, w), bool
        The label map (floor) at GrabCut's working resolution.
    priors : Priors or None
        In the pixel coordinates of ``image_rgb``.
    config : GrabCutConfig
    band_only : bool
        Evaluate at full resolution only near the boundary (the fast path).

    Returns
    -------
    prob : ndarray of shape (H, W), float32 in [0, 1]
    refine_size_wh : (int, int)
    radius : int
        Guided-filter radius at the refinement resolution.
    """
    H, W = image_rgb.shape[:2]
    h, w = fg_small.shape
    rscale = min(1.0, config.refine_max_side / max(H, W))
    rw, rh = max(8, int(round(W * rscale))), max(8, int(round(H * rscale)))
    same = (rw, rh) == (W, H)
    guide_r = image_rgb if same else cv2.resize(image_rgb, (rw, rh), interpolation=cv2.INTER_AREA)
    guide_r = guide_r.astype(np.float32) * np.float32(1.0 / 255.0)
    p_r = cv2.resize(fg_small.astype(np.float32), (rw, rh), interpolation=cv2.INTER_LINEAR)
    radius = max(2, int(np.ceil(config.refine_radius_work_px * rw / w)))
    a, b = guided_filter_coefficients(guide_r, p_r, radius, config.refine_eps)
    margin = config.horizon_margin_frac * H
    if same:
        prob = np.einsum("hwc,hwc->hw", a, guide_r) + b
    elif not band_only:
        a_f = cv2.resize(a, (W, H), interpolation=cv2.INTER_LINEAR)
        prob = cv2.resize(b, (W, H), interpolation=cv2.INTER_LINEAR)
        for c in range(3):
            prob += a_f[..., c] * (image_rgb[..., c].astype(np.float32) * np.float32(1.0 / 255.0))
    else:
        q_r = np.einsum("hwc,hwc->hw", a, guide_r) + b
        prob = cv2.resize(q_r, (W, H), interpolation=cv2.INTER_LINEAR)
        unsure = ((q_r > 0.02) & (q_r < 0.98)).astype(np.uint8)
        unsure = cv2.dilate(unsure, np.ones((3, 3), np.uint8))
        vs, us = np.nonzero(cv2.resize(unsure, (W, H), interpolation=cv2.INTER_NEAREST))
        if len(vs):
            coef = np.concatenate([a, b[..., None]], axis=-1)
            ab = _bilinear(coef, (us + 0.5) * (rw / W) - 0.5, (vs + 0.5) * (rh / H) - 0.5)
            pix = image_rgb[vs, us].astype(np.float32) * np.float32(1.0 / 255.0)
            prob[vs, us] = (ab[:, :3] * pix).sum(axis=1) + ab[:, 3]
    np.clip(prob, 0.0, 1.0, out=prob)
    if priors is not None and priors.horizon is not None:
        # zero the far side of the horizon margin, column by column (the line is straight)
        a_h, b_h, c_h = priors.horizon * priors.floor_side_sign
        dist = _floor_distance_map((H, W), priors) if abs(b_h) < 1e-6 else None
        if dist is not None:
            prob[dist < -margin] = 0.0
        else:
            u = np.arange(W, dtype=np.float64)
            # a*u + b*v + c < -margin  <=>  v < or > v_lim depending on the sign of b
            v_lim = (-margin - c_h - a_h * u) / b_h
            rows = np.arange(H, dtype=np.float64)[:, None]
            if b_h > 0:
                prob[rows < v_lim[None, :]] = 0.0
            else:
                prob[rows > v_lim[None, :]] = 0.0
    return prob.astype(np.float32, copy=False), (rw, rh), radius


def postprocess_mask_coarse(mask: np.ndarray, seed: np.ndarray | None, coarse_wh: tuple[int, int], *,
                            max_hole_frac: float, keep: str = "component") -> np.ndarray:
    """:func:`postprocess_mask` decided at a coarser resolution and applied at full resolution.

    Components and holes are found on ``mask`` reduced to ``coarse_wh``
    (majority vote per coarse pixel); at full resolution the mask keeps the
    pixels within one coarse pixel of the kept component and gains the
    filled holes. It differs from the exact version only for details smaller
    than a coarse pixel next to the boundary, and costs a few resizes instead
    of two full-resolution labellings.

    Parameters
    ----------
    mask : ndarray of shape (H, W), bool
    seed : ndarray of shape (H, W), bool, or None
    coarse_wh : (int, int)
    max_hole_frac : float
        Holes smaller than this fraction of the image are filled.
    keep : {"component", "all"}
        As :func:`postprocess_mask`.

    Returns
    -------
    ndarray of shape (H, W), bool
    """
    H, W = mask.shape
    rw, rh = coarse_wh
    m8 = mask.view(np.uint8) if mask.dtype == bool else mask.astype(np.uint8)
    m_r = cv2.resize(m8 * np.uint8(255), (rw, rh), interpolation=cv2.INTER_AREA) > 127
    seed_r = None
    if seed is not None and seed.any():
        seed_r = cv2.resize(seed.astype(np.uint8) * np.uint8(255), (rw, rh), interpolation=cv2.INTER_AREA) > 0
    post_r = postprocess_mask(m_r, seed_r, max_hole_px=int(max_hole_frac * rw * rh), keep=keep)
    k3 = np.ones((3, 3), np.uint8)
    kept = cv2.resize(cv2.dilate(post_r.view(np.uint8), k3), (W, H), interpolation=cv2.INTER_NEAREST)
    out = mask & kept.view(bool)
    filled_r = post_r & ~m_r
    if filled_r.any():
        fill = cv2.resize(cv2.dilate(filled_r.view(np.uint8), k3), (W, H), interpolation=cv2.INTER_NEAREST)
        out |= fill.view(bool)
    if seed is not None:
        out |= seed
    return out


class GrabCutSegmenter:
    """GrabCut floor segmenter with geometric priors.

    Parameters
    ----------
    preset : str
        One of :data:`PRESETS` (``"default"``, ``"fast"``, ``"fine"``).
    **overrides
        Fields of :class:`GrabCutConfig` to change.

    Examples
    --------
    >>> seg = GrabCutSegmenter(iterations=3)
    >>> seg.name, seg.config.iterations
    ('grabcut', 3)
    """

    name = "grabcut"

    def __init__(self, preset: str = "default", **overrides):
        if preset not in PRESETS:
            raise ValueError(f"unknown GrabCut preset {preset!r}; choose one of {', '.join(PRESETS)}")
        fields = set(GrabCutConfig.__dataclass_fields__)
        unknown = sorted(set(overrides) - fields)
        if unknown:
            raise ValueError(f"unknown GrabCut setting(s) {unknown}; the settings are {sorted(fields)}")
        self.config = replace(PRESETS[preset], **overrides)

    def segment(self, image_rgb: np.ndarray, priors: Priors | None = None, *,
                init_probability: np.ndarray | None = None) -> Segmentation:
        """Segment the floor of ``image_rgb``.

        Parameters
        ----------
        image_rgb : ndarray of shape (H, W, 3), uint8
        priors : Priors or None
            In the pixel coordinates of ``image_rgb``.
        init_probability : ndarray of shape (h, w), float, optional
            A floor probability (a model's, any size: it is resized to the
            work size) to initialise GrabCut from instead of the colour priors
            (:func:`labels_from_probability`).

        Returns
        -------
        Segmentation
            ``probability`` (H, W) float32, ``mask`` (H, W) bool, and ``info``
            with ``work_size_wh``, ``refine_size_wh``, ``iterations``,
            ``grabcut_ran`` (and ``grabcut_skipped`` with the reason when it
            did not), ``init_counts`` of the initial labels, which ``priors``
            were used, ``floor_fraction`` and per-step ``seconds``. The kept
            component is the one holding the board when the priors give one,
            else the largest.
        """
        cfg = self.config
        t0 = time.perf_counter()
        img = check_image(image_rgb)
        if priors is not None and not isinstance(priors, Priors):
            raise PriorsError(f"`priors` must be a models.segment.Priors or None, got {type(priors).__name__}")
        H, W = img.shape[:2]
        scale = min(1.0, cfg.work_max_side / max(H, W))
        w, h = max(8, int(round(W * scale))), max(8, int(round(H * scale)))
        small = cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA) if (w, h) != (W, H) else img
        sp = priors.scaled(w / W, h / H) if priors is not None else None
        if init_probability is not None:
            ip = np.asarray(init_probability, dtype=np.float32)
            if ip.ndim != 2:
                raise PriorsError(f"`init_probability` must have shape (h, w), got {ip.shape}")
            ip = cv2.resize(ip, (w, h), interpolation=cv2.INTER_LINEAR) if ip.shape != (h, w) else ip
            labels = labels_from_probability(ip, sp, cfg)
        else:
            labels = initial_labels(small, sp, cfg)
        t1 = time.perf_counter()

        fg = (labels == cv2.GC_FGD) | (labels == cv2.GC_PR_FGD)
        n_sure_fg, n_sure_bg = int((labels == cv2.GC_FGD).sum()), int((labels == cv2.GC_BGD).sum())
        n_fg, n_bg = int(fg.sum()), int((~fg).sum())
        ran = n_fg >= 20 and n_bg >= 20
        if ran:
            bgd = np.zeros((1, 65), np.float64)
            fgd = np.zeros((1, 65), np.float64)
            # the board's black and white would teach the floor model those colours (and a white wall
            # would become floor): GrabCut sees the board painted over with the floor around it (the board
            # only: the rest of the sure floor keeps its own colours, which are what the floor model should learn)
            board_small = _fill_polys((h, w), sp.sure_floor_px if sp is not None else ()).astype(np.uint8)
            gc_image = cv2.inpaint(small, board_small, 3, cv2.INPAINT_TELEA) if board_small.any() else small
            # GrabCut's k-means draws from OpenCV's global RNG: seed it so the same photo gives the same mask
            cv2.setRNGSeed(0x5EED)
            cv2.grabCut(gc_image, labels, None, bgd, fgd, cfg.iterations, cv2.GC_INIT_WITH_MASK)
            fg = (labels == cv2.GC_FGD) | (labels == cv2.GC_PR_FGD)
        t2 = time.perf_counter()

        prob, (rw, rh), radius = refine_full_resolution(img, fg, priors, cfg)
        seed = _fill_polys((H, W), priors.sure_floor_px if priors is not None else ()).astype(bool)
        prob[seed] = 1.0
        t3 = time.perf_counter()

        keep = resolve_keep(cfg.keep, priors)
        if (rw, rh) == (W, H):
            mask = postprocess_mask(prob > 0.5, seed if seed.any() else None,
                                    max_hole_px=int(cfg.hole_max_frac * H * W), keep=keep)
        else:
            mask = postprocess_mask_coarse(prob > 0.5, seed if seed.any() else None, (rw, rh),
                                           max_hole_frac=cfg.hole_max_frac, keep=keep)
        t4 = time.perf_counter()
        info = {
            "config": asdict(cfg),
            "size_wh": [W, H],
            "work_size_wh": [w, h],
            "refine_size_wh": [rw, rh],
            "guided_radius_px": radius,
            "iterations": cfg.iterations,
            "grabcut_ran": ran,
            "init_counts": {"sure_floor": n_sure_fg, "floor": n_fg, "sure_background": n_sure_bg,
                            "background": n_bg},
            "priors": {"board": bool(seed.any()), "horizon": priors is not None and priors.horizon is not None},
            "init": "probability" if init_probability is not None else "priors",
            "floor_fraction": float(mask.mean()),
            "seconds": {"init": t1 - t0, "grabcut": t2 - t1, "refine": t3 - t2, "postprocess": t4 - t3,
                        "total": t4 - t0},
        }
        if not ran:
            info["grabcut_skipped"] = (
                f"initial labels hold {n_fg} probable-floor and {n_bg} background pixels; "
                "GrabCut needs both, so the initial labels were used as the result"
            )
        return Segmentation(probability=prob, mask=mask, segmenter=self.name, info=info)
