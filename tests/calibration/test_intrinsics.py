import math

import cv2
import numpy as np
import pytest

from calib_synth import DATA, look_at, need, project, render_board
from calibration import (
    BoardSpec,
    Camera,
    CameraFileError,
    CameraIntrinsics,
    IntrinsicsUnreliable,
    adapt_intrinsics,
    detect_corners,
    focal_from_board,
    load_camera_file,
    read_camera_file,
    write_camera_file,
)

BOOK = DATA / "learning-opencv3" / "birdseye" / "intrinsics.xml"


def test_book_intrinsics_rotated_to_portrait():
    intr = load_camera_file(need(BOOK))
    assert intr.size_wh == (1600, 1200)
    assert intr.K[0, 0] == pytest.approx(1747.3845, abs=1e-3)
    cw, ccw = adapt_intrinsics(intr, (1200, 1600))
    for c in (cw, ccw):
        assert c.size_wh == (1200, 1600)
        assert c.K[0, 0] == pytest.approx(intr.K[1, 1]) and c.K[1, 1] == pytest.approx(intr.K[0, 0])
        assert any("rotated 90 degrees" in n for n in c.notes)
    assert cw.K[0, 2] == pytest.approx(1199 - 600) and cw.K[1, 2] == pytest.approx(800)
    assert ccw.K[0, 2] == pytest.approx(600) and ccw.K[1, 2] == pytest.approx(1599 - 800)
    assert read_camera_file(BOOK, (1200, 1600), rotation="counter-clockwise").source.endswith("rot90ccw")


@pytest.mark.parametrize("clockwise", [True, False])
def test_rotated_intrinsics_project_like_the_rotated_image(clockwise):
    W, H = 1600, 1200
    K = np.array([[1500.0, 0, 830], [0, 1510.0, 570], [0, 0, 1]])
    D = np.array([0.08, -0.2, 0.003, -0.002, 0.05])
    intr = CameraIntrinsics(Camera(K, D, (W, H), None, "test"))
    cands = adapt_intrinsics(intr, (H, W))
    rot = cands[0] if clockwise else cands[1]
    pts = np.random.default_rng(0).uniform([-0.5, -0.4, 1.5], [0.5, 0.4, 3.0], (50, 3))
    uv, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), K, D)
    uv = uv.reshape(-1, 2)
    # the same points seen by the camera rolled with the image
    if clockwise:
        expected = np.stack([(H - 1) - uv[:, 1], uv[:, 0]], 1)
        R = np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]])
    else:
        expected = np.stack([uv[:, 1], (W - 1) - uv[:, 0]], 1)
        R = np.array([[0, 1, 0], [-1, 0, 0], [0, 0, 1.0]])
    uv2, _ = cv2.projectPoints(pts @ R.T, np.zeros(3), np.zeros(3), rot.K, rot.dist_coeffs)
    np.testing.assert_allclose(uv2.reshape(-1, 2), expected, atol=1e-6)


def test_opencv_stereo_file_without_size():
    f = need(DATA / "opencv-calib" / "intrinsics.yml")
    (c,) = adapt_intrinsics(load_camera_file(f), (640, 480))
    assert c.K[0, 0] == pytest.approx(534.803, abs=1e-3)
    assert any("no image size" in n for n in c.notes)
    with pytest.raises(CameraFileError, match="principal point .* is outside the 320x240 photo"):
        adapt_intrinsics(load_camera_file(f), (320, 240))


