"""Multi-view calibration (``arlayout calibrate``) on real and synthetic photos."""

import re
from pathlib import Path

import cv2
import numpy as np
import pytest

from calibration import BoardSpec, read_camera_file
from calibration.coverage import coverage_image
from calibration.multiview import (
    ImageSizeMismatch,
    NotEnoughViews,
    calibrate_detections,
    calibrate_views,
    distortion_fold_radius,
    write_camera_file,
)
from calibration.views import ImageUnreadable, detect_views, expand_image_paths

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data"
LEFT = sorted((DATA / "opencv-calib").glob("left[0-9]*.jpg"))
LO3 = sorted((DATA / "learning-opencv3" / "calibration").glob("IMG_*.jpg"))
SPEC_LEFT = BoardSpec(9, 6, 0.025)
SPEC_LO3 = BoardSpec(12, 12, 0.025)  # the square size is not given; it does not change the intrinsics

# OpenCV's samples/data/left_intrinsics.yml (13 left views, CALIB_FIX_ASPECT_RATIO)
REF_FX, REF_CX, REF_CY, REF_RMS = 535.916, 342.283, 235.571, 0.3926

needs_left = pytest.mark.skipif(len(LEFT) != 13, reason="../shared/data/opencv-calib/left*.jpg not present")
needs_lo3 = pytest.mark.skipif(len(LO3) != 23, reason="../shared/data/learning-opencv3/calibration/ not present")


@pytest.fixture(scope="module")
def left_views():
    if len(LEFT) != 13:
        pytest.skip("../shared/data/opencv-calib/left*.jpg not present")
    return detect_views(LEFT, SPEC_LEFT)


@pytest.fixture(scope="module")
def left_views_sample_window():
    """Corners refined the way OpenCV's calibration sample does (cornerSubPix 11 x 11, eps 0.1)."""
    if len(LEFT) != 13:
        pytest.skip("../shared/data/opencv-calib/left*.jpg not present")
    return detect_views(LEFT, SPEC_LEFT, subpix_window_px=11)


@pytest.fixture(scope="module")
def lo3_calib():
    if len(LO3) != 23:
        pytest.skip("../shared/data/learning-opencv3/calibration/ not present")
    seen = []
    calib = calibrate_views(LO3, SPEC_LO3, progress=lambda d, t, v: seen.append((d, t, v.name)))
    return calib, seen


def test_opencv_reference_result_is_reproduced(left_views_sample_window):
    calib = calibrate_detections(left_views_sample_window, SPEC_LEFT, fix_aspect_ratio=True, drop_outliers=False)
    assert len(calib.used) == 13 and not calib.failed
    assert abs(calib.K[0, 0] / REF_FX - 1) < 0.001
    assert calib.K[0, 0] == pytest.approx(calib.K[1, 1])
    assert abs(calib.rms_px - REF_RMS) < 0.01
    assert abs(calib.K[0, 2] - REF_CX) < 1.0 and abs(calib.K[1, 2] - REF_CY) < 1.0
    assert calib.flag_names == ("CALIB_FIX_ASPECT_RATIO",)


def test_sample_window_makes_left02_an_outlier(left_views_sample_window):
    # an 11 px half-window reaches the neighbouring corners of left02's small squares
    calib = calibrate_detections(left_views_sample_window, SPEC_LEFT, fix_aspect_ratio=True)
    assert calib.dropped == ("left02.jpg",)
    assert any("left02.jpg" in w and "outlier" in w for w in calib.warnings)
    assert calib.rms_px < 0.3


def test_default_pipeline_on_opencv_left_views(left_views):
    calib = calibrate_detections(left_views, SPEC_LEFT, fix_aspect_ratio=True)
    assert len(calib.used) == 13 and not calib.dropped
    assert abs(calib.K[0, 0] / REF_FX - 1) < 0.002
    assert calib.rms_px < REF_RMS
    assert set(calib.per_view_rms) == {p.name for p in LEFT}
    assert calib.std_dev["fx"] > 0 and calib.std_dev["k1"] > 0
    free = calibrate_detections(left_views, SPEC_LEFT)
    assert free.flags == 0
    assert abs(free.K[0, 0] / REF_FX - 1) < 0.002 and abs(free.K[1, 1] / REF_FX - 1) < 0.002
    assert free.K[0, 0] != free.K[1, 1]


