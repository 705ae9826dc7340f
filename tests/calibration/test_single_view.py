import math

import cv2
import numpy as np
import pytest

from calib_synth import DATA, look_at, need, render_board
from calibration import BoardSpec, Camera, CameraIntrinsics, calibrate_single_view

BIRDSEYE = DATA / "learning-opencv3" / "birdseye"


@pytest.mark.parametrize("n", ["IMG_0214.jpg", "IMG_0217.jpg"])
def test_birdseye_with_book_camera_file(n):
    img = cv2.imread(str(need(BIRDSEYE / n)))[:, :, ::-1]
    cal = calibrate_single_view(img, BoardSpec(12, 12, 0.02), camera_file=BIRDSEYE / "intrinsics.xml", name=n)
    assert cal.camera.intrinsics_source == "camera_file"
    assert cal.camera.size_wh == (1200, 1600)
    assert cal.reprojection_rms_px < 0.9
    assert cal.camera.K[0, 0] == pytest.approx(1752.333, abs=1e-2)  # landscape fy becomes portrait fx
    assert any("rotated 90 degrees" in w for w in cal.warnings)
    assert any("12x12" in w and "one odd and one even" in w for w in cal.warnings)
    R, t = cal.camera.cam_from_floor[:3, :3], cal.camera.cam_from_floor[:3, 3]
    assert (-R.T @ t)[2] > 0  # camera above the floor
    assert cal.camera.focal_std_px is None


#: The book's calibration of the birdseye phone (intrinsics.xml, landscape fy) is the portrait photos' fx.
BOOK_FX_PORTRAIT = 1752.333


@pytest.mark.parametrize("n, model", [("IMG_0214.jpg", "sheet"), ("IMG_0217.jpg", "k1")])
def test_birdseye_from_board_alone_within_1_percent_of_the_book(n, model):
    # flat and distortion-free the estimates are +0.8 % and +4.4 %. IMG_0217's rows bend as a lens bends them
    # (F = 158, and 260 over a bent sheet): f fitted with k1, -0.2 %. IMG_0214's bend as its sheet would
    # (F = 61, only 22 over a bent sheet): k1 there gave -1.2 %; f fitted with the sheet's bend gives -0.6 %
    img = cv2.imread(str(need(BIRDSEYE / n)), 0)
    cal = calibrate_single_view(img, BoardSpec(12, 12, 0.02), name=n)
    assert cal.camera.intrinsics_source == "board"
    assert abs(cal.camera.K[0, 0] / BOOK_FX_PORTRAIT - 1) < 0.01
    assert abs(cal.camera.K[0, 0] - BOOK_FX_PORTRAIT) < 2 * cal.camera.focal_std_px < 0.05 * cal.camera.K[0, 0]
    if model == "k1":
        assert -0.1 < cal.camera.dist_coeffs[0] < -0.05 and np.all(cal.camera.dist_coeffs[1:] == 0)
        assert any("rows bend" in w and "k1 = -0.0" in w and "over a sheet that is not flat" in w for w in cal.warnings)
        assert any("radial distortion k1" in w and "pass --camera" in w for w in cal.warnings)
    else:
        assert np.all(cal.camera.dist_coeffs == 0)
        assert not any("rows bend" in w for w in cal.warnings)
        assert any("the sheet is not flat" in w and "lay the board flat" in w for w in cal.warnings)
        assert any("no lens distortion" in w and "pass --camera" in w for w in cal.warnings)
    assert cal.reprojection_rms_px < 0.5
    # IMG_0217's board lies off-centre: where the principal point lies moves f by 1.9 %, and the warning says so
    vague = [w for w in cal.warnings if "this view of the board cannot pin the focal length down to 1 %" in w]
    assert len(vague) == (n == "IMG_0217.jpg")


@pytest.mark.parametrize(
    "f_px, center, size",
    [(1100.0, (0.45, -0.8, 0.75), (1280, 960)), (1600.0, (-0.3, -1.3, 1.2), (960, 1280))],
)
def test_synthetic_end_to_end(f_px, center, size):
    w, h = size
    K = np.array([[f_px, 0, (w - 1) / 2], [0, f_px, (h - 1) / 2], [0, 0, 1]])
    spec = BoardSpec(9, 6, 0.03)
    tgt = np.array([0.12, 0.075, 0])
    T = look_at(tgt + center, tgt)
    img = np.repeat(render_board(9, 6, 0.03, K, T, size)[:, :, None], 3, axis=2)
    cal = calibrate_single_view(img, spec)
    assert abs(cal.camera.K[0, 0] - f_px) / f_px < 0.015
    n_true, n_est = T[:3, 2], cal.camera.cam_from_floor[:3, 2]
    assert math.degrees(math.acos(np.clip(n_true @ n_est, -1, 1))) < 1.0
    R, t = cal.camera.cam_from_floor[:3, :3], cal.camera.cam_from_floor[:3, 3]
    assert (-R.T @ t)[2] == pytest.approx(center[2], rel=0.01)
    assert cal.corners_px.shape == (54, 2)
    # with the true intrinsics handed in, the same board
    cal2 = calibrate_single_view(img, spec, camera_file=CameraIntrinsics(Camera(K, np.zeros(5), size, None, "truth")))
    assert cal2.camera.intrinsics_source == "camera_file"
    assert (-cal2.camera.cam_from_floor[:3, :3].T @ cal2.camera.cam_from_floor[:3, 3])[2] == pytest.approx(center[2], rel=0.005)


