"""The board's scale from the sheet around it (issue 30): synthetic rooms with a known sheet, and two real photos."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from pipeline.run import RunOptions, calibrate_stage
from pipeline.scale import board_scale, height_warning, printed_margins_sq

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"
BIRDSEYE = DATA / "learning-opencv3" / "birdseye"


def _room(paper, square_m, seed, *, floor_kind="wood"):
    """A 1280x960 render of a 9x6 board printed by `arlayout board` on ``paper`` (None: a one-square margin)."""
    from models.synthroom import random_camera, random_room_spec, render_room

    rng = np.random.default_rng(seed)
    spec = random_room_spec(rng, board=(9, 6, square_m), shape="rect", size_m=(4.0, 6.0), paper=paper)
    spec = dataclasses.replace(spec, floor_kind=floor_kind)
    cam = random_camera(rng, (1280, 960), room=spec, board_distance_m=(1.4, 2.0), pitch_down_deg=(30, 45))
    return render_room(spec, cam), spec


_SHOTS = {}


def _shot(paper, square_m, seed):
    key = (paper, square_m, seed)
    if key not in _SHOTS:
        _SHOTS[key] = _room(paper, square_m, seed)
    return _SHOTS[key]


@pytest.mark.parametrize("paper,square_m,seed", [("a4", 0.02, 1), ("letter", 0.02, 2), ("a3", 0.03, 3)])
def test_without_square_the_sheet_gives_it(paper, square_m, seed):
    shot, spec = _shot(paper, square_m, seed)
    info = {}
    cam, board, warnings = calibrate_stage(shot.image, RunOptions(), scale_info=info)
    assert info["source"] == "sheet" and info["sheet"]["paper"] == paper and info["sheet"]["layout_matches"]
    assert board.square_m == pytest.approx(square_m, rel=0.01)
    assert cam.height_m == pytest.approx(shot.camera.height_m, rel=0.02)
    said = [w for w in warnings if "no --square given" in w]
    assert len(said) == 1 and f"{board.square_m * 1000:.1f} mm from the sheet" in said[0]
    assert ("A4" if paper == "a4" else "Letter" if paper == "letter" else "A3") in said[0]
    assert info["sheet"]["ambiguous_with"] == []  # A3 of 30 mm squares: A4's would be 21.2 mm, which it cannot print


def test_with_square_a_disagreeing_sheet_and_an_implausible_height_are_warned_about():
    shot, _ = _shot("a4", 0.02, 1)
    _, board, warnings = calibrate_stage(shot.image, RunOptions(square="21mm"))  # 5 %: no warning
    assert board.square_m == 0.021 and not any("disagrees" in w for w in warnings)
    info = {}
    cam, board, warnings = calibrate_stage(shot.image, RunOptions(square="40mm"), scale_info=info)
    assert board.square_m == 0.04 and info["source"] == "option" and info["sheet"]["paper"] == "a4"
    dis = [w for w in warnings if "disagrees with the sheet" in w]
    assert len(dis) == 1 and "--square 40mm" in dis[0] and "20.0 mm" in dis[0]
    if cam.height_m > 2.5:
        assert any("outside 0.2 to 2.5 m" in w and "--square" in w for w in warnings)


def test_without_a_sheet_the_default_square_is_used_and_said():
    shot, _ = _shot(None, 0.04, 4)  # the generator's one-square white margin: no standard sheet
    info = {}
    cam, board, warnings = calibrate_stage(shot.image, RunOptions(), scale_info=info)
    assert info["source"] == "default" and board.square_m == 0.02
    assert any("the squares are taken as the default 20mm" in w for w in warnings)
    assert cam.height_m == pytest.approx(shot.camera.height_m / 2, rel=0.02)


def test_height_warning_names_square():
    assert height_warning(1.5, "sheet") is None and height_warning(0.2, "option") is None
    w = height_warning(0.12, "default")
    assert "0.12 m above the floor, outside 0.2 to 2.5 m" in w and "default square" in w and "--square" in w
    assert "--square as given" in height_warning(3.1, "option")


def test_printed_margins_are_those_of_arlayout_board():
    assert printed_margins_sq(9, 6)("a4", 0.03) is None  # arlayout board refuses it
    m = printed_margins_sq(9, 6)("letter", 0.02)
    assert m[0] == pytest.approx(m[1]) and m[2] > m[3]  # centred across; the text strip below


def test_board_scale_with_square_and_no_sheet_says_nothing():
    img = np.full((480, 640, 3), 128, np.uint8)
    j, i = np.mgrid[0:6, 0:9]
    corners = np.c_[200 + 20 * i.ravel(), 150 + 20 * j.ravel()].astype(float)
    square_m, info, warnings = board_scale(img, corners, 9, 6, "25mm")
    assert (square_m, info["source"], info["sheet"], warnings) == (0.025, "option", None, [])


@pytest.mark.skipif(not (BIRDSEYE / "IMG_0214.jpg").is_file(), reason="shared data absent (learning-opencv3/birdseye)")
def test_the_birdseye_photos_lie_on_letter_sheets_of_one_square():
    """IMG_0214 and IMG_0217 (12x12 inner corners, true square unknown): both sheets are US Letter, the squares agree."""
    from pipeline.imageio import read_photo

    found = {}
    for name in ("IMG_0214.jpg", "IMG_0217.jpg"):
        photo = read_photo(BIRDSEYE / name)
        info = {}
        cam, board, warnings = calibrate_stage(photo.rgb, RunOptions(board="12x12", camera_file=str(BIRDSEYE / "intrinsics.xml")),
                                               scale_info=info)
        assert info["source"] == "sheet" and info["sheet"]["paper"] == "letter", info
        assert info["sheet"]["size_error"] < 0.003  # the sheet's two sides give one square to 0.3 %
        assert 0.2 <= cam.height_m <= 2.5
        found[name] = (board.square_m, cam.height_m)
    (s1, h1), (s2, h2) = found.values()
    assert abs(s1 / s2 - 1) < 0.01, found  # one printed board in both photos
    assert 0.0145 < s1 < 0.0155  # measured: 14.93 and 15.01 mm; 13 squares fill a Letter sheet's 216 mm width