def test_coverage_names_empty_cells_and_is_drawn(left_views):
    calib = calibrate_detections(left_views, SPEC_LEFT, fix_aspect_ratio=True)
    cov = calib.coverage
    assert cov.counts.shape == (4, 4) and cov.counts.sum() == 13 * 54
    assert "top-left" in cov.empty_cells  # no left view reaches the top-left of the frame
    assert 0 < cov.covered_fraction < 1
    assert any("top-left" in w and "cells" in w for w in calib.warnings)
    img = coverage_image(calib)
    assert img.shape == (480, 640, 3) and img.dtype == np.uint8
    # empty cells are tinted, corners drawn in colour
    assert tuple(img[40, 40]) == (250, 215, 215)
    sat = img.max(axis=2).astype(int) - img.min(axis=2)
    assert np.count_nonzero(sat > 80) > 13 * 54


def test_camera_file_round_trip(left_views, tmp_path):
    calib = calibrate_detections(left_views, SPEC_LEFT, fix_aspect_ratio=True)
    path = write_camera_file(tmp_path / "camera.yaml", calib)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["camera.yaml"]
    intr = read_camera_file(path, (640, 480))
    np.testing.assert_allclose(intr.K, calib.K, rtol=1e-12)
    np.testing.assert_allclose(intr.dist_coeffs, calib.dist_coeffs, rtol=1e-12)
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    assert fs.getNode("rms").real() == pytest.approx(calib.rms_px)
    assert int(fs.getNode("image_width").real()) == 640 and int(fs.getNode("image_height").real()) == 480
    assert fs.getNode("per_view_rms").mat().shape == (13, 1)
    assert fs.getNode("view_names").at(0).string() == "left01.jpg"
    assert fs.getNode("std_dev").getNode("cx").real() == pytest.approx(calib.std_dev["cx"])
    assert int(fs.getNode("board").getNode("cols").real()) == 9
    assert fs.getNode("board").getNode("square_m").real() == pytest.approx(0.025)
    assert int(fs.getNode("flags").real()) == cv2.CALIB_FIX_ASPECT_RATIO
    fs.release()
    # and a portrait photo of that camera reads it rotated
    rot = read_camera_file(path, (480, 640))
    assert rot.K[0, 0] == pytest.approx(calib.K[1, 1]) and rot.size_wh == (480, 640)


def test_one_writer_for_single_and_multi_view_camera_files(left_views, tmp_path):
    # a calibration's file is its intrinsics' file plus the calibration's fields, byte for byte
    calib = calibrate_detections(left_views, SPEC_LEFT, fix_aspect_ratio=True)
    for ext in ("yaml", "xml"):
        full = Path(write_camera_file(tmp_path / f"full.{ext}", calib)).read_text()
        bare = Path(write_camera_file(tmp_path / f"bare.{ext}", calib.intrinsics())).read_text()
        closing = "</opencv_storage>\n" if ext == "xml" else ""
        assert full.startswith(bare[: len(bare) - len(closing)])
        assert "per_view_rms" in full and "per_view_rms" not in bare
    # extra fields go after the calibration's own
    path = write_camera_file(tmp_path / "x.yaml", calib, extra={"note": "left camera", "n": 13})
    text = Path(path).read_text()
    assert text.index("warnings") < text.index("note: left camera") < text.index("n: 13")


def test_portrait_views_are_rotated_back(lo3_calib):
    calib, seen = lo3_calib
    assert [d for d, _, _ in seen] == list(range(1, 24)) and seen[-1][1] == 23
    assert calib.size_wh == (1600, 1200)
    assert len(calib.used) == 23 and not calib.dropped
    turned = {v.name: v.rotation for v in calib.views if v.rotation != "none"}
    assert set(turned) == {"IMG_0200.jpg", "IMG_0204.jpg", "IMG_0207.jpg"}
    assert calib.rms_px <= 0.35
    # close to the 20 landscape views alone (data README: fx = fy about 1766.7, cx 829, cy 639)
    assert abs(calib.K[0, 0] / 1766.7 - 1) < 0.01 and abs(calib.K[1, 1] / 1766.7 - 1) < 0.01
    assert abs(calib.K[0, 2] - 829) < 15 and abs(calib.K[1, 2] - 639) < 15
    assert any("rotated back" in w for w in calib.warnings)
    # the kept direction fits each turned view better than the other one would
    for v in calib.views:
        if v.rotation != "none":
            W, H = calib.size_wh
            other = np.stack([(W - 1) - v.corners_px[:, 0], (H - 1) - v.corners_px[:, 1]], 1)  # 180 degrees away
            obj = SPEC_LO3.object_points()
            ok, rvec, tvec = cv2.solvePnP(obj, other, calib.K, calib.dist_coeffs)
            proj, _ = cv2.projectPoints(obj, rvec, tvec, calib.K, calib.dist_coeffs)
            assert np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - other) ** 2, 1))) > 1.2 * v.rms_px


