"""Checkerboard specification: inner-corner counts and square size.

A board ``COLSxROWS`` has ``COLS`` inner corners along its first row (the
floor frame's x axis) and ``ROWS`` along its first column (the y axis); it has
``(COLS + 1) x (ROWS + 1)`` squares. The floor frame's origin is the first
inner corner.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from .errors import BoardSpecError

__all__ = ["BoardSpec", "parse_board", "parse_length", "board_ambiguity_warning", "DEFAULT_BOARD", "DEFAULT_SQUARE"]

#: The default board, the same for ``arlayout board``, a run and the shipped example: 9 x 6 inner corners
#: (one odd and one even count, so its origin is well defined) of 20 mm squares, which ``arlayout board``
#: prints on A4 and on US Letter (landscape) with its margins.
DEFAULT_BOARD = "9x6"
DEFAULT_SQUARE = "20mm"

_UNITS_M = {
    "": 1.0,
    "m": 1.0,
    "cm": 0.01,
    "mm": 0.001,
    "in": 0.0254,
    "inch": 0.0254,
    "inches": 0.0254,
    '"': 0.0254,
}

_LENGTH_RE = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*([a-zA-Z\"]*)\s*$")
_BOARD_RE = re.compile(r"^\s*(\d+)\s*[xX\u00d7*]\s*(\d+)\s*$")

#: Plausible square sides in metres (a printed or bought board).
SQUARE_RANGE_M = (0.002, 0.5)


def parse_length(text: str) -> float:
    """Parse a length such as ``"0.025"``, ``"25mm"``, ``"2.5cm"`` or ``"1in"`` into metres.

    A bare number is in metres.

    Parameters
    ----------
    text : str
        Number followed by an optional unit: ``m``, ``cm``, ``mm``, ``in``.

    Returns
    -------
    float
        The length in metres.

    Raises
    ------
    BoardSpecError
        If the text is not a positive number with a known unit.

    >>> parse_length("25mm"), parse_length("2.5cm"), parse_length("1in")
    (0.025, 0.025, 0.0254)
    """
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        value, unit = float(text), ""
    else:
        m = _LENGTH_RE.match(str(text))
        if m is None:
            raise BoardSpecError(
                f"cannot read the length {text!r}: give a number with an optional unit, "
                "e.g. 0.025 (metres), 25mm, 2.5cm or 1in"
            )
        value, unit = float(m.group(1)), m.group(2).lower()
        if unit not in _UNITS_M:
            raise BoardSpecError(
                f"unknown unit {m.group(2)!r} in {text!r}: use m, cm, mm or in (e.g. 25mm)"
            )
    if not math.isfinite(value) or value <= 0:
        raise BoardSpecError(f"the length {text!r} must be a positive number, e.g. 25mm")
    return round(value * _UNITS_M[unit], 12)


def parse_board(text: str) -> tuple[int, int]:
    """Parse inner-corner counts ``"COLSxROWS"`` such as ``"9x6"``.

    Parameters
    ----------
    text : str
        Two integers separated by ``x`` (``X``, ``*`` and ``\u00d7`` are accepted too).

    Returns
    -------
    (int, int)
        ``(cols, rows)``: inner corners along the first row, along the first column.

    Raises
    ------
    BoardSpecError
        If the text does not parse or a count is below 3.

    >>> parse_board("9x6")
    (9, 6)
    """
    m = _BOARD_RE.match(str(text))
    if m is None:
        raise BoardSpecError(
            f"cannot read the board size {text!r}: give the inner-corner counts as COLSxROWS, "
            "e.g. 9x6 for a board of 10 x 7 squares"
        )
    cols, rows = int(m.group(1)), int(m.group(2))
    _check_counts(cols, rows)
    return cols, rows


def _check_counts(cols: int, rows: int) -> None:
    if cols < 3 or rows < 3:
        raise BoardSpecError(
            f"a {cols}x{rows} board is too small: both inner-corner counts must be at least 3 "
            "(count the corners where four squares meet, not the squares)"
        )


@dataclass(frozen=True)
class BoardSpec:
    """A checkerboard: inner-corner counts and square size.

    Parameters
    ----------
    cols : int
        Inner corners along the board's first row (floor x axis), at least 3.
    rows : int
        Inner corners along the board's first column (floor y axis), at least 3.
    square_m : float
        Side of one square in metres.

    >>> BoardSpec(9, 6, 0.025).object_points().shape
    (54, 3)
    """

    cols: int
    rows: int
    square_m: float

    def __post_init__(self):
        object.__setattr__(self, "cols", int(self.cols))
        object.__setattr__(self, "rows", int(self.rows))
        object.__setattr__(self, "square_m", float(self.square_m))
        _check_counts(self.cols, self.rows)
        lo, hi = SQUARE_RANGE_M
        if not math.isfinite(self.square_m) or not lo <= self.square_m <= hi:
            raise BoardSpecError(
                f"a square of {self.square_m:g} m is implausible (expected {lo * 1000:g} mm to {hi * 100:g} cm): "
                "give the unit, e.g. --square 25mm"
            )

    @classmethod
    def from_strings(cls, board: str, square: str) -> "BoardSpec":
        """Build a spec from ``"9x6"`` and ``"25mm"``-style strings.

        >>> BoardSpec.from_strings("9x6", "25mm")
        BoardSpec(cols=9, rows=6, square_m=0.025)
        """
        cols, rows = parse_board(board)
        return cls(cols, rows, parse_length(square))

    @property
    def pattern_size(self) -> tuple[int, int]:
        """``(cols, rows)``, OpenCV's ``patternSize``."""
        return (self.cols, self.rows)

    @property
    def n_corners(self) -> int:
        """Number of inner corners, ``cols * rows``."""
        return self.cols * self.rows

    @property
    def name(self) -> str:
        """``"COLSxROWS"``."""
        return f"{self.cols}x{self.rows}"

    @property
    def is_ambiguous(self) -> bool:
        """True when the board looks the same after a half (or quarter) turn.

        Boards whose counts are both even, or equal, cannot tell their
        corners apart by the colours of the squares at the corners.
        """
        return (self.cols % 2 == 0 and self.rows % 2 == 0) or self.cols == self.rows

    def object_points(self) -> np.ndarray:
        """Floor-frame inner-corner positions in metres, row-major.

        Returns
        -------
        ndarray of shape (cols * rows, 3) and dtype float64
            Corner ``i`` is at ``((i % cols) * s, (i // cols) * s, 0)``, the
            same as ``pipeline.scene.board_object_points``.

        >>> BoardSpec(3, 4, 0.1).object_points()[4].tolist()
        [0.1, 0.1, 0.0]
        """
        i = np.arange(self.n_corners)
        pts = np.zeros((self.n_corners, 3), dtype=np.float64)
        pts[:, 0] = (i % self.cols) * self.square_m
        pts[:, 1] = (i // self.cols) * self.square_m
        return pts

    def grid_points(self) -> np.ndarray:
        """Corner positions in square units, row-major, shape (cols * rows, 2), float64."""
        i = np.arange(self.n_corners)
        return np.stack([i % self.cols, i // self.cols], axis=1).astype(np.float64)


def board_ambiguity_warning(spec: BoardSpec) -> str | None:
    """A warning text when ``spec`` is rotationally ambiguous, else None.

    >>> board_ambiguity_warning(BoardSpec(9, 6, 0.025)) is None
    True
    >>> "odd" in board_ambiguity_warning(BoardSpec(8, 6, 0.025))
    True
    """
    if not spec.is_ambiguous:
        return None
    why = "equal" if spec.cols == spec.rows else "both even"
    return (
        f"the {spec.name} board's inner-corner counts are {why}, so it looks the same after a "
        f"{'quarter' if spec.cols == spec.rows else 'half'} turn and its origin corner cannot be told apart "
        "from the others; arlayout puts the origin at the candidate corner nearest the bottom of the "
        "image. For a repeatable floor frame use a board with one odd and one even count, e.g. 9x6"
    )