def test_camera_file_extra_fields(tmp_path):
    K = np.array([[1000.0, 0, 639.5], [0, 1000.0, 479.5], [0, 0, 1]])
    intr = CameraIntrinsics(Camera(K, np.zeros(5), (1280, 960), None, "test"))
    extra = {"rms": 0.25, "flags": 3, "camera": "phone", "names": ["a.jpg", "b.jpg"], "std_dev": {"fx": 1.5},
             "per_view_rms": np.array([[0.2], [0.3]])}
    p = write_camera_file(tmp_path / "cam.yaml", intr, extra=extra)
    assert p == str(tmp_path / "cam.yaml") and sorted(x.name for x in tmp_path.iterdir()) == ["cam.yaml"]
    fs = cv2.FileStorage(p, cv2.FILE_STORAGE_READ)
    assert fs.getNode("rms").real() == 0.25 and int(fs.getNode("flags").real()) == 3
    assert fs.getNode("camera").string() == "phone" and fs.getNode("names").at(1).string() == "b.jpg"
    assert fs.getNode("std_dev").getNode("fx").real() == 1.5
    np.testing.assert_array_equal(fs.getNode("per_view_rms").mat(), [[0.2], [0.3]])
    fs.release()
    np.testing.assert_allclose(load_camera_file(p).K, K)
    with pytest.raises(TypeError, match="camera file field `bad` must be a number, str, ndarray, list of str or dict, got set"):
        write_camera_file(tmp_path / "bad.yaml", intr, extra={"bad": {1}})
    assert sorted(x.name for x in tmp_path.iterdir()) == ["cam.yaml"]  # no half-written file left behind


@pytest.mark.parametrize("ext", ["yml", "xml"])
def test_write_read_round_trip_and_scaling(tmp_path, ext):
    K = np.array([[1000.0, 0, 639.5], [0, 1000.0, 479.5], [0, 0, 1]])
    intr = CameraIntrinsics(Camera(K, [0.1, -0.05, 0, 0, 0], (1280, 960), None, "test"))
    p = tmp_path / f"cam.{ext}"
    write_camera_file(p, intr)
    back = load_camera_file(p)
    np.testing.assert_allclose(back.K, K)
    assert back.size_wh == (1280, 960)
    half = read_camera_file(p, (640, 480))
    np.testing.assert_allclose(half.K, [[500, 0, 319.5], [0, 500, 239.5], [0, 0, 1]])
    assert any("scaled K by 0.5" in n for n in half.notes)
    with pytest.raises(CameraFileError, match=r"for 1280x960 images but the photo is 1000x1000 \(another aspect ratio\)"):
        read_camera_file(p, (1000, 1000))


def test_unparsable_camera_file(tmp_path):
    p = tmp_path / "cam.yml"
    p.write_text("this is: [not, { an opencv file\n")
    with pytest.raises(CameraFileError, match="cam.yml"):
        load_camera_file(p)


def test_missing_camera_file(tmp_path):
    with pytest.raises(CameraFileError, match="does not exist"):
        load_camera_file(tmp_path / "nope.yml")


def test_camera_file_without_matrix(tmp_path):
    p = tmp_path / "cam.yml"
    fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", 640)
    fs.release()
    with pytest.raises(CameraFileError, match="has no 3x3 camera matrix"):
        load_camera_file(p)


def test_camera_file_bad_matrix(tmp_path):
    p = tmp_path / "cam.yml"
    fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_WRITE)
    fs.write("camera_matrix", -np.eye(3))
    fs.release()
    with pytest.raises(CameraFileError, match="is not a valid intrinsic matrix"):
        load_camera_file(p)


def test_camera_file_bad_distortion(tmp_path):
    p = tmp_path / "cam.yml"
    fs = cv2.FileStorage(str(p), cv2.FILE_STORAGE_WRITE)
    fs.write("camera_matrix", np.eye(3))
    fs.write("distortion_coefficients", np.zeros((1, 3)))
    fs.release()
    with pytest.raises(CameraFileError, match="must hold 4, 5, 8, 12 or 14"):
        load_camera_file(p)


def test_read_camera_file_rotation_argument():
    with pytest.raises(ValueError, match="`rotation` must be"):
        read_camera_file(need(BOOK), (1200, 1600), rotation="left")


