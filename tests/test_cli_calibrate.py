"""``arlayout calibrate`` and ``arlayout board`` through the real command line."""

import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
LEFT = sorted((DATA / "opencv-calib").glob("left[0-9]*.jpg"))
needs_left = pytest.mark.skipif(len(LEFT) != 13, reason="../shared/data/opencv-calib/left*.jpg not present")


def _cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, str(ROOT / "cli.py"), *map(str, args)], capture_output=True, text=True, cwd=cwd or ROOT, timeout=300
    )


@needs_left
def test_calibrate_opencv_left_views(tmp_path):
    out = tmp_path / "cal" / "camera.yaml"
    r = _cli("calibrate", *LEFT, "--board", "9x6", "--square", "25mm", "--fix-aspect-ratio", "--out", out)
    assert r.returncode == 0, r.stderr
    progress = [line for line in r.stderr.splitlines() if line.startswith("[")]
    assert len(progress) == 13 and progress[0].startswith("[ 1/13] left01.jpg 640x480: 54 corners")
    assert "calibrated 13 of 13 views" in r.stdout
    assert "fx = 535." in r.stdout and "RMS reprojection error 0.3" in r.stdout
    assert "per-view RMS: left01.jpg" in r.stdout
    assert "flags: CALIB_FIX_ASPECT_RATIO" in r.stdout
    fs = cv2.FileStorage(str(out), cv2.FILE_STORAGE_READ)
    K = fs.getNode("camera_matrix").mat()
    assert abs(K[0, 0] / 535.916 - 1) < 0.002 and K[0, 0] == K[1, 1]
    assert 0.3 < fs.getNode("rms").real() < 0.4
    fs.release()
    cov = cv2.imread(str(out.with_name("camera-coverage.png")))
    assert cov is not None and cov.shape == (480, 640, 3)


@needs_left
def test_calibrate_a_folder_reproduces_opencv_with_its_sample_settings(tmp_path):
    folder = tmp_path / "shots"
    folder.mkdir()
    for p in LEFT:
        (folder / p.name).symlink_to(p)
    (folder / "notes.txt").write_text("not an image")
    r = _cli("calibrate", folder, "--board", "9x6", "--square", "0.025", "--fix-aspect-ratio",
             "--subpix-window", "11", "--keep-outliers", "--out", tmp_path / "cam.xml", "-q")
    assert r.returncode == 0, r.stderr
    assert "[" not in r.stderr  # -q: no progress lines
    fs = cv2.FileStorage(str(tmp_path / "cam.xml"), cv2.FILE_STORAGE_READ)
    assert abs(fs.getNode("rms").real() - 0.3926) < 0.01
    assert abs(fs.getNode("camera_matrix").mat()[0, 0] / 535.916 - 1) < 0.001
    fs.release()
    assert (tmp_path / "cam-coverage.png").exists()


@needs_left
def test_calibrate_refuses_mixed_sizes(tmp_path):
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), cv2.resize(cv2.imread(str(LEFT[0])), (320, 240)))
    r = _cli("calibrate", *LEFT[:4], small, "--board", "9x6", "--square", "25mm", "--out", tmp_path / "c.yaml")
    assert r.returncode == 1
    assert "error: ImageSizeMismatch:" in r.stderr and "small.png (320x240)" in r.stderr
    assert not (tmp_path / "c.yaml").exists()


def test_calibrate_usage_errors(tmp_path):
    r = _cli("calibrate", tmp_path, "--board", "9", "--square", "25mm")
    assert r.returncode == 2 and "inner-corner counts as COLSxROWS" in r.stderr
    r = _cli("calibrate", tmp_path, "--board", "9x6", "--square", "25furlongs")
    assert r.returncode == 2 and "unknown unit" in r.stderr
    r = _cli("calibrate", tmp_path, "--board", "9x6", "--square", "25mm", "--out", tmp_path / "c.yaml")
    assert r.returncode == 1 and "error: ImageUnreadable:" in r.stderr and "holds no images" in r.stderr
    r = _cli("calibrate", "--help")
    assert r.returncode == 0
    assert "inner corners" in r.stdout.lower() and "10 x 7 squares" in r.stdout and "9 x 6 inner corners" in r.stdout
    assert "arlayout calibrate photos/calib/ --board 9x6" in r.stdout


def test_calibrate_with_too_few_boards(tmp_path):
    for i in range(2):
        cv2.imwrite(str(tmp_path / f"blank{i}.png"), np.full((240, 320), 200, np.uint8))
    r = _cli("calibrate", tmp_path, "--board", "9x6", "--square", "25mm", "--out", tmp_path / "c.yaml")
    assert r.returncode == 1 and "error: NotEnoughViews:" in r.stderr and "found in 0 of 2 images" in r.stderr
    assert "blank0.png 320x240: not used: CheckerboardNotFound" in r.stderr


