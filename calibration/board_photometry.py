"""The printed board as a light meter: the camera's response, light colour, blur and noise from its pixels.

The board is a known object in every photo: paper white and toner black,
flat on the floor. Its pixels say how the camera maps light to pixel values:

- **Response.** Per channel ``y = offset + scale * t ** (1 / gamma)``, where
  ``t`` is linear radiance relative to the paper at the board (the paper is
  ``t = 1``). The offset (black level) is taken as 0, as camera JPEGs put
  it: the paper's median is ``scale``, and the toner's median over the
  paper's fixes the toner's reflectance ratio ``(black / white) ** gamma``
  (prints differ: 0.4 % to 6 % of the paper). ``gamma``
  itself comes from the shape of the board's edges: in linear light an edge
  blurred by any symmetric lens and pixel footprint rises symmetrically
  about its midpoint, and only the right ``gamma`` makes the measured rise
  symmetric (:func:`fit_gamma`), taken half-way towards an sRGB-like 2.2
  (:data:`EDGE_GAMMA_WEIGHT`). Where the edges are too sharp to tell, 2.2
  is assumed (``gamma_source``).
- **Illuminant colour** is the paper's colour in linear light
  (``scale ** gamma``, normalised); **exposure** the paper's linear level
  as a fraction of the level that saturates.
- **Blur**: the 10-90 % rise of the edge spread function pooled over every
  edge between two squares (each pixel's signed distance to its edge is
  known to a fraction of a pixel, as in the slanted-edge method); in
  linear light it gives the Gaussian that, on top of a one-pixel footprint,
  rises as fast (:func:`sigma_for_rise`).
- **Noise**: the spread (standard deviation) of each white square's
  pixels around the mean of their four neighbours, over the squares' inner
  halves.
- **JPEG quality** from a file's luminance quantisation table
  (:func:`jpeg_quality_from_table`).

Everything here is a pure function of arrays (numpy, cv2).

>>> r = Response(offset=(0.0,) * 3, scale=(255.0,) * 3, gamma=2.2)
>>> r.to_linear(r.from_linear(np.array([[0.25] * 3, [1.0] * 3])))[:, 0].round(3).tolist()  # (n, 3) RGB
[0.25, 1.0]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

__all__ = [
    "PAPER_ALBEDO", "TONER_ALBEDO", "TONER_RATIO", "DEFAULT_GAMMA",
    "Response", "BoardPhotometry", "BoardPhotometryError", "response_from_levels", "default_response",
    "board_squares", "measure_board", "edge_profile", "rise_px", "fit_gamma", "sigma_for_rise",
    "paper_noise_std", "jpeg_quality_from_table",
]

PAPER_ALBEDO = 0.85
"""Linear reflectance of office paper."""
TONER_ALBEDO = 0.04
"""Linear reflectance of laser toner (or inkjet black) on it."""
TONER_RATIO = TONER_ALBEDO / PAPER_ALBEDO
DEFAULT_GAMMA = 2.2
"""Tone curve exponent assumed when the board's edges are too sharp to measure it."""
EDGE_GAMMA_WEIGHT = 0.5
"""The edges' gamma is noisy (about +-0.4 on synthetic photos, more after JPEG ringing): the estimate is this
weight times it plus the rest of the sRGB-like 2.2 (a prior: camera JPEGs are close to sRGB)."""
_GAMMAS = np.round(np.arange(1.0, 3.21, 0.02), 4)
_MIN_SQUARE_PX = 8.0


class BoardPhotometryError(ValueError):
    """The board's pixels cannot be measured (too small in the photo, or no contrast)."""


