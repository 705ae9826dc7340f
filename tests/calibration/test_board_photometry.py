"""The board as a light meter (calibration.board_photometry) on synthetic photos with a known camera look."""

from dataclasses import replace

import numpy as np
import pytest

from calibration.board_photometry import (BoardPhotometryError, Response, jpeg_quality_from_table, measure_board,
                                          response_from_levels, sigma_for_rise)


def _room(seed, **look):
    from models.synthroom import random_camera, random_photo_spec, render_room

    rng = np.random.default_rng(seed)
    spec = random_photo_spec(rng)
    if look:
        spec = replace(spec, look=replace(spec.look, **look))
    cam = random_camera(rng, (1280, 960), room=spec, board_distance_m=(1.3, 2.3), min_square_px=12)
    photo = render_room(spec, cam)
    cols, rows, sq = spec.board
    obj = np.array([[i * sq, j * sq, 0.0] for j in range(rows) for i in range(cols)])
    return spec, cam, photo, cam.project(obj).reshape(rows, cols, 2)


@pytest.fixture(scope="module")
def rooms():
    return [_room(s, jpeg_quality=None) for s in (0, 3, 4)]


def test_blur_noise_and_light_colour_are_recovered(rooms):
    from models.synthroom import light_truth

    for spec, cam, photo, corners in rooms:
        bp = measure_board(photo.image, corners)
        assert bp.blur_sigma_px == pytest.approx(spec.look.blur_sigma_px, rel=0.15, abs=0.15)
        assert bp.noise_std == pytest.approx(spec.look.noise_std, rel=0.2)
        est, true = np.array(bp.response.illuminant_rgb()), np.array(light_truth(spec)["illuminant_rgb"])
        assert np.abs(est - true).max() < 0.04, (est, true)


def test_the_response_between_toner_and_paper_is_recovered(rooms):
    for spec, cam, photo, corners in rooms:
        bp = measure_board(photo.image, corners)
        L = spec.look
        # the true levels of radiance t (relative to the paper) and the estimated ones, from toner to paper
        paper = ((bp.white_rgb - L.offset) / (255 - L.offset)) ** L.gamma
        t = np.linspace((bp.black_rgb.mean() / bp.white_rgb.mean()) ** L.gamma, 1.0, 9)
        true = L.offset + (255 - L.offset) * (t[:, None] * paper) ** (1 / L.gamma)
        # (the gamma is the least certain part: half-way between the edges' estimate and 2.2)
        assert abs(bp.response.gamma - L.gamma) < 0.35
        assert np.abs(bp.response.from_linear(t) - true).max() < 10.0


def test_the_response_inverts_itself_on_every_level():
    r = Response((3.0, 0.0, 1.0), (200.0, 180.0, 220.0), 2.4)
    y = np.arange(256.0)[:, None].repeat(3, 1)
    assert np.allclose(r.from_linear(r.to_linear(y)), y)


def test_a_wider_rise_needs_a_wider_gaussian():
    assert sigma_for_rise(0.5) == 0.0
    assert 0 < sigma_for_rise(1.5) < sigma_for_rise(3.0) < sigma_for_rise(6.0)


def test_jpeg_quality_is_read_from_the_table():
    import cv2

    from pipeline.look import read_jpeg_quality

    assert jpeg_quality_from_table(np.full(64, 1)) == 100
    img = np.random.default_rng(0).integers(0, 255, (64, 64, 3), dtype=np.uint8)
    for q in (60, 77, 95):
        ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, q])
        import tempfile
        from pathlib import Path

        with tempfile.TemporaryDirectory() as d:
            p = Path(d) / "x.jpg"
            p.write_bytes(buf.tobytes())
            assert read_jpeg_quality(p) == q
            png = Path(d) / "x.png"
            cv2.imwrite(str(png), img)
            assert read_jpeg_quality(png) is None


def test_bad_inputs_are_named():
    with pytest.raises(BoardPhotometryError, match="brighter than the toner"):
        response_from_levels((100, 100, 100), (90, 200, 200), 2.2)
    with pytest.raises(BoardPhotometryError, match="must be a"):
        measure_board(np.zeros((10, 10), np.uint8), np.zeros((2, 2, 2)))
    with pytest.raises(BoardPhotometryError, match="grid"):
        measure_board(np.zeros((10, 10, 3), np.uint8), np.zeros((4, 2)))
    g = np.stack(np.meshgrid(np.arange(5) * 4.0 + 20, np.arange(4) * 4.0 + 20), -1)
    with pytest.raises(BoardPhotometryError, match="get closer"):
        measure_board(np.zeros((64, 64, 3), np.uint8), g)
    with pytest.raises(BoardPhotometryError, match="64 entries"):
        jpeg_quality_from_table(np.ones(10))
    with pytest.raises(BoardPhotometryError, match="no contrast"):
        measure_board(np.full((200, 200, 3), 128, np.uint8), np.stack(np.meshgrid(np.arange(5) * 20.0 + 40,
                                                                                  np.arange(4) * 20.0 + 40), -1))
