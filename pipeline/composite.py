"""Compositing rendered furniture into the photo.

Order of operations (all in the photo's sRGB values, which is exact for the
shadow ratio because pyrender's output gamma is a pure power law, so a ratio
of rendered values equals the linear ratio raised to 1/2.2):

1. Floor pixels (and only floor pixels) are darkened by the renderer's
   shadow-catcher ratio (``render.shadow``) and its soft contact shadow
   (``render.contact``), each blended by its strength.
2. The furniture colour is alpha-composited over the result:
   ``out = color * alpha + base * (1 - alpha)`` (``color`` is straight, not
   premultiplied).

Pixels outside the floor mask where the furniture's alpha is 0 are returned
bit-for-bit unchanged.
"""

from __future__ import annotations

import numba
import numpy as np

from pipeline.errors import ArlayoutError
from pipeline.render import RenderResult

__all__ = ["CompositeError", "composite", "floor_shading"]


class CompositeError(ArlayoutError):
    """Inputs of :func:`composite` that do not fit together (sizes, dtypes, strengths)."""


def _check(photo_rgb, render: RenderResult, floor_mask) -> tuple[int, int]:
    photo = np.asarray(photo_rgb)
    if photo.ndim != 3 or photo.shape[2] != 3 or photo.dtype != np.uint8:
        raise CompositeError(f"`photo_rgb` must be a (H, W, 3) uint8 RGB image, got {photo.shape} {photo.dtype}")
    H, W = photo.shape[:2]
    for name in ("alpha", "shadow", "contact", "depth_m"):
        a = getattr(render, name)
        if a.shape != (H, W):
            raise CompositeError(
                f"render.{name} has shape {a.shape} but the photo is {W}x{H}; render with the photo's camera "
                "(camera.size_wh must equal the photo's size)"
            )
    if render.color.shape != (H, W, 3):
        raise CompositeError(f"render.color must have shape {(H, W, 3)}, got {render.color.shape}")
    m = np.asarray(floor_mask)
    if m.shape != (H, W) or m.dtype != bool:
        raise CompositeError(f"`floor_mask` must be a (H, W) = {(H, W)} bool array, got {m.shape} {m.dtype}")
    return H, W


def floor_shading(render: RenderResult, floor_mask: np.ndarray, *, shadow_strength: float = 1.0,
                  contact_strength: float = 1.0) -> np.ndarray:
    """Per-pixel multiplier for the photo: shadow and contact shadow on the floor, 1 elsewhere.

    Returns
    -------
    ndarray of shape (H, W) and dtype float32, values in [0, 1]
    """
    f = (1.0 - shadow_strength * (1.0 - render.shadow)) * (1.0 - contact_strength * (1.0 - render.contact))
    return np.where(floor_mask, np.clip(f, 0.0, 1.0), 1.0).astype(np.float32)


def composite(
    photo_rgb: np.ndarray,
    render: RenderResult,
    floor_mask: np.ndarray,
    *,
    shadow_strength: float = 1.0,
    contact_strength: float = 1.0,
) -> np.ndarray:
    """Composite a furniture render with its shadows into the photo.

    Parameters
    ----------
    photo_rgb : ndarray of shape (H, W, 3) and dtype uint8
        The photo (RGB).
    render : RenderResult
        From :func:`pipeline.render.render_objects` with the photo's camera.
    floor_mask : ndarray of shape (H, W) and dtype bool
        Floor pixels; shadows are applied there and nowhere else.
    shadow_strength, contact_strength : float
        0 (none) to 1 (as rendered) for the key-light shadow and the
        contact shadow.

    Returns
    -------
    ndarray of shape (H, W, 3) and dtype uint8

    Raises
    ------
    CompositeError
        When sizes or dtypes do not match, or a strength is outside [0, 1].

    >>> from pipeline.render import RenderResult
    >>> z = np.zeros((2, 2), np.float32); o = np.ones((2, 2), np.float32)
    >>> r = RenderResult(np.ones((2, 2, 3), np.float32), z + [[1, 0], [0, 0]], z, o * 0.5, o)
    >>> composite(np.full((2, 2, 3), 200, np.uint8), r, np.array([[0, 0], [1, 0]], bool))[..., 0].tolist()
    [[255, 200], [100, 200]]
    """
    for name, v in (("shadow_strength", shadow_strength), ("contact_strength", contact_strength)):
        if not 0.0 <= float(v) <= 1.0:
            raise CompositeError(f"`{name}` must be in [0, 1], got {v}")
    _check(photo_rgb, render, floor_mask)
    result = np.array(photo_rgb, dtype=np.uint8, order="C", copy=True)
    _composite_into(result, np.ascontiguousarray(render.color, np.float32), _f32(render.alpha), _f32(render.shadow),
                    _f32(render.contact), np.ascontiguousarray(floor_mask), np.float32(shadow_strength),
                    np.float32(contact_strength))
    return result


def _f32(a):
    return np.ascontiguousarray(a, dtype=np.float32)


@numba.njit(cache=True)
def _composite_into(img, color, alpha, shadow, contact, floor_mask, shadow_strength, contact_strength):
    """In place on ``img`` (H, W, 3) uint8, one pass: the same arithmetic as :func:`floor_shading` followed by
    ``color * a + photo * f * (1 - a)`` in float32, rounded to nearest; untouched where ``f == 1`` and ``a == 0``."""
    H, W = alpha.shape
    one = np.float32(1.0)
    for y in range(H):
        for x in range(W):
            a = min(max(alpha[y, x], np.float32(0.0)), one)
            f = one
            if floor_mask[y, x]:
                f = (one - shadow_strength * (one - shadow[y, x])) * (one - contact_strength * (one - contact[y, x]))
                f = min(max(f, np.float32(0.0)), one)
            if f >= one and a <= 0:
                continue
            for c in range(3):
                p = np.float32(img[y, x, c]) * np.float32(1.0 / 255.0)
                v = color[y, x, c] * a + (p * f) * (one - a)
                v = np.float32(np.rint(v * np.float32(255.0)))
                img[y, x, c] = np.uint8(min(max(v, np.float32(0.0)), np.float32(255.0)))
