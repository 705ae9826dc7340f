"""EXIF focal lengths: read from the photo, used by the calibrate stage, checked against the board."""

from __future__ import annotations

import io
import math

import cv2
import numpy as np
import pytest
from PIL import Image
from PIL.TiffImagePlugin import IFDRational

from calibration import IntrinsicsUnreliable
from models.synthroom import random_camera, random_room_spec, render_room
from pipeline.imageio import ExifInfo, read_exif, read_photo
from pipeline.run import RunOptions, calibrate_stage
from pipeline.scene import Camera

SIZE_WH = (1024, 768)
DIAG_35MM = math.hypot(36.0, 24.0)


def _exif_bytes(focal_35mm=None, focal_mm=None, make=None, model=None, orientation=None) -> bytes:
    ex = Image.Exif()
    if make is not None:
        ex[0x010F] = make
    if model is not None:
        ex[0x0110] = model
    if orientation is not None:
        ex[0x0112] = orientation
    sub = ex.get_ifd(0x8769)
    if focal_35mm is not None:
        sub[0xA405] = int(focal_35mm)
    if focal_mm is not None:
        sub[0x920A] = IFDRational(round(focal_mm * 100), 100)
    return ex.tobytes()


def _write_jpeg(path, rgb, **tags):
    Image.fromarray(rgb).save(path, "JPEG", quality=95, exif=_exif_bytes(**tags))
    return path


def _f35_of(f_px, size_wh=SIZE_WH):
    """The whole-millimetre 35 mm equivalent a camera would write for ``f_px``."""
    return round(f_px * DIAG_35MM / math.hypot(*size_wh))


@pytest.fixture(scope="module")
def oblique():
    """A room photo with the 9x6, 4 cm board 1.6 to 2.2 m away, seen obliquely (the board's own focal is good)."""
    rng = np.random.default_rng(7)
    spec = random_room_spec(rng)
    cam = random_camera(rng, SIZE_WH, room=spec, board_distance_m=(1.6, 2.2), pitch_down_deg=(35, 50))
    return render_room(spec, cam, ssaa=1)


def _options(photo):
    cols, rows, sq = photo.board_spec
    return RunOptions(board=f"{cols}x{rows}", square=str(sq))


def test_read_exif_tags(tmp_path):
    p = _write_jpeg(tmp_path / "t.jpg", np.zeros((48, 64, 3), np.uint8), focal_35mm=26, focal_mm=4.25,
                    make="Acme", model="Phone 1", orientation=1)
    ex = read_exif(p.read_bytes())
    assert ex == ExifInfo(focal_35mm=26.0, focal_mm=4.25, make="Acme", model="Phone 1", orientation=1)
    assert ex.info() == {"focal_35mm": 26.0, "focal_mm": 4.25, "make": "Acme", "model": "Phone 1", "orientation": 1}
    photo = read_photo(p)
    assert photo.exif == ex
    assert photo.size_wh == (64, 48)


def test_orientation_is_read_and_applied(tmp_path):
    rgb = np.zeros((48, 64, 3), np.uint8)
    p = _write_jpeg(tmp_path / "r.jpg", rgb, orientation=6, focal_35mm=28)
    photo = read_photo(p)
    assert photo.exif.orientation == 6 and photo.exif.focal_35mm == 28.0
    assert photo.size_wh == (48, 64)  # rotated to how a viewer shows it


def test_photos_without_exif_give_empty_info(tmp_path):
    p = tmp_path / "plain.png"
    cv2.imwrite(str(p), np.zeros((32, 32, 3), np.uint8))
    assert read_photo(p).exif == ExifInfo()
    assert ExifInfo().info() == {}
    assert read_exif(b"not an image at all") == ExifInfo()


def test_zero_focal_tags_are_treated_as_missing():
    buf = io.BytesIO()
    Image.fromarray(np.zeros((16, 16, 3), np.uint8)).save(buf, "JPEG", exif=_exif_bytes(focal_35mm=0, focal_mm=0.0))
    ex = read_exif(buf.getvalue())
    assert ex.focal_35mm is None and ex.focal_mm is None


