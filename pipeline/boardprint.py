"""Printable checkerboards at true scale (``arlayout board``).

Checkerboards (:class:`calibration.BoardSpec`) and ChArUco boards
(:class:`calibration.charuco.CharucoSpec`) are supported. One layout, in millimetres on the page, is drawn twice: into a PDF with
reportlab (vector, exact size) and into a PNG at a stated DPI (with that DPI
in the file, so an image viewer that honours it prints at true scale too).
The page holds the board, a white margin of at least one square (and at
least :data:`PAGE_MARGIN_MM` from the paper edge, where printers cannot
print), below it the spec as text and a 10 cm ruler with mm and cm ticks to
check the printer's scale. The page is portrait unless only landscape fits.

The square in the board's top-left corner (as printed) is black, so the
outer square beyond the first inner corner is black, the rule
:func:`calibration.detect_corners` uses to fix the origin on boards with one
odd and one even count.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from calibration import BoardSpec  # noqa: F401 (the doctests use it)
from calibration.charuco import CharucoSpec
from pipeline.errors import ArlayoutError

__all__ = ["BoardDoesNotFit", "PAPER_MM", "PAGE_MARGIN_MM", "BoardLayout", "layout_board", "write_board"]

#: Paper sizes (width, height) in millimetres, portrait.
PAPER_MM = {"a4": (210.0, 297.0), "letter": (215.9, 279.4), "a3": (297.0, 420.0)}
#: Nothing is printed closer than this to the paper edge.
PAGE_MARGIN_MM = 8.0
#: Height of the strip below the board with the text and the ruler.
_STRIP_MM = 18.0
_RULER_MM = 100.0


class BoardDoesNotFit(ArlayoutError, ValueError):
    """The board with its white margin does not fit on the paper."""


@dataclass(frozen=True)
class BoardLayout:
    """Where everything goes on the page, in millimetres from the top-left corner (y down).

    Parameters
    ----------
    page_mm : (float, float)
        Page width and height as printed (landscape when ``landscape``).
    landscape : bool
    board_origin_mm : (float, float)
        Top-left corner of the board's top-left square.
    square_mm : float
    squares : (int, int)
        Squares along x and y: ``(cols + 1, rows + 1)``.
    ruler_origin_mm : (float, float)
        Left end of the ruler's base line.
    text_origin_mm : (float, float)
        Baseline start of the first text line (the next is 4 mm below).
    text : tuple of str
        The spec line and a printing hint.
    markers : tuple of ((float, float), float, ndarray)
        ChArUco markers: top-left corner on the page, cell size (mm) and
        cells (n, n) bool, True = white; empty for checkerboards.
    """

    page_mm: tuple
    landscape: bool
    board_origin_mm: tuple
    square_mm: float
    squares: tuple
    ruler_origin_mm: tuple
    text_origin_mm: tuple
    text: tuple
    markers: tuple = ()

    def black_squares_mm(self) -> list[tuple[float, float, float, float]]:
        """``(x, y, w, h)`` of every black square.

        The top-left one is black; on a ChArUco board the squares without
        a marker are (the markers sit in the white squares).
        """
        x0, y0 = self.board_origin_mm
        s = self.square_mm
        nx, ny = self.squares
        if self.markers:
            white = {(int((mx - x0) // s), int((my - y0) // s)) for (mx, my), _, _ in self.markers}
            return [(x0 + i * s, y0 + j * s, s, s) for j in range(ny) for i in range(nx) if (i, j) not in white]
        return [(x0 + i * s, y0 + j * s, s, s) for j in range(ny) for i in range(nx) if (i + j) % 2 == 0]

    def marker_cells_mm(self) -> list[tuple[float, float, float, float, bool]]:
        """``(x, y, w, h, white)`` of every marker's outline (black) and then its white cells."""
        out = []
        for (mx, my), cell, bits in self.markers:
            n = bits.shape[0]
            out.append((mx, my, n * cell, n * cell, False))
            out += [(mx + c * cell, my + r * cell, cell, cell, True) for r in range(n) for c in range(n) if bits[r, c]]
        return out

    def ruler_ticks_mm(self) -> list[tuple[float, float, float]]:
        """``(x, y_top, length)`` of each tick, hanging down from the ruler's base line."""
        x0, y0 = self.ruler_origin_mm
        return [(x0 + k, y0, 5.0 if k % 10 == 0 else 3.5 if k % 5 == 0 else 2.0) for k in range(int(_RULER_MM) + 1)]


def _squares(spec) -> tuple[int, int]:
    if isinstance(spec, CharucoSpec):
        return spec.squares_x, spec.squares_y
    return spec.cols + 1, spec.rows + 1


def _needs_mm(spec, square_mm: float) -> tuple[float, float]:
    """Page width and height needed (portrait sense) for a board of ``square_mm``."""
    nx, ny = _squares(spec)
    bw, bh = nx * square_mm, ny * square_mm
    side = max(square_mm, PAGE_MARGIN_MM)
    need_w = max(bw + 2 * side, _RULER_MM + 2 * PAGE_MARGIN_MM + 20.0)
    need_h = side + bh + max(square_mm, 4.0) + _STRIP_MM + PAGE_MARGIN_MM
    return need_w, need_h


