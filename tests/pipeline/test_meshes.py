"""Procedural and user meshes: every class reads as itself, shelves where CAPS puts books, no z-fighting, user files."""

from __future__ import annotations

from collections import defaultdict

import numpy as np
import pytest
import shapely
import shapely.geometry as sg
import trimesh

from pipeline.meshes import (
    KNOWN_CLASSES,
    SMALL_OBJECT_CLASSES,
    MeshError,
    MeshLoadError,
    bookshelf_shelf_tops_m,
    furniture_mesh,
    load_user_mesh,
)

from tests.pipeline.test_render import SIZES


def _coplanar_overlap_m2(m: trimesh.Trimesh) -> float:
    """Largest area where two faces of different colours lie in the same plane facing the same way (they z-fight)."""
    n = m.face_normals
    off = np.einsum("ij,ij->i", n, m.vertices[m.faces[:, 0]])
    groups = defaultdict(list)
    for i, key in enumerate(zip(*np.round(n, 4).T, np.round(off, 6))):
        groups[key].append(i)
    worst = 0.0
    for key, idx in groups.items():
        cols = {tuple(m.visual.face_colors[i]) for i in idx}
        if len(cols) < 2:
            continue
        nn = np.array(key[:3])
        a = np.eye(3)[np.argmin(np.abs(nn))]
        e1 = np.cross(nn, a)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(nn, e1)
        by_col = defaultdict(list)
        for i in idx:
            tri = m.vertices[m.faces[i]]
            by_col[tuple(m.visual.face_colors[i])].append(sg.Polygon(np.c_[tri @ e1, tri @ e2]).buffer(0))
        polys = [shapely.union_all(v) for v in by_col.values()]
        for i in range(len(polys)):
            for j in range(i + 1, len(polys)):
                worst = max(worst, polys[i].intersection(polys[j]).area)
    return worst


@pytest.mark.parametrize("cls", KNOWN_CLASSES)
def test_no_two_coloured_parts_share_a_face_plane(cls):
    # coplanar faces of two colours are the "semi-transparent rectangles" that flickered on an armchair's front
    assert _coplanar_overlap_m2(furniture_mesh(cls, SIZES[cls])) < 1e-8


def test_the_old_way_of_touching_boxes_would_be_caught():
    a = trimesh.creation.box((1, 1, 1))
    b = trimesh.creation.box((1, 1, 0.5))
    b.apply_translation((0, 0, -0.25))
    a.visual.face_colors = [200, 0, 0, 255]
    b.visual.face_colors = [0, 200, 0, 255]
    assert _coplanar_overlap_m2(trimesh.util.concatenate([a, b])) > 0.1


def test_every_catalogue_and_caps_class_has_its_own_shape():
    import yaml
    from pathlib import Path

    root = Path(__file__).resolve().parents[2] / "pipeline"
    catalogue = yaml.safe_load((root / "catalogue.yaml").read_text())
    small = {"book", "plate", "cup", "mug", "lamp", "vase", "laptop", "monitor", "cushion", "carafe", "fork", "knife"}
    semantics = yaml.safe_load((root / "semantics.yaml").read_text())["classes"]
    assert small <= set(semantics)
    for cls in set(catalogue) | small:
        assert cls in KNOWN_CLASSES, cls
    assert small <= set(SMALL_OBJECT_CLASSES)


def test_bookshelf_shelves_are_where_caps_puts_books():
    from pipeline.semantics_io import load_semantics_db
    from synth.caps.planning import SupportObject, surfaces_of

    size = (0.9, 0.3, 1.8)
    shelf = furniture_mesh("bookshelf", size)
    db = load_semantics_db()
    obj = SupportObject("bs", "bookshelf", np.array(size), np.zeros(3), 0.0)
    want = sorted(s.z_m for s in surfaces_of(obj, db.info("bookshelf").surfaces))
    # upward-facing faces spanning the inner width of the case: the tops of its boards
    up = shelf.face_normals[:, 2] > 0.99
    z = shelf.triangles_center[up, 2]
    widths = np.ptp(shelf.triangles[up][:, :, 0], axis=1)
    board_tops = np.unique(np.round(z[widths > 0.5 * size[0]], 3))
    for zw in want:
        assert np.min(np.abs(board_tops - zw)) < 0.0015, (zw, board_tops)  # parts are kept apart by < 1.5 mm
    assert np.allclose(sorted(set(np.round(want, 6))), bookshelf_shelf_tops_m(size[2])[:len(set(np.round(want, 6)))], atol=1e-6)


