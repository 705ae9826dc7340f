"""The photo's look, read off the board: its response, blur, noise and JPEG quality, for the furniture layer.

:func:`estimate_look` measures the board where the recovered camera projects
it (:func:`calibration.board_photometry.measure_board`) and, for a JPEG, reads
the quality of its quantisation tables (:func:`read_jpeg_quality`).
:func:`pipeline.composite.composite_look` applies the look to the rendered
layer. :func:`linear_lighting` turns a light's direction and ambient share
into render lights normalised so that the paper, lying on the floor at the
board, renders at :data:`PAPER_RENDER_LEVEL` in linear light: the layer's
``t = linear / PAPER_RENDER_LEVEL`` is then radiance relative to the
paper, which the photo's response maps to levels.

Without a board (or when it cannot be measured) the look is an sRGB-like
response with the paper at 237, no blur, no noise (``source = "default"``).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from calibration.board_photometry import (PAPER_ALBEDO, BoardPhotometry, BoardPhotometryError, Response,
                                          default_response, jpeg_quality_from_table, measure_board)
from pipeline.render import Lighting

__all__ = ["PhotoLook", "estimate_look", "read_jpeg_quality", "linear_lighting", "PAPER_RENDER_LEVEL",
           "DIFFUSE_SHARE", "srgb_to_linear_u8", "response_luts", "T_MAX"]

log = logging.getLogger("arlayout")  # the run's logger: batch collects its warnings per photo, -q silences them

PAPER_RENDER_LEVEL = 0.5
"""Linear level the paper renders at on the floor at the board (headroom for faces lit more squarely)."""
DIFFUSE_SHARE = 0.96
"""pyrender's diffuse colour is the albedo times (1 - 0.04), its dielectric reflectance at normal incidence."""


@dataclass(frozen=True, eq=False)
class PhotoLook:
    """How the photo records light, for the rendered layer.

    Attributes
    ----------
    response : Response
    blur_sigma_px : float
        Gaussian blur (pixels, linear light) the layer gets on top of its own antialiasing.
    noise_std : float
        Noise the layer gets, 8-bit levels.
    jpeg_quality : int or None
        JPEG round trip the layer gets (None: none, the photo is not a JPEG).
    source : str
        ``"board"`` (measured) or ``"default"``.
    photometry : BoardPhotometry or None
        The board's measurements.
    """

    response: Response
    blur_sigma_px: float = 0.0
    noise_std: float = 0.0
    jpeg_quality: int | None = None
    source: str = "default"
    photometry: BoardPhotometry | None = field(default=None, repr=False)

    def to_dict(self) -> dict:
        d = {"source": self.source, "jpeg_quality": self.jpeg_quality, "blur_sigma_px": round(self.blur_sigma_px, 3),
             "noise_std": round(self.noise_std, 3), **self.response.to_dict()}
        if self.photometry is not None:
            d["board"] = self.photometry.to_dict()
        return d


def read_jpeg_quality(path) -> int | None:
    """The IJG quality of a JPEG file's luminance table (Pillow reads it); None for other files or without Pillow."""
    try:
        from PIL import Image
    except ImportError:  # optional: the look then has no JPEG step
        return None
    try:
        with Image.open(Path(path)) as im:
            if im.format != "JPEG" or not getattr(im, "quantization", None):
                return None
            return jpeg_quality_from_table(im.quantization[0])
    except (OSError, ValueError, BoardPhotometryError):
        return None


def estimate_look(rgb: np.ndarray, camera, board, *, jpeg_quality: int | None = None) -> PhotoLook:
    """The photo's look from its board (where ``camera`` projects the board's corners).

    Parameters
    ----------
    rgb : ndarray of shape (H, W, 3) and dtype uint8
    camera : pipeline.scene.Camera
    board : pipeline.scene.Board or None
        None gives the default look.
    jpeg_quality : int or None
        From :func:`read_jpeg_quality`.

    Returns
    -------
    PhotoLook
        ``source`` says whether the board was measured; a board that cannot
        be measured (too small, no contrast) gives the default look and a warning.
    """
    if board is None:
        return PhotoLook(default_response(), jpeg_quality=jpeg_quality)
    corners = camera.project(board.object_points_m()).reshape(board.rows, board.cols, 2)
    try:
        bp = measure_board(np.asarray(rgb), corners)
    except BoardPhotometryError as e:
        log.warning("the board's light was not measured (%s); the furniture gets a default sRGB look", e)
        return PhotoLook(default_response(), jpeg_quality=jpeg_quality)
    return PhotoLook(bp.response, bp.blur_sigma_px, bp.noise_std, jpeg_quality, "board", bp)


def linear_lighting(key_dir_floor, ambient_share: float, *, source: str = "estimated") -> Lighting:
    """White render lights, normalised so the paper on the floor renders at :data:`PAPER_RENDER_LEVEL`.

    Parameters
    ----------
    key_dir_floor : (float, float, float)
        Direction the key light travels (pointing down).
    ambient_share : float
        Share of the floor's light that is ambient, in [0, 1].

    >>> L = linear_lighting((0.0, 0.0, -1.0), 0.25)
    >>> round(PAPER_ALBEDO * (L.ambient + DIFFUSE_SHARE * L.key_intensity / math.pi), 6)
    0.5
    """
    d = np.asarray(key_dir_floor, np.float64)
    a = float(np.clip(ambient_share, 0.0, 1.0))
    cos = float(-d[2] / np.linalg.norm(d))
    level = PAPER_RENDER_LEVEL / PAPER_ALBEDO
    key = (1.0 - a) * level * math.pi / (DIFFUSE_SHARE * max(cos, 0.05))
    return Lighting(key_dir_floor=tuple(float(v) for v in d), key_intensity=key, ambient=a * level, source=source)


T_MAX = 4.0
"""Brightest radiance (relative to the paper) the encoding table reaches; brighter is encoded as this."""
N_LUT = 4096
_LUT_CACHE: dict = {}


def response_luts(response):
    """Tables of ``response`` for :func:`pipeline.composite.composite_look`: ``to_lin`` (3, 256) float32, and
    ``from_lin`` (3, N_LUT) float32 levels at ``t = T_MAX * (i / (n - 1)) ** 2``
    (square-spaced: fine steps in the dark, where the curve is steep)."""
    key = (response.offset, response.scale, response.gamma)
    if _LUT_CACHE.get("key") != key:
        to_lin = np.ascontiguousarray(response.to_linear(np.arange(256.0)).T, np.float32)
        t = T_MAX * np.linspace(0.0, 1.0, N_LUT) ** 2
        from_lin = np.ascontiguousarray(response.from_linear(t).T, np.float32)
        _LUT_CACHE.update(key=key, value=(to_lin, from_lin))
    return _LUT_CACHE["value"]


def srgb_to_linear_u8(rgb_u8: np.ndarray) -> np.ndarray:
    """sRGB 8-bit colours to linear 8-bit colours (rounded), for meshes whose colours are sRGB.

    >>> srgb_to_linear_u8(np.array([0, 128, 255], np.uint8)).tolist()
    [0, 55, 255]
    """
    x = np.arange(256) / 255.0
    lut = np.round(255 * np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4)).astype(np.uint8)
    return lut[np.asarray(rgb_u8, np.uint8)]