def test_board_command(tmp_path):
    r = _cli("board", "--board", "9x6", "--square", "20mm", "--paper", "a4", "--out", tmp_path / "b.pdf", "--dpi", "100")
    assert r.returncode == 0, r.stderr
    assert "wrote" in r.stdout and "10 cm ruler" in r.stdout
    assert (tmp_path / "b.pdf").read_bytes().startswith(b"%PDF")
    png = cv2.imread(str(tmp_path / "b.png"), cv2.IMREAD_GRAYSCALE)
    assert png.shape == (round(210 / 25.4 * 100), round(297 / 25.4 * 100))
    assert cv2.findChessboardCorners(png, (9, 6))[0]


def test_board_command_errors(tmp_path):
    r = _cli("board", "--board", "9x6", "--square", "0.03", "--paper", "a4", "--out", tmp_path / "b.pdf")
    assert r.returncode == 1 and "error: BoardDoesNotFit:" in r.stderr and "--square 20mm or smaller" in r.stderr
    r = _cli("board", "--board", "9x6", "--square", "0.03", "--paper", "a5")
    assert r.returncode == 2 and "invalid choice" in r.stderr
    r = _cli("board", "--board", "9x6", "--square", "0.03", "--dpi", "20")
    assert r.returncode == 2 and "--dpi must be from 72 to 1200" in r.stderr
    r = _cli("board", "--help")
    assert r.returncode == 0 and "9 x 6 inner corners" in r.stdout and "arlayout board --board 9x6" in r.stdout


def test_charuco_board_and_calibration_through_the_cli(tmp_path):
    r = _cli("board", "--charuco", "7x5", "--square", "25mm", "--marker", "19mm", "--out", tmp_path / "ch.pdf", "--dpi", "100")
    assert r.returncode == 0, r.stderr
    assert "charuco 7x5 squares" in r.stdout
    page = cv2.imread(str(tmp_path / "ch.png"), cv2.IMREAD_GRAYSCALE)
    # photograph the printed page: a pinhole camera (f = 900 px) at four poses, page plane in metres
    px_m = 0.0254 / 100
    A = np.array([[px_m, 0, 0], [0, px_m, 0], [0, 0, 1.0]])
    K = np.array([[900.0, 0, 639.5], [0, 900.0, 479.5], [0, 0, 1]])
    centre = np.array([page.shape[1] * px_m / 2, page.shape[0] * px_m / 2 - 0.02, 0])
    shots = tmp_path / "shots"
    shots.mkdir()
    for i, rvec in enumerate([(0.4, 0.1, 0.05), (-0.35, 0.2, -0.1), (0.1, -0.45, 0.0), (0.2, 0.35, 0.15)]):
        R = cv2.Rodrigues(np.array(rvec))[0]
        t = -R @ centre + np.array([0.02 * (i - 1.5), 0.0, 0.42])
        H = K @ np.column_stack([R[:, 0], R[:, 1], t]) @ A
        cv2.imwrite(str(shots / f"shot{i}.png"), cv2.warpPerspective(page, H, (1280, 960), flags=cv2.INTER_AREA, borderValue=120))
    r = _cli("calibrate", shots, "--charuco", "7x5", "--square", "25mm", "--marker", "19mm", "--fix-k3", "--no-tangential",
             "--out", tmp_path / "cam.yaml")
    assert r.returncode == 0, r.stderr
    assert "shot0.png 1280x960: 24 of 24 corners (charuco)" in r.stderr
    assert "calibrated 4 of 4 views (1280x960, ChArUco 7x5 squares of 25 mm, 19 mm DICT_5X5_100 markers)" in r.stdout
    fs = cv2.FileStorage(str(tmp_path / "cam.yaml"), cv2.FILE_STORAGE_READ)
    assert abs(fs.getNode("camera_matrix").mat()[0, 0] / 900 - 1) < 0.02
    assert fs.getNode("board").getNode("type").string() == "charuco"
    fs.release()
    r = _cli("board", "--charuco", "7x5", "--square", "25mm", "--marker", "30mm")
    assert r.returncode == 1 and "error: CharucoSpecError: the marker (30 mm) must be smaller" in r.stderr
    r = _cli("board", "--charuco", "7", "--square", "25mm")
    assert r.returncode == 2 and "SQUARES as SXxSY" in r.stderr
