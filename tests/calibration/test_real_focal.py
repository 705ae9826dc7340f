"""Single-view focal length on every real photo we have: within 1 % of the truth, or the run says it cannot tell.

The sets of ``bench/single_view.py``: the 20 landscape views of Learning
OpenCV 3's phone (truth: their multi-view calibration together, computed
once per session), OpenCV's ``left01-14`` (truth 535.916 px) and the two
birdseye photos (truth: the book's ``intrinsics.xml``, rotated). Each photo
is calibrated alone from its board. It passes when the focal length is
within 1 % of the truth; a view that cannot give it that well (a board seen
nearly face-on, or where the principal point's place moves f) must be
refused (``IntrinsicsUnreliable``) or come with a stated uncertainty above
1 % that the warning spells out, and that covers the error.
"""

from __future__ import annotations

import cv2
import pytest

from calib_synth import DATA
from calibration import BoardSpec, IntrinsicsUnreliable, calibrate_single_view
from calibration.intrinsics import adapt_intrinsics, load_camera_file
from calibration.multiview import calibrate_views

PHONE = DATA / "learning-opencv3" / "calibration"
LEFT = DATA / "opencv-calib"
BIRDSEYE = DATA / "learning-opencv3" / "birdseye"
PHONE_VIEWS = ["IMG_%04d.jpg" % i for i in range(191, 214) if i not in (200, 204, 207)]  # the portrait three left out
LEFT_VIEWS = ["left%02d.jpg" % i for i in range(1, 15) if i != 10]
BOARD_12 = BoardSpec(12, 12, 0.02)


@pytest.fixture(scope="module")
def phone_fx():
    paths = [PHONE / n for n in PHONE_VIEWS]
    if not all(p.exists() for p in paths):
        pytest.skip(f"test data {PHONE} is absent (see ../shared/data/README.md)")
    return float(calibrate_views([str(p) for p in paths], BOARD_12, fix_aspect_ratio=True).K[0, 0])


def _case(path, spec, truth_px):
    if not path.exists():
        pytest.skip(f"test data {path} is absent (see ../shared/data/README.md)")
    try:
        cal = calibrate_single_view(cv2.imread(str(path), cv2.IMREAD_GRAYSCALE), spec, name=path.name)
    except IntrinsicsUnreliable as e:
        assert "pass --camera" in str(e)
        return
    f, std = float(cal.camera.K[0, 0]), float(cal.camera.focal_std_px)
    err = f / truth_px - 1
    if abs(err) <= 0.01:
        return
    vague = [w for w in cal.warnings if "cannot pin the focal length down to 1 %" in w]
    assert vague and std > 0.01 * f, f"{path.name}: {100 * err:+.2f} % off, stated +-{100 * std / f:.2f} %, not flagged"
    assert abs(f - truth_px) < 2 * std, f"{path.name}: {100 * err:+.2f} % off, beyond twice its +-{100 * std / f:.2f} %"


@pytest.mark.parametrize("name", PHONE_VIEWS)
def test_phone_view_alone(name, phone_fx):
    _case(PHONE / name, BOARD_12, phone_fx)


@pytest.mark.parametrize("name", LEFT_VIEWS)
def test_opencv_left_view_alone(name):
    _case(LEFT / name, BoardSpec(9, 6, 0.025), 535.916)


@pytest.mark.parametrize("name", ["IMG_0214.jpg", "IMG_0217.jpg"])
def test_birdseye_photo_alone(name):
    xml = BIRDSEYE / "intrinsics.xml"
    if not xml.exists():
        pytest.skip(f"test data {xml} is absent (see ../shared/data/README.md)")
    _case(BIRDSEYE / name, BOARD_12, float(adapt_intrinsics(load_camera_file(xml), (1200, 1600))[0].K[0, 0]))