def _fits(spec, square_mm, page):
    need_w, need_h = _needs_mm(spec, square_mm)
    return need_w <= page[0] + 1e-9 and need_h <= page[1] + 1e-9


def _largest_square_mm(spec, page) -> float:
    lo, hi = 0.0, 500.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _fits(spec, mid, page) else (lo, mid)
    return lo


def layout_board(spec, paper: str = "a4") -> BoardLayout:
    """Lay a board out on a page.

    Parameters
    ----------
    spec : BoardSpec or CharucoSpec
    paper : str
        ``"a4"``, ``"letter"`` or ``"a3"``.

    Returns
    -------
    BoardLayout

    Raises
    ------
    BoardDoesNotFit
        The board with its margin does not fit either way round; the message
        gives the largest square that fits and a paper it would fit on.
    ValueError
        Unknown ``paper``.

    >>> lay = layout_board(BoardSpec(9, 6, 0.02), "a4")
    >>> lay.landscape, lay.squares, len(lay.black_squares_mm())
    (True, (10, 7), 35)
    """
    key = str(paper).lower()
    if key not in PAPER_MM:
        raise ValueError(f"`paper` must be one of {', '.join(PAPER_MM)}, got {paper!r}")
    pw, ph = PAPER_MM[key]
    s = spec.square_m * 1000.0
    for landscape in (False, True):
        page = (ph, pw) if landscape else (pw, ph)
        if _fits(spec, s, page):
            break
    else:
        best = max(_largest_square_mm(spec, (pw, ph)), _largest_square_mm(spec, (ph, pw)))
        bigger = [n for n, (w, h) in PAPER_MM.items() if w * h > pw * ph and (_fits(spec, s, (w, h)) or _fits(spec, s, (h, w)))]
        nx, ny = _squares(spec)
        bw, bh = nx * s, ny * s
        what = f"{nx}x{ny}-square ChArUco board" if isinstance(spec, CharucoSpec) else f"{spec.name} board (inner corners)"
        raise BoardDoesNotFit(
            f"a {what} of {s:g} mm squares is {bw:g} x {bh:g} mm, and with its white "
            f"margin of one square, the ruler and the text it does not fit on {key} paper ({pw:g} x {ph:g} mm): "
            f"use --square {np.floor(best * 2) / 2:g}mm or smaller"
            + (f", or --paper {bigger[0]}" if bigger else ", or a board with fewer corners")
        )
    W, H = page
    nx, ny = _squares(spec)
    bw, bh = nx * s, ny * s
    side = max(s, PAGE_MARGIN_MM)
    gap = max(s, 4.0)
    block = bh + gap + _STRIP_MM  # board, gap, text and ruler, centred on the page
    y0 = max(side, 0.5 * (H - block))
    x0 = 0.5 * (W - bw)
    strip_top = y0 + bh + gap
    markers = ()
    if isinstance(spec, CharucoSpec):
        first = (
            f"arlayout ChArUco board {nx}x{ny} squares ({nx - 1} x {ny - 1} inner corners), {s:.1f} mm squares, "
            f"{spec.marker_m * 1000:.1f} mm {spec.dictionary} markers"
        )
        markers = tuple(
            ((x0 + mx * 1000.0, y0 + my * 1000.0), spec.marker_m * 1000.0 / bits.shape[0], bits)
            for (mx, my), bits in spec.marker_bits()
        )
    else:
        first = f"arlayout board {spec.name} inner corners ({nx} x {ny} squares), {s:.1f} mm squares"
    lines = (first, "Print at 100 % (actual size, no fit to page); lay it flat on the floor.")
    return BoardLayout(
        page_mm=(W, H), landscape=landscape, board_origin_mm=(x0, y0), square_mm=s,
        squares=(nx, ny), ruler_origin_mm=(x0, strip_top + 10.0),
        text_origin_mm=(x0, strip_top + 3.5), text=lines, markers=markers,
    )


_MM_TO_PT = 72.0 / 25.4


