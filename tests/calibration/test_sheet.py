"""The sheet around a board: its outline in the board's plane (drawn in perspective), and the standard sheet it is."""

import cv2
import numpy as np
import pytest

from calibration.sheet import SHEETS_MM, SheetOutline, match_sheet, measure_sheet


def _perspective_photo(sheet_sq, cols=9, rows=6, *, floor=90, paper=230, px=1.0):
    """A board on a sheet (bounds in squares) seen through a homography; returns (image, corners_px)."""
    # board point (x, y) squares -> image: a slanted view
    H = np.array([[38.0, 6.0, 300.0], [-2.0, 14.0, 260.0], [0.0, 0.03, 1.0]]) * px
    H[2] /= px
    w, h = int(1000 * px), int(700 * px)
    top_px = 20  # a metric top view of the sheet and board at 20 px a square, warped into the photo
    x0, x1, y0, y1 = sheet_sq
    ox, oy = -12.0, -12.0
    W, Ht = int((cols + 25) * top_px), int((rows + 25) * top_px)
    top = np.full((Ht, W), floor, np.uint8)

    def tp(x, y):
        return int(round((x - ox) * top_px)), int(round((y - oy) * top_px))

    cv2.rectangle(top, tp(x0, y0), tp(x1, y1), paper, -1)
    for j in range(rows + 1):
        for i in range(cols + 1):
            if (i + j) % 2 == 0:
                cv2.rectangle(top, tp(i - 1, j - 1), tp(i, j), 10, -1)
    img_from_top = H @ np.array([[1 / top_px, 0, ox], [0, 1 / top_px, oy], [0, 0, 1.0]])
    img = cv2.warpPerspective(top, img_from_top, (w, h), flags=cv2.INTER_AREA, borderValue=floor)
    j, i = np.mgrid[0:rows, 0:cols]
    pts = np.c_[i.ravel(), j.ravel(), np.ones(cols * rows)] @ H.T
    return np.dstack([img] * 3), pts[:, :2] / pts[:, 2:]


def test_the_outline_of_a_slanted_sheet_is_measured_in_the_board_plane():
    truth = (-3.4, 11.4, -3.5, 7.0)
    img, corners = _perspective_photo(truth)
    out = measure_sheet(img, corners, 9, 6)
    assert out is not None
    assert np.allclose(out.bounds_sq, truth, atol=0.08), out.bounds_sq
    assert out.contrast > 0.5 and max(out.spread_sq) < 0.1
    assert np.allclose(out.margins_sq(9, 6), (2.4, 2.4, 2.5, 1.0), atol=0.08)


def test_no_sheet_when_the_floor_is_as_light_as_the_paper_or_a_side_is_out_of_view():
    img, corners = _perspective_photo((-3.4, 11.4, -3.5, 7.0), floor=225)
    assert measure_sheet(img, corners, 9, 6) is None
    img, corners = _perspective_photo((-3.4, 11.4, -3.5, 7.0))
    shifted = corners + (-250.0, 0.0)  # the board near the left border: the sheet's left edge leaves the picture
    img2 = np.full_like(img, 90)
    img2[:, : img.shape[1] - 250] = img[:, 250:]
    assert measure_sheet(img2, shifted, 9, 6) is None


def test_wrong_corner_count_is_refused():
    with pytest.raises(ValueError, match=r"`corners_px` must have 54 rows \(cols \* rows\), got 53"):
        measure_sheet(np.zeros((10, 10), np.uint8), np.zeros((53, 2)), 9, 6)


@pytest.mark.parametrize("paper,landscape", [("a4", True), ("a4", False), ("letter", True), ("letter", False), ("a3", True)])
def test_each_standard_sheet_is_told_apart_by_its_shape(paper, landscape):
    w, h = SHEETS_MM[paper]
    if landscape:
        w, h = h, w
    s_mm = 18.0
    out = SheetOutline((-2.0, -2.0 + w / s_mm, -3.0, -3.0 + h / s_mm), (0, 0, 0, 0), 0.5)
    matches = match_sheet(out, 9, 6)
    best, this = matches[0], next(m for m in matches if m.paper == paper)
    assert this.landscape == landscape and this.square_m == pytest.approx(s_mm / 1000, rel=1e-9)
    # A4 and A3 have one shape: without a printer's layout to tell them apart, A4 (listed first) names A3
    twins = ("a3",) if paper in ("a4", "a3") else ()
    assert best.paper == ("a4" if paper in ("a4", "a3") else "letter") and best.ambiguous_with == twins


def test_a_known_printers_layout_settles_a4_against_a3():
    # 9x6 of 20 mm on A4 landscape as arlayout board prints it: margins 2.425, 2.425, 2.5 (text strip), 1.0 squares
    out = SheetOutline((-3.425, 11.425, -3.5, 7.0), (0, 0, 0, 0), 0.5)

    def printer(paper, square_m):
        return (2.425, 2.425, 2.5, 1.0) if paper == "a4" and abs(square_m - 0.02) < 1e-4 else (1.0, 1.0, 1.0, 1.0)

    best = match_sheet(out, 9, 6, expected_margins_sq=printer)[0]
    assert (best.paper, best.layout_matches, best.ambiguous_with) == ("a4", True, ())
    # the board the other way up (origin at another black corner): the same layout, flipped
    flipped = SheetOutline((-3.425, 11.425, -2.0, 8.5), (0, 0, 0, 0), 0.5)
    assert match_sheet(flipped, 9, 6, expected_margins_sq=printer)[0].layout_matches


def test_a_margin_of_one_square_is_no_standard_sheet():
    out = SheetOutline((-2.0, 10.0, -2.0, 7.0), (0, 0, 0, 0), 0.5)  # 12 x 9 squares: 4:3
    assert match_sheet(out, 9, 6) == []
    assert match_sheet(SheetOutline((0, 0, 0, 0), (0, 0, 0, 0), 0.0), 9, 6) == []
