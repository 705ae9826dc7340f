"""Obstacles on the floor (the floor mask's holes) hide the furniture behind them, not the furniture in front.

A synthetic room (real EGL renders) with a box standing on the floor beyond
the board: a bookshelf placed behind the box shows the photo's box where the
box is in front of it, an ottoman placed before the box covers it. The
ground truth of which furniture pixel is behind the box comes from rendering
the box itself with the same camera and comparing depths.
"""

from __future__ import annotations

import dataclasses
import math

import cv2
import numpy as np
import pytest
import shapely.geometry as sg

from models.synthroom import RoomSpec, random_camera, render_room
from pipeline.composite import CompositeError, composite, occluded_pixels
from pipeline.meshes import furniture_mesh
from pipeline.render import Lighting, RenderObject, RenderResult, render_objects
from pipeline.scene import Camera

BOX_SIZE_M = (0.5, 0.4, 0.55)


def _pose(xy, yaw):
    T = np.eye(4)
    T[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
    T[:2, 3] = xy
    return T


@pytest.fixture(scope="module")
def room():
    rng = np.random.default_rng(11)
    spec = RoomSpec(floor_polygon_m=((-3.5, -3.5), (3.8, -3.5), (3.8, 3.8), (-3.5, 3.8)), noise_std=0.0)
    cam = random_camera(rng, (480, 360), room=spec, board_distance_m=(2.2, 2.6), pitch_down_deg=(20, 30),
                        min_square_px=4)
    fwd = cam.R[2, :2] / np.linalg.norm(cam.R[2, :2])  # the camera's view direction on the floor
    board_centre = np.array([0.16, 0.1])
    box_xy = board_centre + 0.6 * fwd
    yaw = math.atan2(-fwd[1], -fwd[0]) - math.pi / 2  # fronts facing the camera
    box = ("box", *box_xy, BOX_SIZE_M[0], BOX_SIZE_M[1], BOX_SIZE_M[2], yaw, (0.2, 0.45, 0.7))
    spec = dataclasses.replace(spec, clutter=(box,))
    assert spec.polygon.contains(sg.Point(box_xy + 1.4 * fwd)), "the room must hold the furniture behind the box"
    photo = render_room(spec, cam)
    return photo, cam, box_xy, fwd, yaw


def _hole_pixels(mask):
    """Non-floor regions that do not reach the image border (an independent labelling, for the checks)."""
    n, lab, stats, _ = cv2.connectedComponentsWithStats((~mask).astype(np.uint8), connectivity=8)
    H, W = mask.shape
    x, y, w, h = (stats[:, k] for k in range(4))
    hole = (x > 0) & (y > 0) & (x + w < W) & (y + h < H)
    hole[0] = False
    return hole[lab]


def _furnish(room, cls, size, dist_m):
    photo, cam, box_xy, fwd, yaw = room
    obj = RenderObject(furniture_mesh(cls, size), _pose(box_xy + dist_m * fwd, yaw))
    render = render_objects(cam, [obj], light=Lighting())
    # where the box itself is, as the renderer sees it: the truth for "behind the box"
    box_render = render_objects(cam, [RenderObject(_box_mesh(), _pose(box_xy, yaw))], light=Lighting())
    return photo, cam, render, box_render


def _box_mesh():
    import trimesh

    m = trimesh.creation.box(BOX_SIZE_M)
    m.apply_translation((0, 0, BOX_SIZE_M[2] / 2))
    return m


def test_the_box_is_a_hole_of_the_floor_mask(room):
    photo = room[0]
    holes = _hole_pixels(photo.floor_mask)
    assert holes.sum() > 500  # the box stands on the floor, floor all around it in the image


def test_furniture_behind_an_obstacle_keeps_the_obstacle(room):
    photo, cam, render, box_render = _furnish(room, "bookshelf", (1.0, 0.35, 1.8), 1.0)
    holes = _hole_pixels(photo.floor_mask)
    behind = holes & (render.alpha > 0) & (box_render.alpha > 0.999)
    assert behind.sum() > 300, "the bookshelf must be seen behind the box"
    solid = behind & (render.depth_m > 0)  # (the renderer's soft rim has coverage but no depth)
    assert np.all(render.depth_m[solid] > box_render.depth_m[solid])  # the set-up: it really is behind
    out = composite(photo.image, render, photo.floor_mask, camera=cam)
    assert np.array_equal(out[behind], photo.image[behind])  # the photo's box shows
    drawn_over = composite(photo.image, render, photo.floor_mask)  # without the camera: over everything
    assert np.abs(drawn_over[behind].astype(int) - photo.image[behind]).max() > 40
    # the rest of the bookshelf is drawn as before
    rest = (render.alpha == 1.0) & ~holes
    assert rest.sum() > 2000
    assert np.array_equal(out[rest], drawn_over[rest])
    # what is hidden is what the box's own depth says is behind it, pixel for pixel but a thin rim
    rows, cols = occluded_pixels(render, photo.floor_mask, cam)
    hidden = np.zeros_like(holes)
    hidden[rows, cols] = True
    truth = (render.alpha > 0) & (box_render.alpha > 0) & (render.depth_m > box_render.depth_m)
    truth |= (render.alpha > 0) & (render.depth_m == 0) & (box_render.alpha > 0.999)  # the rim, behind too
    assert (hidden & truth).sum() >= 0.95 * truth[holes].sum()
    assert (hidden & ~truth).sum() <= 0.02 * hidden.sum()


def test_furniture_in_front_of_an_obstacle_covers_it(room):
    photo, cam, render, box_render = _furnish(room, "ottoman", (0.7, 0.6, 0.45), -0.7)
    holes = _hole_pixels(photo.floor_mask)
    covered = holes & (render.alpha == 1.0)
    assert covered.sum() > 300, "the ottoman must stand in front of the box in the image"
    out = composite(photo.image, render, photo.floor_mask, camera=cam)
    assert np.array_equal(out, composite(photo.image, render, photo.floor_mask))
    want = np.rint(render.color[covered] * 255)
    assert np.abs(out[covered].astype(int) - want).max() <= 1
    assert len(occluded_pixels(render, photo.floor_mask, cam)[0]) == 0


def _flat_camera(size=(12, 10)):
    """A level camera 1 m above the floor looking along +y (floor depth 5 / (row - 4.5) m below the horizon)."""
    w, h = size
    K = np.array([[5.0, 0, (w - 1) / 2], [0, 5.0, 4.5], [0, 0, 1]])
    T = np.array([[1.0, 0, 0, 0], [0, 0, -1, 1], [0, 1, 0, 0], [0, 0, 0, 1]])
    return Camera(K, np.zeros(5), size, T, "test")


def _render(alpha, depth):
    z = np.zeros(alpha.shape, np.float32)
    return RenderResult(np.ones((*alpha.shape, 3), np.float32), alpha.astype(np.float32), depth.astype(np.float32),
                        z + 1, z + 1)


def test_non_floor_that_reaches_the_border_never_hides_furniture():
    cam = _flat_camera()
    floor = np.ones((10, 12), bool)
    floor[:3] = False  # the wall
    floor[6:8, 3:6] = False  # a box: a hole
    floor[6:8, 8:12] = False  # a box cut by the image's right edge: not a hole
    a = np.ones((10, 12), np.float32)
    r = _render(a, a * 50.0)
    rows, cols = occluded_pixels(r, floor, cam)
    assert sorted(zip(rows.tolist(), cols.tolist())) == [(y, x) for y in (6, 7) for x in (3, 4, 5)]
    floor[5, 6] = False  # ... joined to the cut box through a diagonal step: no longer a hole either
    floor[5, 7] = False
    rows, _ = occluded_pixels(r, floor, cam)
    assert len(rows) == 0


def test_each_column_of_a_hole_stands_where_its_lowest_pixel_meets_the_floor():
    cam = _flat_camera()
    floor = np.ones((10, 12), bool)
    floor[:3] = False
    floor[5, 2:11] = False  # a stepped obstacle: a bar on two feet, columns 2-4 down to row 6, 8-10 to row 8
    floor[6, 2:5] = False
    floor[6:9, 8:11] = False
    foot = {3: 5.0 / (7 - 4.5), 9: 5.0 / (9 - 4.5)}  # camera z of the floor just below each foot
    a = np.zeros((10, 12), np.float32)
    a[5, :] = 1
    for x in (3, 9):
        for eps, hidden in ((-0.01, False), (0.01, True)):
            d = np.zeros((10, 12), np.float32)
            d[5, x] = foot[x] + eps
            r = _render(a * (np.arange(12) == x), d)
            rows, cols = occluded_pixels(r, floor, cam)
            assert (rows.tolist(), cols.tolist()) == (([5], [x]) if hidden else ([], [])), (x, eps)
    # the upper run of a hole that reaches down again in the same column stands on the lowest foot
    floor2 = np.ones((10, 12), bool)
    floor2[:3] = False
    floor2[4, 4:7] = False  # a table top ...
    floor2[5:9, 4] = False  # ... on a leg down to row 8; column 6's top has floor below it at row 5
    floor2[6:9, 6] = False  # ... and a leg in column 6 from row 6 (a gap of floor under the top)
    a2 = np.zeros((10, 12), np.float32)
    a2[4, 6] = 1
    d2 = a2 * (5.0 / (9 - 4.5) + 0.05)  # behind the leg's foot, in front of the floor seen under the top
    rows, cols = occluded_pixels(_render(a2, d2), floor2, cam)
    assert list(zip(rows.tolist(), cols.tolist())) == [(4, 6)]


def test_the_floor_depth_follows_lens_distortion():
    from pipeline.composite import _floor_depth_m

    K = np.array([[300.0, 0, 160], [0, 300, 120], [0, 0, 1]])
    eye, target = np.array([0.0, -1.0, 1.4]), np.array([0.0, 2.0, 0.0])
    fwd = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(fwd, [0, 0, 1.0])
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, np.cross(fwd, x), fwd])
    T[:3, 3] = -T[:3, :3] @ eye
    cam = Camera(K, np.array([-0.25, 0.08, 0.001, -0.002, 0.0]), (320, 240), T, "test")
    pts = np.array([[0.3, 1.0, 0.0], [-0.8, 2.5, 0.0], [1.0, 0.4, 0.0]])
    uv = cam.project(pts)
    z = (pts @ cam.R.T + cam.t)[:, 2]
    assert np.allclose(_floor_depth_m(cam, uv), z, rtol=1e-4)


def test_occlusion_checks_its_inputs():
    cam = _flat_camera()
    r = _render(np.zeros((10, 12)), np.zeros((10, 12)))
    with pytest.raises(CompositeError, match=r"`floor_mask` must be a \(H, W\) = \(10, 12\) bool array"):
        occluded_pixels(r, np.ones((10, 12), np.uint8), cam)
    with pytest.raises(CompositeError, match=r"render.alpha has shape \(10, 12\) but the photo is 12x9"):
        occluded_pixels(r, np.ones((9, 12), bool), cam)