@dataclass(frozen=True)
class Response:
    """A camera response: ``y = offset + scale * t ** (1 / gamma)`` per channel (8-bit levels).

    ``t`` is linear radiance relative to the paper at the board (paper is 1).
    Negative ``t`` (below the offset) is mirrored, so :meth:`to_linear` and
    :meth:`from_linear` invert each other on every level.
    """

    offset: tuple
    scale: tuple
    gamma: float

    def from_linear(self, t: np.ndarray) -> np.ndarray:
        """Linear radiance (..., 3) or (...) broadcast against the channels -> 8-bit levels, float, unclipped."""
        t = np.asarray(t, np.float64)
        o, s = np.asarray(self.offset), np.asarray(self.scale)
        if t.ndim == 0 or t.shape[-1] != 3:
            t = t[..., None]
        return o + s * np.sign(t) * np.abs(t) ** (1.0 / self.gamma)

    def to_linear(self, y: np.ndarray) -> np.ndarray:
        """8-bit levels (..., 3) (or (...), broadcast) -> linear radiance relative to the paper."""
        y = np.asarray(y, np.float64)
        o, s = np.asarray(self.offset), np.asarray(self.scale)
        if y.ndim == 0 or y.shape[-1] != 3:
            y = y[..., None]
        d = (y - o) / s
        return np.sign(d) * np.abs(d) ** self.gamma

    def luts(self, n: int = 4096, t_max: float = 4.0) -> tuple[np.ndarray, np.ndarray]:
        """Look-up tables: ``to_lin`` (3, 256) float32 for each level, ``from_lin`` (3, n) float32 of levels for
        ``t = i * t_max / (n - 1)``."""
        to_lin = self.to_linear(np.arange(256.0)).T.astype(np.float32)
        from_lin = self.from_linear(np.linspace(0.0, t_max, n)).T.astype(np.float32)
        return np.ascontiguousarray(to_lin), np.ascontiguousarray(from_lin)

    def illuminant_rgb(self) -> tuple[float, float, float]:
        """The paper's colour in linear light (the light's colour as the camera records it), mean 1."""
        lin = np.asarray(self.scale, np.float64).clip(1e-6) ** self.gamma
        return tuple(float(v) for v in lin / lin.mean())

    def exposure(self) -> float:
        """The paper's linear level as a fraction of the level at which the camera saturates (255)."""
        sat = self.to_linear(np.full(3, 255.0))
        return float(1.0 / max(float(np.min(sat)), 1e-6))

    def to_dict(self) -> dict:
        return {"offset": [round(float(v), 3) for v in self.offset], "scale": [round(float(v), 3) for v in self.scale],
                "gamma": round(float(self.gamma), 3)}


def response_from_levels(black_rgb, white_rgb, gamma: float) -> Response:
    """The response with no offset through the paper's levels (``t = 1``); the toner is then at
    ``t = (black / white) ** gamma``.

    >>> r = response_from_levels((40, 40, 40), (200, 200, 200), 2.2)
    >>> [round(float(v), 1) for v in r.from_linear(np.array([0.2 ** 2.2, 1.0]))[:, 0]]
    [40.0, 200.0]
    """
    b, w = np.asarray(black_rgb, np.float64), np.asarray(white_rgb, np.float64)
    if not np.all(w > b):
        raise BoardPhotometryError(f"the paper ({w.round(1).tolist()}) must be brighter than the toner "
                                   f"({b.round(1).tolist()}) in every channel; is the board in shadow or glare?")
    return Response((0.0, 0.0, 0.0), tuple(float(v) for v in w), float(gamma))


def default_response(paper_level: float = 255.0 * PAPER_ALBEDO ** (1 / 2.2)) -> Response:
    """An sRGB-like response (gamma 2.2, no offset) with the paper at ``paper_level``: for photos without a board."""
    return Response((0.0, 0.0, 0.0), (float(paper_level),) * 3, DEFAULT_GAMMA)