def test_parts_read_as_their_class():
    oc = furniture_mesh("office_chair", SIZES["office_chair"])
    feet = [p for p in oc.split(only_watertight=False) if p.bounds[0, 2] < 0.002 and p.bounds[1, 2] < 0.06]
    assert len(feet) == 5  # five castors on the floor
    tv = furniture_mesh("tv_stand", (1.5, 0.4, 1.1))
    dark = np.all(tv.visual.face_colors[:, :3] < 30, axis=1)
    assert tv.triangles_center[dark, 2].max() > 1.0  # the screen stands on top of the cabinet
    lamp = furniture_mesh("floor_lamp", SIZES["floor_lamp"])
    hull_top = lamp.vertices[lamp.vertices[:, 2] > 1.3]
    assert np.ptp(hull_top[:, 0]) > 0.5 * SIZES["floor_lamp"][0]  # a wide shade at the top, a thin pole below
    mid = lamp.section(plane_origin=(0, 0, 0.8), plane_normal=(0, 0, 1))
    assert np.ptp(mid.vertices[:, 0]) < 0.1
    plate = furniture_mesh("plate", SIZES["plate"])
    assert plate.bounds[1, 2] == pytest.approx(0.025)
    r = np.hypot(*plate.vertices[:, :2].T)
    assert r.max() == pytest.approx(0.13, abs=1e-3)  # round
    mug = furniture_mesh("mug", SIZES["mug"])
    cup = furniture_mesh("cup", SIZES["cup"])
    assert len(mug.split(only_watertight=False)) > len(cup.split(only_watertight=False))  # the handle


# --- user meshes ------------------------------------------------------------------


def _arrow_mesh():
    """A tall box (up along file +y) with a nose sticking out along file +z (its front), glTF style."""
    body = trimesh.creation.box((0.4, 1.0, 0.2))
    body.apply_translation((0, 0.5, 0))
    nose = trimesh.creation.box((0.1, 0.1, 0.3))
    nose.apply_translation((0, 0.5, 0.25))
    return trimesh.util.concatenate([body, nose])


@pytest.mark.parametrize("suffix", [".glb", ".obj", ".ply"])
def test_user_mesh_is_turned_by_its_axes_and_fitted(tmp_path, suffix):
    f = tmp_path / f"arrow{suffix}"
    _arrow_mesh().export(f)
    kw = {} if suffix == ".glb" else {"front_axis": "+z", "up_axis": "+y"}  # glTF files default to glTF's axes
    m = load_user_mesh(f, (0.5, 0.6, 1.2), **kw)
    assert np.allclose(m.bounds, [[-0.25, -0.3, 0], [0.25, 0.3, 1.2]], atol=1e-9)
    nose = m.vertices[np.abs(m.vertices[:, 0]) < 0.07]
    assert nose[:, 1].max() == pytest.approx(0.3)  # the nose is the front: +y of the object frame
    far_front = m.vertices[m.vertices[:, 1] > 0.2]
    assert np.abs(far_front[:, 0]).max() < 0.1  # only the nose reaches that far forward


def test_user_mesh_in_object_axes_by_default_for_obj(tmp_path):
    f = tmp_path / "crate.obj"
    trimesh.creation.box((2.0, 1.0, 0.5)).export(f)
    m = load_user_mesh(f, (1.0, 0.5, 0.25), color_rgb=(255, 0, 0))
    assert np.allclose(m.bounds, [[-0.5, -0.25, 0], [0.5, 0.25, 0.25]])
    assert tuple(m.visual.face_colors[0, :3]) == (255, 0, 0)


