import time

import cv2
import numpy as np
import pytest

from calib_synth import DATA, look_at, need, project, render_board
from calibration import (
    BoardCutOff,
    BoardSpec,
    CheckerboardNotFound,
    MultipleBoards,
    NoWhiteBorder,
    WrongBoardSize,
    detect_corners,
    homography_residual_px,
    solve_floor_pose,
)

K_SYN = np.array([[1100.0, 0, 639.5], [0, 1100.0, 479.5], [0, 0, 1]])
SIZE = (1280, 960)
# opencv-calib reference intrinsics (data README)
K_LEFT = np.array([[535.916, 0, 342.283], [0, 535.916, 235.571], [0, 0, 1]])
D_LEFT = np.array([-0.2664, -0.0386, 0.00178, -0.00028, 0.2384])


def _rotate_uv(uv, k, size_wh):
    """Pixel coordinates after np.rot90(img, -k) (k quarter turns clockwise)."""
    w, h = size_wh
    u, v = uv[:, 0].copy(), uv[:, 1].copy()
    for _ in range(k):
        u, v = (h - 1) - v, u
        w, h = h, w
    return np.stack([u, v], 1)


def _synthetic(cols, rows, center=(0.35, -0.75, 0.7), seed=0):
    spec = BoardSpec(cols, rows, 0.03)
    target = [0.5 * (cols - 1) * 0.03, 0.5 * (rows - 1) * 0.03, 0]
    T = look_at(np.add(center, [target[0], target[1], 0]), target)
    img = render_board(cols, rows, 0.03, K_SYN, T, SIZE, seed=seed)
    return spec, T, img, project(K_SYN, T, spec.object_points())


@pytest.mark.parametrize("k", [0, 1, 2, 3])
@pytest.mark.parametrize("cols, rows", [(9, 6), (6, 9), (7, 4)])
def test_odd_even_board_origin_is_rotation_invariant(cols, rows, k):
    spec, T, img, truth = _synthetic(cols, rows)
    img_r = np.ascontiguousarray(np.rot90(img, -k))
    truth_r = _rotate_uv(truth, k, SIZE)
    det = detect_corners(img_r, spec)
    assert det.origin_rule == "colour"
    # the texture's corner 0 has a black outer square: the same physical corner in every rotation
    np.testing.assert_allclose(det.corners_px, truth_r, atol=0.3)
    assert det.homography_residual_px < 0.2
    assert det.detector in ("sb", "classic")


@pytest.mark.parametrize("k", [0, 1, 2, 3])
@pytest.mark.parametrize("cols, rows", [(8, 6), (7, 7)])
def test_ambiguous_board_origin_nearest_bottom(cols, rows, k):
    spec, T, img, truth = _synthetic(cols, rows, center=(0.5, -0.6, 0.7))
    img_r = np.ascontiguousarray(np.rot90(img, -k))
    det = detect_corners(img_r, spec)
    c = det.corners_px
    grid = c.reshape(rows, cols, 2)
    # handedness: z towards the camera <=> negative signed area in (u, v)
    q = np.array([grid[0, 0], grid[0, -1], grid[-1, -1], grid[-1, 0]])
    area = 0.5 * np.sum(q[:, 0] * np.roll(q[:, 1], -1) - np.roll(q[:, 0], -1) * q[:, 1])
    assert area < 0
    # corner 0 is the lowest candidate in the image (largest v)
    cands = [grid[0, 0], grid[-1, -1]] if cols != rows else [grid[0, 0], grid[0, -1], grid[-1, -1], grid[-1, 0]]
    if cols == rows:
        assert det.origin_rule == "colour+bottom"
        cands = [grid[0, 0], grid[-1, -1]]  # the two with a black outer square
    else:
        assert det.origin_rule == "bottom"
        assert any("one odd and one even" in w for w in det.warnings)
    assert c[0, 1] >= max(p[1] for p in cands) - 1e-9
    # the corner set is the true one
    d = np.linalg.norm(c[:, None] - _rotate_uv(truth, k, SIZE)[None], axis=2)
    assert np.all(d.min(axis=1) < 0.3)


def test_homography_residual_of_exact_grid_is_zero_and_grows_with_noise():
    spec, T, img, truth = _synthetic(9, 6)
    g = spec.grid_points()
    assert homography_residual_px(truth, g) < 1e-3
    noisy = truth + np.random.default_rng(1).normal(0, 0.5, truth.shape)
    assert 0.3 < homography_residual_px(noisy, g) < 0.7


def _left_images():
    files = sorted((DATA / "opencv-calib").glob("left[0-9][0-9].jpg"))
    if len(files) != 13:
        pytest.skip("opencv-calib left01..left14 are absent (see ../shared/data/README.md)")
    return files