@dataclass(frozen=True, eq=False)
class BoardPhotometry:
    """What the board's pixels say about the photo.

    Attributes
    ----------
    response : Response
    gamma_source : str
        ``"edges"`` when the tone curve was fitted to the edges, ``"default"`` otherwise.
    white_rgb, black_rgb : ndarray of shape (3,)
        Median levels of the paper (white squares) and the toner (black squares).
    rise_px : float
        10-90 % rise of the edge spread function in pixel levels (the photo as seen).
    rise_linear_px : float
        The same in linear light.
    blur_sigma_px : float
        Gaussian (pixels) that, on top of a one-pixel footprint, rises as fast as the photo in linear light.
    noise_std : float
        Noise on the paper, 8-bit levels (mean over the channels).
    square_px : float
        Median side of a square in the photo, pixels.
    """

    response: Response
    gamma_source: str
    white_rgb: np.ndarray
    black_rgb: np.ndarray
    rise_px: float
    rise_linear_px: float
    blur_sigma_px: float
    noise_std: float
    square_px: float

    def to_dict(self) -> dict:
        return {**self.response.to_dict(), "gamma_source": self.gamma_source,
                "white_rgb": [round(float(v), 2) for v in self.white_rgb],
                "black_rgb": [round(float(v), 2) for v in self.black_rgb],
                "illuminant_rgb": [round(v, 4) for v in self.response.illuminant_rgb()],
                "exposure": round(self.response.exposure(), 4), "rise_px": round(self.rise_px, 3),
                "rise_linear_px": round(self.rise_linear_px, 3), "blur_sigma_px": round(self.blur_sigma_px, 3),
                "noise_std": round(self.noise_std, 3), "square_px": round(self.square_px, 2)}


def _check_grid(corners_px) -> np.ndarray:
    g = np.asarray(corners_px, np.float64)
    if g.ndim != 3 or g.shape[2] != 2 or g.shape[0] < 2 or g.shape[1] < 2 or not np.all(np.isfinite(g)):
        raise BoardPhotometryError(f"`corners_px` must be a finite (rows >= 2, cols >= 2, 2) grid, got {g.shape}")
    return g


def board_squares(shape_hw, corners_px, *, inner: float = 0.5):
    """Pixels inside each square between the inner corners.

    Parameters
    ----------
    shape_hw : (int, int)
    corners_px : ndarray of shape (rows, cols, 2)
        The board's inner corners in the image (row-major).
    inner : float
        Fraction of each square's side kept about its centre (0.5: the middle half).

    Returns
    -------
    list of (j, i, rows, cols)
        Square (j, i) lies between corner rows j, j + 1 and columns i, i + 1;
        ``rows``, ``cols`` its pixels (intp) inside the image.
    """
    g = _check_grid(corners_px)
    h, w = shape_hw
    a, b = 0.5 - inner / 2, 0.5 + inner / 2
    unit = np.float32([[0, 0], [1, 0], [1, 1], [0, 1]])
    inner_pts = np.float32([[a, a], [b, a], [b, b], [a, b]]).reshape(-1, 1, 2)
    out = []
    for j in range(g.shape[0] - 1):
        for i in range(g.shape[1] - 1):
            quad = np.float32([g[j, i], g[j, i + 1], g[j + 1, i + 1], g[j + 1, i]])
            H = cv2.getPerspectiveTransform(unit, quad)
            poly = cv2.perspectiveTransform(inner_pts, H).reshape(-1, 2)
            x0, y0 = np.floor(poly.min(0)).astype(int)
            x1, y1 = np.ceil(poly.max(0)).astype(int) + 1
            x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
            if x1 - x0 < 1 or y1 - y0 < 1:
                continue
            m = np.zeros((y1 - y0, x1 - x0), np.uint8)
            cv2.fillConvexPoly(m, np.round((poly - [x0, y0]) * 16).astype(np.int32), 1, lineType=cv2.LINE_8, shift=4)
            rr, cc = np.nonzero(m)
            if len(rr):
                out.append((j, i, rr + y0, cc + x0))
    return out


