"""Doors, windows and standing things from a room parse (pipeline/room.py), kept clear by the layout and
hidden behind by the composite.

The parses here are class maps drawn from the scene's geometry (what a perfect
scene parser would give, through :func:`models.room.parse_from_labels`), so
these tests run without the network; tests/models/test_ade20k.py runs it.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
import shapely.geometry as sg

from models.room import CLASSES, parse_from_labels
from pipeline.floor import fit_floor_polygon
from pipeline.room import understand_room, window_zones_for_tall
from pipeline.scene import Camera, Floor

IDX = {n: i for i, n in enumerate(CLASSES)}


def _camera():
    R = np.array([[1, 0, 0], [0, -0.6, -0.8], [0, 0.8, -0.6]])  # pitched down about 37 degrees, 1.5 m up
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = -R @ [0, 0, 1.5]
    return Camera(np.array([[400, 0, 320], [0, 400, 240], [0, 0, 1.0]]), np.zeros(5), (640, 480), T, "test")


@pytest.fixture(scope="module")
def scene():
    """Floor below row 200 with a table standing on it (rows 250-330, columns 40-160, cut by nothing); above row
    200 a wall with a door reaching the floor (columns 260-360) and a window higher up (columns 450-600)."""
    cam = _camera()
    mask = np.zeros((480, 640), bool)
    mask[200:] = True
    mask[250:331, 40:161] = False  # the table hides the floor
    lab = np.full((480, 640), IDX["wall"], np.uint8)
    lab[mask] = IDX["floor"]
    lab[90:200, 260:361] = IDX["door"]
    lab[40:150, 450:601] = IDX["windowpane"]
    lab[250:331, 40:161] = IDX["table"]
    parse = parse_from_labels(cv2.resize(lab, (160, 120), interpolation=cv2.INTER_NEAREST), (640, 480))
    floor = fit_floor_polygon(mask, cam, segmenter="test")
    return cam, mask, parse, floor


def test_edges_are_typed_door_window_and_wall(scene):
    cam, mask, parse, floor = scene
    new, report = understand_room(floor, parse, mask, cam)
    assert {"door", "window", "wall"} <= set(new.edge_types)
    xy = np.asarray(new.polygon.exterior.coords)
    door_px = [cam.project(np.r_[0.5 * (xy[i] + xy[i + 1]), 0.0][None])[0] for i, e in enumerate(new.edge_types)
               if e == "door"]
    assert all(255 <= u <= 365 for u, v in door_px)
    win_px = [cam.project(np.r_[0.5 * (xy[i] + xy[i + 1]), 0.0][None])[0] for i, e in enumerate(new.edge_types)
              if e == "window"]
    assert win_px and all(445 <= u <= 605 for u, v in win_px)
    # only walls are walls for the layout: the door and the window are not
    def wall_length(f):
        seg = f.wall_segments_m()
        return float(np.linalg.norm(seg[:, 1] - seg[:, 0], axis=1).sum())

    assert wall_length(new) < wall_length(floor) - 1.0
    assert new.polygon.symmetric_difference(floor.polygon).area < 1e-9  # the same floor, edges cut where the type changes


def test_a_door_keeps_a_clearance_region_as_wide_as_the_door_and_0_9_m_deep(scene):
    cam, mask, parse, floor = scene
    new, report = understand_room(floor, parse, mask, cam)
    assert len(report.door_zones) == 1
    zone = report.door_zones[0]
    # the door's width on the floor: where columns 260 and 360 meet the floor at row 200
    from pipeline.floor import backproject_to_floor

    a, b = backproject_to_floor(np.array([[260.0, 199.5], [360.0, 199.5]]), cam)
    width = float(np.linalg.norm(b - a))
    rect = sg.Polygon(zone).minimum_rotated_rectangle
    sides = sorted(np.linalg.norm(np.diff(np.asarray(rect.exterior.coords), axis=0), axis=1)[:2])
    assert sides == pytest.approx(sorted([0.9, width]), abs=0.12)  # the door's width (a step of 0.1 m), 0.9 m deep
    assert zone.within(new.polygon.buffer(0.05)) or zone.intersection(new.polygon).area > 0.9 * zone.area
    assert any(z.equals(zone) for z in new.forbidden)
    d = report.to_dict()
    assert len(d["door_clearance_m"]) == 1 and len(d["window_zones_m"]) == 1


def test_a_standing_table_becomes_a_footprint_where_it_meets_the_floor(scene):
    cam, mask, parse, floor = scene
    new, report = understand_room(floor, parse, mask, cam)
    assert [c for c, _ in report.standing] == ["table"]
    fp = report.standing[0][1]
    from pipeline.floor import backproject_to_floor

    front = backproject_to_floor(np.array([[100.0, 331.0]]), cam)[0]  # the middle of the table's foot
    assert fp.distance(sg.Point(front)) < 0.1
    assert 0.1 < fp.area < 2.0
    assert any(z.equals(fp) for z in new.forbidden)
    assert report.standing_mask[260:320, 50:150].all() and not report.standing_mask[mask].any()
    d = report.to_dict()
    assert d["standing"][0]["class"] == "table" and len(d["standing"][0]["footprint_m"]) >= 4
    assert d["shares"]["floor"] > 0.4 and "table" in d["shares"]


def test_other_counts_only_where_it_touches_the_floor(scene):
    cam, mask, parse, floor = scene
    lab = parse.labels.copy()
    lab[5:20, 5:30] = IDX["other"]  # something on the wall, high up: not standing on the floor
    new, report = understand_room(floor, parse_from_labels(lab, (640, 480)), mask, cam)
    assert [c for c, _ in report.standing] == ["table"]


def test_tall_pieces_keep_out_of_window_zones(scene):
    from pipeline.furniture import load_furniture_list

    cam, mask, parse, floor = scene
    _, report = understand_room(floor, parse, mask, cam)
    tall = load_furniture_list("examples/bookshelf-room.yaml")
    assert any(it.size_m[2] > 1.0 for it in tall.items)
    assert window_zones_for_tall(report, tall) == report.window_zones
    assert window_zones_for_tall(None, tall) == ()


def _door_room(seed):
    """A synthetic room with a door: its floor polygon, the door edge typed, as the parser would type it."""
    from models.synthroom import random_room_spec

    for attempt in range(50):
        spec = random_room_spec(np.random.default_rng([seed, attempt]), shape="rect")
        if spec.door is not None:
            break
    else:
        raise AssertionError("no room with a door")
    e, off, dw, _ = spec.door
    pts = [np.asarray(p, float) for p in spec.floor_polygon_m]
    ring, types = [], []
    for i in range(len(pts)):
        a, b = pts[i], pts[(i + 1) % len(pts)]
        if i != e:
            ring.append(a)
            types.append("wall")
            continue
        d = (b - a) / np.linalg.norm(b - a)
        ring += [a, a + off * d, a + (off + dw) * d]
        types += ["wall", "door", "wall"]
    floor = Floor(polygon=sg.Polygon(ring), edge_types=tuple(types), segmenter="truth")
    return floor, dw


@pytest.mark.parametrize("seed", range(20))
def test_no_piece_stands_in_a_door_clearance(seed):
    from pipeline.furniture import load_furniture_list
    from pipeline.layout import solve_furniture_layout
    from pipeline.room import door_clearances

    floor, door_w = _door_room(seed)
    zones = door_clearances(floor, floor.edge_types)
    assert len(zones) == 1 and zones[0].area == pytest.approx(0.9 * door_w, rel=1e-6)
    kept = Floor(polygon=floor.polygon, edge_types=floor.edge_types, segmenter="truth", forbidden=zones)
    furniture = load_furniture_list("examples/living-room.yaml")
    placements, report = solve_furniture_layout(furniture, kept, seed=seed)
    assert placements
    rugs = {it.id for it in furniture.items if it.floor_covering}  # a rug may lie where a door swings
    for p in placements:
        if p.id in rugs:
            continue
        assert p.footprint_m().intersection(zones[0]).area < 1e-6, (p.id, seed)


@pytest.fixture(scope="module")
def table_at_the_edge():
    """A synthetic room (real EGL renders) with a table cut by the photo's left edge: not a hole of the floor
    mask, so only the scene parser's standing mask can hide what is behind it."""
    import dataclasses

    from pipeline.floor import backproject_to_floor
    from models.synthroom import RoomSpec, random_camera, render_room

    rng = np.random.default_rng(11)
    spec = RoomSpec(floor_polygon_m=((-3.5, -3.5), (3.8, -3.5), (3.8, 3.8), (-3.5, 3.8)), noise_std=0.0)
    cam = random_camera(rng, (480, 360), room=spec, board_distance_m=(2.2, 2.6), pitch_down_deg=(20, 30),
                        min_square_px=4)
    fwd = cam.R[2, :2] / np.linalg.norm(cam.R[2, :2])
    xy = backproject_to_floor(np.array([[15.0, 250.0]]), cam)[0]  # near the left edge, below the middle
    yaw = math.atan2(-fwd[1], -fwd[0]) - math.pi / 2
    size = (0.8, 0.6, 0.75)
    spec = dataclasses.replace(spec, clutter=(("table", *xy, *size, yaw, (0.5, 0.35, 0.2)),))
    photo = render_room(spec, cam)
    return photo, cam, xy, fwd, yaw, size