def test_opencv_left_views_all_detected_with_camera_above_board():
    spec = BoardSpec(9, 6, 0.025)
    detectors = {}
    for f in _left_images():
        img = cv2.imread(str(f), cv2.IMREAD_GRAYSCALE)
        det = detect_corners(img, spec, name=f.name)
        detectors[f.name] = det.detector
        pose = solve_floor_pose(det.corners_px, spec, K_LEFT, D_LEFT)
        assert pose.height_m > 0, f.name
        assert pose.rms_px < 1.0, f.name
        assert det.origin_rule == "colour", f.name
        # independent check of the colour rule: the outer square beyond corner 0 is dark
        rvec = cv2.Rodrigues(pose.cam_from_floor[:3, :3])[0]
        beyond = np.array([[-0.25 * spec.square_m, -0.25 * spec.square_m, 0.0]])
        uv, _ = cv2.projectPoints(beyond, rvec, pose.cam_from_floor[:3, 3], K_LEFT, D_LEFT)
        u, v = np.round(uv.ravel()).astype(int)
        assert img[v - 1 : v + 2, u - 1 : u + 2].mean() < 100, f.name
    assert len(detectors) == 13


def test_birdseye_photos_detected():
    spec = BoardSpec(12, 12, 0.02)
    for n in ("IMG_0214.jpg", "IMG_0217.jpg"):
        img = cv2.imread(str(need(DATA / "learning-opencv3" / "birdseye" / n)))[:, :, ::-1]
        det = detect_corners(img, spec, name=n)
        assert det.corners_px.shape == (144, 2)
        assert det.size_wh == (1200, 1600)
        assert det.homography_residual_px < 1.0
        assert det.origin_rule == "bottom"


def test_no_board_in_blank_image():
    img = np.full((480, 640), 128, np.uint8)
    with pytest.raises(CheckerboardNotFound, match=r"found 0 of 9x6 inner corners in blank\.png; is the whole board in view"):
        detect_corners(img, BoardSpec(9, 6, 0.025), name="blank.png")


def test_no_board_in_real_photo():
    f = need(DATA / "no-floor" / "nyuv2" / "image.png")
    with pytest.raises(CheckerboardNotFound, match="found 0 of 9x6 inner corners in image.png"):
        detect_corners(cv2.imread(str(f)), BoardSpec(9, 6, 0.025), name=f.name)


def test_wrong_size_suggests_the_found_one():
    f = _left_images()[0]
    with pytest.raises(WrongBoardSize, match=r"no 9x7 board in left01\.jpg, but a 9x6 board was found: pass --board 9x6") as e:
        detect_corners(cv2.imread(str(f), 0), BoardSpec(9, 7, 0.025), name=f.name)
    assert e.value.found_size == (9, 6)


def test_smaller_size_on_a_larger_board_suggests_the_larger():
    f = need(DATA / "learning-opencv3" / "birdseye" / "IMG_0214.jpg")
    with pytest.raises(WrongBoardSize, match="no 9x6 board in IMG_0214.jpg, but a 12x12 board was found: pass --board 12x12"):
        detect_corners(cv2.imread(str(f), 0), BoardSpec(9, 6, 0.02), name=f.name)


def test_board_cut_off_by_the_image_edge():
    f = _left_images()[0]
    img = cv2.imread(str(f), 0)[:, :400]  # cuts through the board's right half
    with pytest.raises(BoardCutOff, match=r"found \d+ of 9x6 inner corners in left01\.jpg .*running off the image edge"):
        detect_corners(img, BoardSpec(9, 6, 0.025), name=f.name)


def test_corners_touching_the_edge_are_cut_off():
    spec, T, img, truth = _synthetic(9, 6)
    u_max = truth[:, 0].max()
    # crop so the outermost corner column lies 4 px (~0.15 square) inside the image: still detectable
    crop = np.ascontiguousarray(img[:, : int(u_max) + 5])
    with pytest.raises(BoardCutOff, match="corners reach the image edge"):
        detect_corners(crop, spec, name="crop.png")


def test_bad_image_shape():
    with pytest.raises(ValueError, match="`image` must have shape"):
        detect_corners(np.zeros((10, 10, 2), np.uint8), BoardSpec(9, 6, 0.025))


@pytest.mark.parametrize("which", [("classic",), ("sb",)])
def test_each_detector_alone_finds_the_opencv_left_views(which):
    spec = BoardSpec(9, 6, 0.025)
    ok = []
    for f in _left_images():
        det = detect_corners(cv2.imread(str(f), 0), spec, detectors=which, name=f.name)
        assert det.detector == which[0]
        ok.append(f.name)
    assert len(ok) == 13


