"""Named errors of the calibration package.

Every error a user can cause derives from :class:`CalibrationError`; its
message says what is wrong, names the image or file when it is known, and
says how to fix it.
"""

from __future__ import annotations

__all__ = [
    "CalibrationError",
    "BoardSpecError",
    "CheckerboardNotFound",
    "WrongBoardSize",
    "BoardCutOff",
    "NoWhiteBorder",
    "MultipleBoards",
    "CameraFileError",
    "IntrinsicsUnreliable",
    "PoseImplausible",
]


class CalibrationError(Exception):
    """Base class of the calibration package's user-facing errors."""


class BoardSpecError(CalibrationError, ValueError):
    """A board size or square size that does not parse or is implausible."""


class CheckerboardNotFound(CalibrationError):
    """No checkerboard with the given inner-corner counts was found in the image."""


class WrongBoardSize(CheckerboardNotFound):
    """No board of the given size was found, but a board of another size was.

    ``found_size`` holds the ``(cols, rows)`` that was found.
    """

    def __init__(self, message: str, found_size: tuple[int, int]):
        super().__init__(message)
        self.found_size = tuple(found_size)


class BoardCutOff(CheckerboardNotFound):
    """The board runs off the image edge, so not all of its inner corners are visible."""


class NoWhiteBorder(CheckerboardNotFound):
    """The board's outer squares touch a dark floor: without a white margin its edge cannot be found."""


class MultipleBoards(CheckerboardNotFound):
    """More than one board of the given size is in view, so the floor frame would be ambiguous.

    ``centres_px`` holds the ``(u, v)`` centre of each board found.
    """

    def __init__(self, message: str, centres_px):
        super().__init__(message)
        self.centres_px = tuple(tuple(float(x) for x in c) for c in centres_px)


class CameraFileError(CalibrationError):
    """A camera file that cannot be read, lacks a field, or does not fit the photo."""


class IntrinsicsUnreliable(CalibrationError):
    """The single-view focal estimate is meaningless (board too close to fronto-parallel)."""


class PoseImplausible(CalibrationError):
    """The board's reprojection error is too high for the pose to be trusted."""
