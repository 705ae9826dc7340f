"""Floor segmenters: one interface, geometric priors, and a registry by name.

Every segmenter takes an RGB ``uint8`` image of shape (H, W, 3) and optional
:class:`Priors`, and returns a :class:`Segmentation`: a floor probability
map of shape (H, W), ``float32`` in [0, 1], and a binary floor mask.

Priors are plain arrays, so this package does not depend on ``pipeline``
(``pipeline.floor_priors.floor_priors`` builds them from a camera and a board):

- ``sure_floor_px``: polygons that are certainly floor (the printed board with
  its white margin, projected into the image), pixel coordinates ``(u, v)``;
- ``horizon``: the image line ``(a, b, c)``, ``a*u + b*v + c = 0``, of the
  floor plane's vanishing line, with ``floor_side_sign`` such that
  ``sign(a*u + b*v + c) == floor_side_sign`` on the floor side. Nothing on
  the other side of the horizon can be floor.

Segmenters are found by name with :func:`get_segmenter`: ``grabcut``
(:mod:`models.grabcut`), ``onnx`` (any network described by a model card,
the shipped ``models/floor.onnx`` by default) and ``auto`` (the model refined
by GrabCut, GrabCut alone when the model is missing or implausible; the
installed ADE20K scene parser first when there is one), both in
:mod:`models.onnx`, and ``ade20k`` (:mod:`models.ade20k`). The registry maps a name to ``"module:attribute"`` and
imports it on first use, so a segmenter's heavy dependencies (onnxruntime)
load only when it is asked for. Another module adds its segmenter with
:func:`register_segmenter`.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol, runtime_checkable

import numpy as np

from models.errors import ImageFormatError, PriorsError, UnknownSegmenter

__all__ = [
    "Priors",
    "Segmentation",
    "Segmenter",
    "get_segmenter",
    "register_segmenter",
    "available_segmenters",
    "check_image",
]


def _ro(a, dtype=np.float64) -> np.ndarray:
    arr = np.array(a, dtype=dtype)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Priors:
    """What geometry says about where the floor is, in image pixels.

    Parameters
    ----------
    sure_floor_px : sequence of ndarray of shape (k, 2), k >= 3
        Polygons ``(u, v)`` that are certainly floor (the board and its white
        margin). Stored as a tuple of read-only float64 arrays.
    horizon : ndarray of shape (3,) or None
        The floor plane's vanishing line ``(a, b, c)``; stored normalised so
        that ``hypot(a, b) == 1`` (then ``a*u + b*v + c`` is a distance in
        pixels). None when unknown.
    floor_side_sign : {1, -1}
        ``sign(a*u + b*v + c)`` on the floor side of ``horizon``.

    Examples
    --------
    >>> p = Priors(horizon=[0.0, 2.0, -200.0])   # the line v = 100
    >>> p.horizon.tolist()
    [0.0, 1.0, -100.0]
    >>> p.floor_distance_px(np.array([[5.0, 130.0], [5.0, 40.0]])).tolist()
    [30.0, -60.0]
    """

    sure_floor_px: tuple = ()
    horizon: np.ndarray | None = None
    floor_side_sign: int = 1

    def __post_init__(self):
        polys = []
        for i, p in enumerate(self.sure_floor_px):
            arr = np.asarray(p, dtype=np.float64)
            if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 3:
                raise PriorsError(
                    f"`sure_floor_px[{i}]` must be a polygon of shape (k, 2) with k >= 3, got shape {arr.shape}"
                )
            if not np.all(np.isfinite(arr)):
                raise PriorsError(f"`sure_floor_px[{i}]` must be finite; drop polygons that project behind the camera")
            polys.append(_ro(arr))
        object.__setattr__(self, "sure_floor_px", tuple(polys))
        if self.horizon is not None:
            h = np.asarray(self.horizon, dtype=np.float64).reshape(-1)
            if h.shape != (3,) or not np.all(np.isfinite(h)):
                raise PriorsError(f"`horizon` must be a finite line (a, b, c), got {self.horizon!r}")
            n = float(np.hypot(h[0], h[1]))
            if n == 0.0:
                raise PriorsError("`horizon` has a == b == 0, which is no image line; pass horizon=None instead")
            object.__setattr__(self, "horizon", _ro(h / n))
        if self.floor_side_sign not in (1, -1):
            raise PriorsError(f"`floor_side_sign` must be 1 or -1, got {self.floor_side_sign!r}")
        object.__setattr__(self, "floor_side_sign", int(self.floor_side_sign))

    def floor_distance_px(self, uv: np.ndarray) -> np.ndarray:
        """Signed distance in pixels from the horizon, positive on the floor side.

        Parameters
        ----------
        uv : ndarray of shape (..., 2)
            Pixel points ``(u, v)``.

        Returns
        -------
        ndarray of shape (...), float64
            ``+inf`` everywhere when there is no horizon.
        """
        uv = np.asarray(uv, dtype=np.float64)
        if self.horizon is None:
            return np.full(uv.shape[:-1], np.inf)
        a, b, c = self.horizon
        return self.floor_side_sign * (a * uv[..., 0] + b * uv[..., 1] + c)

    def scaled(self, sx: float, sy: float) -> "Priors":
        """The same priors for the image resized by ``(sx, sy)`` (pixel centres map ``u' = (u + 0.5) * sx - 0.5``).

        >>> Priors(horizon=[0, 1, -99.5]).scaled(0.5, 0.5).horizon.tolist()
        [0.0, 1.0, -49.5]
        """
        polys = []
        for p in self.sure_floor_px:
            q = (p + 0.5) * np.array([sx, sy]) - 0.5
            polys.append(q)
        horizon = None
        if self.horizon is not None:
            a, b, c = self.horizon
            # a*u + b*v + c with u = (u' + 0.5) / sx - 0.5
            a2, b2 = a / sx, b / sy
            c2 = c + a * (0.5 / sx - 0.5) + b * (0.5 / sy - 0.5)
            horizon = np.array([a2, b2, c2])
        return Priors(sure_floor_px=tuple(polys), horizon=horizon, floor_side_sign=self.floor_side_sign)


@dataclass(frozen=True, eq=False)
class Segmentation:
    """The output of a segmenter.

    Parameters
    ----------
    probability : ndarray of shape (H, W), float32
        Floor probability in [0, 1].
    mask : ndarray of shape (H, W), bool
        The binary floor mask after post-processing (connected component
        holding the board, small holes filled); it can differ from
        ``probability > 0.5`` there.
    segmenter : str
        Name of the segmenter that produced it (for ``Floor.segmenter``).
    info : dict
        What it used and measured (work size, iterations, seconds, ...),
        plain JSON-able values.
    room : models.room.RoomParse or None
        What a scene-parsing network saw in the photo, class by class (the
        ``ade20k`` segmenter's parse); None for the floor-only segmenters.

    Both arrays are stored read-only; copy them to edit.
    """

    probability: np.ndarray
    mask: np.ndarray
    segmenter: str
    info: dict = field(default_factory=dict)
    room: Any = None

    def __post_init__(self):
        p = np.asarray(self.probability, dtype=np.float32)
        m = np.asarray(self.mask, dtype=bool)
        if p.ndim != 2 or p.shape != m.shape:
            raise ValueError(f"`probability` {p.shape} and `mask` {m.shape} must be the same (H, W) shape")
        p.setflags(write=False)
        m.setflags(write=False)
        object.__setattr__(self, "probability", p)
        object.__setattr__(self, "mask", m)

    @property
    def floor_fraction(self) -> float:
        """Fraction of the image's pixels in ``mask``."""
        return float(self.mask.mean())


@runtime_checkable
class Segmenter(Protocol):
    """What every segmenter provides."""

    name: str

    def segment(self, image_rgb: np.ndarray, priors: Priors | None = None) -> Segmentation:
        """Segment the floor of ``image_rgb`` (H, W, 3) uint8."""
        ...


def check_image(image_rgb: Any) -> np.ndarray:
    """Return ``image_rgb`` as a C-contiguous (H, W, 3) uint8 array, or raise :class:`ImageFormatError`.

    >>> check_image(np.zeros((8, 10, 3), np.uint8)).shape
    (8, 10, 3)
    """
    img = np.asarray(image_rgb)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ImageFormatError(
            f"`image_rgb` must have shape (H, W, 3), got {img.shape}; convert grey or RGBA images to RGB first"
        )
    if img.dtype != np.uint8:
        raise ImageFormatError(
            f"`image_rgb` must have dtype uint8, got {img.dtype}; scale float images to 0..255 and cast"
        )
    if img.shape[0] < 8 or img.shape[1] < 8:
        raise ImageFormatError(f"`image_rgb` must be at least 8x8 pixels, got {img.shape[1]}x{img.shape[0]}")
    return np.ascontiguousarray(img)


# --- registry ---------------------------------------------------------------

_REGISTRY: dict[str, str | Callable[..., Segmenter]] = {
    "grabcut": "models.grabcut:GrabCutSegmenter",
    "onnx": "models.onnx:OnnxSegmenter",
    "auto": "models.onnx:AutoSegmenter",
    "ade20k": "models.ade20k:Ade20kSegmenter",
}


def register_segmenter(name: str, factory: str | Callable[..., Segmenter], *, replace: bool = False) -> None:
    """Add a segmenter to the registry.

    Parameters
    ----------
    name : str
        Registry name (``"onnx"``, ``"auto"``, ...).
    factory : str or callable
        ``"module:attribute"`` imported on first use, or a callable that
        takes the keyword configuration and returns a :class:`Segmenter`.
    replace : bool
        Allow replacing an existing name.
    """
    if not replace and name in _REGISTRY:
        raise ValueError(f"segmenter {name!r} is already registered; pass replace=True to override it")
    _REGISTRY[name] = factory


def available_segmenters() -> tuple[str, ...]:
    """Names accepted by :func:`get_segmenter`.

    >>> "grabcut" in available_segmenters()
    True
    """
    return tuple(sorted(_REGISTRY))


def get_segmenter(name: str, **config) -> Segmenter:
    """The segmenter registered as ``name``, built with ``config``.

    >>> get_segmenter("grabcut").name
    'grabcut'
    """
    try:
        factory = _REGISTRY[name]
    except KeyError:
        raise UnknownSegmenter(
            f"unknown segmenter {name!r}; choose one of {', '.join(available_segmenters())}"
        ) from None
    if isinstance(factory, str):
        mod_name, _, attr = factory.partition(":")
        factory = getattr(importlib.import_module(mod_name), attr)
    return factory(**config)
