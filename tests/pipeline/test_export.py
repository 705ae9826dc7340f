"""scene.glb: every placed object comes back from trimesh.load with its size and pose, in glTF axes."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely.geometry as sg
import trimesh

from pipeline.export import GLTF_FROM_FLOOR, ExportError, export_scene_glb, floor_mesh, scene_to_trimesh
from pipeline.render import objects_from_placements
from pipeline.scene import Floor, Placement, Scene, read_scene, write_scene

from tests.pipeline.test_render import make_camera


def _scene():
    cam = make_camera((320, 240))
    poly = sg.Polygon([(-1, -1), (3, -1), (3, 2.5), (1, 2.5), (1, 4), (-1, 4)], holes=[[(2, 0), (2.4, 0), (2.4, 0.4), (2, 0.4)]])
    floor = Floor(poly, ("wall",) * 6, "test")
    ps = (
        Placement("sofa", "sofa", (2.0, 0.9, 0.85), (0.5, 3.0, 0.0), 0.3, (0.3, 0.4, 0.5)),
        Placement("table", "coffee_table", (1.0, 0.55, 0.42), (0.4, 1.6, 0.0), -1.1),
        Placement("plant", "plant", (0.4, 0.4, 1.1), (2.5, 2.0, 0.0), 2.0),
        Placement("book", "book", (0.15, 0.22, 0.035), (0.4, 1.6, 0.42), 0.7, support="table"),
    )
    return Scene(photo={"name": "x.jpg"}, camera=cam, board=None, floor=floor, placements=ps)


def _box_corners(p: Placement) -> np.ndarray:
    w, d, h = p.size_m
    c = np.array([[x, y, z, 1.0] for x in (-w / 2, w / 2) for y in (-d / 2, d / 2) for z in (0.0, h)])
    return c @ p.floor_from_object().T


def test_glb_round_trip_gives_every_object_within_a_millimetre(tmp_path):
    scene = _scene()
    write_scene(scene, tmp_path / "scene.json")
    export_scene_glb(scene, tmp_path / "scene.glb")
    back = read_scene(tmp_path / "scene.json")
    loaded = trimesh.load(tmp_path / "scene.glb")
    assert isinstance(loaded, trimesh.Scene)
    for p in back.placements:
        T, geom_name = loaded.graph[p.id]
        geom = loaded.geometry[geom_name]
        w, d, h = p.size_m
        # the mesh itself, in the object frame, fills its size
        assert np.allclose(geom.bounds, [[-w / 2, -d / 2, 0], [w / 2, d / 2, h]], atol=1e-3), p.id
        # and the node puts its box where scene.json says, in glTF axes (y up)
        lo, hi = geom.bounds
        local = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        got = (local @ T.T)[:, :3]
        want = (_box_corners(p) @ GLTF_FROM_FLOOR.T)[:, :3]
        assert np.allclose(got.min(0), want.min(0), atol=1e-3) and np.allclose(got.max(0), want.max(0), atol=1e-3), p.id
    # glTF is y up: the stacked book's base is at the table's height in glTF y
    T, _ = loaded.graph["book"]
    assert T[1, 3] == pytest.approx(0.42, abs=1e-6)


def test_glb_holds_the_floor_and_the_camera(tmp_path):
    scene = _scene()
    export_scene_glb(scene, tmp_path / "scene.glb")
    loaded = trimesh.load(tmp_path / "scene.glb")
    T, g = loaded.graph["floor"]
    fl = loaded.geometry[g]
    assert fl.area == pytest.approx(scene.floor.polygon.area, rel=1e-6)
    world = trimesh.transform_points(fl.vertices, T)
    assert np.allclose(world[:, 1], 0.0)  # the floor lies in glTF's y = 0 plane
    assert loaded.has_camera
    cam = scene.camera
    w, h = cam.size_wh
    assert loaded.camera.fov[1] == pytest.approx(math.degrees(2 * math.atan(h / 2 / cam.K[1, 1])), abs=0.01)
    pose = loaded.camera_transform
    centre = GLTF_FROM_FLOOR[:3, :3] @ cam.center_floor_m
    assert np.allclose(pose[:3, 3], centre, atol=1e-6)
    # the glTF camera looks down its -z: that is the OpenCV camera's +z (optical axis) in glTF axes
    assert np.allclose(-pose[:3, 2], GLTF_FROM_FLOOR[:3, :3] @ cam.R[2], atol=1e-6)


def test_glb_keeps_the_colours(tmp_path):
    scene = _scene()
    export_scene_glb(scene, tmp_path / "scene.glb")
    sofa = trimesh.load(tmp_path / "scene.glb").geometry["sofa"]
    rgb = np.median(sofa.visual.vertex_colors[:, :3].astype(float) / 255, axis=0)
    assert np.abs(rgb - [0.3, 0.4, 0.5]).max() < 0.08  # the sofa's own colour, not a default grey


def test_export_errors():
    scene = _scene()
    with pytest.raises(ExportError, match="meshes for 4 placements"):
        scene_to_trimesh(scene, objects=objects_from_placements(scene.placements[:2]))
    with pytest.raises(ExportError, match="no area"):
        floor_mesh(sg.Polygon())


def test_floor_mesh_of_a_polygon_geos_cannot_triangulate():
    # found by tests/pipeline/test_small_floor.py's fuzzing: holes touching the outline at a point, on a
    # 2 mm floor; GEOS's constrained triangulation stopped with "Unable to find a convex corner"
    import shapely

    from pipeline.export import floor_mesh

    p = shapely.from_wkt(
        "POLYGON ((0 0.002, 0 0, 0.001 0, 0.001 0.002, 0.0005 0.002, 0.0005 0.0015, 1.6e-21 0.0015, 1.6e-21 0.002, "
        "0 0.002), (0.0005 0.001, 0.0005 0.0015, 0.00075 0.0015, 0.00075 0.001, 0.0005 0.001), (7.5e-227 0.00125, "
        "0.00025 0.00125, 0.00025 0.001, 7.5e-227 0.001, 7.5e-227 0.00125))")
    m = floor_mesh(p)
    assert m.area == pytest.approx(p.area, rel=1e-6)
    assert np.allclose(m.vertices[:, 2], 0)
