import json
import math

import numpy as np
import pytest
import shapely.geometry

from pipeline.scene import (
    Board,
    Camera,
    Floor,
    Placement,
    Scene,
    SceneFileError,
    board_object_points,
    dumps_scene,
    read_scene,
    write_scene,
)


def _camera(rng):
    a = rng.uniform(-0.5, 0.5, 3)
    R, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    if np.linalg.det(R) < 0:
        R[:, 0] *= -1
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = rng.normal(size=3)
    K = np.array([[rng.uniform(300, 2000), 0, rng.uniform(200, 900)], [0, rng.uniform(300, 2000), rng.uniform(200, 700)], [0, 0, 1]])
    return Camera(K, np.r_[a, 0.0, 0.001], (1280, 960), T, "board", focal_std_px=rng.uniform(1, 20))


def _scene(seed=0):
    rng = np.random.default_rng(seed)
    cam = _camera(rng)
    board = Board(9, 6, 0.04, rng.uniform(0, 1000, (54, 2)), 0.123456789, "sb")
    poly = shapely.geometry.Polygon([(0, 0), (4.1, 0), (4.1, 3.3), (2, 3.3), (2, 5.0), (0, 5.0)], [[(1, 1), (1.5, 1), (1.5, 1.4)]])
    floor = Floor(poly, ("wall", "wall", "image_border", "occluder", "wall", "wall"), "grabcut")
    pl = tuple(
        Placement(f"chair-{i}", "chair", rng.uniform(0.3, 1, 3), np.r_[rng.uniform(0, 3, 2), 0.0], rng.uniform(-math.pi, math.pi), (0.1, 0.2, 1 / 3))
        for i in range(4)
    )
    return Scene(
        photo={"name": "room.jpg", "sha256": "ab" * 32, "size_wh": [1280, 960]},
        camera=cam,
        board=board,
        floor=floor,
        placements=pl,
        report={"collisions": 0, "out_of_floor": 0, "energy": 1 / 7},
        config={"seed": 3},
    )


def test_round_trip_is_exact(tmp_path):
    s = _scene()
    p = write_scene(s, tmp_path / "scene.json")
    s2 = read_scene(p)
    assert s2 == s
    assert s2.placements[2].yaw_rad == s.placements[2].yaw_rad
    assert np.array_equal(s2.camera.K, s.camera.K)
    write_scene(s2, tmp_path / "again.json")
    assert (tmp_path / "again.json").read_bytes() == p.read_bytes()


def test_scene_json_fields(tmp_path):
    d = json.loads(dumps_scene(_scene()))
    assert d["schema_version"] == 1
    for key in ("K", "dist_coeffs", "size_wh", "cam_from_floor", "intrinsics_source"):
        assert key in d["camera"]
    assert d["board"]["reprojection_rms_px"] == 0.123456789
    assert {"id", "class", "size_m", "pos_m", "yaw_rad"} <= set(d["placements"][0])
    assert len(d["placements"][0]["pos_m"]) == 3
    assert d["report"]["collisions"] == 0


def test_arrays_are_read_only():
    s = _scene()
    with pytest.raises(ValueError):
        s.camera.K[0, 0] = 1.0
    with pytest.raises(AttributeError):
        s.camera.K = np.eye(3)


def test_bad_shapes_are_named():
    with pytest.raises(ValueError, match="`K` must have shape"):
        Camera(np.eye(2), np.zeros(5), (10, 10), np.eye(4), "x")
    with pytest.raises(ValueError, match="`edge_types` must have one entry per exterior edge"):
        Floor(shapely.geometry.box(0, 0, 1, 1), ("wall",))
    with pytest.raises(ValueError, match="`edge_types` must be among"):
        Floor(shapely.geometry.box(0, 0, 1, 1), ("wall", "wall", "portal", "wall"))  # door and window are types now
    with pytest.raises(ValueError, match="`size_wh` must be positive"):
        Camera(np.eye(3), np.zeros(5), (0, 10), np.eye(4), "x")


def test_clockwise_floor_is_reoriented_with_its_edge_types():
    cw = shapely.geometry.Polygon([(0, 0), (0, 1), (1, 1), (1, 0)])
    f = Floor(cw, ("wall", "image_border", "occluder", "wall"))
    assert f.polygon.exterior.is_ccw
    xy = np.asarray(f.polygon.exterior.coords)
    types = dict()
    for i, t in enumerate(f.edge_types):
        types[tuple(sorted([tuple(xy[i]), tuple(xy[i + 1])]))] = t
    assert types[((0.0, 1.0), (1.0, 1.0))] == "image_border"
    assert types[((1.0, 0.0), (1.0, 1.0))] == "occluder"


def test_read_errors_name_the_problem(tmp_path):
    p = tmp_path / "scene.json"
    p.write_text("{not json")
    with pytest.raises(SceneFileError, match="not valid JSON"):
        read_scene(p)
    d = json.loads(dumps_scene(_scene()))
    d["schema_version"] = 99
    p.write_text(json.dumps(d))
    with pytest.raises(SceneFileError, match="schema_version 99 is not supported"):
        read_scene(p)
    d["schema_version"] = 1
    del d["placements"][1]["size_m"]
    p.write_text(json.dumps(d))
    with pytest.raises(SceneFileError, match=r"placements\[1\]: missing field `size_m`"):
        read_scene(p)
    d = json.loads(dumps_scene(_scene()))
    d["camera"]["K"] = [[1, 2], [3, 4]]
    p.write_text(json.dumps(d))
    with pytest.raises(SceneFileError, match="`K` must have shape"):
        read_scene(p)
    d["camera"]["K"] = json.loads(dumps_scene(_scene()))["camera"]["K"]
    d["camera"]["cam_from_floor"] = None  # a camera without pose is intrinsics alone, no scene's camera
    p.write_text(json.dumps(d))
    with pytest.raises(SceneFileError, match="`camera` has no `cam_from_floor`: a scene's camera must be posed"):
        read_scene(p)


def test_project_matches_opencv():
    import cv2

    rng = np.random.default_rng(4)
    cam = _camera(rng)
    pts = rng.normal(size=(20, 3))
    pc = pts @ cam.R.T + cam.t
    pts = pts[pc[:, 2] > 0.5]
    rvec, _ = cv2.Rodrigues(cam.R)
    ref, _ = cv2.projectPoints(pts, rvec, cam.t, cam.K, cam.dist_coeffs)
    assert np.allclose(cam.project(pts), ref.reshape(-1, 2), atol=1e-6)


def test_placement_footprint_faces_plus_y_at_zero_yaw():
    p = Placement("a", "sofa", (2.0, 1.0, 0.8), (1.0, 1.0, 0.0), math.pi / 2)
    minx, miny, maxx, maxy = p.footprint_m().bounds
    assert np.allclose([minx, miny, maxx, maxy], [0.5, 0.0, 1.5, 2.0])
    T = p.floor_from_object()
    # the object's front (+y) points along -x after a quarter turn counter-clockwise
    assert np.allclose(T[:3, :3] @ [0, 1, 0], [-1, 0, 0])


def test_board_points_are_row_major():
    pts = board_object_points(9, 6, 0.04)
    assert pts.shape == (54, 3)
    assert np.allclose(pts[1], [0.04, 0, 0]) and np.allclose(pts[9], [0, 0.04, 0])