def test_bad_detectors_argument():
    with pytest.raises(ValueError, match="`detectors` must be a non-empty tuple"):
        detect_corners(np.zeros((64, 64), np.uint8), BoardSpec(9, 6, 0.025), detectors=("hough",))


def test_small_checker_patch_is_not_a_board():
    img = np.full((480, 640), 200, np.uint8)
    for i in range(4):
        for j in range(4):
            if (i + j) % 2 == 0:
                img[200 + 25 * j : 225 + 25 * j, 280 + 25 * i : 305 + 25 * i] = 30
    with pytest.raises(CheckerboardNotFound, match=r"found 0 of 9x6 inner corners in patch\.png \(only a 3x3 patch"):
        detect_corners(img, BoardSpec(9, 6, 0.025), name="patch.png")


def test_dark_photo_still_detected():
    spec, T, img, truth = _synthetic(9, 6)
    dark = (img.astype(np.float64) * 0.12 + 0.5).astype(np.uint8)  # board black 4, white 27 grey levels
    det = detect_corners(dark, spec)
    np.testing.assert_allclose(det.corners_px, truth, atol=0.5)


def test_bad_image_dtype():
    with pytest.raises(ValueError, match="`image` must have dtype"):
        detect_corners(np.zeros((64, 64), np.int32), BoardSpec(9, 6, 0.025))


def test_board_without_white_border_on_a_dark_floor():
    spec = BoardSpec(9, 6, 0.03)
    tgt = np.array([0.12, 0.075, 0])
    T = look_at(tgt + np.array([0.2, -1.5, 0.8]), tgt)
    # outer squares and floor as dark as the black squares: no margin to find the edge by
    img = render_board(9, 6, 0.03, K_SYN, T, SIZE, margin=30, floor=30)
    with pytest.raises(NoWhiteBorder, match=r"the 9x6 board in dark\.png has no white border: its outer squares touch a dark floor"):
        detect_corners(img, spec, name="dark.png")
    # the same board with its white margin is found
    ok = detect_corners(render_board(9, 6, 0.03, K_SYN, T, SIZE, floor=30), spec)
    assert ok.corners_px.shape == (54, 2)


def test_two_boards_in_view():
    spec = BoardSpec(9, 6, 0.03)
    T = look_at([0.6, -1.2, 0.9], [0.3, 0.1, 0])
    one = render_board(9, 6, 0.03, K_SYN, T, SIZE)
    two = render_board(9, 6, 0.03, K_SYN, T, SIZE, origin_m=(0.45, 0.0), background=one)
    with pytest.raises(MultipleBoards, match=r"found two 9x6 boards in two\.png, centred near \(\d+, \d+\) and \(\d+, \d+\) px") as e:
        detect_corners(two, spec, name="two.png")
    c = np.array(e.value.centres_px)
    truth = [project(K_SYN, T, spec.object_points() + [ox, 0, 0]).mean(axis=0) for ox in (0.0, 0.45)]
    # the two centres are the two boards', in either order
    d = np.linalg.norm(c[:, None] - np.array(truth)[None], axis=2)
    assert min(d[0, 0] + d[1, 1], d[0, 1] + d[1, 0]) < 2.0
    # either board alone is found
    assert detect_corners(one, spec).corners_px.shape == (54, 2)


K_VGA = np.array([[550.0, 0, 319.5], [0, 550.0, 239.5], [0, 0, 1]])


def test_two_boards_of_small_squares_in_view():
    # squares of about 9 px: cv2.checkChessboard misses the second board at this size unless enlarged
    spec = BoardSpec(9, 6, 0.03)
    T = look_at([0.5, -1.5, 0.9], [0.45, 0.1, 0])
    one = render_board(9, 6, 0.03, K_VGA, T, (640, 480))
    two = render_board(9, 6, 0.03, K_VGA, T, (640, 480), origin_m=(0.45, 0.0), background=one)
    with pytest.raises(MultipleBoards, match=r"found two 9x6 boards in two\.png, centred near \(\d+, \d+\) and \(\d+, \d+\) px") as e:
        detect_corners(two, spec, name="two.png")
    truth = [project(K_VGA, T, spec.object_points() + [ox, 0, 0]).mean(axis=0) for ox in (0.0, 0.45)]
    d = np.linalg.norm(np.array(e.value.centres_px)[:, None] - np.array(truth)[None], axis=2)
    assert min(d[0, 0] + d[1, 1], d[0, 1] + d[1, 0]) < 2.0
    assert detect_corners(one, spec).corners_px.shape == (54, 2)


