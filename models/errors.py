"""Named errors of the floor segmenters in :mod:`models`.

Every error a caller can cause by passing a wrong image, wrong priors or an
unknown segmenter name is a subclass of :class:`SegmenterError`; the message
says what is wrong and how to fix it.
"""

from __future__ import annotations

__all__ = ["SegmenterError", "UnknownSegmenter", "ImageFormatError", "PriorsError", "ModelCardError"]


class SegmenterError(ValueError):
    """Base class of the user-facing errors raised by the segmenters."""


class UnknownSegmenter(SegmenterError):
    """A segmenter name that is not in the registry."""


class ImageFormatError(SegmenterError):
    """An image that is not an RGB uint8 array of shape (H, W, 3)."""


class PriorsError(SegmenterError):
    """Priors with the wrong shapes or values (a polygon of fewer than 3 points, a zero horizon line, ...)."""


class ModelCardError(SegmenterError):
    """A model card (YAML) that is missing, unreadable, or lacks or mistypes a field; or its model file is missing."""