def test_portrait_views_with_landscape_size_would_be_worse(lo3_calib):
    # what the check prevents: the rotated views fed in as if they were landscape images
    calib, _ = lo3_calib
    obj = SPEC_LO3.object_points().astype(np.float32)
    pts = [v.corners_px.astype(np.float32) for v in calib.views if v.rotation == "none"]
    W, H = calib.size_wh
    for v in calib.views:  # back to the portrait files' own pixel frame
        x, y = v.corners_px[:, 0], v.corners_px[:, 1]
        if v.rotation == "cw":
            pts.append(np.stack([(H - 1) - y, x], 1).astype(np.float32))
        elif v.rotation == "ccw":
            pts.append(np.stack([y, (W - 1) - x], 1).astype(np.float32))
    assert len(pts) == 23
    rms = cv2.calibrateCamera([obj] * len(pts), pts, (1600, 1200), None, None)[0]
    assert rms > calib.rms_px + 0.2


@needs_left
def test_mismatched_size_is_refused(tmp_path):
    img = cv2.imread(str(LEFT[3]))
    big = tmp_path / "left04_big.png"
    cv2.imwrite(str(big), cv2.resize(img, (800, 600)))
    with pytest.raises(ImageSizeMismatch, match=r"other 3 \(640x480\) and are not their 90-degree rotation: left04_big\.png \(800x600\)"):
        calibrate_views(LEFT[:3] + [big], SPEC_LEFT)


@needs_left
def test_outlier_view_is_dropped_and_named(tmp_path, left_views):
    # a view from another "camera": left01 bent by a ripple no lens model describes
    img = cv2.imread(str(LEFT[0]), cv2.IMREAD_GRAYSCALE)
    h, w = img.shape
    u, v = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))
    bent = cv2.remap(img, u + 2.5 * np.sin(v / 9.0), v + 2.5 * np.sin(u / 11.0), cv2.INTER_CUBIC)
    path = tmp_path / "ripple.png"
    cv2.imwrite(str(path), bent)
    extra = detect_views([path], SPEC_LEFT)
    assert extra[0].ok
    calib = calibrate_detections(tuple(left_views) + extra, SPEC_LEFT, fix_aspect_ratio=True)
    assert calib.dropped == ("ripple.png",)
    assert len(calib.used) == 13
    dropped = next(v for v in calib.views if v.name == "ripple.png")
    assert dropped.status == "dropped" and dropped.rms_px > 3 * np.median(list(calib.per_view_rms.values()))
    assert any("ripple.png" in w for w in calib.warnings)
    assert "dropped as outliers: ripple.png" in "\n".join(calib.summary_lines())
    kept = calibrate_detections(tuple(left_views) + extra, SPEC_LEFT, fix_aspect_ratio=True, drop_outliers=False)
    assert not kept.dropped and kept.rms_px > calib.rms_px


@needs_left
def test_images_without_board_are_listed_not_fatal():
    blank = np.full((480, 640), 128, np.uint8)
    lines = []
    calib = calibrate_views([blank] + LEFT[:6], SPEC_LEFT, progress=lambda d, t, v: lines.append(v.line()))
    assert calib.failed == ("image 0",)
    assert calib.views[0].status == "failed" and "CheckerboardNotFound" in calib.views[0].error
    assert lines[0].startswith("image 0 640x480: not used: CheckerboardNotFound")
    assert re.fullmatch(r"left01\.jpg 640x480: 54 corners \((sb|classic)\)", lines[1])
    assert len(calib.used) == 6
    assert any("only 6 views" in w and "fix-k3" in w for w in calib.warnings)


