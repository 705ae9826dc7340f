"""The board's scale: the square's side from ``--square``, from the printed sheet around the board, or the default.

The board alone fixes the camera and the floor up to scale: a board of
20 mm squares read as 40 mm gives a room twice as large, with nothing in the
photo to say so. The sheet the board is printed on is seen around it in most
photos; :func:`calibration.sheet.measure_sheet` measures its outline in the
board's plane and :func:`calibration.sheet.match_sheet` matches it to the
standard sheets, and to where ``arlayout board`` puts the board on them
(:func:`pipeline.boardprint.layout_board`). :func:`board_scale` decides:

- without ``--square``: the matched sheet's square (of two sheets of one
  shape, A4 and A3, the one that makes it the default square; the nearest whole
  millimetre when the board sits as ``arlayout board`` prints it and that is
  within :data:`SNAP_MM_WITHIN`), said so; no sheet found:
  the default square (:data:`calibration.board.DEFAULT_SQUARE`), said so;
- with ``--square``: that square, with a warning when the sheet says
  otherwise by more than :data:`MAX_DISAGREEMENT`.

:func:`height_warning` flags a camera height no hand-held photo has, naming
``--square`` as the likely cause.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from calibration import BoardSpec
from calibration.board import DEFAULT_SQUARE, parse_length
from calibration.sheet import SheetMatch, match_sheet, measure_sheet
from pipeline.boardprint import PAPER_MM, BoardDoesNotFit, layout_board

__all__ = ["MAX_DISAGREEMENT", "HEIGHT_RANGE_M", "printed_margins_sq", "board_scale", "height_warning"]

#: ``--square`` and the sheet's square further apart than this (relative) are warned about.
MAX_DISAGREEMENT = 0.10
#: A sheet printed as ``arlayout board`` prints gives whole millimetres when its measure is this close to one.
SNAP_MM_WITHIN = 0.01
#: Camera heights outside this range (metres) are warned about.
HEIGHT_RANGE_M = (0.2, 2.5)


def printed_margins_sq(cols: int, rows: int):
    """``(paper, square_m) -> margins`` where ``arlayout board`` puts a ``cols x rows`` board, in squares.

    The margins are ``(x_min side, x_max side, y_min side, y_max side)`` of
    :meth:`calibration.sheet.SheetOutline.margins_sq`, as the page lies face
    up (its top at the board's ``y_max`` side); None when ``arlayout board``
    would refuse the board on that paper.

    >>> [round(v, 3) for v in printed_margins_sq(9, 6)("a4", 0.02)]
    [2.425, 2.425, 2.5, 1.0]
    """

    def margins(paper: str, square_m: float):
        try:
            lay = layout_board(BoardSpec(int(cols), int(rows), float(square_m)), paper)
        except (BoardDoesNotFit, ValueError):
            return None
        s = lay.square_mm
        W, H = lay.page_mm
        bx, by = lay.board_origin_mm
        bw, bh = lay.squares[0] * s, lay.squares[1] * s
        return (bx / s, (W - bx - bw) / s, (H - by - bh) / s, by / s)

    return margins


def _describe(m: SheetMatch) -> str:
    how = "as `arlayout board` prints it" if m.layout_matches else "not where `arlayout board` puts the board"
    s = f"{m.paper.upper() if m.paper != 'letter' else 'Letter'} {'landscape' if m.landscape else 'portrait'} ({how})"
    if m.ambiguous_with:
        s += f"; a sheet of the same shape ({', '.join(m.ambiguous_with)}) would fit as well"
    return s


def board_scale(rgb: np.ndarray, corners_px: np.ndarray, cols: int, rows: int, square: str | None):
    """The square's side for this photo, what decided it, and the warnings to give.

    Parameters
    ----------
    rgb : ndarray of shape (H, W, 3) and dtype uint8
    corners_px : ndarray of shape (cols * rows, 2)
        The detected inner corners, row-major.
    cols, rows : int
    square : str or None
        ``--square`` as given (``"25mm"``), or None when it was not.

    Returns
    -------
    square_m : float
        The side to use, metres.
    info : dict
        For ``scene.json``: ``source`` (``"option"``, ``"sheet"`` or
        ``"default"``), ``square_m``, ``sheet`` (the match: ``paper``,
        ``landscape``, ``square_m``, ``layout_matches``, ``size_error``,
        ``ambiguous_with``, and the outline ``bounds_sq``) or None.
    warnings : list of str
    """
    outline = measure_sheet(rgb, corners_px, cols, rows)
    matches = [] if outline is None else match_sheet(outline, cols, rows, sheets_mm=PAPER_MM,
                                                     expected_margins_sq=printed_margins_sq(cols, rows))
    best = matches[0] if matches else None
    if best is not None and best.ambiguous_with:
        # A4 and A3 look alike (arlayout board's margins scale with the square): the default board settles it
        default_m = parse_length(DEFAULT_SQUARE)
        for m in matches:
            if (m.paper in (best.paper, *best.ambiguous_with) and m.layout_matches == best.layout_matches
                    and abs(m.square_m / default_m - 1) < SNAP_MM_WITHIN):
                best = dataclasses.replace(m, ambiguous_with=())
                break
    sheet = None
    if best is not None:
        sheet = {
            "paper": best.paper, "landscape": best.landscape, "square_m": round(best.square_m, 6),
            "layout_matches": best.layout_matches, "size_error": round(best.size_error, 5),
            "ambiguous_with": list(best.ambiguous_with), "bounds_sq": [round(v, 4) for v in outline.bounds_sq],
        }
    warnings = []
    if square is not None:
        square_m = parse_length(square)
        source = "option"
        if best is not None and abs(best.square_m / square_m - 1.0) > MAX_DISAGREEMENT:
            warnings.append(
                f"--square {square} disagrees with the sheet around the board: it looks like {_describe(best)}, "
                f"which makes the squares {best.square_m * 1000:.1f} mm; measure one square on the print and "
                "check --square, or the scene's sizes are off by "
                f"{abs(square_m / best.square_m - 1) * 100:.0f} %")
    elif best is not None:
        square_m, source = best.square_m, "sheet"
        if best.layout_matches and abs(round(square_m * 1000) / (square_m * 1000) - 1) < SNAP_MM_WITHIN:
            square_m = round(square_m * 1000) / 1000  # `arlayout board` was given a whole number of millimetres
        warnings.append(f"no --square given: the squares are taken as {square_m * 1000:.1f} mm from the sheet around "
                        f"the board, {_describe(best)}; pass --square to set them")
    else:
        square_m, source = parse_length(DEFAULT_SQUARE), "default"
        why = "is not seen whole against a darker floor" if outline is None else "matches no standard sheet"
        warnings.append(f"no --square given and the sheet around the board {why}: the squares are taken as the "
                        f"default {DEFAULT_SQUARE}; pass --square with the printed size if it is another")
    return square_m, {"source": source, "square_m": square_m, "sheet": sheet}, warnings


def height_warning(height_m: float, source: str) -> str | None:
    """A warning when the camera stands implausibly low or high, or None.

    >>> height_warning(1.4, "option") is None
    True
    >>> height_warning(4.2, "default")[:40]
    'the camera comes out 4.20 m above the fl'
    """
    lo, hi = HEIGHT_RANGE_M
    if lo <= height_m <= hi:
        return None
    said = {"option": "--square as given", "sheet": "the square measured from the sheet",
            "default": "the default square, as no --square was given"}.get(source, "the square's size")
    return (f"the camera comes out {height_m:.2f} m above the floor, outside {lo:g} to {hi:g} m for a photo taken "
            f"by hand; the likely cause is {said}: measure one printed square and pass it with --square")