def _write_pdf(lay: BoardLayout, path: Path) -> None:
    try:
        from reportlab.pdfgen import canvas
    except ImportError as e:  # a declared dependency; say how to get it
        raise ArlayoutError("writing the PDF needs reportlab: pip install reportlab") from e
    W, H = lay.page_mm
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    c = canvas.Canvas(str(tmp), pagesize=(W * _MM_TO_PT, H * _MM_TO_PT), pageCompression=0)
    c.setTitle(f"arlayout board {lay.squares[0] - 1}x{lay.squares[1] - 1}, {lay.square_mm:g} mm squares")
    c.setAuthor("arlayout")

    def rect(x, y, w, h):  # top-left mm, y down -> PDF points, y up
        c.rect(x * _MM_TO_PT, (H - y - h) * _MM_TO_PT, w * _MM_TO_PT, h * _MM_TO_PT, stroke=0, fill=1)

    c.setFillGray(0.0)
    for sq in lay.black_squares_mm():
        rect(*sq)
    for x, y, w, h, white in lay.marker_cells_mm():
        c.setFillGray(1.0 if white else 0.0)
        rect(x, y, w, h)
    c.setFillGray(0.0)
    # ruler: base line and ticks as thin filled rectangles (0.2 mm), labels every cm
    x0, y0 = lay.ruler_origin_mm
    t = 0.2
    rect(x0 - t / 2, y0 - t / 2, _RULER_MM + t, t)
    for x, y, length in lay.ruler_ticks_mm():
        rect(x - t / 2, y, t, length)
    c.setFont("Helvetica", 6)
    for k in range(11):
        c.drawCentredString((x0 + 10 * k) * _MM_TO_PT, (H - y0 - 8.0) * _MM_TO_PT, f"{k}")
    c.drawString((x0 + _RULER_MM + 3) * _MM_TO_PT, (H - y0 - 4.5) * _MM_TO_PT, "cm: this ruler must measure 10 cm")
    c.setFont("Helvetica", 8)
    for k, line in enumerate(lay.text):
        c.drawString(lay.text_origin_mm[0] * _MM_TO_PT, (H - lay.text_origin_mm[1] - 4.0 * k) * _MM_TO_PT, line)
    c.showPage()
    c.save()
    os.replace(tmp, path)


def _render_png(lay: BoardLayout, dpi: int) -> np.ndarray:
    W, H = lay.page_mm
    px = dpi / 25.4

    def p(v):
        return int(round(v * px))

    img = np.full((p(H), p(W)), 255, dtype=np.uint8)
    for x, y, w, h in lay.black_squares_mm():
        img[p(y):p(y + h), p(x):p(x + w)] = 0
    for x, y, w, h, white in lay.marker_cells_mm():
        img[p(y):p(y + h), p(x):p(x + w)] = 255 if white else 0
    x0, y0 = lay.ruler_origin_mm
    lw = max(1, int(round(0.2 * px)))
    img[p(y0) - lw // 2:p(y0) - lw // 2 + lw, p(x0) - lw // 2:p(x0 + _RULER_MM) - lw // 2 + lw] = 0
    for x, y, length in lay.ruler_ticks_mm():
        img[p(y):p(y + length), p(x) - lw // 2:p(x) - lw // 2 + lw] = 0
    font = cv2.FONT_HERSHEY_SIMPLEX
    small = 2.1 * px / 22.0  # about 2.1 mm high digits
    for k in range(11):
        (tw, _), _ = cv2.getTextSize(f"{k}", font, small, max(1, lw))
        cv2.putText(img, f"{k}", (p(x0 + 10 * k) - tw // 2, p(y0 + 8.0)), font, small, 0, max(1, lw), cv2.LINE_AA)
    cv2.putText(img, "cm: this ruler must measure 10 cm", (p(x0 + _RULER_MM + 3), p(y0 + 4.5)), font, small, 0, max(1, lw), cv2.LINE_AA)
    scale = 2.6 * px / 22.0
    for k, line in enumerate(lay.text):
        cv2.putText(img, line, (p(lay.text_origin_mm[0]), p(lay.text_origin_mm[1] + 4.0 * k)), font, scale, 0, max(1, lw), cv2.LINE_AA)
    return img


def _write_png(img: np.ndarray, path: Path, dpi: int) -> None:
    from PIL import Image

    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}.png")
    Image.fromarray(img).save(tmp, format="PNG", dpi=(dpi, dpi))
    os.replace(tmp, path)


def write_board(spec, out_pdf: str | os.PathLike, *, paper: str = "a4", dpi: int = 300) -> tuple[Path, Path]:
    """Write a printable board: a PDF at true scale and a PNG at ``dpi`` beside it.

    Parameters
    ----------
    spec : BoardSpec or CharucoSpec
    out_pdf : path
        The PDF to write (``.pdf`` is added when missing); the PNG goes
        beside it with the suffix ``.png``.
    paper : str, optional
        ``"a4"``, ``"letter"`` or ``"a3"``.
    dpi : int, optional
        Resolution of the PNG (72 to 1200).

    Returns
    -------
    (Path, Path)
        The PDF and PNG written.

    Raises
    ------
    BoardDoesNotFit
        The board with its margin does not fit on the paper.
    ValueError
        Unknown paper or a DPI outside 72 to 1200.
    """
    if not (isinstance(dpi, (int, np.integer)) and 72 <= int(dpi) <= 1200):
        raise ValueError(f"`dpi` must be an integer from 72 to 1200, got {dpi!r}")
    lay = layout_board(spec, paper)
    pdf = Path(out_pdf)
    if pdf.suffix.lower() != ".pdf":
        pdf = pdf.with_name(pdf.name + ".pdf")
    pdf.parent.mkdir(parents=True, exist_ok=True)
    png = pdf.with_suffix(".png")
    _write_pdf(lay, pdf)
    _write_png(_render_png(lay, int(dpi)), png, int(dpi))
    return pdf, png