@needs_left
def test_too_few_views_are_refused():
    with pytest.raises(NotEnoughViews, match=r"found in 2 of 3 images; calibration needs at least 3"):
        calibrate_views([np.zeros((480, 640), np.uint8)] + LEFT[:2], SPEC_LEFT)
    with pytest.raises(NotEnoughViews, match="no calibration images given"):
        calibrate_detections([], SPEC_LEFT)


def test_unreadable_images_are_named(tmp_path):
    bad = tmp_path / "notes.jpg"
    bad.write_text("not an image")
    with pytest.raises(ImageUnreadable, match=r"cannot decode notes\.jpg"):
        detect_views([bad], SPEC_LEFT)
    with pytest.raises(ImageUnreadable, match="does not exist"):
        detect_views([tmp_path / "missing.jpg"], SPEC_LEFT)
    with pytest.raises(ImageUnreadable, match="does not exist"):
        expand_image_paths([tmp_path / "missing.jpg"])
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ImageUnreadable, match="holds no images"):
        expand_image_paths([empty])
    (empty / "b.PNG").write_bytes(b"")
    (empty / "a.jpg").write_bytes(b"")
    (empty / "c.txt").write_bytes(b"")
    assert [Path(p).name for p in expand_image_paths([empty])] == ["a.jpg", "b.PNG"]


def test_distortion_fold_radius():
    K = np.array([[500.0, 0, 319.5], [0, 500.0, 239.5], [0, 0, 1]])
    assert distortion_fold_radius(K, np.zeros(5), (640, 480)) is None
    assert distortion_fold_radius(K, np.array([0.3, 0.1, 0, 0, 0]), (640, 480)) is None
    # r_d = r (1 + k1 r^2) turns at r = 1 / sqrt(3 |k1|), i.e. r_d = (2/3) r
    k1 = -1.2
    r = 1 / np.sqrt(3 * -k1)
    got = distortion_fold_radius(K, np.array([k1, 0, 0, 0, 0]), (640, 480))
    assert got == pytest.approx(500 * (2 / 3) * r, rel=2e-3)
    # the same model is fine for a small image around the principal point
    Kc = np.array([[500.0, 0, 99.5], [0, 500.0, 74.5], [0, 0, 1]])
    assert distortion_fold_radius(Kc, np.array([k1, 0, 0, 0, 0]), (200, 150)) is None


def test_synthetic_views_recover_the_camera():
    """Ground truth from code: eight renders of a board by a known camera."""
    from calib_synth import look_at, render_board

    K = np.array([[700.0, 0, 491.0], [0, 700.0, 352.0], [0, 0, 1]])
    size = (960, 720)
    spec = BoardSpec(9, 6, 0.03)
    centre = np.array([0.12, 0.075, 0.0])
    images = []
    for i, (dx, dy, h) in enumerate([(-0.3, -0.4, 0.5), (0.3, -0.4, 0.5), (0.0, -0.5, 0.4), (-0.4, 0.0, 0.45),
                                     (0.4, 0.1, 0.45), (0.0, -0.2, 0.55), (-0.2, -0.3, 0.35), (0.25, -0.25, 0.38)]):
        T = look_at(centre + np.array([dx, dy, h]), centre + np.array([0.03 * (i % 3 - 1), 0.02 * (i % 2), 0]))
        images.append(render_board(spec.cols, spec.rows, spec.square_m, K, T, size, seed=i, noise=1.0, supersample=2))
    calib = calibrate_views(images, spec, fix_k3=True, no_tangential=True)
    assert len(calib.used) == 8
    assert abs(calib.K[0, 0] / 700 - 1) < 0.005 and abs(calib.K[1, 1] / 700 - 1) < 0.005
    assert abs(calib.K[0, 2] - 491) < 4 and abs(calib.K[1, 2] - 352) < 4
    assert np.all(np.abs(calib.dist_coeffs[:2]) < 0.05)
    assert calib.rms_px < 0.2
    assert calib.flag_names == ("CALIB_ZERO_TANGENT_DIST", "CALIB_FIX_K3")
    assert re.search(r"calibrated 8 of 8 views \(960x720", calib.summary_lines()[0])


