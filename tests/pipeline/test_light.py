"""Light estimation: ambient from the floor, key light from a bright window, overrides."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.light import LightEstimateError, default_key_dir, estimate_lighting
from pipeline.render import DEFAULT_LIGHTING

from tests.pipeline.test_render import make_camera


def _photo(floor_rgb, wall_rgb=(120, 120, 120), size=(320, 240)):
    cam = make_camera(size, eye=(0.0, -3.0, 1.4), target=(0.0, 0.0, 0.6))
    w, h = size
    img = np.empty((h, w, 3), np.uint8)
    mask = np.zeros((h, w), bool)
    mask[int(0.6 * h):] = True
    img[:] = wall_rgb
    img[mask] = floor_rgb
    return img, mask, cam


def test_ambient_follows_the_floor_colour_and_brightness():
    warm = estimate_lighting(*_photo((200, 160, 110)))
    cool = estimate_lighting(*_photo((110, 150, 200)))
    assert warm.ambient_rgb[0] > 1.05 > warm.ambient_rgb[2]
    assert cool.ambient_rgb[2] > 1.05 > cool.ambient_rgb[0]
    dark = estimate_lighting(*_photo((60, 60, 60)))
    bright = estimate_lighting(*_photo((200, 200, 200)))
    assert dark.ambient < bright.ambient and dark.key_intensity < bright.key_intensity
    assert dark.source == "floor" and np.allclose(dark.ambient_rgb, 1.0, atol=1e-6)


def test_without_a_bright_source_the_key_light_is_the_camera_relative_default():
    img, mask, cam = _photo((150, 150, 150))
    light = estimate_lighting(img, mask, cam)
    assert light.source == "floor"
    assert np.allclose(light.key_dir_floor, default_key_dir(cam))
    d = np.asarray(light.key_dir_floor)
    assert d[2] < 0 and d[:2] @ cam.R[2, :2] > 0  # down and away from the camera: shadows fall behind objects


@pytest.mark.parametrize("side", ["left", "right"])
def test_a_bright_window_sets_the_key_light_direction(side):
    img, mask, cam = _photo((150, 150, 150))
    h, w = mask.shape
    cols = slice(10, 70) if side == "left" else slice(w - 70, w - 10)
    img[20:80, cols] = 255  # a window in the wall, above the horizon
    light = estimate_lighting(img, mask, cam)
    assert light.source == "estimated"
    d = np.asarray(light.key_dir_floor)
    right = cam.R[0, :2]
    # light from a window on the left travels to the right, and the other way round
    assert (d[:2] @ right > 0) == (side == "left")
    assert d[2] < 0


def test_bright_floor_reflections_are_not_light_sources():
    img, mask, cam = _photo((150, 150, 150))
    img[200:230, 100:200] = 255  # a specular patch on the floor
    assert estimate_lighting(img, mask, cam).source == "floor"


def test_overrides_win():
    img, mask, cam = _photo((150, 150, 150))
    light = estimate_lighting(img, mask, cam, override={"key_dir_floor": (0.0, 1.0, -1.0), "ambient": 0.2})
    assert light.source == "override" and light.key_dir_floor == (0.0, 1.0, -1.0) and light.ambient == 0.2
    assert light.to_dict()["source"] == "override"


def test_no_floor_pixels_keep_the_defaults():
    img, mask, cam = _photo((150, 150, 150))
    light = estimate_lighting(img, np.zeros_like(mask), cam)
    assert light.ambient == DEFAULT_LIGHTING.ambient and light.source == "default"


def test_light_estimate_errors():
    img, mask, cam = _photo((150, 150, 150))
    with pytest.raises(LightEstimateError, match="unknown light override"):
        estimate_lighting(img, mask, cam, override={"sun": 1})
    with pytest.raises(LightEstimateError, match="bad light override"):
        estimate_lighting(img, mask, cam, override={"key_dir_floor": (0, 0, 1)})
    with pytest.raises(LightEstimateError, match="must be a \\(H, W, 3\\) uint8"):
        estimate_lighting(img.astype(float), mask, cam)
    with pytest.raises(LightEstimateError, match="bool array"):
        estimate_lighting(img, mask[:10], cam)
    with pytest.raises(LightEstimateError, match="estimate with the photo's own camera"):
        estimate_lighting(img, mask, make_camera((640, 480)))


def test_lighting_colours_are_checked():
    from pipeline.render import Lighting

    with pytest.raises(ValueError, match="`ambient_rgb` must be 3 numbers in \\[0, 2\\]"):
        Lighting(ambient_rgb=(3.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="`key_rgb` must be 3 numbers in \\[0, 2\\]"):
        Lighting(key_rgb=(1.0, 1.0))
