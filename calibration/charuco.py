"""ChArUco boards: a checkerboard with ArUco markers in its white squares, and their detection in one view."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from .errors import CalibrationError, CheckerboardNotFound

__all__ = ["CharucoSpec", "CharucoSpecError", "MIN_CHARUCO_CORNERS"]


class CharucoSpecError(CalibrationError, ValueError):
    """A ChArUco board description that does not parse or cannot exist."""


@dataclass(frozen=True)
class CharucoSpec:
    """A ChArUco board: a checkerboard with ArUco markers in its white squares.

    Detection survives partial occlusion and the board has no orientation
    ambiguity (each corner is identified by the markers around it).

    Parameters
    ----------
    squares_x, squares_y : int
        Squares along the board's x and y (OpenCV counts squares here, not
        inner corners: a 7 x 5 board has 6 x 4 inner corners).
    square_m : float
        Side of one square in metres.
    marker_m : float
        Side of one marker in metres (less than ``square_m``; 0.75 of it is usual).
    dictionary : str
        OpenCV ArUco dictionary name, e.g. ``"DICT_5X5_100"``.

    >>> CharucoSpec(7, 5, 0.04, 0.03).n_corners
    24
    """

    squares_x: int
    squares_y: int
    square_m: float
    marker_m: float
    dictionary: str = "DICT_5X5_100"

    def __post_init__(self):
        object.__setattr__(self, "squares_x", int(self.squares_x))
        object.__setattr__(self, "squares_y", int(self.squares_y))
        if min(self.squares_x, self.squares_y) < 3:
            raise CharucoSpecError(
                f"a {self.squares_x}x{self.squares_y} ChArUco board is too small: give at least 3 squares each way (e.g. 7x5)"
            )
        if not 0.002 <= float(self.square_m) <= 0.5:
            raise CharucoSpecError(f"a square of {self.square_m:g} m is implausible: give the unit, e.g. 40mm")
        if not 0.2 * self.square_m <= float(self.marker_m) < self.square_m:
            raise CharucoSpecError(
                f"the marker ({self.marker_m * 1000:g} mm) must be smaller than the square ({self.square_m * 1000:g} mm) "
                "and at least a fifth of it; 0.75 of the square is usual"
            )
        if not hasattr(cv2.aruco, str(self.dictionary)) or not str(self.dictionary).startswith("DICT_"):
            raise CharucoSpecError(f"unknown ArUco dictionary {self.dictionary!r}: use e.g. DICT_5X5_100 or DICT_4X4_50")
        n_markers = (self.squares_x * self.squares_y) // 2
        if n_markers > _dictionary_size(self.dictionary):
            raise CharucoSpecError(
                f"a {self.squares_x}x{self.squares_y} ChArUco board needs {n_markers} markers but {self.dictionary} "
                f"has {_dictionary_size(self.dictionary)}: use a larger dictionary such as DICT_5X5_250"
            )

    @property
    def name(self) -> str:
        """``"charuco SXxSY"`` (squares)."""
        return f"charuco {self.squares_x}x{self.squares_y}"

    @property
    def pattern_size(self) -> tuple[int, int]:
        """Inner corners ``(squares_x - 1, squares_y - 1)``."""
        return (self.squares_x - 1, self.squares_y - 1)

    @property
    def n_corners(self) -> int:
        return (self.squares_x - 1) * (self.squares_y - 1)

    def cv_board(self):
        """The ``cv2.aruco.CharucoBoard``."""
        d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, self.dictionary))
        return cv2.aruco.CharucoBoard((self.squares_x, self.squares_y), self.square_m, self.marker_m, d)

    def object_points(self) -> np.ndarray:
        """Inner corners in metres, row-major by corner id, shape (n_corners, 3), float64.

        Corner ``k`` is at ``((k % (sx - 1) + 1) s, (k // (sx - 1) + 1) s, 0)``:
        OpenCV's ChArUco frame, origin at the board's outer corner.
        """
        return np.asarray(self.cv_board().getChessboardCorners(), dtype=np.float64).reshape(-1, 3)

    def marker_bits(self) -> list[tuple[tuple[float, float], np.ndarray]]:
        """Each marker's top-left corner in metres (board frame, y down as printed) and its cells.

        Returns
        -------
        list of ((float, float), ndarray of shape (n, n) and dtype bool)
            True for white cells; ``n`` is the dictionary's marker size plus
            the two border cells.
        """
        b = self.cv_board()
        d = b.getDictionary()
        n = int(d.markerSize) + 2
        out = []
        for mid, corners in zip(np.asarray(b.getIds()).ravel(), b.getObjPoints()):
            tl = np.asarray(corners, dtype=np.float64).reshape(-1, 3)[0]
            cells = d.generateImageMarker(int(mid), n) > 127
            out.append(((float(tl[0]), float(tl[1])), cells))
        return out


def _dictionary_size(name: str) -> int:
    d = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, name))
    return int(d.bytesList.shape[0])


#: Fewest ChArUco corners a view must show to be used.
MIN_CHARUCO_CORNERS = 8


def _detect_charuco(gray, spec: CharucoSpec, detector, name: str):
    """ChArUco corners ``(n, 2)`` and their ids ``(n,)``; CheckerboardNotFound when too few."""
    cc, ci, _, mi = detector.detectBoard(gray)
    n = 0 if ci is None else len(ci)
    n_markers = 0 if mi is None else len(mi)
    if n >= MIN_CHARUCO_CORNERS:
        ids = np.asarray(ci, dtype=np.int64).ravel()
        cols = spec.squares_x - 1
        if len(np.unique(ids % cols)) >= 2 and len(np.unique(ids // cols)) >= 2:
            return np.asarray(cc, dtype=np.float64).reshape(-1, 2), ids
    raise CheckerboardNotFound(
        f"found {n} of {spec.n_corners} ChArUco corners ({n_markers} markers) in {name}, need at least "
        f"{MIN_CHARUCO_CORNERS} not on one line: is the board in view and sharp, and are --charuco "
        f"{spec.squares_x}x{spec.squares_y} (squares) and --dict {spec.dictionary} right?"
    )
