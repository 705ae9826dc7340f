"""Printable boards (``arlayout board``): true scale, margins, ruler, detectability."""

import re

import cv2
import numpy as np
import pytest
from PIL import Image

from calibration import BoardSpec, detect_corners
from pipeline.boardprint import PAPER_MM, BoardDoesNotFit, layout_board, write_board

MM_TO_PT = 72 / 25.4


def _media_box(pdf_bytes: bytes):
    boxes = re.findall(rb"/MediaBox\s*\[\s*([-\d. ]+)\]", pdf_bytes)
    assert len(boxes) == 1, "one page expected"
    return [float(v) for v in boxes[0].split()]


@pytest.fixture(scope="module")
def a4_board(tmp_path_factory):
    out = tmp_path_factory.mktemp("board") / "board.pdf"
    spec = BoardSpec(9, 6, 0.02)
    pdf, png = write_board(spec, out, paper="a4", dpi=150)
    return spec, pdf, png, 150


def test_pdf_page_is_a4_landscape_with_the_spec(a4_board):
    spec, pdf, png, dpi = a4_board
    data = pdf.read_bytes()
    assert data.startswith(b"%PDF-")
    x0, y0, x1, y1 = _media_box(data)
    assert (x0, y0) == (0, 0)
    assert x1 == pytest.approx(297 * MM_TO_PT, abs=0.01) and y1 == pytest.approx(210 * MM_TO_PT, abs=0.01)
    assert rb"arlayout board 9x6 inner corners \(10 x 7 squares\), 20.0 mm squares" in data  # PDF escapes ( )
    # 35 filled black squares of 20 mm (56.693 pt) each
    rects = [tuple(map(float, m)) for m in re.findall(rb"([-\d.]+) ([-\d.]+) ([-\d.]+) ([-\d.]+) re f", data)]
    squares = [r for r in rects if abs(r[2] - 20 * MM_TO_PT) < 1e-3 and abs(r[3] - 20 * MM_TO_PT) < 1e-3]
    assert len(squares) == 35


def test_png_is_true_scale_and_detectable(a4_board):
    spec, pdf, png, dpi = a4_board
    im = Image.open(png)
    assert im.info["dpi"] == pytest.approx((dpi, dpi), abs=0.05)  # PNG stores pixels per metre
    img = np.asarray(im.convert("L"))
    assert img.shape == (round(210 / 25.4 * dpi), round(297 / 25.4 * dpi))
    ok, corners = cv2.findChessboardCorners(img, spec.pattern_size)
    assert ok
    det = detect_corners(img, spec)
    assert det.origin_rule == "colour"
    grid = det.corners_px.reshape(spec.rows, spec.cols, 2)
    step = np.concatenate([np.linalg.norm(np.diff(grid, axis=0), axis=2).ravel(), np.linalg.norm(np.diff(grid, axis=1), axis=2).ravel()])
    want = spec.square_m * dpi / 0.0254
    assert np.all(np.abs(step - want) < 1.0)


def test_white_margin_of_one_square(a4_board):
    spec, pdf, png, dpi = a4_board
    img = np.asarray(Image.open(png).convert("L"))
    s = spec.square_m * dpi / 0.0254
    det = detect_corners(img, spec)
    u, v = det.corners_px[:, 0], det.corners_px[:, 1]
    # board outline: one square beyond the outer inner corners
    bx0, bx1 = u.min() - s, u.max() + s
    by0, by1 = v.min() - s, v.max() + s
    x0, x1 = int(np.floor(bx0 - s)) + 1, int(np.ceil(bx1 + s)) - 1
    y0, y1 = int(np.floor(by0 - s)) + 1, int(np.ceil(by1 + s)) - 1
    assert x0 >= 0 and y0 >= 0 and x1 < img.shape[1] and y1 < img.shape[0]
    ring = np.ones(img.shape, bool)
    ring[:y0] = ring[y1 + 1:] = False
    ring[:, :x0] = ring[:, x1 + 1:] = False
    ring[int(np.floor(by0)) - 1:int(np.ceil(by1)) + 2, int(np.floor(bx0)) - 1:int(np.ceil(bx1)) + 2] = False
    assert img[ring].min() == 255
    # and the board itself is black and white
    inner = img[int(by0) + 3:int(by1) - 3, int(bx0) + 3:int(bx1) - 3]
    assert 0.45 < np.mean(inner < 128) < 0.55


def test_ruler_is_ten_centimetres(a4_board):
    spec, pdf, png, dpi = a4_board
    img = np.asarray(Image.open(png).convert("L"))
    lay = layout_board(spec, "a4")
    y = round(lay.ruler_origin_mm[1] / 25.4 * dpi)
    best = 0
    for row in img[y - 2:y + 3] < 128:
        edges = np.flatnonzero(np.diff(np.concatenate([[0], row.astype(np.int8), [0]])))
        runs = edges[1::2] - edges[::2]
        best = max(best, runs.max() if runs.size else 0)
    assert abs(best - 100 / 25.4 * dpi) <= 2  # 100 mm plus the line width
    # the cm ticks are longer than the mm ticks
    x0 = lay.ruler_origin_mm[0] / 25.4 * dpi
    col_cm = img[y:y + 40, round(x0 + 10 / 25.4 * dpi)] < 128
    col_mm = img[y:y + 40, round(x0 + 1 / 25.4 * dpi)] < 128
    assert col_cm.sum() > 2 * col_mm.sum() > 0


def test_letter_page_size(tmp_path):
    pdf, png = write_board(BoardSpec(7, 4, 0.025), tmp_path / "b", paper="letter", dpi=72)
    assert pdf.name == "b.pdf" and png.name == "b.png" and png.exists()
    x0, y0, x1, y1 = _media_box(pdf.read_bytes())
    assert sorted([x1, y1]) == pytest.approx(sorted(v * MM_TO_PT for v in PAPER_MM["letter"]), abs=0.01)