def _split_squares(rgb: np.ndarray, squares):
    """Median colour per square, and which squares are the paper's (the brighter cluster)."""
    med = np.array([np.median(rgb[r, c].astype(np.float64), axis=0) for _, _, r, c in squares])
    lum = med.mean(1)
    thr = 0.5 * (lum.min() + lum.max())
    white = lum > thr
    if white.all() or not white.any() or lum.max() - lum.min() < 10:
        raise BoardPhotometryError("the board's squares show no contrast (is the board in view and lit?)")
    return med, white


def paper_noise_std(rgb: np.ndarray, squares, white: np.ndarray) -> float:
    """Noise on the paper, 8-bit levels: per channel the spread (standard deviation, the brightest 0.5 % of
    outliers left out) of each white-square pixel around the mean of its four neighbours, corrected to one
    pixel's white noise (x 1 / sqrt(1.25)), mean over channels.

    >>> rng = np.random.default_rng(0)
    >>> img = np.clip(200 + rng.normal(0, 3, (60, 60, 3)), 0, 255)
    >>> sq = [(0, 0, *np.nonzero(np.pad(np.ones((40, 40)), 10))), (0, 1, np.array([0]), np.array([0]))]
    >>> round(paper_noise_std(img, sq, np.array([True, False])), 0)
    3.0
    """
    f = np.asarray(rgb, np.float32)
    res = f - 0.25 * (np.roll(f, 1, 0) + np.roll(f, -1, 0) + np.roll(f, 1, 1) + np.roll(f, -1, 1))
    vals = [res[r, c] - res[r, c].mean(0) for (_, _, r, c), wt in zip(squares, white) if wt]
    if not vals:
        raise BoardPhotometryError("no white square to measure noise on")
    v = np.concatenate(vals, 0).astype(np.float64)
    lim = np.percentile(np.abs(v), 99.5, axis=0)  # a speck of dust is not noise
    v = np.where(np.abs(v) <= lim, v, np.nan)
    return float(np.mean(np.nanstd(v, axis=0) / math.sqrt(1.25)))


def edge_profile(gray: np.ndarray, corners_px, *, span: float = 0.5, reach: float = 0.45):
    """Pooled edge samples: every pixel near the middle of an edge between two squares, by signed distance.

    Only edges between two inner squares are read; each edge's samples are
    normalised by the medians of its two squares' middles (the toner's and
    the paper's level there, so light falling off across the board does not
    matter).

    Parameters
    ----------
    gray : ndarray of shape (H, W), float
    corners_px : ndarray of shape (rows, cols, 2)
    span : float
        Fraction of each edge's length used, about its middle (keeps the corners out).
    reach : float
        Samples lie up to this fraction of the edge's length from it.

    Returns
    -------
    d_px : ndarray of shape (n,)
        Signed distance of each sample to its edge, pixels, positive on the paper's side.
    u : ndarray of shape (n,)
        The sample's level normalised by its edge: 0 the toner's level, 1 the paper's.
    reach_px : float
        Largest ``|d_px|`` kept (the same on every edge).
    """
    g = _check_grid(corners_px)
    h, w = gray.shape
    level = {(j, i): float(np.median(gray[r, c])) for j, i, r, c in board_squares(gray.shape, g, inner=0.3)}
    # (p, q, the squares on either side)
    segs = [(g[j, i], g[j, i + 1], (j - 1, i), (j, i)) for j in range(1, g.shape[0] - 1) for i in range(g.shape[1] - 1)]
    segs += [(g[j, i], g[j + 1, i], (j, i - 1), (j, i)) for j in range(g.shape[0] - 1) for i in range(1, g.shape[1] - 1)]
    lengths = np.array([np.linalg.norm(q - p) for p, q, _, _ in segs])
    if not len(segs):
        raise BoardPhotometryError("the board needs at least 3 x 2 inner corners to measure its edges")
    R = float(min(reach * np.median(lengths), 12.0))
    ds, us = [], []
    for (p, q, sa, sb), L in zip(segs, lengths):
        if L < _MIN_SQUARE_PX or sa not in level or sb not in level:
            continue
        t = (q - p) / L
        n = np.array([-t[1], t[0]])
        pts = np.array([p + t * L * (0.5 - span / 2) + n * R, p + t * L * (0.5 + span / 2) + n * R,
                        p + t * L * (0.5 + span / 2) - n * R, p + t * L * (0.5 - span / 2) - n * R])
        x0, y0 = np.floor(pts.min(0)).astype(int)
        x1, y1 = np.ceil(pts.max(0)).astype(int) + 1
        if x0 < 0 or y0 < 0 or x1 > w or y1 > h:
            continue
        yy, xx = np.mgrid[y0:y1, x0:x1]
        rel = np.stack([xx - p[0], yy - p[1]], -1).reshape(-1, 2)
        s = rel @ t / L
        d = rel @ n
        keep = (np.abs(s - 0.5) <= span / 2) & (np.abs(d) <= R)
        d, v = d[keep], gray[yy.ravel()[keep], xx.ravel()[keep]].astype(np.float64)
        # n points from p->q's left: for a row edge (+x) that is -y in image terms... decide by the data
        a_side, b_side = v[d > 0.5], v[d < -0.5]
        if len(a_side) < 3 or len(b_side) < 3:
            continue
        la, lb = level[sa], level[sb]
        hi, lo = max(la, lb), min(la, lb)
        if hi - lo < 10:
            continue
        if np.mean(a_side) < np.mean(b_side):
            d = -d
        ds.append(d)
        us.append((v - lo) / (hi - lo))
    if not ds:
        raise BoardPhotometryError("no edge between two squares is long enough to measure (squares under "
                                   f"{_MIN_SQUARE_PX:.0f} px or off the image); get closer to the board")
    return np.concatenate(ds), np.concatenate(us), R