def test_second_board_search_on_an_enlarged_copy_looks_only_where_the_gate_says_yes(monkeypatch):
    # an enlarged 2560x1920 search copy with one board of 30-40 px squares in its top-right corner: the detectors
    # run on the windows (1280x1120 here) that pass cv2.checkChessboard, never on the whole copy, and find that board
    import calibration.diagnosis as det

    spec = BoardSpec(9, 6, 0.03)
    K2 = np.array([[2200.0, 0, 1279.5], [0, 2200.0, 959.5], [0, 0, 1]])
    T = look_at([-0.55, -1.2, 0.9], [-0.35, 0.0, 0])
    big = render_board(9, 6, 0.03, K2, T, (2560, 1920), supersample=2)
    truth = project(K2, T, spec.object_points())
    assert truth[:, 0].min() > 1280 and truth[:, 1].max() < 960  # wholly in the top-right window
    shapes = []
    run = det._run_detectors

    def recording(img, *a, **k):
        shapes.append(img.shape)
        return run(img, *a, **k)

    monkeypatch.setattr(det, "_run_detectors", recording)
    # scale 2 to "full resolution": corners come back in the halved frame, the window's offset included
    found = det._detect_in_windows(big, 2.0, spec, time.perf_counter() + 5.0, (1280, 960), 2 * det._GATE_MIN_SQUARE_PX)
    assert found and shapes and all(sh == (1120, 1280) for sh in shapes)
    c = found[0][1].reshape(-1, 2)
    # the detectors' raw corners (before sub-pixel refinement): each true corner has one within 1.5 px
    c_big = (c + 0.5) * 2 - 0.5
    assert np.linalg.norm(c_big[:, None] - truth[None], axis=2).min(axis=0).max() < 1.5
    # a copy with no board anywhere: nothing found and no detector run
    shapes.clear()
    assert det._detect_in_windows(np.full((1920, 2560), 128, np.uint8), 2.0, spec, time.perf_counter() + 5.0,
                                  (1280, 960), 2 * det._GATE_MIN_SQUARE_PX) == []
    assert shapes == []


def test_small_board_cut_off_by_the_image_edge_is_not_a_smaller_board():
    # the last corner column is just outside the image; the 7x6 part found ends squares away from the edge,
    # but its checker pattern runs on up to it
    spec = BoardSpec(9, 6, 0.03)
    T = look_at([0.1, -1.2, 0.7], [0.45, 0.1, 0])
    img = render_board(9, 6, 0.03, K_VGA, T, (640, 480))
    u_max = project(K_VGA, T, spec.object_points())[:, 0].max()
    cut = np.ascontiguousarray(img[:, : int(u_max) - 4])
    with pytest.raises(BoardCutOff, match=r"found \d+ of 9x6 inner corners in cut\.png \(a \d+x\d+ part of the board\) running off"):
        detect_corners(cut, spec, name="cut.png")


def test_lattice_of_unrelated_corners_in_a_street_photo_is_no_board():
    # window frames, a car and a hedge give SB a 3x3 'grid' at the image edge; it fits no plane homography
    f = need(DATA / "no-floor" / "ade20k" / "ADE_val_00000003.jpg")
    img = cv2.imread(str(f))[:, :, ::-1]
    with pytest.raises(CheckerboardNotFound, match=r"found 0 of 9x6 inner corners in ADE_val_00000003\.jpg; is the whole board") as e:
        detect_corners(img, BoardSpec(9, 6, 0.025), name=f.name)
    assert type(e.value) is CheckerboardNotFound


def test_far_board_at_a_grazing_angle_is_found_on_a_stretched_copy():
    # a 12 MP photo from 1.1 m up with a wide lens, the board 4.7 m away: its squares are slanted
    # slivers with sides of 22 and 36 px; the search copy stretched 2x must be made from the full photo, not from the
    # 1280 px copy (whose squares are too flat and blurred for either detector)
    w, h = 4032, 3024
    f = (w / 2) / np.tan(np.radians(79.0 / 2))
    K = np.array([[f, 0, (w - 1) / 2], [0, f, (h - 1) / 2], [0, 0, 1]])
    spec = BoardSpec(9, 6, 0.08)
    target = np.array([0.32, 0.2, 0.0])
    T = look_at([-3.63, 2.53, 1.13], target)
    img = render_board(9, 6, 0.08, K, T, (w, h), supersample=2)
    det = detect_corners(img, spec, time_budget_s=30.0)
    assert det.search_stretch_v == 2.0
    truth = project(K, T, spec.object_points())
    assert np.sqrt(np.mean(np.sum((det.corners_px - truth) ** 2, axis=1))) < 0.3