def test_too_large_board_is_refused_with_a_square_that_fits(tmp_path):
    spec = BoardSpec(9, 6, 0.03)
    with pytest.raises(BoardDoesNotFit, match=r"does not fit on a4 paper .*use --square (\d+(\.\d)?)mm or smaller, or --paper a3") as e:
        write_board(spec, tmp_path / "board.pdf", paper="a4")
    assert not list(tmp_path.iterdir())
    suggested = float(re.search(r"--square ([\d.]+)mm", str(e.value)).group(1))
    layout_board(BoardSpec(9, 6, suggested / 1000), "a4")  # fits
    with pytest.raises(BoardDoesNotFit):
        layout_board(BoardSpec(9, 6, (suggested + 1) / 1000), "a4")
    layout_board(spec, "a3")
    with pytest.raises(BoardDoesNotFit, match="or a board with fewer corners"):
        layout_board(BoardSpec(12, 9, 0.05), "a3")


def test_bad_paper_and_dpi_are_refused(tmp_path):
    with pytest.raises(ValueError, match="`paper` must be one of a4, letter, a3"):
        write_board(BoardSpec(9, 6, 0.02), tmp_path / "b.pdf", paper="a5")
    with pytest.raises(ValueError, match="`dpi` must be an integer from 72 to 1200"):
        write_board(BoardSpec(9, 6, 0.02), tmp_path / "b.pdf", dpi=50)


def test_charuco_board_prints_at_scale_and_is_detected(tmp_path):
    from calibration.charuco import CharucoSpec

    spec = CharucoSpec(7, 5, 0.025, 0.019)
    pdf, png = write_board(spec, tmp_path / "charuco.pdf", paper="a4", dpi=200)
    data = pdf.read_bytes()
    assert rb"arlayout ChArUco board 7x5 squares \(6 x 4 inner corners\), 25.0 mm squares, 19.0 mm DICT_5X5_100" in data
    img = np.asarray(Image.open(png).convert("L"))
    corners, ids, _, marker_ids = cv2.aruco.CharucoDetector(spec.cv_board()).detectBoard(img)
    assert len(ids) == 24 and len(marker_ids) == 17
    order = np.argsort(ids.ravel())
    c = corners.reshape(-1, 2)[order]
    lay = layout_board(spec, "a4")
    px = 200 / 25.4
    # corner k sits at the layout's board origin plus OpenCV's object point (metres -> mm -> px)
    want = (np.asarray(lay.board_origin_mm) + spec.object_points()[:, :2] * 1000.0) * px - 0.5
    assert np.max(np.abs(c - want)) < 1.0
    # the PDF draws the same: 18 black squares and 17 marker outlines
    rects = re.findall(rb"([-\d.]+) ([-\d.]+) ([-\d.]+) ([-\d.]+) re f", data)
    sides = [round(float(w) / MM_TO_PT, 3) for _, _, w, h in rects if float(w) == float(h)]
    assert sides.count(25.0) == 18 and sides.count(19.0) == 17


def test_charuco_board_too_large(tmp_path):
    from calibration.charuco import CharucoSpec

    with pytest.raises(BoardDoesNotFit, match=r"a 7x5-square ChArUco board of 40 mm squares is 280 x 200 mm"):
        write_board(CharucoSpec(7, 5, 0.04, 0.03), tmp_path / "c.pdf", paper="letter")


# --- the default board (issue 30): printable on A4 and Letter, the same for `board` and a run -------------------


@pytest.mark.parametrize("paper", ["a4", "letter"])
def test_the_default_board_prints_on_a4_and_letter(paper):
    from calibration.board import DEFAULT_BOARD, DEFAULT_SQUARE

    spec = BoardSpec.from_strings(DEFAULT_BOARD, DEFAULT_SQUARE)
    assert (spec.cols * spec.rows) % 2 == 0 and (spec.cols + spec.rows) % 2 == 1  # one odd, one even: a defined origin
    lay = layout_board(spec, paper)
    W, H = lay.page_mm
    x0, y0 = lay.board_origin_mm
    s = lay.square_mm
    bw, bh = lay.squares[0] * s, lay.squares[1] * s
    margins = (x0, W - x0 - bw, y0, H - y0 - bh)
    assert min(margins) >= max(s, 8.0) - 1e-9, margins  # a white margin of a square, clear of the printer's edge


def test_board_without_options_writes_the_default_board_that_a_run_assumes(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    import cli
    from calibration.board import DEFAULT_SQUARE, parse_length
    from pipeline.run import RunOptions

    root = Path(__file__).resolve().parents[2]
    r = subprocess.run([sys.executable, str(root / "cli.py"), "board", "--out", str(tmp_path / "board.pdf")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "9x6 inner corners, 20 mm squares, a4" in r.stdout
    assert rb"arlayout board 9x6 inner corners \(10 x 7 squares\), 20.0 mm squares" in (tmp_path / "board.pdf").read_bytes()
    r = subprocess.run([sys.executable, str(root / "cli.py"), "board", "--paper", "letter", "--out", str(tmp_path / "l.pdf")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    # the main command's defaults are that board: its --board, and its --square when the sheet is not seen
    opts = cli._options(cli._build_main_parser().parse_args(["room.jpg", "--furniture", "list.yaml"]))
    assert opts == RunOptions() and opts.board == "9x6" and opts.square is None
    assert parse_length(DEFAULT_SQUARE) == 0.02
    assert "default 9x6" in cli._build_main_parser().format_help()