@pytest.mark.parametrize(
    "f_px, center, seed",
    [(1100.0, (0.4, -0.8, 0.7), 0), (900.0, (-0.5, -0.9, 0.6), 1), (1400.0, (0.2, -1.1, 1.0), 2)],
)
def test_focal_from_synthetic_views(f_px, center, seed):
    size = (1280, 960)
    K = np.array([[f_px, 0, 639.5], [0, f_px, 479.5], [0, 0, 1]])
    spec = BoardSpec(9, 6, 0.03)
    tgt = np.array([0.12, 0.075, 0])
    T = look_at(tgt + center, tgt)
    img = render_board(9, 6, 0.03, K, T, size, seed=seed)
    det = detect_corners(img, spec)
    f, std = focal_from_board(det.corners_px, spec, size)
    assert abs(f - f_px) / f_px < 0.015
    assert 0 < std < 0.05 * f


def test_fronto_parallel_board_is_unreliable():
    size = (1280, 960)
    K = np.array([[1000.0, 0, 639.5], [0, 1000.0, 479.5], [0, 0, 1]])
    spec = BoardSpec(9, 6, 0.03)
    tgt = np.array([0.12, 0.075, 0])
    T = look_at(tgt + [0.03, -0.05, 0.6], tgt)  # about 5 degrees from straight down
    det_corners = project(K, T, spec.object_points())
    with pytest.raises(IntrinsicsUnreliable, match=r"tilted only \d+\.\d degrees .*arlayout calibrate"):
        focal_from_board(det_corners, spec, size)


def test_noisy_weak_view_is_unreliable():
    size = (1280, 960)
    K = np.array([[1000.0, 0, 639.5], [0, 1000.0, 479.5], [0, 0, 1]])
    spec = BoardSpec(4, 3, 0.03)
    tgt = np.array([0.045, 0.03, 0])
    T = look_at(tgt + [0.05, -0.6, 1.5], tgt)  # small, distant board, ~22 degrees tilt, 1 px noise
    c = project(K, T, spec.object_points()) + np.random.default_rng(3).normal(0, 1.0, (12, 2))
    with pytest.raises(IntrinsicsUnreliable, match=r"too uncertain \(\+-\d+ px, limit 10 %\).*arlayout calibrate"):
        focal_from_board(c, spec, size)


def test_birdseye_single_view_focal_near_book_value():
    spec = BoardSpec(12, 12, 0.02)
    for n, tol in (("IMG_0214.jpg", 0.03), ("IMG_0217.jpg", 0.04)):
        img = cv2.imread(str(need(DATA / "learning-opencv3" / "birdseye" / n)), 0)
        det = detect_corners(img, spec)
        f, std = focal_from_board(det.corners_px, spec, (1200, 1600))
        assert abs(f - 1750.0) / 1750.0 < tol, (n, f)
        assert math.isfinite(std) and std > 0


def test_empty_camera_file(tmp_path):
    p = tmp_path / "cam.xml"
    p.write_text("")
    with pytest.raises(CameraFileError, match="cam.xml"):
        load_camera_file(p)


def test_thin_prism_terms_cannot_be_rotated():
    d = np.zeros(12)
    d[8] = 0.01
    K = np.array([[1000.0, 0, 800], [0, 1000, 600], [0, 0, 1]])
    intr = CameraIntrinsics(Camera(K, d, (1600, 1200), None, "camera_file:c.yml"))
    with pytest.raises(CameraFileError, match="cannot rotate thin-prism/tilt distortion terms"):
        adapt_intrinsics(intr, (1200, 1600))


def test_focal_from_exif_35mm_uses_the_full_frame_diagonal():
    from calibration import focal_from_exif

    f, std, how = focal_from_exif((4032, 3024), focal_35mm=26)
    assert f == pytest.approx(26 * 5040 / math.hypot(36, 24))
    assert std == pytest.approx(0.03 * f)
    assert "35 mm equivalent" in how
    # the diagonal does not rotate: portrait gives the same
    assert focal_from_exif((3024, 4032), focal_35mm=26)[0] == pytest.approx(f)
    # the 35 mm equivalent wins over the lens focal length
    assert focal_from_exif((4032, 3024), focal_35mm=26, focal_mm=4.25, sensor_width_mm=5.6)[0] == pytest.approx(f)