def test_user_mesh_errors_name_the_file(tmp_path):
    bad = tmp_path / "broken.glb"
    bad.write_bytes(b"glTF this is not a binary gltf")
    with pytest.raises(MeshLoadError, match="broken.glb: cannot read the mesh"):
        load_user_mesh(bad, (1, 1, 1))
    with pytest.raises(MeshLoadError, match="missing.ply: mesh file not found"):
        load_user_mesh(tmp_path / "missing.ply", (1, 1, 1))
    pts = tmp_path / "points.ply"
    trimesh.PointCloud(np.random.default_rng(0).random((20, 3))).export(pts)
    with pytest.raises(MeshLoadError, match="points.ply: the file holds no triangles"):
        load_user_mesh(pts, (1, 1, 1))
    ok = tmp_path / "ok.obj"
    trimesh.creation.box((1, 1, 1)).export(ok)
    with pytest.raises(MeshLoadError, match="`front_axis` must be one of"):
        load_user_mesh(ok, (1, 1, 1), front_axis="forward")
    with pytest.raises(MeshLoadError, match="must be perpendicular"):
        load_user_mesh(ok, (1, 1, 1), front_axis="+z", up_axis="-z")
    with pytest.raises(MeshError, match="must be 3 positive numbers"):
        load_user_mesh(ok, (1, 0, 1))


# --- the shipped example of a mesh with declared axes ----------------------------------------------------------

def test_example_mesh_is_what_its_script_writes_and_stands_up_with_the_declared_axes(tmp_path):
    import importlib.util
    from pathlib import Path

    from pipeline.furniture import load_furniture_list

    examples = Path(__file__).resolve().parents[2] / "examples"
    spec = importlib.util.spec_from_file_location("make_meshes", examples / "meshes" / "make_meshes.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    (written,) = mod.write_meshes(tmp_path)
    assert written.read_bytes() == (examples / "meshes" / "lounge_chair.obj").read_bytes()
    assert written.stat().st_size < 4000

    fl = load_furniture_list(examples / "reading-corner.yaml")
    chair = next(it for it in fl.items if it.mesh)
    assert (chair.mesh_front, chair.mesh_up) == ("+x", "+y")
    m = load_user_mesh(chair.mesh, chair.size_m, front_axis=chair.mesh_front, up_axis=chair.mesh_up)
    w, d, h = chair.size_m
    assert np.allclose(m.bounds, [[-w / 2, -d / 2, 0], [w / 2, d / 2, h]])
    back = m.vertices[m.vertices[:, 2] > 0.7 * h]
    assert back[:, 1].max() < -0.25 * d  # the tall back is behind: the front is +y
    feet = m.vertices[m.vertices[:, 2] < 0.05 * h]
    assert len(feet) == 16 and np.allclose(np.abs(feet[:, 0]).max(), w / 2)  # four legs stand on the floor
    # the OBJ's own default axes (z up, front +y) would lay it on its back
    lying = load_user_mesh(chair.mesh, chair.size_m)
    assert lying.vertices[lying.vertices[:, 2] > 0.7 * h][:, 1].max() > 0


def test_a_turned_book_stands_with_its_spine_to_the_front():
    from pipeline.meshes import MeshError, turned_furniture_mesh

    flat = furniture_mesh("book", (0.15, 0.22, 0.035))
    m = turned_furniture_mesh("book", (0.035, 0.15, 0.22), front_axis="-x", up_axis="+y")
    np.testing.assert_allclose(m.bounds, [[-0.0175, -0.075, 0.0], [0.0175, 0.075, 0.22]], atol=1e-12)
    spine = np.asarray(flat.visual.face_colors)[:, :3].astype(int).sum(axis=1).min()  # its darkest part
    dark = np.asarray(m.visual.face_colors)[:, :3].astype(int).sum(axis=1) == spine
    assert m.triangles_center[dark][:, 1].min() > 0.075 - 0.01  # the spine is the front face (+y)
    assert np.allclose(turned_furniture_mesh("book", (0.15, 0.22, 0.035)).vertices, flat.vertices)  # not turned
    with pytest.raises(MeshError, match="`front_axis` must be one of"):
        turned_furniture_mesh("book", (0.1, 0.1, 0.1), front_axis="x")
    with pytest.raises(MeshError, match="`front_axis` \\+x and `up_axis` -x are parallel"):
        turned_furniture_mesh("book", (0.1, 0.1, 0.1), front_axis="+x", up_axis="-x")
    with pytest.raises(MeshError, match="`size_m` must be 3 positive numbers"):
        turned_furniture_mesh("book", (0.1, 0.0, 0.1), front_axis="-x", up_axis="+y")
