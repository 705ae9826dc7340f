"""Named errors of arlayout's pipeline.

Every error a user can cause is a subclass of :class:`ArlayoutError` (or of
the error base class of the package that raised it, listed in
:data:`USER_ERRORS`). Its message says what is wrong, names the file, and
says how to fix it. The CLI prints ``error: <ClassName>: <message>`` and
exits with status 1.
"""

from __future__ import annotations


class ArlayoutError(Exception):
    """Base class of the pipeline's user-facing errors."""


class ImageReadError(ArlayoutError):
    """A photo that cannot be read: not an image, truncated, empty, too large, a folder."""


class FurnitureListError(ArlayoutError):
    """A furniture list that does not parse or validate; the message names file, line and field."""


class NoFloorFound(ArlayoutError):
    """The photo shows no usable floor around the board."""


class FurnitureDidNotFit(ArlayoutError):
    """With ``--strict``: some items of the furniture list found no place on the floor."""


class NothingFits(FurnitureDidNotFit):
    """No item of the furniture list found a place on the floor (with or without ``--strict``)."""


class RenderError(ArlayoutError):
    """Rendering could not start (for example Mesa's EGL libraries are missing)."""


class OptionError(ArlayoutError):
    """A run option (:class:`pipeline.options.RunOptions`) with a value it cannot take; the message names the flag."""


def _user_errors() -> tuple[type[BaseException], ...]:
    """Every error class a user's input can cause, across the packages."""
    errs: list[type[BaseException]] = [ArlayoutError]
    from calibration.errors import CalibrationError
    from models.errors import SegmenterError
    from synth.caps import CapsError
    from synth.layout import LayoutInputError

    from pipeline.meshes import MeshError
    from pipeline.scene import SceneFileError

    errs += [CalibrationError, SegmenterError, LayoutInputError, CapsError, MeshError, SceneFileError]
    return tuple(errs)


def __getattr__(name):
    if name == "USER_ERRORS":
        return _user_errors()
    raise AttributeError(name)
