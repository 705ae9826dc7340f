"""calibration.Camera: the one camera type, its validation, equality and pose, and the types that carry it."""

import math

import cv2
import numpy as np
import pytest

from calibration import BoardSpec, Camera, CameraIntrinsics, adapt_intrinsics, calibrate_single_view, load_camera_file
from calibration import write_camera_file
from calib_synth import look_at, render_board

K = np.array([[800.0, 0, 319.5], [0, 800.0, 239.5], [0, 0, 1]])


def test_the_scene_camera_is_the_calibration_camera():
    import pipeline.scene

    assert pipeline.scene.Camera is Camera


def test_arrays_are_float64_read_only_and_distortion_padded():
    cam = Camera(K.astype(np.float32), [0.1, -0.02], (640, 480), np.eye(4), "test", focal_std_px=np.float32(3))
    assert cam.K.dtype == np.float64 and not cam.K.flags.writeable
    assert cam.dist_coeffs.tolist() == pytest.approx([0.1, -0.02, 0, 0, 0])
    assert not cam.cam_from_floor.flags.writeable
    assert type(cam.focal_std_px) is float and cam.size_wh == (640, 480)
    with pytest.raises(ValueError):
        cam.dist_coeffs[0] = 1.0


def test_bad_values_are_named():
    with pytest.raises(ValueError, match=r"`K` must have shape \(3, 3\)"):
        Camera(np.eye(2), np.zeros(5), (640, 480), None, "x")
    with pytest.raises(ValueError, match="`dist_coeffs` must be finite"):
        Camera(K, [np.nan, 0, 0, 0, 0], (640, 480), None, "x")
    with pytest.raises(ValueError, match=r"`cam_from_floor` must have shape \(4, 4\)"):
        Camera(K, np.zeros(5), (640, 480), np.eye(3), "x")
    with pytest.raises(ValueError, match=r"`size_wh` must be positive, got \(640, -1\)$"):
        Camera(K, np.zeros(5), (640, -1), None, "x")
    # an unknown size (a camera file without image_width/height) is for intrinsics alone
    assert Camera(K, np.zeros(5), (0, 0), None, "camera_file:c.yml").size_wh == (0, 0)
    with pytest.raises(ValueError, match=r"\(0, 0\), an unknown size, only for a camera without pose"):
        Camera(K, np.zeros(5), (0, 0), np.eye(4), "x")


def test_equality_compares_contents_and_pose():
    a = Camera(K, np.zeros(5), (640, 480), np.eye(4), "board", 2.0)
    assert a == Camera(K.copy(), np.zeros(4), (640, 480), np.eye(4), "board", 2.0)
    assert a != Camera(K, np.zeros(5), (640, 480), np.eye(4), "board", 2.5)
    assert a != Camera(K, np.zeros(5), (640, 480), np.diag([1.0, 1, 1, 1]) + np.eye(4, k=3), "board", 2.0)
    assert a != Camera(K, np.zeros(5), (640, 480), None, "board", 2.0)
    assert Camera(K, np.zeros(5), (640, 480), None, "x") == Camera(K, np.zeros(5), (640, 480), None, "x")
    assert a != "a camera"
    with pytest.raises(TypeError):
        hash(a)


def test_pose_properties_and_project_agree_with_opencv():
    T = look_at((0.5, -2.0, 1.6), (0.5, 1.0, 0.0))
    cam = Camera(K, [-0.2, 0.05, 0.001, -0.002, 0.0], (640, 480), T, "test")
    assert cam.height_m == pytest.approx(1.6)
    assert cam.center_floor_m == pytest.approx([0.5, -2.0, 1.6])
    pts = np.array([[0.0, 0.0, 0.0], [1.0, 0.5, 0.0], [0.3, 1.2, 0.4]])
    ref, _ = cv2.projectPoints(pts, cv2.Rodrigues(cam.R)[0], cam.t, cam.K, cam.dist_coeffs)
    assert cam.project(pts) == pytest.approx(ref.reshape(-1, 2), abs=1e-9)
    behind = cam.project(np.array([[0.5, -4.0, 1.6]]))
    assert np.isnan(behind).all()


def test_a_camera_without_pose_says_so():
    cam = Camera(K, np.zeros(5), (640, 480), None, "calibrate")
    with pytest.raises(ValueError, match=r"this camera \(calibrate\) has no floor pose: calibrate it against the board"):
        cam.height_m
    with pytest.raises(ValueError, match="has no floor pose"):
        cam.project(np.zeros((1, 3)))


def test_camera_file_intrinsics_are_a_camera_without_pose_plus_notes(tmp_path):
    path = write_camera_file(tmp_path / "cam.yaml", Camera(K, [0.1, 0, 0, 0, 0], (640, 480), None, "truth"))
    intr = load_camera_file(path)
    assert intr.camera == Camera(K, [0.1, 0, 0, 0, 0], (640, 480), None, "camera_file:cam.yaml")
    assert (intr.K is intr.camera.K, intr.size_wh, intr.source) == (True, (640, 480), "camera_file:cam.yaml")
    (half,) = adapt_intrinsics(intr, (320, 240))
    assert half.camera.cam_from_floor is None and half.K[0, 0] == 400.0 and half.notes == ("scaled K by 0.5 from 640x480 to 320x240",)
    with pytest.raises(TypeError, match="`camera` must be a calibration.Camera without pose"):
        CameraIntrinsics(Camera(K, np.zeros(5), (640, 480), np.eye(4), "x"))
    with pytest.raises(TypeError, match="`camera` must be a calibration.Camera without pose"):
        CameraIntrinsics(K)


def test_single_view_calibration_carries_a_posed_camera():
    size = (960, 720)
    f = 900.0
    Kt = np.array([[f, 0, (size[0] - 1) / 2], [0, f, (size[1] - 1) / 2], [0, 0, 1]])
    T = look_at((0.3, -1.2, 1.4), (0.1, 0.1, 0.0))
    img = render_board(9, 6, 0.04, Kt, T, size, supersample=2, noise=1.0, seed=1)
    spec = BoardSpec(9, 6, 0.04)
    cal = calibrate_single_view(img, spec, camera_file=CameraIntrinsics(Camera(Kt, np.zeros(5), size, None, "truth")))
    cam = cal.camera
    assert isinstance(cam, Camera) and cam.intrinsics_source == "camera_file" and cam.focal_std_px is None
    assert cam.K == pytest.approx(Kt) and cam.size_wh == size
    assert cam.height_m == pytest.approx(-(T[:3, :3].T @ T[:3, 3])[2], rel=0.01)
    assert cal.corners_px.shape == (54, 2) and math.isfinite(cal.reprojection_rms_px)