def _synthetic_detections(seed, K, D, spec, n=4):
    """Exact projections (plus 0.3 px noise) of boards near the image centre: k3 is poorly constrained."""
    from calibration.views import ViewDetection

    rng = np.random.default_rng(seed)
    obj = spec.object_points()
    out = []
    for i in range(n):
        rvec = rng.normal(0, 0.35, 3)
        tvec = np.array([-0.12, -0.075, 0.55]) + rng.normal(0, [0.03, 0.03, 0.05])
        p, _ = cv2.projectPoints(obj, rvec, tvec, K, D)
        out.append(ViewDetection(f"v{i}", (1280, 960), p.reshape(-1, 2) + rng.normal(0, 0.3, (len(obj), 2)), "sb"))
    return out


def test_folding_distortion_is_caught_and_k3_fixed():
    spec = BoardSpec(9, 6, 0.03)
    K = np.array([[700.0, 0, 640], [0, 700, 480], [0, 0, 1]])
    D = np.array([-0.32, 0.12, 0, 0, 0])  # monotonic: 1 - 0.96 r^2 + 0.6 r^4 > 0
    assert distortion_fold_radius(K, D, (1280, 960)) is None
    views = _synthetic_detections(4, K, D, spec)
    free = calibrate_detections(views, spec, fix_k3=False)
    assert free.fold_radius_px is not None and free.fold_radius_px < 0.5 * np.hypot(1280, 960)
    assert any("turns back" in w and "--fix-k3" in w for w in free.warnings)
    auto = calibrate_detections(views, spec)
    assert auto.fold_radius_px is None and "CALIB_FIX_K3" in auto.flag_names and auto.dist_coeffs[4] == 0
    assert any("refitted with k3 fixed at 0" in w for w in auto.warnings)
    # the refitted model stays close to the truth out to the image corners
    r = np.linspace(0, 1.1, 50)
    def rd(d):
        return r * (1 + d[0] * r**2 + d[1] * r**4 + d[4] * r**6)
    assert np.max(np.abs(rd(auto.dist_coeffs) - rd(D))) < np.max(np.abs(rd(free.dist_coeffs) - rd(D)))


# ----------------------------------------------------------------------------- ChArUco

def _charuco_views(spec, K, size_wh, n=8, seed=0, occlude=()):
    """Renders of OpenCV's own drawing of ``spec`` by a pinhole camera K, seen from the front."""
    P = 80  # texture pixels per square
    margin = P // 2
    sx, sy = spec.squares_x, spec.squares_y
    tex = spec.cv_board().generateImage((sx * P + 2 * margin, sy * P + 2 * margin), marginSize=margin)
    s = spec.square_m
    A = np.array([[s / P, 0, (0.5 - margin) * s / P], [0, s / P, (0.5 - margin) * s / P], [0, 0, 1.0]])
    rng = np.random.default_rng(seed)
    centre = np.array([sx * s / 2, sy * s / 2, 0.0])
    images = []
    while len(images) < n:
        rvec = rng.normal(0, [0.35, 0.35, 0.2])
        R = cv2.Rodrigues(rvec)[0]
        t = -R @ centre + np.array([rng.uniform(-0.12, 0.12), rng.uniform(-0.09, 0.09), rng.uniform(0.33, 0.45)])
        H = K @ np.column_stack([R[:, 0], R[:, 1], t]) @ A
        img = cv2.warpPerspective(tex, H, size_wh, flags=cv2.INTER_AREA, borderValue=140).astype(np.float64)
        img += rng.normal(0, 1.5, img.shape)
        img = np.clip(img + 0.5, 0, 255).astype(np.uint8)
        if len(images) in occlude:  # a foot on the board: its right 40 % hidden
            u = cv2.perspectiveTransform(spec.object_points()[None, :, :2], K @ np.column_stack([R[:, 0], R[:, 1], t]))[0, :, 0]
            img[:, int(u.min() + 0.6 * (u.max() - u.min())):] = 90
        images.append(img)
    return images