def test_a_real_table_hides_the_virtual_piece_behind_it(table_at_the_edge):
    import trimesh

    from pipeline.composite import composite, occluded_pixels
    from pipeline.meshes import furniture_mesh
    from pipeline.render import Lighting, RenderObject, render_objects

    photo, cam, xy, fwd, yaw, size = table_at_the_edge

    def pose(p):
        T = np.eye(4)
        T[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
        T[:2, 3] = p
        return T

    box = trimesh.creation.box(size)
    box.apply_translation((0, 0, size[2] / 2))
    table = render_objects(cam, [RenderObject(box, pose(xy))], light=Lighting())
    standing = (table.alpha > 0.5) & ~photo.floor_mask  # what a perfect parser calls "table"
    assert standing[:, 0].any(), "the table must touch the image's left edge"
    assert len(occluded_pixels(table, photo.floor_mask, cam)[0]) == 0  # not a hole: the old rule sees nothing
    shelf = render_objects(cam, [RenderObject(furniture_mesh("bookshelf", (1.2, 0.35, 1.8)), pose(xy + 1.2 * fwd))],
                           light=Lighting())
    behind = standing & (shelf.alpha > 0) & (table.alpha > 0.999) & (shelf.depth_m > table.depth_m)
    assert behind.sum() > 200, "the bookshelf must be seen behind the table"
    out = composite(photo.image, shelf, photo.floor_mask, camera=cam, standing_mask=standing)
    assert np.array_equal(out[behind], photo.image[behind])  # the photo's table shows, untouched
    before = composite(photo.image, shelf, photo.floor_mask, camera=cam)
    assert np.abs(before[behind].astype(int) - photo.image[behind]).max() > 40  # without it: drawn through
    # a piece in front of the table covers it
    stool = render_objects(cam, [RenderObject(furniture_mesh("ottoman", (0.5, 0.5, 0.45)), pose(xy - 0.8 * fwd))],
                           light=Lighting())
    front = standing & (stool.alpha == 1.0)
    if front.any():
        out2 = composite(photo.image, stool, photo.floor_mask, camera=cam, standing_mask=standing)
        assert np.abs(out2[front].astype(int) - np.rint(stool.color[front] * 255)).max() <= 1


def test_standing_mask_must_match_the_render():
    from pipeline.composite import CompositeError, occluded_by_standing
    from pipeline.render import RenderResult

    z = np.zeros((4, 4), np.float32)
    r = RenderResult(np.zeros((4, 4, 3), np.float32), z, z, z + 1, z + 1)
    with pytest.raises(CompositeError, match="must have the same shape"):
        occluded_by_standing(r, np.zeros((5, 4), bool), np.ones((4, 4), bool), _camera())
    rows, cols = occluded_by_standing(r, np.zeros((4, 4), bool), np.ones((4, 4), bool), _camera())
    assert len(rows) == 0


ROOT = __import__("pathlib").Path(__file__).resolve().parents[2]
BIRDSEYE = ROOT.parent / "shared" / "data" / "learning-opencv3" / "birdseye" / "IMG_0214.jpg"


def test_a_run_without_the_network_says_how_to_install_it(tmp_path, monkeypatch):
    from pipeline.run import RunOptions, run_photo

    monkeypatch.setenv("ARLAYOUT_MODELS", str(tmp_path / "no-models"))
    res = run_photo(ROOT / "examples" / "room.jpg", ROOT / "examples" / "living-room.yaml", out_dir=tmp_path / "out",
                    options=RunOptions())
    line = res.summary_line()
    assert "floor by onnx+grabcut (floor.onnx)" in line
    assert "arlayout models install ade20k-mosaic-r3" in line
    assert "room" not in res.scene.report and res.scene.report["segmentation"]["model"] == "floor.onnx"


@pytest.mark.skipif(not BIRDSEYE.is_file(), reason="shared data absent")
def test_a_run_with_the_network_records_the_room(tmp_path):
    import json

    from models.ade20k import find_network
    from pipeline.run import RunOptions, run_photo

    if find_network() is None:
        pytest.skip("the ade20k-mosaic-r3 network is not installed (arlayout models install ade20k-mosaic-r3)")
    res = run_photo(BIRDSEYE, ROOT / "examples" / "living-room.yaml", out_dir=tmp_path / "out",
                    options=RunOptions(board="12x12", square="0.025"))
    assert "floor by ade20k+grabcut (ade20k-mosaic-r3)" in res.summary_line()
    d = json.loads((tmp_path / "out" / "scene.json").read_text())
    room = d["report"]["room"]
    assert room["ground"] == "indoor" and room["shares"]["floor"] > 0.6 and "wall" in room["shares"]
    assert isinstance(room["standing"], list) and isinstance(room["door_clearance_m"], list)
    assert d["report"]["segmentation"]["ran"] == "ade20k+grabcut" and "_parse" not in d["report"]["segmentation"]
    assert (tmp_path / "out" / "overlay.png").is_file()
    assert d["report"]["collisions"] == 0 and d["report"]["out_of_floor"] == 0


def test_a_picnic_on_an_outdoor_photo_with_a_board_on_the_ground(tmp_path):
    from models.ade20k import find_network
    from models.training.outdoor import outdoor_photo_with_board
    from pipeline.imageio import write_image_atomic
    from pipeline.run import RunOptions, run_photo

    if find_network() is None:
        pytest.skip("the ade20k-mosaic-r3 network is not installed (arlayout models install ade20k-mosaic-r3)")
    photo = write_image_atomic(tmp_path / "outdoor.png", outdoor_photo_with_board([9, 15]))
    res = run_photo(photo, ROOT / "examples" / "picnic.yaml", out_dir=tmp_path / "out",
                    options=RunOptions(square="0.08", ground="outdoor"))
    r = res.scene.report
    assert r["collisions"] == 0 and r["out_of_floor"] == 0 and r["placed"] == 7
    assert r["segmentation"]["ground"] == "outdoor" and r["room"]["ground"] == "outdoor"
    assert (tmp_path / "out" / "composite.png").is_file()
