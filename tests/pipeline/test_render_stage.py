"""The render stage on a synthetic room: composite, report fields, shadows next to each object, outputs on disk."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
import shapely
import shapely.geometry as sg
import trimesh

from pipeline.errors import ArlayoutError
from pipeline.run import render_stage, write_outputs
from pipeline.scene import Board, Floor, Placement, Scene, board_object_points


@pytest.fixture(scope="module")
def room():
    from models.synthroom import random_camera, random_room_spec, render_room

    rng = np.random.default_rng(5)
    spec = random_room_spec(rng, shape="rect")
    cam = random_camera(rng, (480, 360), room=spec, board_distance_m=(2.6, 3.4), min_square_px=4)
    photo = render_room(spec, cam)
    fwd = cam.R[2, :2] / np.linalg.norm(cam.R[2, :2])
    right = cam.R[0, :2] / np.linalg.norm(cam.R[0, :2])
    yaw = math.atan2(-fwd[1], -fwd[0]) - math.pi / 2  # fronts towards the camera
    centre = np.array([0.16, 0.1])
    placements = []
    for i, (cls, size, off) in enumerate((("armchair", (0.8, 0.8, 0.85), (-0.9, 0.7)), ("side_table", (0.5, 0.5, 0.55), (0.6, 0.5)),
                                          ("bookshelf", (0.8, 0.3, 1.6), (0.2, 1.6)))):
        xy = centre + right * off[0] + fwd * off[1]
        placements.append(Placement(f"o{i}", cls, size, (xy[0], xy[1], 0.0), yaw))
    board = Board(9, 6, 0.04, cam.project(board_object_points(9, 6, 0.04)), 0.0, "ideal")
    comp, extra = render_stage(photo.image, cam, placements, photo.floor_mask, board=board)
    return photo, cam, placements, board, comp, extra


def test_render_stage_reports_alignment_light_and_sampling(room):
    photo, cam, placements, board, comp, extra = room
    assert comp.shape == photo.image.shape and comp.dtype == np.uint8
    assert extra["board_alignment_px"] < 0.5
    assert extra["lighting"]["source"] in ("lamp", "window", "floor falloff", "default")
    assert extra["photometry"]["source"] in ("board", "default")  # this board's squares are 6 px: default
    assert extra["render_ssaa"] == 2 and extra["lens_distortion_rendered"] is False


def _projected_box(cam, p: Placement, pad_m=0.0):
    w, d, h = p.size_m
    T = p.floor_from_object()
    c = np.array([[x, y, z, 1.0] for x in (-w / 2 - pad_m, w / 2 + pad_m) for y in (-d / 2 - pad_m, d / 2 + pad_m) for z in (0, h)])
    return sg.MultiPoint(cam.project((c @ T.T)[:, :3])).convex_hull


def test_floor_next_to_each_object_is_darker_and_nothing_else_changes(room):
    photo, cam, placements, board, comp, extra = room
    H, W = photo.floor_mask.shape
    vv, uu = np.mgrid[0:H, 0:W]
    covered = np.zeros((H, W), bool)
    for p in placements:
        covered |= shapely.contains_xy(_projected_box(cam, p).buffer(1.5), uu, vv)
    changed = np.any(comp != photo.image, axis=-1)
    assert not np.any(changed & ~photo.floor_mask & ~covered)  # off the floor only furniture changes pixels
    for p in placements:
        fp = p.footprint_m()
        ring = fp.buffer(0.08).difference(fp.buffer(0.01))
        pts = np.array(ring.exterior.coords)
        dense = np.array(sg.LineString(pts).segmentize(0.01).coords)
        uv = cam.project(np.c_[dense, np.zeros(len(dense))])
        ok = np.all(np.isfinite(uv), 1) & (uv[:, 0] >= 0) & (uv[:, 0] < W - 0.5) & (uv[:, 1] >= 0) & (uv[:, 1] < H - 0.5)
        u, v = np.round(uv[ok]).astype(int).T
        keep = photo.floor_mask[v, u] & ~covered[v, u]
        assert keep.sum() > 10, p.id
        before = photo.image[v[keep], u[keep]].astype(float).mean()
        after = comp[v[keep], u[keep]].astype(float).mean()
        # a contact shadow hugs every object (the light is estimated; the armchair stands on short legs: 0.9 levels)
        assert after < before - 0.75, p.id


def test_write_outputs_writes_glb_variants_and_jpg(room, tmp_path):
    photo, cam, placements, board, comp, extra = room
    floor = Floor(photo.floor_polygon_m, ("wall",) * (len(photo.floor_polygon_m.exterior.coords) - 1), "truth")
    scene = Scene(photo={"name": "synthetic.png"}, camera=cam, board=board, floor=floor, placements=tuple(placements),
                  report=dict(extra))
    other = comp[::-1].copy()
    out = write_outputs(tmp_path, scene, photo.image, comp, photo.floor_mask, {"render": 1.0}, variants=[other], image_format="jpg")
    for name in ("composite.png", "composite.jpg", "composite-1.jpg", "composite-2.jpg", "scene.glb", "scene.json", "plan.png"):
        assert (out / name).is_file(), name
    png = cv2.imread(str(out / "composite.png"))[..., ::-1]
    assert np.array_equal(png, comp)  # same size and orientation as the photo, lossless
    jpg = cv2.imread(str(out / "composite-2.jpg"))[..., ::-1]
    assert np.abs(jpg.astype(int) - other).mean() < 4
    glb = trimesh.load(out / "scene.glb")
    assert {p.id for p in placements} <= set(glb.graph.nodes_geometry)
    with pytest.raises(ArlayoutError, match="unknown image format 'tif'"):
        write_outputs(tmp_path, scene, photo.image, comp, photo.floor_mask, {}, image_format="tif")


def test_pictures_encoded_in_threads_are_the_sequential_bytes_and_the_mask_is_one_bit(room, tmp_path):
    from pipeline.imageio import encode_image, encode_mask
    from pipeline.plots import draw_overlay

    photo, cam, placements, board, comp, extra = room
    floor = Floor(photo.floor_polygon_m, ("wall",) * (len(photo.floor_polygon_m.exterior.coords) - 1), "truth")
    scene = Scene(photo={"name": "synthetic.png"}, camera=cam, board=board, floor=floor, placements=tuple(placements),
                  report=dict(extra))
    out = write_outputs(tmp_path, scene, photo.image, comp, photo.floor_mask, {"render": 1.0})
    assert (out / "composite.png").read_bytes() == encode_image(comp)
    overlay = draw_overlay(photo.image, cam, board=board, floor=floor, mask=photo.floor_mask)
    assert (out / "overlay.png").read_bytes() == encode_image(overlay)
    png = (out / "mask.png").read_bytes()
    assert png == encode_mask(photo.floor_mask)
    assert png[24] == 1 and png[25] == 0  # IHDR: bit depth 1, greyscale
    back = cv2.imread(str(out / "mask.png"), cv2.IMREAD_GRAYSCALE)
    assert np.array_equal(back, np.where(photo.floor_mask, 255, 0).astype(np.uint8))
    with pytest.raises(ValueError, match="must be a \\(H, W\\) bool array"):
        encode_mask(photo.floor_mask.astype(np.uint8))


def test_a_failing_picture_job_leaves_no_outputs(room, tmp_path, monkeypatch):
    import pipeline.plots

    photo, cam, placements, board, comp, extra = room
    floor = Floor(photo.floor_polygon_m, ("wall",) * (len(photo.floor_polygon_m.exterior.coords) - 1), "truth")
    scene = Scene(photo={"name": "synthetic.png"}, camera=cam, board=board, floor=floor, placements=tuple(placements),
                  report=dict(extra))

    def broken_plan(*a, **k):
        raise RuntimeError("plan drawing broke")

    monkeypatch.setattr(pipeline.plots, "draw_plan", broken_plan)
    with pytest.raises(RuntimeError, match="plan drawing broke"):
        write_outputs(tmp_path / "out", scene, photo.image, comp, photo.floor_mask, {})
    assert not any((tmp_path / "out").iterdir())  # the other pictures, encoded in threads, were never written


@pytest.mark.parametrize("shape", [(3024, 4032, 3), (7, 5, 3), (1, 1, 3), (33, 17)])
def test_png_pictures_read_back_as_their_pixels(shape):
    import io

    from PIL import Image

    from pipeline.imageio import encode_image

    img = np.random.default_rng(sum(shape)).integers(0, 256, shape).astype(np.uint8)
    img[: shape[0] // 2] = 128  # flat rows, as most of a photo's, and noisy ones
    png = encode_image(img)
    back = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_UNCHANGED)
    assert np.array_equal(back[..., ::-1] if back.ndim == 3 else back, img)
    assert np.array_equal(np.asarray(Image.open(io.BytesIO(png))), img)