def _oblique(f_px=1100.0, size=(1280, 960)):
    w, h = size
    K = np.array([[f_px, 0, (w - 1) / 2], [0, f_px, (h - 1) / 2], [0, 0, 1]])
    tgt = np.array([0.12, 0.075, 0])
    T = look_at(tgt + np.array([0.45, -0.8, 0.75]), tgt)
    return render_board(9, 6, 0.03, K, T, size), BoardSpec(9, 6, 0.03), f_px


def test_exif_35mm_focal_is_used_and_checked_against_the_board():
    img, spec, f_px = _oblique()
    f35 = round(f_px * math.hypot(36, 24) / math.hypot(1280, 960))
    cal = calibrate_single_view(img, spec, exif_focal_35mm=f35)
    assert cal.camera.intrinsics_source == "exif"
    assert cal.camera.K[0, 0] == pytest.approx(f35 * math.hypot(1280, 960) / math.hypot(36, 24))
    assert cal.camera.focal_std_px == pytest.approx(0.03 * cal.camera.K[0, 0])
    assert any("agrees" in w for w in cal.warnings)


def test_exif_lens_focal_with_sensor_width():
    img, spec, f_px = _oblique()
    cal = calibrate_single_view(img, spec, exif_focal_mm=4.0, sensor_width_mm=4.0 * 1280 / f_px)
    assert cal.camera.intrinsics_source == "exif"
    assert cal.camera.K[0, 0] == pytest.approx(f_px)
    assert cal.camera.focal_std_px == pytest.approx(0.02 * f_px)


def test_implausible_exif_is_ignored_with_a_warning():
    img, spec, f_px = _oblique()
    cal = calibrate_single_view(img, spec, exif_focal_35mm=3000)
    assert cal.camera.intrinsics_source == "board"
    assert any(w.startswith("EXIF focal length ignored") and "not a 35 mm equivalent" in w for w in cal.warnings)


def test_exif_disagreeing_within_the_uncertainties_is_kept_with_a_warning():
    # EXIF 8.7 % off: past the 8 % that warns, but within 3 combined sigma (EXIF's own 3 % dominates: the
    # board's pixels give f to about 0.4 %), so EXIF is kept
    w, h = 1280, 960
    f_px = 900.0
    K = np.array([[f_px, 0, (w - 1) / 2], [0, f_px, (h - 1) / 2], [0, 0, 1]])
    tgt = np.array([0.12, 0.075, 0])
    T = look_at(tgt + np.array([0.3, -1.7, 1.1]), tgt)
    img = render_board(9, 6, 0.03, K, T, (w, h))
    spec = BoardSpec(9, 6, 0.03)
    f35 = 1.087 * f_px * math.hypot(36, 24) / math.hypot(w, h)
    cal = calibrate_single_view(img, spec, exif_focal_35mm=f35)
    b = calibrate_single_view(img, spec)
    f_exif = f35 * math.hypot(w, h) / math.hypot(36, 24)
    assert abs(f_exif - b.camera.K[0, 0]) / math.hypot(b.camera.focal_std_px, 0.03 * f_exif) < 3  # the premise
    assert cal.camera.intrinsics_source == "exif"
    assert any("disagrees by +9 %" in x and "within the uncertainties" in x and "used EXIF" in x for x in cal.warnings)
    # twice the focal length is far outside them: the board's own estimate is used
    cal2 = calibrate_single_view(img, spec, exif_focal_35mm=2 * f35 / 1.087)
    assert cal2.camera.intrinsics_source == "board"
    assert cal2.camera.K[0, 0] == pytest.approx(b.camera.K[0, 0])
    assert any("sigma): used the board's" in x for x in cal2.warnings)


@pytest.mark.parametrize("bend_m", [0.003, -0.003])
def test_rendered_sheet_that_is_not_flat_is_not_taken_for_lens_distortion(bend_m):
    # a room rendered with its printed sheet bowed (its middle 3 mm up) or curled (its ends 3 mm up): flat and
    # distortion-free the focal estimate is 6 to 9 % off; the F test alone fitted k1 to the bend (F about 200)
    # and stayed 9 to 12 % off; the sheet's bend explains the rows, and f fitted with it is within 1 %
    import dataclasses

    from models.synthroom import bent_sheet_xz, random_camera, random_room_spec, render_room

    rng = np.random.default_rng(0)
    spec = random_room_spec(rng)
    cam = random_camera(rng, (1600, 1200), room=spec, min_square_px=12)
    photo = render_room(dataclasses.replace(spec, board_bend_m=bend_m), cam)
    cols, rows, sq = spec.board
    board = BoardSpec(cols, rows, sq)
    cal = calibrate_single_view(photo.image, board)
    # the generator put the corners where the bent sheet has them
    obj = board.object_points().copy()
    lo, hi = -(1 + spec.board_margin_squares) * sq, (cols - 1) * sq + (1 + spec.board_margin_squares) * sq
    obj[:, 0], z = bent_sheet_xz(obj[:, 0], lo, hi, bend_m)
    from models.synthroom import BENT_SHEET_LIFT_M

    obj[:, 2] = z + BENT_SHEET_LIFT_M
    assert np.abs(cal.corners_px - cam.project(obj)).max() < 0.3
    f_true = cam.K[0, 0]
    assert np.all(cal.camera.dist_coeffs == 0) and not any("rows bend" in w for w in cal.warnings)
    assert any("the sheet is not flat" in w for w in cal.warnings)
    assert abs(cal.camera.K[0, 0] / f_true - 1) < 0.01
    assert abs(cal.camera.K[0, 0] - f_true) < 2 * cal.camera.focal_std_px