def _esf(d: np.ndarray, u: np.ndarray, reach_px: float, bin_px: float = 0.1):
    """Binned (median per bin) edge spread function: centres, values (NaN-free, monotone enough to read)."""
    nb = int(math.ceil(reach_px / bin_px))
    edges = np.arange(-nb, nb + 1) * bin_px
    idx = np.clip(np.digitize(d, edges) - 1, 0, 2 * nb - 1)
    cnt = np.bincount(idx, minlength=2 * nb)
    order = np.argsort(idx, kind="stable")
    splits = np.cumsum(cnt)[:-1]
    med = np.array([np.median(x) if len(x) else np.nan for x in np.split(u[order], splits)])
    centres = 0.5 * (edges[:-1] + edges[1:])
    ok = np.isfinite(med)
    med = np.interp(centres, centres[ok], med[ok])
    k = np.ones(3) / 3
    med = np.convolve(np.pad(med, 1, mode="edge"), k, mode="valid")
    return centres, med


def _crossing(x: np.ndarray, y: np.ndarray, level: float) -> float:
    """The x where y crosses ``level`` nearest the centre (y rising overall)."""
    above = y >= level
    c = len(x) // 2
    idx = np.flatnonzero(above[1:] != above[:-1])
    if not len(idx):
        return float("nan")
    k = idx[np.argmin(np.abs(idx - c))]
    y0, y1 = y[k], y[k + 1]
    return float(x[k] + (level - y0) / (y1 - y0) * (x[k + 1] - x[k])) if y1 != y0 else float(x[k])


def rise_px(d: np.ndarray, u: np.ndarray, reach_px: float) -> float:
    """10-90 % rise (pixels) of the pooled edge spread function of :func:`edge_profile`."""
    x, y = _esf(d, u, reach_px)
    return _crossing(x, y, 0.9) - _crossing(x, y, 0.1)


def _to_linear_unit(u, gamma: float, r: float):
    """Normalised levels (0 toner, 1 paper) -> linear radiance normalised the same way, for a response without
    offset whose toner level is ``r`` times the paper's."""
    x = np.clip(r + np.asarray(u) * (1.0 - r), 0.0, None)
    rho = r**gamma
    return (x**gamma - rho) / (1.0 - rho)