def test_charuco_views_recover_the_camera_despite_occlusion():
    from calibration.charuco import CharucoSpec

    spec = CharucoSpec(7, 5, 0.025, 0.019)
    K = np.array([[820.0, 0, 645.0], [0, 820.0, 475.0], [0, 0, 1]])
    images = _charuco_views(spec, K, (1280, 960), occlude=(2,))
    lines = []
    calib = calibrate_views(images, spec, fix_k3=True, no_tangential=True, progress=lambda d, t, v: lines.append(v.line()))
    assert len(calib.used) == 8, lines
    hidden = calib.views[2]
    assert 8 <= len(hidden.ids) < spec.n_corners and re.search(r"image 2 1280x960: \d+ of 24 corners \(charuco\)", lines[2])
    assert abs(calib.K[0, 0] / 820 - 1) < 0.005 and abs(calib.K[1, 1] / 820 - 1) < 0.005
    assert abs(calib.K[0, 2] - 645) < 5 and abs(calib.K[1, 2] - 475) < 5
    assert calib.rms_px < 0.3
    assert "ChArUco 7x5 squares of 25 mm, 19 mm DICT_5X5_100 markers" in calib.summary_lines()[0]
    coverage_image(calib)  # outlines of partial boards are drawn as hulls


def test_charuco_camera_file_records_the_board(tmp_path):
    from calibration.charuco import CharucoSpec

    spec = CharucoSpec(7, 5, 0.025, 0.019)
    K = np.array([[700.0, 0, 479.5], [0, 700.0, 359.5], [0, 0, 1]])
    calib = calibrate_views(_charuco_views(spec, K, (960, 720), n=4, seed=3), spec, fix_k3=True)
    path = write_camera_file(tmp_path / "c.yaml", calib)
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    board = fs.getNode("board")
    assert board.getNode("type").string() == "charuco"
    assert int(board.getNode("squares_x").real()) == 7 and board.getNode("marker_m").real() == pytest.approx(0.019)
    assert board.getNode("dictionary").string() == "DICT_5X5_100"
    fs.release()
    assert read_camera_file(path, (960, 720)).K[0, 0] == pytest.approx(calib.K[0, 0])


def test_charuco_failures_are_explained():
    from calibration.charuco import CharucoSpec, CharucoSpecError

    spec = CharucoSpec(7, 5, 0.025, 0.019)
    views = detect_views([np.full((480, 640), 128, np.uint8)], spec)
    assert not views[0].ok
    assert re.search(r"found 0 of 24 ChArUco corners \(0 markers\) in image 0, need at least 8.*--dict DICT_5X5_100", views[0].error)
    # the wrong dictionary finds no markers
    img = _charuco_views(spec, np.array([[700.0, 0, 320], [0, 700, 240], [0, 0, 1]]), (640, 480), n=1)[0]
    other = CharucoSpec(7, 5, 0.025, 0.019, "DICT_4X4_50")
    assert detect_views([img], spec)[0].ok and not detect_views([img], other)[0].ok
    with pytest.raises(NotEnoughViews, match=r"check --charuco \(squares\), --marker and --dict"):
        calibrate_views([img] * 2, other)
    with pytest.raises(CharucoSpecError, match="must be smaller than the square"):
        CharucoSpec(7, 5, 0.025, 0.03)
    with pytest.raises(CharucoSpecError, match="unknown ArUco dictionary 'DICT_9X9'"):
        CharucoSpec(7, 5, 0.025, 0.019, "DICT_9X9")
    with pytest.raises(CharucoSpecError, match="needs 60 markers but DICT_4X4_50 has 50"):
        CharucoSpec(12, 10, 0.025, 0.019, "DICT_4X4_50")
    with pytest.raises(CharucoSpecError, match="too small"):
        CharucoSpec(2, 5, 0.025, 0.019)
    with pytest.raises(CharucoSpecError, match="implausible"):
        CharucoSpec(7, 5, 25.0, 19.0)


@needs_left
def test_rotation_direction_found_without_a_majority_calibration():
    # two views in the frame, two turned: too few for a first calibration of the frame alone
    # (two sizes, two views each: the first image's size is the frame)
    imgs = [cv2.imread(str(p), cv2.IMREAD_GRAYSCALE) for p in LEFT[:4]]
    imgs[2] = cv2.rotate(imgs[2], cv2.ROTATE_90_CLOCKWISE)
    imgs[3] = cv2.rotate(imgs[3], cv2.ROTATE_90_COUNTERCLOCKWISE)
    calib = calibrate_views(imgs, SPEC_LEFT, fix_aspect_ratio=True)
    assert calib.size_wh == (640, 480)
    assert [v.rotation for v in calib.views] == ["none", "none", "cw", "ccw"]
    assert calib.rms_px < 0.5 and abs(calib.K[0, 0] / REF_FX - 1) < 0.03
