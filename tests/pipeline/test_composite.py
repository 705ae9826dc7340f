"""Compositing: shadows only on the floor, furniture alpha-composited, everything else untouched."""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.synthroom import random_camera, random_room_spec, render_room
from pipeline.composite import CompositeError, composite, floor_shading
from pipeline.meshes import furniture_mesh
from pipeline.render import Lighting, RenderObject, RenderResult, render_objects


@pytest.fixture(scope="module")
def furnished():
    rng = np.random.default_rng(4)
    spec = random_room_spec(rng, shape="rect")
    cam = random_camera(rng, (480, 360), room=spec, board_distance_m=(2.5, 3.5), min_square_px=4)
    photo = render_room(spec, cam)
    # a table and a chair beside the board, facing the camera
    fwd = cam.R[2, :2] / np.linalg.norm(cam.R[2, :2])
    right = cam.R[0, :2] / np.linalg.norm(cam.R[0, :2])
    centre = np.array([0.16, 0.1])
    yaw = math.atan2(-fwd[1], -fwd[0]) - math.pi / 2
    objs = []
    for cls, size, off in (("coffee_table", (0.9, 0.5, 0.45), (0.0, 0.6)), ("chair", (0.45, 0.5, 0.9), (0.8, 0.1))):
        T = np.eye(4)
        T[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
        T[:2, 3] = centre + right * off[0] + fwd * off[1]
        objs.append(RenderObject(furniture_mesh(cls, size), T))
    light = Lighting(key_dir_floor=(*(0.8 * right), -1.0))
    render = render_objects(cam, objs, light=light)
    return photo, render


def test_pixels_off_the_floor_without_furniture_are_unchanged(furnished):
    photo, render = furnished
    out = composite(photo.image, render, photo.floor_mask)
    keep = ~photo.floor_mask & (render.alpha == 0)
    assert keep.sum() > 1000
    assert np.array_equal(out[keep], photo.image[keep])
    assert out.dtype == np.uint8 and out.shape == photo.image.shape


def test_shadows_darken_the_floor_and_only_the_floor(furnished):
    photo, render = furnished
    out = composite(photo.image, render, photo.floor_mask).astype(int)
    src = photo.image.astype(int)
    free = render.alpha == 0
    darker = (out.sum(-1) < src.sum(-1) - 6) & free
    assert darker.sum() > 200  # a visible shadow on the floor next to the furniture
    assert not np.any(darker & ~photo.floor_mask)
    # pixels the renderer says are in shadow got darker by about that ratio
    shaded = free & photo.floor_mask & (render.shadow < 0.8) & (render.contact > 0.999)
    assert shaded.sum() > 50
    ratio = out[shaded].sum(-1) / np.maximum(src[shaded].sum(-1), 1)
    assert np.allclose(ratio, render.shadow[shaded], atol=0.05)


def test_shadow_and_contact_strength_zero_leave_the_floor_alone(furnished):
    photo, render = furnished
    out = composite(photo.image, render, photo.floor_mask, shadow_strength=0.0, contact_strength=0.0)
    free = render.alpha == 0
    assert np.array_equal(out[free], photo.image[free])
    half = composite(photo.image, render, photo.floor_mask, shadow_strength=0.5, contact_strength=0.0)
    full = composite(photo.image, render, photo.floor_mask, contact_strength=0.0)
    m = free & photo.floor_mask & (render.shadow < 0.8)
    assert np.all(half[m].astype(int).sum(-1) >= full[m].astype(int).sum(-1))


def test_furniture_covers_the_photo_where_opaque(furnished):
    photo, render = furnished
    out = composite(photo.image, render, photo.floor_mask)
    solid = render.alpha == 1.0
    assert solid.sum() > 500
    want = np.rint(render.color[solid] * 255)
    assert np.abs(out[solid].astype(int) - want).max() <= 1


def test_alpha_compositing_is_linear_in_alpha():
    h, w = 4, 6
    color = np.zeros((h, w, 3), np.float32)
    color[..., 0] = 1.0  # red furniture
    alpha = np.tile(np.linspace(0, 1, w, dtype=np.float32), (h, 1))
    ones = np.ones((h, w), np.float32)
    r = RenderResult(color, alpha, ones * 2.0, ones, ones)
    photo = np.full((h, w, 3), 100, np.uint8)
    out = composite(photo, r, np.zeros((h, w), bool))
    expect_r = np.rint(255 * alpha + 100 * (1 - alpha))
    expect_g = np.rint(100 * (1 - alpha))
    assert np.array_equal(out[..., 0], expect_r.astype(np.uint8))
    assert np.array_equal(out[..., 1], expect_g.astype(np.uint8))


def test_floor_shading_is_one_off_the_floor():
    ones = np.ones((3, 3), np.float32)
    r = RenderResult(np.zeros((3, 3, 3), np.float32), ones * 0, ones * 0, ones * 0.5, ones * 0.8)
    mask = np.eye(3, dtype=bool)
    f = floor_shading(r, mask)
    assert np.allclose(f[mask], 0.4) and np.all(f[~mask] == 1)


def test_composite_errors():
    ones = np.ones((4, 4), np.float32)
    r = RenderResult(np.zeros((4, 4, 3), np.float32), ones * 0, ones * 0, ones, ones)
    photo = np.zeros((4, 4, 3), np.uint8)
    mask = np.zeros((4, 4), bool)
    with pytest.raises(CompositeError, match=r"`photo_rgb` must be a \(H, W, 3\) uint8"):
        composite(photo.astype(np.float32), r, mask)
    with pytest.raises(CompositeError, match="render with the photo's camera"):
        composite(np.zeros((5, 4, 3), np.uint8), r, np.zeros((5, 4), bool))
    with pytest.raises(CompositeError, match="`floor_mask` must be a"):
        composite(photo, r, mask.astype(np.uint8))
    with pytest.raises(CompositeError, match=r"`shadow_strength` must be in \[0, 1\]"):
        composite(photo, r, mask, shadow_strength=1.5)
    with pytest.raises(CompositeError, match="render.color must have shape"):
        composite(photo, RenderResult(np.zeros((4, 4), np.float32), ones, ones, ones, ones), mask)


def test_composite_matches_the_formula_pixel_for_pixel():
    rng = np.random.default_rng(5)
    H, W = 37, 53
    photo = rng.integers(0, 256, (H, W, 3), dtype=np.uint8)
    a = np.where(rng.random((H, W)) < 0.4, 0.0, rng.random((H, W))).astype(np.float32)
    shadow = np.where(rng.random((H, W)) < 0.5, 1.0, rng.random((H, W))).astype(np.float32)
    r = RenderResult(rng.random((H, W, 3)).astype(np.float32), a, np.zeros((H, W), np.float32), shadow,
                     (1 - 0.3 * rng.random((H, W))).astype(np.float32))
    mask = rng.random((H, W)) < 0.6
    out = composite(photo, r, mask, shadow_strength=0.7, contact_strength=0.9)
    f = floor_shading(r, mask, shadow_strength=0.7, contact_strength=0.9)
    ref = r.color * a[..., None] + photo / 255.0 * f[..., None] * (1 - a[..., None])
    ref8 = np.clip(np.rint(ref * 255), 0, 255)
    assert np.abs(out.astype(int) - ref8).max() <= 1
    untouched = (f == 1) & (a == 0)
    assert untouched.any() and np.array_equal(out[untouched], photo[untouched])
