"""Procedural textures for the furniture materials, made here with numpy: deterministic, tileable, cached.

Each texture is a pair of square RGBA images of :data:`TEXTURE_PX` pixels:

- an albedo *modulation* (grey, except foliage), stored sRGB-encoded as glTF
  expects of a ``baseColorTexture``; a material's colour factor carries the
  piece's colour and is divided by the texture's mean linear value
  (:func:`mean_linear`), so the mean albedo of the part is the colour asked for;
- a tangent-space normal map (glTF convention: x along the texture's u
  (columns), y along v, z out of the surface; 128 is zero) made from the
  same height field, so fabric shows its weave and wood its grain in the
  light.

Texture u (image columns) runs along the grain of wood and the warp of a
weave; :func:`pipeline.meshes.materials.primitive_arrays` lays u along each
part's longest side.

All images tile: the noise is white noise filtered in the Fourier domain.

>>> a, n = texture_maps("wood")
>>> a.shape, a.dtype.name, n.shape
((256, 256, 4), 'uint8', (256, 256, 4))
>>> bool(np.array_equal(a, texture_maps("wood")[0]))   # deterministic (and cached)
True
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from pipeline.meshes.errors import MeshError

__all__ = ["TEXTURE_PX", "TEXTURE_NAMES", "texture_maps", "mean_linear", "srgb_to_linear", "linear_to_srgb"]

TEXTURE_PX = 256
"""Side of every texture, pixels (a power of two: mipmapped by OpenGL)."""


def srgb_to_linear(c):
    """IEC 61966-2-1 sRGB decoding of values in [0, 1] (what glTF viewers apply to colour textures).

    >>> round(float(srgb_to_linear(0.5)), 4)
    0.214
    """
    c = np.asarray(c, np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c):
    """Inverse of :func:`srgb_to_linear`.

    >>> round(float(linear_to_srgb(0.214)), 3)
    0.5
    """
    c = np.clip(np.asarray(c, np.float64), 0, None)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


def _noise(n: int, sigma_px: tuple[float, float], seed: int) -> np.ndarray:
    """Tileable Gaussian-filtered white noise, (n, n) float64, zero mean and unit standard deviation.

    ``sigma_px`` is the filter's (row, column) width: a larger column width
    stretches the noise along u (wood's grain).
    """
    rng = np.random.default_rng(seed)
    f = np.fft.fft2(rng.normal(size=(n, n)))
    ky = np.fft.fftfreq(n)[:, None]
    kx = np.fft.fftfreq(n)[None, :]
    g = np.exp(-2 * np.pi**2 * ((ky * sigma_px[0]) ** 2 + (kx * sigma_px[1]) ** 2))
    x = np.real(np.fft.ifft2(f * g))
    return (x - x.mean()) / max(x.std(), 1e-12)


def _wood(n):
    grid = np.arange(n) / n
    warp = 1.4 * _noise(n, (12, 80), 11) + 0.4 * _noise(n, (3, 24), 12)
    rings = 10 * grid[:, None] + 0.3 * warp  # growth rings run along u, close together across it
    ring = 0.5 + 0.5 * np.cos(2 * np.pi * rings)
    fibre = _noise(n, (0.6, 12), 13)
    albedo = 0.82 + 0.13 * ring**3 - 0.04 * np.clip(fibre, -2, 2) / 2 + 0.03 * _noise(n, (20, 60), 14)
    height = 0.6 * ring + 0.25 * fibre
    return albedo, height, 0.6


def _weave(n, threads: int = 32):
    p = n // threads
    r, c = np.mgrid[0:n, 0:n]
    i, j = r // p, c // p
    over = (i + j) % 2 == 0  # plain weave: warp over weft on alternate cells
    fr, fc = (r % p + 0.5) / p, (c % p + 0.5) / p
    warp = np.sin(np.pi * fr) * (0.6 + 0.4 * np.sin(np.pi * fc))  # the warp thread spans the cell's rows
    weft = np.sin(np.pi * fc) * (0.6 + 0.4 * np.sin(np.pi * fr))
    height = np.where(over, warp, weft)
    slub = _noise(n, (1.0, 6.0), 21)
    albedo = 0.86 + 0.09 * height + 0.03 * slub + 0.02 * np.where(over, 1, -1)
    return albedo, height + 0.15 * slub, 1.6


def _leather(n):
    cells = np.abs(_noise(n, (2.5, 2.5), 31)) + 0.5 * np.abs(_noise(n, (1.2, 1.2), 32))
    height = -cells
    albedo = 0.93 - 0.05 * np.clip(cells, 0, 3) / 3 + 0.03 * _noise(n, (30, 30), 33)
    return albedo, height, 0.8


def _grain(n):
    height = _noise(n, (1.0, 1.0), 41)
    albedo = 0.95 + 0.02 * height + 0.02 * _noise(n, (16, 16), 42)
    return albedo, height, 0.25


def _brushed(n):
    height = _noise(n, (0.5, 40), 51)
    albedo = 0.94 + 0.04 * height
    return albedo, height, 0.3


def _pages(n, sheets: int = 64):
    grid = np.arange(n) / n
    lines = 0.5 + 0.5 * np.cos(2 * np.pi * sheets * grid[:, None] + 0.4 * _noise(n, (8, 40), 61))
    albedo = 0.86 + 0.1 * lines
    return albedo * np.ones((1, n)), lines * np.ones((1, n)), 0.8


def _foliage(n):
    leaves = _noise(n, (3.0, 3.0), 71) + 0.5 * _noise(n, (1.2, 1.2), 72)
    light = 0.62 + 0.3 * np.clip(0.5 + 0.35 * leaves, 0, 1)
    hue = _noise(n, (12, 12), 73)
    rgb = np.stack([light * (1.0 + 0.10 * hue), light, light * (1.0 - 0.15 * hue)], -1)
    return np.clip(rgb, 0, 1), leaves, 2.0


_MAKERS = {"wood": _wood, "weave": _weave, "leather": _leather, "grain": _grain, "brushed": _brushed,
           "pages": _pages, "foliage": _foliage}
TEXTURE_NAMES = tuple(_MAKERS)


def _normal_map(height: np.ndarray, strength: float) -> np.ndarray:
    """Tangent-space normals (n, n, 3) in [0, 1] from a tileable height field (periodic differences)."""
    h = height / max(np.ptp(height), 1e-12)
    du = (np.roll(h, -1, 1) - np.roll(h, 1, 1)) / 2
    dv = -(np.roll(h, -1, 0) - np.roll(h, 1, 0)) / 2  # image rows run down; v runs up
    nrm = np.stack([-strength * du, -strength * dv, np.ones_like(h)], -1)
    nrm /= np.linalg.norm(nrm, axis=-1, keepdims=True)
    return nrm * 0.5 + 0.5


@lru_cache(maxsize=None)
def _maps(name: str) -> tuple[np.ndarray, np.ndarray, float]:
    if name not in _MAKERS:
        raise MeshError(f"no procedural texture {name!r}; use one of {list(_MAKERS)}")
    albedo, height, strength = _MAKERS[name](TEXTURE_PX)
    albedo = np.clip(albedo, 0, 1)
    if albedo.ndim == 2:
        albedo = np.repeat(albedo[..., None], 3, -1)
    rgba = np.full((TEXTURE_PX, TEXTURE_PX, 4), 255, np.uint8)
    rgba[..., :3] = np.round(linear_to_srgb(albedo) * 255)
    nrm = np.full_like(rgba, 255)
    nrm[..., :3] = np.round(_normal_map(height, strength) * 255)
    mean = srgb_to_linear(rgba[..., :3] / 255.0).reshape(-1, 3).mean(0)
    for a in (rgba, nrm):
        a.setflags(write=False)
    return rgba, nrm, tuple(float(v) for v in mean)


def texture_maps(name: str) -> tuple[np.ndarray, np.ndarray]:
    """The albedo modulation and the normal map of texture ``name`` (one of :data:`TEXTURE_NAMES`).

    Returns
    -------
    albedo_rgba : ndarray of shape (TEXTURE_PX, TEXTURE_PX, 4) and dtype uint8
        sRGB-encoded, read-only, the same array on every call.
    normal_rgba : ndarray of shape (TEXTURE_PX, TEXTURE_PX, 4) and dtype uint8
        Tangent-space normals, read-only.
    """
    a, n, _ = _maps(name)
    return a, n


def mean_linear(name: str) -> tuple[float, float, float]:
    """Mean linear value per channel of texture ``name``'s albedo modulation (what a colour factor divides by).

    >>> all(0.5 < v <= 1.0 for v in mean_linear("weave"))
    True
    """
    return _maps(name)[2]