def fit_gamma(d: np.ndarray, u: np.ndarray, reach_px: float, *, black_over_white: float,
              min_rise_px: float = 1.6) -> tuple[float, str]:
    """The tone curve's gamma that makes the board's edges rise symmetrically in linear light.

    Returns ``(gamma, source)``: ``source`` is ``"edges"``, or ``"default"``
    (with :data:`DEFAULT_GAMMA`) when the rise is under ``min_rise_px``
    (too few samples across it) or the best fit lies on the search's bound.
    """
    x, y = _esf(d, u, reach_px)
    rise = _crossing(x, y, 0.9) - _crossing(x, y, 0.1)
    if not np.isfinite(rise) or rise < min_rise_px:
        return DEFAULT_GAMMA, "default"
    costs = []
    for gm in _GAMMAS:
        t = _to_linear_unit(y, gm, black_over_white)
        c = _crossing(x, t, 0.5)
        if not np.isfinite(c):
            costs.append(np.inf)
            continue
        off = np.linspace(0.05, min(1.5 * rise, reach_px * 0.8), 40)
        a = np.interp(c + off, x, t)
        b = np.interp(c - off, x, t)
        costs.append(float(np.mean((a + b - 1.0) ** 2)))
    k = int(np.argmin(costs))
    if k in (0, len(_GAMMAS) - 1) or not np.isfinite(costs[k]):
        return DEFAULT_GAMMA, "default"
    return float(_GAMMAS[k]), "edges"


def _box_gauss_rise(sigma: np.ndarray) -> np.ndarray:
    """10-90 % rise of a step seen through a one-pixel box and a Gaussian of ``sigma`` px."""
    x = np.linspace(-8, 8, 3201)
    out = []
    for s in np.atleast_1d(sigma):
        if s < 1e-3:
            esf = np.clip(x + 0.5, 0, 1)
        else:
            from math import erf, sqrt
            e = np.vectorize(lambda z: 0.5 * (1 + erf(z / (sqrt(2) * s))))
            # box (width 1) convolved with a Gaussian: mean of the Gaussian's ESF over the box
            sub = np.linspace(-0.5, 0.5, 21)
            esf = np.mean([e(x + k) for k in sub], axis=0)
        out.append(np.interp(0.9, esf, x) - np.interp(0.1, esf, x))
    return np.array(out)


_SIGMAS = np.linspace(0.0, 6.0, 121)
_RISES = None


def sigma_for_rise(rise_linear_px: float) -> float:
    """The Gaussian sigma (px) that, on top of a one-pixel box, gives a linear 10-90 % rise of ``rise_linear_px``.

    >>> sigma_for_rise(0.5)
    0.0
    >>> round(sigma_for_rise(2.563 * 2.0), 1)
    2.0
    """
    global _RISES
    if _RISES is None:
        _RISES = _box_gauss_rise(_SIGMAS)
    if not np.isfinite(rise_linear_px) or rise_linear_px <= _RISES[0]:
        return 0.0
    return float(np.interp(rise_linear_px, _RISES, _SIGMAS))