def test_focal_from_exif_lens_focal_and_sensor_width():
    from calibration import focal_from_exif

    f, std, how = focal_from_exif((3024, 4032), focal_mm=4.25, sensor_width_mm=5.6)
    assert f == pytest.approx(4.25 * 4032 / 5.6)
    assert std == pytest.approx(0.02 * f)
    assert focal_from_exif((4032, 3024), focal_mm=4.25) is None
    assert focal_from_exif((4032, 3024)) is None


def test_focal_from_exif_bad_values():
    from calibration import focal_from_exif

    with pytest.raises(ValueError, match=r"`focal_mm` must be a positive number of millimetres"):
        focal_from_exif((640, 480), focal_mm=-4.0, sensor_width_mm=5.0)
    with pytest.raises(ValueError, match=r"`sensor_width_mm` must be a positive number"):
        focal_from_exif((640, 480), focal_mm=4.0, sensor_width_mm=float("nan"))
    with pytest.raises(ValueError, match=r"`focal_35mm` = 3 mm is not a 35 mm equivalent focal length of a camera"):
        focal_from_exif((640, 480), focal_35mm=3)


def _bent_board(k1, noise_px, seed, f_px=1750.0, size=(1200, 1600)):
    """Corners of a 12x12 board in the lower half of a portrait frame, through a lens with radial k1."""
    w, h = size
    K = np.array([[f_px, 0, (w - 1) / 2], [0, f_px, (h - 1) / 2], [0, 0, 1.0]])
    spec = BoardSpec(12, 12, 0.02)
    tgt = np.array([0.11, 0.11, 0])
    T = look_at(tgt + [0.0, -0.35, 0.42], tgt + [0.0, 0.12, 0.0])
    obj = spec.object_points()
    rvec = cv2.Rodrigues(T[:3, :3])[0]
    c, _ = cv2.projectPoints(obj, rvec, T[:3, 3], K, np.array([k1, 0, 0, 0, 0.0]))
    c = c.reshape(-1, 2) + np.random.default_rng(seed).normal(0, noise_px, (len(obj), 2))
    return c, spec, size, f_px


def test_board_intrinsics_fits_k1_when_the_rows_bend():
    from calibration import board_intrinsics

    for seed in range(3):
        c, spec, size, f_true = _bent_board(-0.08, 0.1, seed)
        f0, _ = focal_from_board(c, spec, size)
        f, std, dist, note = board_intrinsics(c, spec, size)
        assert note is not None and "rows bend" in note
        assert abs(f / f_true - 1) < 0.01 < abs(f0 / f_true - 1)  # the bend biases the first estimate
        assert dist[0] == pytest.approx(-0.08, abs=0.02) and np.all(dist[1:] == 0)
        assert abs(f - f_true) < 3 * std and std >= 0.5 * abs(f - f0)


def test_board_intrinsics_keeps_the_plain_estimate_for_a_straight_lens():
    from calibration import board_intrinsics

    for seed in range(5):
        c, spec, size, _ = _bent_board(0.0, 0.1, seed)
        f0, s0 = focal_from_board(c, spec, size)
        assert board_intrinsics(c, spec, size) == (f0, s0, pytest.approx(np.zeros(5)), None)


def _bent_sheet(bend_m, axis, noise_px, seed, f_px=1750.0, size=(1200, 1600)):
    """Corners of the 12x12 board of :func:`_bent_board` through a pinhole lens, its sheet bent by ``bend_m``.

    The sheet (board with a one-square margin) is bent as ``models.synthroom`` bends it, about an axis
    along y (``axis`` 0: the rows bend) or along x (``axis`` 1: the columns bend).
    """
    from models.synthroom import bent_sheet_xz

    w, h = size
    K = np.array([[f_px, 0, (w - 1) / 2], [0, f_px, (h - 1) / 2], [0, 0, 1.0]])
    spec = BoardSpec(12, 12, 0.02)
    tgt = np.array([0.11, 0.11, 0])
    T = look_at(tgt + [0.0, -0.35, 0.42], tgt + [0.0, 0.12, 0.0])
    obj = spec.object_points().copy()
    s = spec.square_m
    lo, hi = -2 * s, (spec.cols - 1 + 2) * s
    obj[:, axis], obj[:, 2] = bent_sheet_xz(obj[:, axis], lo, hi, bend_m)
    c, _ = cv2.projectPoints(obj, cv2.Rodrigues(T[:3, :3])[0], T[:3, 3], K, np.zeros(5))
    c = c.reshape(-1, 2) + np.random.default_rng(seed).normal(0, noise_px, (len(obj), 2))
    return c, spec, size, f_px


