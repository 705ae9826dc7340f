"""Alignment of renders with the photo: the virtual board against the detected corners, objects against the floor."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from pipeline.meshes import KNOWN_CLASSES, SMALL_OBJECT_CLASSES, furniture_mesh
from pipeline.render import BoardAlignmentError, RenderObject, board_alignment_px, board_mesh, render_objects
from pipeline.render.board import _BOARD_LIGHT, _board_gray
from pipeline.render.lens import _distortion_maps
from pipeline.scene import Board, Camera, board_object_points

from tests.pipeline.test_render import SIZES, make_camera

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data"
BIRDSEYE = DATA / "learning-opencv3" / "birdseye"
DIST = np.array([-0.22, 0.06, 0.0008, -0.0006, 0.0])


def _ideal_board(cam, cols=9, rows=6, sq=0.04):
    return Board(cols, rows, sq, cam.project(board_object_points(cols, rows, sq)), 0.0, "ideal")


@pytest.mark.parametrize("dist", [None, DIST], ids=["pinhole", "distorted"])
def test_virtual_board_lands_on_ideal_corners(dist):
    cam = make_camera((640, 480), dist=dist, eye=(0.6, -1.0, 0.8), target=(0.15, 0.1, 0.0))
    rms, err = board_alignment_px(cam, _ideal_board(cam), return_errors=True)
    assert rms < 0.2 and np.abs(err).max() < 0.35


@pytest.mark.parametrize("ssaa", [1, 2])
@pytest.mark.parametrize("dist", [None, DIST], ids=["pinhole", "distorted"])
def test_the_windowed_board_render_equals_the_full_frame_render(dist, ssaa):
    # the measurement renders only the window around the board; every pixel must be what a full-frame
    # render of the same board gives (zero outside the window), so the measured corners cannot change
    cam = make_camera((800, 600), dist=dist, eye=(0.9, -1.2, 0.9), target=(0.1, 0.1, 0.0))
    board = _ideal_board(cam)
    rr = render_objects(cam, [RenderObject(board_mesh(board.cols, board.rows, board.square_m), np.eye(4))],
                        light=_BOARD_LIGHT, shadows=False, contact_strength=0.0, ssaa=ssaa, split=False)
    full = (rr.color.mean(-1) * rr.alpha).astype(np.float32)
    win = _board_gray(cam, board, ssaa=ssaa)
    assert full.any() and 0 < np.count_nonzero(win) < 0.5 * win.size
    np.testing.assert_array_equal(win, full)


def test_a_board_partly_off_the_frame_is_windowed_like_the_full_frame():
    cam = make_camera((320, 240), dist=DIST, eye=(0.1, -0.25, 0.3), target=(0.2, 0.2, 0.0))
    board = _ideal_board(cam)
    rr = render_objects(cam, [RenderObject(board_mesh(board.cols, board.rows, board.square_m), np.eye(4))],
                        light=_BOARD_LIGHT, shadows=False, contact_strength=0.0, ssaa=2, split=False)
    full = (rr.color.mean(-1) * rr.alpha).astype(np.float32)
    # the board's print runs off at least one edge of the frame
    assert full[0].any() or full[-1].any() or full[:, 0].any() or full[:, -1].any()
    np.testing.assert_array_equal(_board_gray(cam, board, ssaa=2), full)


def test_a_misplaced_camera_shows_as_misalignment():
    cam = make_camera((640, 480), eye=(0.6, -1.0, 0.8), target=(0.15, 0.1, 0.0))
    board = _ideal_board(cam)
    K = cam.K.copy()
    K[0, 2] += 2.0  # principal point off by 2 px: the render moves, the detection does not
    off = Camera(K, cam.dist_coeffs, cam.size_wh, cam.cam_from_floor, "test")
    assert board_alignment_px(off, board) == pytest.approx(2.0, abs=0.25)


def test_board_off_the_image_is_a_named_error():
    cam = make_camera((320, 240), eye=(0.6, -1.0, 0.8), target=(3.0, 0.1, 0.0))
    board = Board(9, 6, 0.04, np.zeros((54, 2)), 0.0)
    with pytest.raises(BoardAlignmentError, match="project outside the image"):
        board_alignment_px(cam, board)


def test_board_mesh_colours_match_the_print():
    m = board_mesh(3, 2, 0.5)
    centre = m.triangles_center
    black = m.visual.face_colors[:, 0] == 0
    # the square just below-left of the first inner corner is black, its neighbours white
    assert black[np.all(np.abs(centre[:, :2] - [-0.25, -0.25]) < 0.26, axis=1)].all()
    assert not black[np.all(np.abs(centre[:, :2] - [0.25, -0.25]) < 0.26, axis=1)].any()


def _synthetic_photo(dist):
    from models.synthroom import random_camera, random_room_spec, render_room

    rng = np.random.default_rng(11)
    spec = random_room_spec(rng, shape="rect")
    cam = random_camera(rng, (800, 600), room=spec, board_distance_m=(1.6, 2.2), min_square_px=10)
    photo = render_room(spec, cam).image
    if dist is None:
        return photo, cam
    # the same room through a lens: each distorted pixel samples the pinhole photo where its ray went
    cam_d = Camera(cam.K, dist, cam.size_wh, cam.cam_from_floor, "synthetic")
    map_x, map_y, (left, top, _, _) = _distortion_maps(cam_d)
    photo_d = cv2.remap(photo, map_x - left, map_y - top, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return photo_d, cam_d


@pytest.mark.parametrize("dist", [None, DIST], ids=["pinhole", "distorted"])
def test_board_alignment_on_synthetic_photos_is_under_a_pixel(tmp_path, dist):
    from calibration import BoardSpec, calibrate_single_view

    photo, truth = _synthetic_photo(dist)
    f = tmp_path / "cam.yaml"
    fs = cv2.FileStorage(str(f), cv2.FILE_STORAGE_WRITE)
    fs.write("image_width", truth.size_wh[0])
    fs.write("image_height", truth.size_wh[1])
    fs.write("camera_matrix", truth.K)
    fs.write("distortion_coefficients", np.asarray(truth.dist_coeffs, float).reshape(1, -1))
    fs.release()
    cal = calibrate_single_view(photo, BoardSpec(9, 6, 0.04), camera_file=f)
    cam = cal.camera
    board = Board(9, 6, 0.04, cal.corners_px, cal.reprojection_rms_px, cal.detector)
    assert board_alignment_px(cam, board) < 1.0


@pytest.mark.skipif(not (BIRDSEYE / "IMG_0214.jpg").is_file(), reason="shared data learning-opencv3/birdseye is absent")
def test_board_alignment_on_img_0214_with_the_books_intrinsics():
    from pipeline.imageio import read_photo
    from pipeline.run import RunOptions, calibrate_stage

    rgb = read_photo(BIRDSEYE / "IMG_0214.jpg").rgb
    cam, board, _ = calibrate_stage(rgb, RunOptions(board="12x12", square="0.02", camera_file=str(BIRDSEYE / "intrinsics.xml")))
    assert np.any(cam.dist_coeffs != 0)
    assert board_alignment_px(cam, board) < 1.0


# --- contact: objects stand on the floor where their footprint projects ------------------------

FLOOR_CLASSES = [c for c in KNOWN_CLASSES if c not in SMALL_OBJECT_CLASSES and c != "table"]


@pytest.mark.parametrize(("ssaa", "split"), [(2, False), (1, True)], ids=["ssaa2", "split"])
@pytest.mark.parametrize("dist", [None, DIST], ids=["pinhole", "distorted"])
def test_silhouettes_meet_the_floor_at_their_footprint(dist, ssaa, split):
    cam = make_camera((640, 480), dist=dist, eye=(0.3, -3.2, 1.5), target=(0.0, 0.0, 0.3))
    for cls in FLOOR_CLASSES:
        size = SIZES[cls]
        mesh = furniture_mesh(cls, size)
        T = np.eye(4)
        T[:2, 3] = (0.1, 0.15)
        alpha = render_objects(cam, [RenderObject(mesh, T)], shadows=False, contact_strength=0.0, ssaa=ssaa,
                               split=split).alpha
        # the contact points: vertices within 3 mm of the floor (parts are kept apart by a fraction of a millimetre)
        base = mesh.vertices[mesh.vertices[:, 2] < 0.003] + [0.1, 0.15, 0.0]
        assert len(base) >= 3, cls
        uv = cam.project(np.c_[base[:, :2], np.zeros(len(base))])
        u, v = uv[np.argmax(uv[:, 1])]  # the lowest contact point in the image: nothing of the object lies below it
        rows, cols = np.nonzero(alpha > 0.5)
        assert len(rows), cls
        # the silhouette reaches the contact point (a pixel at least a quarter covered within 1 px of it) ...
        # (the split render point-samples the silhouette at pixel centres: up to half a pixel more at corners)
        r4, c4 = np.nonzero(alpha >= 0.25)
        assert np.hypot(c4 - u, r4 - v).min() <= (1.5 if split else 1.0), cls
        # ... and goes no further down: nothing sinks into the floor or floats above it
        assert rows.max() <= v + 1.0, (cls, rows.max(), v)