def measure_board(rgb: np.ndarray, corners_px, *, gamma: float | None = None) -> BoardPhotometry:
    """Estimate the response, blur and noise from the board's pixels.

    Parameters
    ----------
    rgb : ndarray of shape (H, W, 3) and dtype uint8
        The photo.
    corners_px : ndarray of shape (rows, cols, 2)
        The board's inner corners in the photo (where the camera projects them).
    gamma : float, optional
        Use this tone curve exponent instead of fitting it.

    Returns
    -------
    BoardPhotometry

    Raises
    ------
    BoardPhotometryError
        When the image is not RGB uint8, or the board is too small or shows no contrast.
    """
    img = np.asarray(rgb)
    if img.ndim != 3 or img.shape[2] != 3 or img.dtype != np.uint8:
        raise BoardPhotometryError(f"`rgb` must be a (H, W, 3) uint8 image, got {img.shape} {img.dtype}")
    g = _check_grid(corners_px)
    # crop around the board: every measurement reads only these pixels
    pad = 16
    (x0, y0), (x1, y1) = np.floor(g.reshape(-1, 2).min(0)).astype(int) - pad, np.ceil(g.reshape(-1, 2).max(0)).astype(int) + pad
    x0, y0 = max(x0, 0), max(y0, 0)
    x1, y1 = min(x1, img.shape[1]), min(y1, img.shape[0])
    if x1 - x0 < 8 or y1 - y0 < 8:
        raise BoardPhotometryError("the board lies off the image")
    crop = img[y0:y1, x0:x1]
    gc = g - [x0, y0]
    side = float(np.median(np.linalg.norm(np.diff(gc, axis=1), axis=-1)))
    if side < _MIN_SQUARE_PX:
        raise BoardPhotometryError(f"the board's squares are {side:.1f} px in the photo, under {_MIN_SQUARE_PX:.0f}; "
                                   "get closer to the board or use a bigger one")
    squares = board_squares(crop.shape[:2], gc)
    med, white = _split_squares(crop, squares)
    white_rgb, black_rgb = np.median(med[white], axis=0), np.median(med[~white], axis=0)
    noise = paper_noise_std(crop, board_squares(crop.shape[:2], gc, inner=0.6), white)
    gray = crop.astype(np.float64).mean(-1)
    d, u, R = edge_profile(gray, gc)
    rise = rise_px(d, u, R)
    r = float(np.clip(black_rgb.mean() / white_rgb.mean(), 0.0, 0.95))
    if gamma is None:
        gm, src = fit_gamma(d, u, R, black_over_white=r)
        gm = DEFAULT_GAMMA + EDGE_GAMMA_WEIGHT * (gm - DEFAULT_GAMMA)
    else:
        gm, src = float(gamma), "given"
    response = response_from_levels(black_rgb, white_rgb, gm)
    rise_lin = rise_px(d, _to_linear_unit(u, gm, r), R)
    return BoardPhotometry(response, src, white_rgb, black_rgb, float(rise), float(rise_lin),
                           sigma_for_rise(rise_lin), noise, side)


# standard JPEG luminance quantisation table (ITU-T T.81, Annex K), quality 50
_STD_LUMA = np.array([
    16, 11, 10, 16, 24, 40, 51, 61, 12, 12, 14, 19, 26, 58, 60, 55, 14, 13, 16, 24, 40, 57, 69, 56,
    14, 17, 22, 29, 51, 87, 80, 62, 18, 22, 37, 56, 68, 109, 103, 77, 24, 35, 55, 64, 81, 104, 113, 92,
    49, 64, 78, 87, 103, 121, 120, 101, 72, 92, 95, 98, 112, 100, 103, 99], np.float64)


def jpeg_quality_from_table(luma_table) -> int:
    """The IJG quality (1-100) whose scaled standard luminance table is closest to ``luma_table`` (64 values,
    any order: the sums are compared).

    >>> q = 85; s = 200 - 2 * q
    >>> jpeg_quality_from_table(np.clip(np.floor((_STD_LUMA * s + 50) / 100), 1, 255))
    85
    """
    t = np.asarray(luma_table, np.float64).ravel()
    if t.size != 64:
        raise BoardPhotometryError(f"a JPEG quantisation table has 64 entries, got {t.size}")
    best, best_err = 50, np.inf
    for q in range(1, 101):
        s = 5000.0 / q if q < 50 else 200.0 - 2.0 * q
        ref = np.clip(np.floor((_STD_LUMA * s + 50.0) / 100.0), 1, 255)
        err = abs(ref.sum() - t.sum())
        if err < best_err:
            best, best_err = q, err
    return best
