"""The photo's look applied to the rendered layer (pipeline.look, composite_look, estimate_photo_light); real EGL."""

from dataclasses import replace

import numpy as np
import pytest
import trimesh

from calibration.board_photometry import PAPER_ALBEDO, measure_board, response_from_levels
from pipeline.composite import composite_look
from pipeline.look import PhotoLook, estimate_look, linear_lighting
from pipeline.render import RenderObject, render_objects
from pipeline.scene import Board


def _room(seed):
    from models.synthroom import random_camera, random_photo_spec, render_room

    rng = np.random.default_rng(seed)
    spec = random_photo_spec(rng)
    cam = random_camera(rng, (1280, 960), room=spec, board_distance_m=(1.3, 2.3), min_square_px=12)
    photo = render_room(spec, cam)
    cols, rows, sq = spec.board
    obj = np.array([[i * sq, j * sq, 0.0] for j in range(rows) for i in range(cols)])
    return spec, cam, photo, Board(cols, rows, sq, cam.project(obj), 0.0, "synthetic")


@pytest.fixture(scope="module")
def room():
    return _room(5)


def _flat(size_m, albedo_u8, z=0.0):
    m = trimesh.creation.box((size_m, size_m, 0.002))
    m.apply_translation((0.15, 0.1, z + 0.001))
    m.visual.face_colors = [*albedo_u8, 255]
    m.metadata["albedo"] = "linear"
    return RenderObject(m, np.eye(4))


@pytest.mark.parametrize("key_dir", [(0.0, 0.0, -1.0), (0.6, 0.3, -1.0)])
def test_a_paper_albedo_piece_maps_to_the_papers_levels(room, key_dir):
    spec, cam, photo, board = room
    look = PhotoLook(response_from_levels((40, 38, 30), (210, 190, 160), 2.3))
    paper = round(255 * PAPER_ALBEDO)
    rr = render_objects(cam, [_flat(0.3, (paper,) * 3)], light=linear_lighting(key_dir, 0.3), shadows=False,
                        contact_strength=0.0, ssaa=2)
    out = composite_look(photo.image, rr, np.zeros(photo.image.shape[:2], bool), look)
    inner = rr.alpha >= 1.0
    assert inner.sum() > 500
    assert np.abs(np.median(out[inner], axis=0) - [210, 190, 160]).max() <= 4


def test_blur_and_noise_applied_match_the_measured_ones(room):
    spec, cam, photo, board = room
    look = estimate_look(photo.image, cam, board)
    # the board as a piece: paper and toner where the photo has them
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
    from realism import board_piece

    rr = render_objects(cam, [board_piece(board, look, photo.image, cam)], light=linear_lighting((0, 0, -1), 0.4),
                        shadows=False, contact_strength=0.0, ssaa=2)
    out = composite_look(photo.image, rr, np.zeros(photo.image.shape[:2], bool), look)
    corners = cam.project(board.object_points_m()).reshape(board.rows, board.cols, 2)
    a, b = measure_board(photo.image, corners), measure_board(out, corners)
    assert b.rise_px == pytest.approx(a.rise_px, rel=0.15)
    assert b.noise_std == pytest.approx(a.noise_std, rel=0.2)
    assert np.abs(b.white_rgb - a.white_rgb).max() <= 3


def test_the_lamp_is_found_from_the_floors_falloff(room):
    from pipeline.light import estimate_photo_light
    from models.synthroom import light_truth

    spec, cam, photo, board = room
    look = estimate_look(photo.image, cam, board)
    pl = estimate_photo_light(photo.image, photo.floor_mask, cam, look, board=board)
    assert pl.source == "floor falloff"
    d = np.asarray(pl.lighting.key_dir_floor) / np.linalg.norm(pl.lighting.key_dir_floor)
    err = np.degrees(np.arccos(d @ light_truth(spec)["direction_floor"]))
    assert err <= 15.0


def _level_camera(size_wh=(640, 480)):
    """A camera 1.5 m high at (0, -3) looking along +y, 10 degrees down."""
    from pipeline.scene import Camera

    w, h = size_wh
    pitch = np.radians(10)
    fwd = np.array([0, np.cos(pitch), -np.sin(pitch)])
    right = np.array([1.0, 0, 0])
    down = np.cross(fwd, right)
    R = np.stack([right, down, fwd])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = -R @ np.array([0, -3.0, 1.5])
    return Camera(np.array([[500.0, 0, (w - 1) / 2], [0, 500, (h - 1) / 2], [0, 0, 1]]), np.zeros(5), size_wh, T, "test")


def test_a_bright_region_above_the_horizon_is_a_ceiling_lamp():
    from calibration.board_photometry import default_response
    from pipeline.light import CEILING_M, estimate_photo_light

    cam = _level_camera()
    img = np.full((480, 640, 3), 90, np.uint8)
    u, v = 400, 40
    img[v - 10:v + 11, u - 10:u + 11] = 255
    ray = cam.R.T @ np.linalg.inv(cam.K) @ np.array([u, v, 1.0])
    c = cam.center_floor_m
    lamp = c + (CEILING_M - c[2]) / ray[2] * ray
    floor = np.zeros((480, 640), bool)
    floor[300:] = True
    pl = estimate_photo_light(img, floor, cam, PhotoLook(default_response()), target_xy_m=(0.0, 0.0))
    assert pl.source == "lamp"
    assert np.abs(np.asarray(pl.lamp_m) - lamp).max() < 0.05
    d = np.asarray(pl.lighting.key_dir_floor)
    assert np.allclose(d / np.linalg.norm(d), -lamp / np.linalg.norm(lamp), atol=0.02)  # towards the target


def test_the_composite_leaves_untouched_pixels_alone(room):
    spec, cam, photo, board = room
    look = estimate_look(photo.image, cam, board)
    rr = render_objects(cam, [_flat(0.2, (120, 60, 30))], light=linear_lighting((0.3, 0.2, -1), 0.4), ssaa=1)
    out = composite_look(photo.image, rr, photo.floor_mask, look, seed=3)
    far = np.ones(rr.alpha.shape, bool)
    far[max(0, np.nonzero(rr.alpha)[0].min() - 40):, :] = False  # rows above the piece and its shadow
    assert np.array_equal(out[far], photo.image[far])
    assert np.array_equal(out, composite_look(photo.image, rr, photo.floor_mask, look, seed=3))


def test_bad_strength_is_refused(room):
    from pipeline.composite import CompositeError

    spec, cam, photo, board = room
    rr = render_objects(cam, [], light=linear_lighting((0, 0, -1), 0.4))
    with pytest.raises(CompositeError, match="shadow_strength"):
        composite_look(photo.image, rr, photo.floor_mask, estimate_look(photo.image, cam, None), shadow_strength=2)


def test_camera_look_checks_its_values():
    from models.synthroom import CameraLook, SynthError

    with pytest.raises(SynthError, match="bad CameraLook"):
        CameraLook(gamma=5.0)
    with pytest.raises(SynthError, match="jpeg_quality"):
        CameraLook(jpeg_quality=0)
