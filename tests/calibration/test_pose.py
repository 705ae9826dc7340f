import math

import cv2
import numpy as np
import pytest

from calib_synth import DATA, look_at, need, project, render_board
from calibration import BoardSpec, PoseImplausible, detect_corners, max_plausible_rms_px, solve_floor_pose

SIZE = (1280, 960)
K = np.array([[1100.0, 0, 639.5], [0, 1100.0, 479.5], [0, 0, 1]])


@pytest.mark.parametrize("center", [(0.4, -0.8, 0.7), (-0.6, -0.5, 1.1), (0.1, -1.2, 0.5)])
def test_synthetic_pose_recovered(center):
    spec = BoardSpec(9, 6, 0.03)
    tgt = np.array([0.12, 0.075, 0])
    T = look_at(tgt + center, tgt)
    img = render_board(9, 6, 0.03, K, T, SIZE)
    det = detect_corners(img, spec)
    pose = solve_floor_pose(det.corners_px, spec, K, np.zeros(5))
    assert pose.rms_px < 0.3
    n_true, n_est = T[:3, 2], pose.cam_from_floor[:3, 2]
    assert math.degrees(math.acos(np.clip(n_true @ n_est, -1, 1))) < 1.0
    assert pose.height_m == pytest.approx(center[2], rel=0.01)
    np.testing.assert_allclose(pose.cam_from_floor[:3, 3], T[:3, 3], atol=0.01)


def test_wrong_intrinsics_are_implausible():
    spec = BoardSpec(12, 12, 0.02)
    img = cv2.imread(str(need(DATA / "learning-opencv3" / "birdseye" / "IMG_0214.jpg")), 0)
    det = detect_corners(img, spec)
    K_bad = np.array([[600.0, 0, 599.5], [0, 600.0, 799.5], [0, 0, 1]])  # a third of the real focal
    with pytest.raises(PoseImplausible, match=r"reprojects with RMS \d+\.\d+ px \(limit \d\.\d+ px\).*arlayout calibrate"):
        solve_floor_pose(det.corners_px, spec, K_bad, np.zeros(5))


def test_mirrored_corner_order_puts_camera_below_floor():
    spec = BoardSpec(9, 6, 0.03)
    tgt = np.array([0.12, 0.075, 0])
    T = look_at(tgt + [0.4, -0.8, 0.7], tgt)
    c = project(K, T, spec.object_points()).reshape(6, 9, 2)[:, ::-1].reshape(-1, 2)
    with pytest.raises(PoseImplausible, match="below the floor"):
        solve_floor_pose(c, spec, K, np.zeros(5))


def test_rms_limit_rule():
    spec = BoardSpec(3, 3, 0.03)
    g = spec.grid_points()
    assert max_plausible_rms_px(g * 10.0, spec) == pytest.approx(1.0)
    assert max_plausible_rms_px(g * 1.0, spec) == pytest.approx(0.5)
    assert max_plausible_rms_px(g * 100.0, spec) == pytest.approx(3.0)


def test_corner_count_must_match():
    with pytest.raises(ValueError, match=r"`corners_px` must have shape \(54, 2\)"):
        solve_floor_pose(np.zeros((10, 2)), BoardSpec(9, 6, 0.03), K, np.zeros(5))