def test_calibrate_stage_uses_the_exif_focal(tmp_path, oblique):
    f_true = oblique.camera.K[0, 0]
    f35 = _f35_of(f_true)
    photo = read_photo(_write_jpeg(tmp_path / "room.jpg", oblique.image, focal_35mm=f35, make="Acme"))
    cam, board, warnings = calibrate_stage(photo.rgb, _options(oblique), name="room.jpg", exif=photo.exif)
    assert cam.intrinsics_source == "exif"
    f_exif = f35 * math.hypot(*SIZE_WH) / DIAG_35MM
    assert cam.K[0, 0] == pytest.approx(f_exif, rel=1e-12)
    assert cam.focal_std_px == pytest.approx(0.03 * f_exif)
    assert abs(f_exif - f_true) / f_true < 0.03  # whole-millimetre rounding only
    assert any("EXIF 35 mm equivalent focal length" in w and "agrees" in w for w in warnings)
    assert cam.height_m == pytest.approx(oblique.camera.height_m, rel=0.03)


def test_camera_file_wins_over_exif(tmp_path, oblique):
    from calibration import write_camera_file

    cf = tmp_path / "cam.yaml"
    write_camera_file(cf, Camera(oblique.camera.K, np.zeros(5), SIZE_WH, None, "truth"))
    photo = read_photo(_write_jpeg(tmp_path / "room.jpg", oblique.image, focal_35mm=50))
    cols, rows, sq = oblique.board_spec
    cam, _, _ = calibrate_stage(photo.rgb, RunOptions(board=f"{cols}x{rows}", square=str(sq), camera_file=str(cf)), exif=photo.exif)
    assert cam.intrinsics_source == "camera_file"
    assert cam.K[0, 0] == pytest.approx(oblique.camera.K[0, 0])


def test_exif_far_from_a_certain_board_estimate_gives_way(tmp_path, oblique):
    f_true = oblique.camera.K[0, 0]
    f35 = _f35_of(1.3 * f_true)  # as if the photo were a crop of a wider frame
    photo = read_photo(_write_jpeg(tmp_path / "crop.jpg", oblique.image, focal_35mm=f35))
    cam, _, warnings = calibrate_stage(photo.rgb, _options(oblique), exif=photo.exif)
    assert cam.intrinsics_source == "board"
    assert abs(cam.K[0, 0] - f_true) / f_true < 0.03
    assert any("but the board gives" in w and "used the board's" in w for w in warnings)


def test_lens_focal_without_sensor_size_is_not_used(tmp_path, oblique):
    photo = read_photo(_write_jpeg(tmp_path / "lens.jpg", oblique.image, focal_mm=4.15))
    cam, _, warnings = calibrate_stage(photo.rgb, _options(oblique), exif=photo.exif)
    assert cam.intrinsics_source == "board"
    assert any("no 35 mm equivalent" in w and "cannot be turned into pixels" in w for w in warnings)


def test_exif_rescues_a_board_seen_from_straight_above(tmp_path):
    """Fronto-parallel: the board alone cannot give the focal length, EXIF can."""
    rng = np.random.default_rng(3)
    spec = random_room_spec(rng)
    cols, rows, sq = spec.board
    f_true = 700.0
    K = np.array([[f_true, 0, SIZE_WH[0] / 2], [0, f_true, SIZE_WH[1] / 2], [0, 0, 1.0]])
    c = np.array([(cols - 1) * sq / 2, (rows - 1) * sq / 2, 1.2])  # 1.2 m above the board centre, looking down
    R = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, -R @ c
    photo_s = render_room(spec, Camera(K, np.zeros(5), SIZE_WH, T, "synthetic"), ssaa=1)
    opts = RunOptions(board=f"{cols}x{rows}", square=str(sq))
    with pytest.raises(IntrinsicsUnreliable, match="one view cannot give the focal length"):
        calibrate_stage(photo_s.image, opts)
    photo = read_photo(_write_jpeg(tmp_path / "top.jpg", photo_s.image, focal_35mm=_f35_of(f_true)))
    cam, _, warnings = calibrate_stage(photo.rgb, opts, exif=photo.exif)
    assert cam.intrinsics_source == "exif"
    assert cam.height_m == pytest.approx(1.2, rel=0.03)
    assert any("the board could not check it" in w for w in warnings)
