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
    from pipeline.meshes import MeshError, turned_furniture_mesh, turned_furniture_parts

    flat = furniture_mesh("book", (0.15, 0.22, 0.035))
    m = turned_furniture_mesh("book", (0.035, 0.15, 0.22), front_axis="-x", up_axis="+y")
    np.testing.assert_allclose(m.bounds, [[-0.0175, -0.075, 0.0], [0.0175, 0.075, 0.22]], atol=1e-12)
    spine = next(p for p in turned_furniture_parts("book", (0.035, 0.15, 0.22), front_axis="-x", up_axis="+y")
                 if p.name == "spine")
    assert spine.mesh.bounds[0, 1] > 0.075 - 0.01  # the spine is the front face (+y)
    assert np.allclose(turned_furniture_mesh("book", (0.15, 0.22, 0.035)).vertices, flat.vertices)  # not turned
    with pytest.raises(MeshError, match="`front_axis` must be one of"):
        turned_furniture_mesh("book", (0.1, 0.1, 0.1), front_axis="x")
    with pytest.raises(MeshError, match="`front_axis` \\+x and `up_axis` -x are parallel"):
        turned_furniture_mesh("book", (0.1, 0.1, 0.1), front_axis="+x", up_axis="-x")
    with pytest.raises(MeshError, match="`size_m` must be 3 positive numbers"):
        turned_furniture_mesh("book", (0.1, 0.0, 0.1), front_axis="-x", up_axis="+y")


# --- parts, materials, textures ---------------------------------------------------------------------------------

from pipeline.meshes import MATERIAL_KINDS, furniture_parts, material, primitive_arrays  # noqa: E402
from pipeline.meshes.textures import TEXTURE_NAMES, _maps, mean_linear, srgb_to_linear, texture_maps  # noqa: E402


@pytest.mark.parametrize("cls", KNOWN_CLASSES)
def test_parts_are_closed_fit_the_size_and_stand_on_the_floor(cls):
    w, d, h = SIZES[cls]
    parts = furniture_parts(cls, (w, d, h))
    assert len(parts) >= 1
    lo = np.min([p.mesh.bounds[0] for p in parts], axis=0)
    hi = np.max([p.mesh.bounds[1] for p in parts], axis=0)
    assert np.allclose(lo, [-w / 2, -d / 2, 0], atol=1e-3) and np.allclose(hi, [w / 2, d / 2, h], atol=1e-3)
    assert min(p.mesh.bounds[0, 2] for p in parts) == pytest.approx(0.0, abs=1e-9)  # sits on z = 0
    for p in parts:
        assert p.mesh.is_watertight, (cls, p.name)
        assert p.material.kind in MATERIAL_KINDS
    assert furniture_parts(cls, (w, d, h)) is parts  # cached: built once per size and colour


# part (by name) that lies at the front (+1) or at the back (-1) of the object
FRONT_MARKERS = {
    "sofa": ("back", -1), "armchair": ("back", -1), "chair": ("back_post", -1), "office_chair": ("back_cushion", -1),
    "bed": ("headboard", -1), "single_bed": ("pillow", -1), "bookshelf": ("back_panel", -1),
    "wardrobe": ("pull", 1), "nightstand": ("knob", 1), "dresser": ("drawer", 1), "sideboard": ("pull", 1),
    "tv_stand": ("knob", 1), "desk": ("pull", 1), "console_table": ("knob", 1),
}


@pytest.mark.parametrize("cls", sorted(FRONT_MARKERS))
def test_pieces_face_plus_y(cls):
    name, sign = FRONT_MARKERS[cls]
    d = SIZES[cls][1]
    marked = [p for p in furniture_parts(cls, SIZES[cls]) if p.name == name]
    assert marked, (cls, name)
    for p in marked:
        assert sign * p.mesh.centroid[1] > 0.25 * d, (cls, name, p.mesh.centroid)


def test_the_monitor_screen_faces_plus_y():
    parts = {p.name: p for p in furniture_parts("monitor", SIZES["monitor"])}
    assert parts["screen"].mesh.bounds[1, 1] > parts["panel"].mesh.bounds[1, 1]


MATERIALS_BY_CLASS = {
    "sofa": {"fabric", "wood"}, "chair": {"wood", "fabric"}, "dining_table": {"wood"}, "floor_lamp": {"metal", "fabric"},
    "plant": {"foliage", "terracotta"}, "wardrobe": {"wood", "metal"}, "tv_stand": {"wood", "metal"},
    "office_chair": {"fabric", "plastic", "metal"}, "plate": {"ceramic"}, "carafe": {"glass"}, "book": {"paper", "fabric"},
    "monitor": {"screen", "plastic"}, "laptop": {"metal"},
}


@pytest.mark.parametrize("cls", sorted(MATERIALS_BY_CLASS))
def test_materials_by_part(cls):
    kinds = {p.material.kind for p in furniture_parts(cls, SIZES[cls])}
    assert MATERIALS_BY_CLASS[cls] <= kinds, kinds


