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


class ConversionError(SegmenterError):
    """A network file that cannot be translated to ONNX (not TFLite, or an operator or option not translated)."""


class ModelInstallError(SegmenterError):
    """An installed network that cannot be had: an unknown name, a missing or wrong source file, no download."""


class UnknownModel(ModelInstallError):
    """A network name that :mod:`models.installed` does not know."""


class ModelSourceMissing(ModelInstallError):
    """The network's source file is not where it was said to be."""


class ChecksumMismatch(ModelInstallError):
    """A source file whose sha256 is not the one its provenance records."""


class DownloadFailed(ModelInstallError):
    """The network's upstream location could not be reached or did not answer with the file."""


__all__ += ["ConversionError", "ModelInstallError", "UnknownModel", "ModelSourceMissing", "ChecksumMismatch",
            "DownloadFailed"]
