"""Issue 4's must-show through the real CLI: a board in a photo with no floor is refused, not furnished.

The floor stage refuses a photo in which (almost) nothing looks like floor (``NoFloorFound``, tested on the
stage in ``test_bad_input_boards.py``); whether a real floorless photo gets there depends on the floor
segmenter finding under 2 % floor in it, which is the floor model's target (issue 4).
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tests.bad_input_helpers import DATA, LIVING, assert_named_failure, run_many

NO_FLOOR = DATA / "no-floor"


@pytest.fixture(scope="module")
def board_on_a_table(tmp_path_factory):
    """A real floorless photo (NYUv2) with a printed 9x6 board drawn lying on its table."""
    src = NO_FLOOR / "nyuv2" / "image.png"
    board_png = DATA / "learning-opencv3" / "checkerboard9x6.png"
    if not src.is_file() or not board_png.is_file():
        pytest.skip(f"{src} or {board_png} is absent (shared real data)")
    img = cv2.imread(str(src))
    b = cv2.imread(str(board_png))
    h, w = b.shape[:2]
    quad = np.float32([(150, 385), (300, 360), (330, 440), (140, 480)])
    H = cv2.getPerspectiveTransform(np.float32([(0, 0), (w, 0), (w, h), (0, h)]), quad)
    warped = cv2.warpPerspective(b, H, img.shape[1::-1], flags=cv2.INTER_AREA)
    m = cv2.warpPerspective(np.full((h, w), 255, np.uint8), H, img.shape[1::-1]) > 127
    img[m] = warped[m]
    d = tmp_path_factory.mktemp("nofloor")
    cv2.imwrite(str(d / "table.png"), img)
    res = run_many([[d / "table.png", "--furniture", LIVING, "--out", d / "out"]])[0]
    return res, d / "out"


def _network_installed() -> bool:
    from models.installed import find_installed

    return find_installed("ade20k-mosaic-r3") is not None


@pytest.mark.xfail(not _network_installed(), strict=True, reason=(
    "without the pretrained scene parser (`arlayout models install ade20k-mosaic-r3`): "
    "issue 4 target not reached: the shipped floor model (trained on indoor renders only) and GrabCut both mark "
    "about 40 % of this floorless photo as floor around the board (the table, the wall beside it), so furniture "
    "is laid on the walls; needs a floor model that finds under 2 % floor here (non-room negatives, more training)"))
def test_board_found_but_no_floor_in_view_is_refused(board_on_a_table):
    res, out = board_on_a_table
    assert_named_failure(res, "NoFloorFound", r"floor", out)