def test_the_list_colour_is_the_main_part_albedo_in_linear_light():
    c = (0.61, 0.48, 0.33)  # #9c7a54
    top = next(p for p in furniture_parts("dining_table", SIZES["dining_table"], c) if p.name == "top")
    assert top.material.albedo_srgb == pytest.approx(c)
    factor = top.material.base_color_factor()
    # factor x the texture's mean linear modulation = the sRGB colour decoded to linear (glTF baseColorFactor is linear)
    assert np.allclose(factor[:3] * np.array(mean_linear("wood")), srgb_to_linear(np.array(c)), atol=1e-6)
    assert np.all(factor[:3] < np.array(c))  # linear values of mid-tones are darker than their sRGB codes
    white = material("ceramic", (1.0, 1.0, 1.0)).base_color_factor()
    assert np.allclose(white[:3], 0.9)  # no surface brighter than 90 %


def test_primitive_arrays_group_parts_by_material():
    parts = furniture_parts("sofa", SIZES["sofa"])
    prims = primitive_arrays(parts)
    assert {m.kind for m, *_ in prims} == {"fabric", "wood"}
    n_tri = sum(len(p.mesh.faces) for p in parts)
    assert sum(len(idx) for *_, idx in prims) == n_tri
    for mat, pos, nrm, uv, idx in prims:
        assert pos.dtype == np.float32 and pos.shape == nrm.shape and uv.shape == (len(pos), 2)
        assert np.allclose(np.linalg.norm(nrm, axis=1), 1, atol=1e-4)
        assert idx.max() < len(pos)
    assert primitive_arrays(parts) is prims  # cached


@pytest.mark.parametrize("name", TEXTURE_NAMES)
def test_textures_are_deterministic_tileable_and_modest(name):
    a, n = texture_maps(name)
    _maps.cache_clear()
    a2, n2 = texture_maps(name)
    assert a is not a2 and np.array_equal(a, a2) and np.array_equal(n, n2)  # the same pixels when made again
    assert a.shape[0] in (256, 512) and a.shape[:2] == n.shape[:2] and a.dtype == np.uint8
    nv = n[..., :3].astype(float) / 255 * 2 - 1
    assert np.allclose(np.linalg.norm(nv, axis=-1), 1, atol=0.02) and nv[..., 2].min() > 0.2  # unit, facing out
    # tileable: the step across the seam is like the step across the middle column (a weave cell boundary too)
    g = a[..., :3].astype(float).mean(-1)
    half = g.shape[1] // 2
    middle = np.abs(g[:, half] - g[:, half - 1]).mean()
    seam = np.abs(g[:, 0] - g[:, -1]).mean()
    assert seam < 1.5 * middle + 1


def test_material_and_texture_errors():
    with pytest.raises(MeshError, match="unknown material kind 'velvet'"):
        material("velvet", (0.5, 0.5, 0.5))
    with pytest.raises(MeshError, match="no procedural texture 'marble'"):
        texture_maps("marble")


# --- rendered silhouettes are not boxes --------------------------------------------------------------------------

# the rendered mask's fill of its bounding box, over a plain box's of the same size and view, stays below this
NOT_A_BOX = {"sofa": 0.94, "armchair": 0.92, "bed": 0.92, "chair": 0.6, "dining_table": 0.5, "coffee_table": 0.8,
             "side_table": 0.6, "desk": 0.8, "office_chair": 0.6, "floor_lamp": 0.5, "plant": 0.85, "bench": 0.7,
             "console_table": 0.6, "table_lamp": 0.85}


def _fill(alpha):
    r, c = np.nonzero(alpha > 0.5)
    return (alpha > 0.5).sum() / ((np.ptp(r) + 1) * (np.ptp(c) + 1))


@pytest.mark.parametrize("cls", sorted(NOT_A_BOX))
def test_rendered_silhouette_is_not_a_box(cls):
    from pipeline.render import RenderObject, render_objects
    from tests.pipeline.test_render import make_camera

    w, d, h = SIZES[cls]
    s = max(w, d, h)
    cam = make_camera((240, 180), eye=(1.3 * s, 2.2 * s, 1.0 * s), target=(0, 0, 0.4 * h))
    piece = RenderObject(furniture_mesh(cls, SIZES[cls]), np.eye(4), parts=furniture_parts(cls, SIZES[cls]))
    box = trimesh.creation.box((w, d, h))
    box.apply_translation((0, 0, h / 2))
    a = render_objects(cam, [piece], shadows=False, contact_strength=0.0)
    b = render_objects(cam, [RenderObject(box, np.eye(4))], shadows=False, contact_strength=0.0)
    assert a.alpha.sum() > 300
    assert _fill(a.alpha) / _fill(b.alpha) < NOT_A_BOX[cls]
    # drawn with its materials: more than one colour, and the textures show (not one flat colour per part)
    solid = a.alpha > 0.99
    assert a.color[solid].std(axis=0).max() > 0.02
