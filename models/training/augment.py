"""Photometric and geometric augmentation of training renders (numpy + cv2).

Camera effects the renderer does not make: exposure, gamma and white-balance
shifts, blur, sensor noise, JPEG artefacts, and a left-right mirror.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["augment"]


def augment(image_rgb: np.ndarray, mask: np.ndarray, rng: np.random.Generator, *, flip: bool = True):
    """A randomly degraded copy of a render and its mask.

    Parameters
    ----------
    image_rgb : ndarray of shape (H, W, 3), uint8
    mask : ndarray of shape (H, W), bool or uint8
    rng : numpy Generator
    flip : bool
        Allow a left-right mirror (applied to both).

    Returns
    -------
    image : ndarray of shape (H, W, 3), uint8
    mask : ndarray of shape (H, W), same dtype as ``mask``

    Examples
    --------
    >>> img = np.full((24, 32, 3), 128, np.uint8); m = np.zeros((24, 32), bool)
    >>> a, b = augment(img, m, np.random.default_rng(0))
    >>> a.shape, a.dtype, b.shape
    ((24, 32, 3), dtype('uint8'), (24, 32))
    """
    x = image_rgb.astype(np.float32) / 255.0
    # exposure, gamma, white balance
    x = x * np.float32(rng.uniform(0.55, 1.5))
    x = np.clip(x, 0, 1) ** np.float32(rng.uniform(0.75, 1.35))
    wb = rng.uniform(0.82, 1.18, 3).astype(np.float32)
    x = x * (wb / wb.mean())
    if rng.random() < 0.3:  # contrast / saturation
        grey = x.mean(axis=2, keepdims=True)
        x = grey + (x - grey) * np.float32(rng.uniform(0.5, 1.4))
    if rng.random() < 0.35:
        s = rng.uniform(0.4, 1.4)
        x = cv2.GaussianBlur(x, (0, 0), s)
    if rng.random() < 0.15:  # motion blur
        k = int(rng.integers(3, 8))
        ker = np.zeros((k, k), np.float32)
        ker[k // 2] = 1.0 / k
        M = cv2.getRotationMatrix2D(((k - 1) / 2, (k - 1) / 2), float(rng.uniform(0, 180)), 1.0)
        ker = cv2.warpAffine(ker, M, (k, k))
        x = cv2.filter2D(x, -1, ker / max(ker.sum(), 1e-6))
    x = x + rng.normal(0, rng.uniform(0, 0.025), x.shape).astype(np.float32)
    img = np.clip(x * 255 + 0.5, 0, 255).astype(np.uint8)
    if rng.random() < 0.5:
        ok, buf = cv2.imencode(".jpg", img[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, int(rng.integers(25, 95))])
        img = cv2.imdecode(buf, cv2.IMREAD_COLOR)[..., ::-1]
    m = mask
    if flip and rng.random() < 0.5:
        img, m = img[:, ::-1], m[:, ::-1]
    return np.ascontiguousarray(img), np.ascontiguousarray(m)