@pytest.mark.parametrize("bend_m, axis", [(0.003, 0), (-0.003, 0), (0.003, 1), (-0.004, 1)])
def test_a_sheet_that_is_not_flat_does_not_pass_for_lens_distortion(bend_m, axis):
    # a sheet bowed or curled by 3 mm: the F test alone took the rows' bend for k1 (F 120 to 140) and moved f
    # by 3.5 %; the bend of the sheet explains it (k1 adds F under 10 to it), and f fitted with it is within 0.5 %
    from calibration import board_intrinsics

    for seed in range(2):
        c, spec, size, f_true = _bent_sheet(bend_m, axis, 0.1, seed)
        f, std, dist, note = board_intrinsics(c, spec, size)
        assert np.all(dist == 0)
        assert note is not None and "the sheet is not flat" in note
        # the inner corners span 11 of the sheet's 15 squares: they rise by (11 / 15)^2 of its bend
        assert f"{1000 * abs(bend_m) * (11 / 15) ** 2:.1f} mm high" in note
        assert abs(f / f_true - 1) < 0.005 and abs(f - f_true) < 3 * std


def test_lens_distortion_on_a_sheet_that_is_not_flat_is_still_found():
    from calibration import board_intrinsics

    c, spec, size, f_true = _bent_board(-0.08, 0.1, 0)
    f, std, dist, note = board_intrinsics(c, spec, size)
    assert note is not None and "rows bend" in note and dist[0] == pytest.approx(-0.08, abs=0.02)
    assert abs(f / f_true - 1) < 0.01


def test_radial_never_keeps_the_lens_distortion_free():
    from calibration import board_intrinsics

    c, spec, size, f_true = _bent_board(-0.08, 0.1, 0)
    f0, s0 = focal_from_board(c, spec, size)
    f, std, dist, note = board_intrinsics(c, spec, size, radial="never")
    assert np.all(dist == 0) and (note is None or "rows bend" not in note)
    with pytest.raises(ValueError, match="`radial` must be 'auto' or 'never', got 'always'"):
        board_intrinsics(c, spec, size, radial="always")


def test_principal_point_uncertainty_grows_with_the_boards_offset_in_the_frame():
    from calibration.intrinsics import PRINCIPAL_POINT_REL_STD, principal_point_focal_std

    w, h = 1600, 1200
    K = np.array([[1500.0, 0, (w - 1) / 2], [0, 1500.0, (h - 1) / 2], [0, 0, 1]])
    spec = BoardSpec(9, 6, 0.03)
    tgt = np.array([0.12, 0.075, 0])
    stds = []
    for side_m in (0.0, 0.45):  # camera straight behind the board, then off to one side looking past it
        T = look_at(tgt + [side_m, -0.8, 0.75], tgt + [side_m, 0.0, 0.0])
        c = project(K, T, spec.object_points())
        stds.append(principal_point_focal_std(c, spec, (w, h)))
    assert 0 < stds[0] < stds[1]
    # the shift of f for a principal point moved by PRINCIPAL_POINT_REL_STD, measured directly
    from calibration.intrinsics import _grid_focal

    moved = _grid_focal(c, 9, 6, 0.03, (w - 1) / 2 + PRINCIPAL_POINT_REL_STD * w, (h - 1) / 2, math.hypot(w, h))[0]
    assert stds[1] >= abs(moved - _grid_focal(c, 9, 6, 0.03, (w - 1) / 2, (h - 1) / 2, math.hypot(w, h))[0])
