"""Renderer and procedural meshes: real EGL renders, checked for alignment and coverage."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import shapely
import shapely.geometry as sg
import trimesh

from pipeline.errors import RenderError
from pipeline.meshes import KNOWN_CLASSES, MeshError, furniture_mesh
from pipeline.render import (
    Lighting,
    RenderObject,
    Renderer,
    Surface,
    downsample_box,
    floor_xy_from_pixels,
    get_renderer,
    gl_camera_pose,
    render_objects,
)
from pipeline.scene import Camera

REPO = Path(__file__).resolve().parents[2]


def look_at(eye, target) -> np.ndarray:
    """cam_from_floor of an OpenCV camera at ``eye`` looking at ``target`` (floor z up)."""
    eye = np.asarray(eye, float)
    f = np.asarray(target, float) - eye
    f /= np.linalg.norm(f)
    x = np.cross(f, [0, 0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(f, x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, y, f])
    T[:3, 3] = -T[:3, :3] @ eye
    return T


def make_camera(size_wh=(320, 240), dist=None, eye=(1.2, -2.0, 1.4), target=(0.3, 0.2, 0.0)) -> Camera:
    w, h = size_wh
    # deliberately off-centre principal point and fx != fy
    K = np.array([[0.8 * w, 0, 0.47 * w + 0.3], [0, 0.82 * w, 0.53 * h - 0.2], [0, 0, 1]])
    return Camera(K, np.zeros(5) if dist is None else dist, size_wh, look_at(eye, target), "test")


def translate(x, y, z=0.0) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def slab(w, d, t=0.001) -> trimesh.Trimesh:
    m = trimesh.creation.box((w, d, t))
    m.apply_translation((0, 0, t / 2))
    return m


def alpha_centroid(alpha):
    v, u = np.mgrid[0 : alpha.shape[0], 0 : alpha.shape[1]]
    return np.array([(alpha * u).sum(), (alpha * v).sum()]) / alpha.sum()


def test_gl_camera_pose_turns_opencv_axes_into_opengl_axes():
    T = look_at((1.0, -2.0, 1.5), (0.0, 0.0, 0.0))
    pose = gl_camera_pose(T)
    centre = -T[:3, :3].T @ T[:3, 3]
    assert np.allclose(pose[:3, 3], centre)
    forward_cv = T[2, :3]  # OpenCV +z in floor coordinates
    assert np.allclose(pose[:3, :3] @ [0, 0, -1], forward_cv)  # GL looks down its -z
    assert np.allclose(pose[:3, :3] @ [0, 1, 0], -T[1, :3])  # GL y up = OpenCV -y
    assert np.allclose(pose[:3, :3] @ [1, 0, 0], T[0, :3])
    with pytest.raises(ValueError, match="must have shape"):
        gl_camera_pose(np.eye(3))


@pytest.mark.parametrize(("ssaa", "split"), [(1, None), (2, None), (1, True)], ids=["msaa", "ssaa2", "split"])
@pytest.mark.parametrize("where", [(0.3, 0.2), (-0.2, 0.6), (0.8, -0.1)])
def test_small_cube_lands_where_camera_project_says(where, ssaa, split):
    cam = make_camera()
    cube = trimesh.creation.box((0.08, 0.08, 0.08))
    cube.apply_translation((0, 0, 0.04))
    T = translate(*where)
    res = render_objects(cam, [RenderObject(cube, T, (0.8, 0.2, 0.2))], ssaa=ssaa, shadows=False, split=split)
    corners = trimesh.bounds.corners(cube.bounds) + [where[0], where[1], 0]
    uv = cam.project(corners)
    hull = sg.MultiPoint(uv).convex_hull
    # every covered pixel lies within a pixel of the projected cube, and every pixel a pixel inside it is covered
    # (the split render's 3x3 tent reaches one pixel, diagonals included, past its hard silhouette)
    reach = 1.5 if split else 1.0
    v, u = np.nonzero(res.alpha > 0)
    assert shapely.contains_xy(hull.buffer(reach), u.astype(float), v.astype(float)).all()
    vv, uu = np.mgrid[0:240, 0:320]
    deep = shapely.contains_xy(hull.buffer(-reach), uu.ravel().astype(float), vv.ravel().astype(float)).reshape(240, 320)
    assert deep.sum() > 10 and np.all(res.alpha[deep] > 0.99)
    # and its coverage-weighted centre the projected hull's centre
    assert np.linalg.norm(alpha_centroid(res.alpha) - np.array(hull.centroid.coords[0])) < 0.35
    assert abs(res.alpha.sum() - hull.area) < 0.05 * hull.area


def test_flat_square_coverage_is_subpixel_accurate():
    cam = make_camera((400, 300))
    sq = slab(0.3, 0.2, 0.0005)
    res = render_objects(cam, [RenderObject(sq, translate(0.2, 0.1), (0.5, 0.5, 0.5))], ssaa=2, shadows=False)
    top = np.array([[-0.15, -0.1, 0.0005], [0.15, -0.1, 0.0005], [0.15, 0.1, 0.0005], [-0.15, 0.1, 0.0005]])
    poly = sg.Polygon(cam.project(top + [0.2, 0.1, 0]))
    assert np.linalg.norm(alpha_centroid(res.alpha) - np.array(poly.centroid.coords[0])) < 0.2
    assert abs(res.alpha.sum() - poly.area) < 0.02 * poly.area


def test_distorted_camera_renders_where_distorted_projection_says():
    cam = make_camera((320, 240), dist=np.array([-0.15, 0.02, 0.0, 0.0, 0.0]), target=(0.0, 0.0, 0.0))
    sq = slab(0.12, 0.12, 0.0005)
    where = (0.9, 0.5)  # towards the image edge, where distortion moves pixels most
    res = render_objects(cam, [RenderObject(sq, translate(*where), (0.5, 0.5, 0.5))], ssaa=2, shadows=False)
    assert res.alpha.sum() > 20
    ring = np.array([[x, y, 0.0005] for x, y in sg.box(-0.06, -0.06, 0.06, 0.06).exterior.coords[:-1]])
    dense = np.array(sg.LineString(np.r_[ring, ring[:1]]).segmentize(0.002).coords)
    poly_d = sg.Polygon(cam.project(dense + [where[0], where[1], 0]))
    poly_p = sg.Polygon(cam.project(dense + [where[0], where[1], 0], distort=False))
    c = alpha_centroid(res.alpha)
    assert np.linalg.norm(c - np.array(poly_d.centroid.coords[0])) < 0.5
    assert np.linalg.norm(np.array(poly_p.centroid.coords[0]) - np.array(poly_d.centroid.coords[0])) > 1.5


def test_result_shapes_dtypes_and_depth():
    cam = make_camera((200, 150))
    box = trimesh.creation.box((0.4, 0.4, 0.4))
    box.apply_translation((0, 0, 0.2))
    res = render_objects(cam, [RenderObject(box, translate(0.3, 0.2), (0.2, 0.6, 0.2))], ssaa=2)
    for name in ("alpha", "depth_m", "shadow", "contact"):
        a = getattr(res, name)
        assert a.shape == (150, 200) and a.dtype == np.float32, name
    assert res.color.shape == (150, 200, 3) and res.color.dtype == np.float32
    assert 0 <= res.alpha.min() and res.alpha.max() <= 1
    assert np.all(res.depth_m[res.alpha == 0] == 0)
    full = res.alpha == 1
    assert full.sum() > 100
    # rendered depth agrees with the camera z of the box's visible surface points
    z_centre = (cam.cam_from_floor @ [0.3, 0.2, 0.2, 1])[2]
    assert np.all(np.abs(res.depth_m[full] - z_centre) < 0.45)
    # colour is straight (not premultiplied): green where covered
    g = res.color[full]
    assert np.all(g[:, 1] > g[:, 0]) and np.all(g[:, 1] > g[:, 2])


def test_no_objects_gives_empty_render():
    cam = make_camera((64, 48))
    res = render_objects(cam, [])
    assert res.alpha.sum() == 0 and np.all(res.shadow == 1) and np.all(res.contact == 1)


def _floor_pixel(cam, xy):
    u, v = cam.project(np.array([[xy[0], xy[1], 0.0]]))[0]
    return int(round(v)), int(round(u))


@pytest.mark.parametrize("method", ["raster", "pyrender"])
def test_shadow_darkens_floor_beside_the_object_on_the_far_side_of_the_light(method):
    cam = make_camera((320, 240), eye=(0.0, -3.0, 2.0), target=(0.0, 0.3, 0.0))
    box = trimesh.creation.box((0.3, 0.3, 0.6))
    box.apply_translation((0, 0, 0.3))
    light = Lighting(key_dir_floor=(1.0, 0.0, -1.0))  # shadow falls towards +x
    res = render_objects(cam, [RenderObject(box, translate(0, 0.3), (0.7, 0.7, 0.7))], light=light,
                         shadow_method=method, contact_strength=0.0)
    in_shadow = _floor_pixel(cam, (0.45, 0.3))  # 0.3 m beyond the box's +x face
    lit = _floor_pixel(cam, (-0.45, 0.3))
    assert res.alpha[in_shadow] == 0 and res.alpha[lit] == 0
    assert res.shadow[in_shadow] < 0.85
    assert res.shadow[lit] > 0.97
    assert res.shadow[_floor_pixel(cam, (1.5, -0.5))] > 0.97


def test_raster_and_pyrender_shadows_agree():
    cam = make_camera((320, 240), eye=(0.0, -3.0, 2.0), target=(0.0, 0.3, 0.0))
    box = trimesh.creation.box((0.3, 0.3, 0.6))
    box.apply_translation((0, 0, 0.3))
    objs = [RenderObject(box, translate(0, 0.3), (0.7, 0.7, 0.7))]
    a = render_objects(cam, objs, shadow_method="raster", contact_strength=0.0)
    b = render_objects(cam, objs, shadow_method="pyrender", contact_strength=0.0)
    free = (a.alpha == 0) & (b.alpha == 0)
    sa, sb = (a.shadow < 0.85) & free, (b.shadow < 0.85) & free
    assert sa.sum() > 100
    assert (sa & sb).sum() / (sa | sb).sum() > 0.8
    both = sa & sb
    assert abs(float(np.median(a.shadow[both])) - float(np.median(b.shadow[both]))) < 0.08


def test_contact_shadow_hugs_the_base():
    cam = make_camera((320, 240))
    box = trimesh.creation.box((0.3, 0.3, 0.3))
    box.apply_translation((0, 0, 0.15))
    res = render_objects(cam, [RenderObject(box, translate(0.3, 0.2), (0.7, 0.7, 0.7))], shadows=False,
                         contact_strength=0.5, contact_blur_m=0.04)
    near = _floor_pixel(cam, (0.3, 0.2 - 0.16))  # 1 cm in front of the front face
    far = _floor_pixel(cam, (0.3, 0.2 - 0.6))
    assert res.contact[near] < 0.85
    assert res.contact[far] > 0.999


def test_floor_xy_from_pixels_inverts_project():
    cam = make_camera((160, 120))
    xy, hits = floor_xy_from_pixels(cam)
    vv, uu = np.nonzero(hits)
    i = np.linspace(0, len(vv) - 1, 50).astype(int)
    pts = np.column_stack([xy[vv[i], uu[i]], np.zeros(len(i))])
    assert np.allclose(cam.project(pts), np.column_stack([uu[i], vv[i]]), atol=1e-3)


def test_downsample_box_is_block_mean():
    rng = np.random.default_rng(0)
    a = rng.random((6, 9)).astype(np.float32)
    assert np.allclose(downsample_box(a, 3), a.reshape(2, 3, 3, 3).mean(axis=(1, 3)), atol=1e-6)


def test_renderer_is_reused_and_resizes():
    r = get_renderer()
    assert get_renderer() is r
    cam = make_camera((96, 72))
    box = trimesh.creation.box((0.3, 0.3, 0.3))
    res1 = render_objects(cam, [RenderObject(box, translate(0.3, 0.2))], renderer=r, shadows=False)
    res2 = render_objects(make_camera((64, 48)), [RenderObject(box, translate(0.3, 0.2))], renderer=r,
                          shadows=False)
    assert res1.alpha.shape == (72, 96) and res2.alpha.shape == (48, 64)


def test_closed_renderer_raises():
    r = Renderer(16, 16)
    r.close()
    with pytest.raises(RenderError, match="closed"):
        render_objects(make_camera((16, 16)), [RenderObject(trimesh.creation.box((1, 1, 1)), np.eye(4))], renderer=r)


def test_egl_failure_names_the_install_command():
    code = (
        "from pipeline.render import Renderer\n"
        "try:\n    Renderer(8, 8)\nexcept Exception as e:\n    print(type(e).__name__, e)\n"
    )
    env = dict(os.environ, EGL_DEVICE_ID="99", PYOPENGL_PLATFORM="egl")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True, timeout=60)
    assert out.stdout.startswith("RenderError"), out.stdout + out.stderr
    assert "apt-get install -y libegl1 libegl-mesa0 libgl1-mesa-dri libgl1 libopengl0" in out.stdout


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"ssaa": 0}, "`ssaa` must be an integer from 1 to 4"),
        ({"ssaa": 1.5}, "`ssaa` must be an integer"),
        ({"shadow_method": "magic"}, "`shadow_method` must be"),
    ],
)
def test_bad_render_arguments_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        render_objects(make_camera((16, 16)), [], **kwargs)


def test_bad_objects_and_lights_raise():
    with pytest.raises(ValueError, match="must be a RenderObject"):
        render_objects(make_camera((16, 16)), ["sofa"])
    with pytest.raises(ValueError, match=r"`floor_from_object` must have shape \(4, 4\)"):
        RenderObject(trimesh.creation.box((1, 1, 1)), np.eye(3))
    with pytest.raises(ValueError, match="must point down"):
        Lighting(key_dir_floor=(0, 0, 1))
    with pytest.raises(ValueError, match="non-zero 3-vector"):
        Lighting(key_dir_floor=(0, 0))
    with pytest.raises(ValueError, match="intensities must be >= 0"):
        Lighting(ambient=-1)
    with pytest.raises(ValueError, match="render size must be"):
        Renderer(0, 10)
    with pytest.raises(ValueError, match="`positions_m` must have shape"):
        Surface(np.zeros((3, 2)), np.zeros((3, 2)), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="`normals` must have shape"):
        Surface(np.zeros((3, 3)), np.zeros((2, 3)), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="needs `texcoord`"):
        Surface(np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((1, 3)), texture_rgb=np.zeros((2, 2, 3), np.uint8))


# --- meshes -------------------------------------------------------------------------

SIZES = {
    "sofa": (2.0, 0.9, 0.85), "armchair": (0.9, 0.85, 0.9), "chair": (0.45, 0.5, 0.9),
    "table": (1.2, 0.8, 0.75), "dining_table": (1.6, 0.9, 0.75), "coffee_table": (1.0, 0.55, 0.45),
    "desk": (1.4, 0.7, 0.75), "bed": (1.6, 2.0, 1.0), "bookshelf": (0.9, 0.32, 1.8),
    "tv_stand": (1.5, 0.4, 1.1), "plant": (0.5, 0.5, 1.2), "floor_lamp": (0.4, 0.4, 1.6),
    "rug": (2.0, 1.4, 0.01), "wardrobe": (1.0, 0.6, 2.0),
    "single_bed": (0.97, 2.07, 0.9), "side_table": (0.5, 0.5, 0.55), "nightstand": (0.45, 0.4, 0.55),
    "dresser": (1.2, 0.5, 0.9), "bench": (1.2, 0.4, 0.45), "office_chair": (0.65, 0.65, 1.1),
    "sideboard": (1.6, 0.45, 0.85), "ottoman": (0.6, 0.6, 0.42), "console_table": (1.1, 0.35, 0.78),
    "book": (0.15, 0.22, 0.035), "plate": (0.26, 0.26, 0.025), "cup": (0.08, 0.08, 0.1), "mug": (0.09, 0.09, 0.1),
    "lamp": (0.3, 0.3, 0.5), "table_lamp": (0.3, 0.3, 0.5), "small_plant": (0.25, 0.25, 0.4), "vase": (0.14, 0.14, 0.3), "laptop": (0.34, 0.24, 0.02), "monitor": (0.6, 0.2, 0.45),
    "cushion": (0.4, 0.4, 0.15), "carafe": (0.14, 0.14, 0.3), "fork": (0.025, 0.19, 0.01), "knife": (0.02, 0.22, 0.01),
}


@pytest.mark.parametrize("cls", sorted(SIZES))
def test_furniture_mesh_fits_its_size_exactly(cls):
    w, d, h = SIZES[cls]
    m = furniture_mesh(cls, (w, d, h))
    assert np.allclose(m.bounds, [[-w / 2, -d / 2, 0], [w / 2, d / 2, h]], atol=1e-9)
    assert len(m.visual.face_colors) == len(m.faces)


BOX_LIKE = {"rug", "wardrobe", "book", "laptop"}  # boxes by nature: told apart by their parts' colours


def test_box_like_classes_show_their_parts():
    for cls in sorted(BOX_LIKE):
        m = furniture_mesh(cls, SIZES[cls])
        assert len(np.unique(m.visual.face_colors, axis=0)) >= 2, cls  # border, doors and handles, pages, lid
        assert len(m.split(only_watertight=False)) >= 3, cls


def test_shaped_classes_are_not_boxes():
    for cls in KNOWN_CLASSES:
        if cls in BOX_LIKE:
            continue
        m = furniture_mesh(cls, SIZES[cls])
        box_volume = np.prod(SIZES[cls])
        # a shape with legs, backs or shelves has many faces and does not fill its box
        assert len(m.faces) > 12, cls
        fill = m.convex_hull.volume / box_volume
        vox = _filled_fraction(m)
        assert vox < 0.92 or fill < 0.92, cls


def _filled_fraction(m, n=12):
    """Fraction of a grid of points in the bounding box that lies inside some part (parts are closed boxes)."""
    lo, hi = m.bounds
    g = np.stack(np.meshgrid(*[np.linspace(lo[i], hi[i], n + 2)[1:-1] for i in range(3)]), -1).reshape(-1, 3)
    inside = np.zeros(len(g), bool)
    for part in m.split(only_watertight=False):
        plo, phi = part.bounds
        inside |= np.all((g >= plo) & (g <= phi), axis=1)
    return inside.mean()


def test_sofa_back_is_at_minus_y_and_chair_has_four_legs():
    w, d, h = SIZES["sofa"]
    sofa = furniture_mesh("sofa", (w, d, h))
    tall = sofa.vertices[sofa.vertices[:, 2] > 0.9 * h]
    assert tall[:, 1].max() < -d / 4  # only the back reaches full height, at the rear
    chair = furniture_mesh("chair", SIZES["chair"])
    low = chair.vertices[chair.vertices[:, 2] < 0.05]
    corners = {(np.sign(x), np.sign(y)) for x, y in low[:, :2]}
    assert corners == {(-1, -1), (-1, 1), (1, -1), (1, 1)}
    cx, cy = np.abs(low[:, :2]).max(0)
    assert np.abs(low[:, :2]).min(0).max() > 0.5 * max(cx, cy)  # nothing near the middle touches the floor


def test_bed_pillows_lie_at_the_head_end():
    w, d, h = SIZES["bed"]
    bed = furniture_mesh("bed", (w, d, h))
    white = np.all(bed.visual.face_colors[:, :3] >= 240, axis=1)
    ys = bed.vertices[bed.faces[white].ravel(), 1]
    assert ys.max() < 0  # pillows are in the -y half


def test_meshes_render_and_carry_colour():
    cam = make_camera((160, 120), eye=(1.0, 3.0, 1.6), target=(0.0, 0.0, 0.8))  # in front (+y)
    objs = [RenderObject(furniture_mesh("bookshelf", SIZES["bookshelf"]), np.eye(4))]
    res = render_objects(cam, objs, shadows=False)
    assert res.alpha.sum() > 300
    cols = res.color[res.alpha > 0.99]
    assert cols.std(axis=0).max() > 0.05  # several part colours, not one flat colour


def test_mesh_errors():
    with pytest.raises(MeshError, match="must be 3 positive numbers"):
        furniture_mesh("sofa", (1.0, 0.0, 1.0))
    with pytest.raises(MeshError, match="must be 3 positive numbers"):
        furniture_mesh("sofa", (1.0, 1.0))
    with pytest.raises(MeshError, match="`color_rgb` must be 3 numbers"):
        furniture_mesh("sofa", (1.0, 1.0, 1.0), color_rgb=(1, 2))
    m = furniture_mesh("rug", (1.0, 1.0, 0.01), color_rgb=(255, 0, 0))
    assert tuple(m.visual.face_colors[0, :3]) == (255, 0, 0)


def test_yawed_placement_renders_like_project():
    cam = make_camera((320, 240))
    yaw = math.radians(30)
    T = translate(0.2, 0.3)
    T[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
    m = slab(0.4, 0.1, 0.0005)
    res = render_objects(cam, [RenderObject(m, T)], shadows=False)
    pts = np.c_[np.array(sg.box(-0.2, -0.05, 0.2, 0.05).exterior.coords[:-1]), np.full(4, 0.0005), np.ones(4)]
    uv = cam.project((pts @ T.T)[:, :3])
    assert np.linalg.norm(alpha_centroid(res.alpha) - np.array(sg.Polygon(uv).centroid.coords[0])) < 0.3


def test_objects_from_placements_render_at_their_pose(tmp_path):
    from pipeline.render import objects_from_placements
    from pipeline.scene import Placement

    cam = make_camera((320, 240))
    p = Placement("t1", "coffee_table", (0.6, 0.4, 0.4), (0.3, 0.3, 0.0), 0.5, (0.5, 0.3, 0.2))
    mesh_file = tmp_path / "crate.stl"
    trimesh.creation.box((2.0, 1.0, 1.0)).export(mesh_file)
    q = Placement("c1", "crate", (0.3, 0.3, 0.3), (-0.3, 0.5, 0.0), 0.0, None, mesh=str(mesh_file))
    objs = objects_from_placements([p, q])
    assert np.allclose(objs[0].floor_from_object, p.floor_from_object())
    assert np.allclose(objs[1].mesh.bounds, [[-0.15, -0.15, 0], [0.15, 0.15, 0.3]])
    res = render_objects(cam, objs, shadows=False)
    for pl in (p, q):
        u, v = cam.project(np.array([[pl.pos_m[0], pl.pos_m[1], pl.size_m[2]]]))[0]
        assert res.alpha[int(round(v)), int(round(u))] > 0.5
    with pytest.raises(RenderError, match="nope.obj: mesh file not found"):
        objects_from_placements([Placement("x", "crate", (1, 1, 1), (0, 0, 0), 0.0, mesh=str(tmp_path / "nope.obj"))])


def test_distorted_camera_shadow_follows_the_distortion():
    kw = dict(eye=(0.0, -3.0, 2.0), target=(0.0, 0.3, 0.0))
    cam_d = make_camera((320, 240), dist=np.array([-0.3, 0.05, 0.0, 0.0, 0.0]), **kw)
    cam_p = make_camera((320, 240), **kw)
    box = trimesh.creation.box((0.3, 0.3, 0.6))
    box.apply_translation((0, 0, 0.3))
    objs = [RenderObject(box, translate(1.0, 0.6))]  # off-centre, where distortion moves pixels most
    light = Lighting(key_dir_floor=(1.0, 0.0, -1.0))
    s_d = render_objects(cam_d, objs, light=light).shadow
    s_p = render_objects(cam_p, objs, light=light).shadow
    gx, gy = np.meshgrid(np.linspace(1.1, 2.0, 40), np.linspace(0.2, 1.0, 40))
    P = np.c_[gx.ravel(), gy.ravel(), np.zeros(gx.size)]

    def at(s, uv):
        ok = np.all(np.isfinite(uv), 1) & (uv[:, 0] >= 0) & (uv[:, 0] <= 319) & (uv[:, 1] >= 0) & (uv[:, 1] <= 239)
        uv = np.round(uv[ok]).astype(int)
        return s[uv[:, 1], uv[:, 0]], ok

    ref, ok_p = at(s_p, cam_p.project(P, distort=False))
    got, ok_d = at(s_d, cam_d.project(P))
    ok = ok_p & ok_d
    ref, _ = at(s_p, cam_p.project(P[ok], distort=False))
    got, _ = at(s_d, cam_d.project(P[ok]))
    wrong, _ = at(s_d, cam_d.project(P[ok], distort=False))  # looking where a pinhole would
    assert (ref < 0.85).sum() > 50
    assert np.mean(np.abs(got - ref)) < 0.5 * np.mean(np.abs(wrong - ref))
    assert np.mean(np.abs(got - ref)) < 0.03


# --- the split render for big frames, framebuffer reuse, determinism ------------------------------


def _room_objects():
    objs = []
    for i, (cls, where) in enumerate([("sofa", (0.2, 0.8)), ("chair", (-0.6, 0.2)), ("plant", (0.9, 0.0))]):
        T = translate(*where)
        T[:3, :3] = trimesh.transformations.rotation_matrix(0.4 * i, (0, 0, 1))[:3, :3]
        objs.append(RenderObject(furniture_mesh(cls, SIZES[cls]), T))
    return objs


def test_split_render_matches_the_single_pass_render():
    cam = make_camera((480, 360), eye=(0.3, -3.0, 1.6), target=(0.1, 0.3, 0.3))
    objs = _room_objects()
    full = render_objects(cam, objs, shadows=False, contact_strength=0.0, split=False)
    fast = render_objects(cam, objs, shadows=False, contact_strength=0.0, split=True)
    assert fast.color.dtype == np.float32 and fast.color.shape == full.color.shape
    # the same silhouettes (coverage within a pixel's worth along the edges) ...
    assert abs(fast.alpha.sum() - full.alpha.sum()) < 0.01 * full.alpha.sum()
    assert np.abs(fast.alpha - full.alpha).max() <= 0.75
    solid = (full.alpha > 0.999) & (fast.alpha > 0.999)
    assert solid.sum() > 0.9 * (full.alpha > 0.999).sum()
    # ... the same colours inside them, softened only along edges between faces ...
    diff = np.abs(fast.color - full.color).max(-1)[solid]
    # (textured parts: more edges between faces and texels than plain boxes, so a few more softened pixels)
    assert np.median(diff) < 1 / 255 and np.mean(diff > 0.1) < 0.03
    # ... and the same depth where both are solid (MSAA's depth is a sample's, a fraction of a pixel off centre)
    assert np.median(np.abs(fast.depth_m - full.depth_m)[solid] / full.depth_m[solid]) < 2e-3
    assert np.all(fast.depth_m[fast.alpha == 0] == 0)


def test_big_crops_take_the_split_path_by_default(monkeypatch):
    import pipeline.render.furniture as R

    cam = make_camera((320, 240))
    objs = [RenderObject(trimesh.creation.box((0.3, 0.3, 0.3)), translate(0.3, 0.2, 0.15), (0.5, 0.5, 0.5))]
    monkeypatch.setattr(R, "SPLIT_MIN_PX", 100)  # any crop counts as big
    auto = render_objects(cam, objs, shadows=False)
    forced = render_objects(cam, objs, shadows=False, split=True)
    single = render_objects(cam, objs, shadows=False, split=False)
    assert np.array_equal(auto.alpha, forced.alpha) and not np.array_equal(auto.alpha, single.alpha)
    # ssaa > 1 asks for quality: never split by default
    assert np.array_equal(render_objects(cam, objs, shadows=False, ssaa=2).alpha,
                          render_objects(cam, objs, shadows=False, ssaa=2, split=False).alpha)


def test_a_renderer_that_changed_size_renders_like_a_fresh_one():
    cam = make_camera((320, 240))
    objs = _room_objects()
    big = make_camera((640, 480))
    with Renderer() as fresh:
        ref = render_objects(cam, objs, renderer=fresh)
    with Renderer() as r:
        render_objects(big, objs, renderer=r, ssaa=2)  # grows the multisample buffers
        render_objects(big, objs, renderer=r, split=True)  # and the single-sample ones
        again = render_objects(cam, objs, renderer=r)  # now a corner of the larger buffers
        split = render_objects(cam, objs, renderer=r, split=True)
    assert np.array_equal(again.color, ref.color) and np.array_equal(again.alpha, ref.alpha)
    assert np.array_equal(again.shadow, ref.shadow)
    with Renderer() as fresh:
        assert np.array_equal(render_objects(cam, objs, renderer=fresh, split=True).alpha, split.alpha)


def test_msaa_sample_count_is_checked():
    with Renderer(32, 32) as r:
        with pytest.raises(ValueError, match="`msaa` must be 0, 2, 4 or 8"):
            r.render_raw(None, (32, 32), msaa=3)


def test_a_colour_only_read_gives_the_same_colour_and_no_depth():
    from pipeline.render.camera import intrinsics_camera
    from pipeline.render.gl import _pyrender, _scene_add

    pyrender = _pyrender()
    cam = make_camera((96, 72))
    scene = pyrender.Scene(bg_color=[0.0, 0.0, 0.0, 0.0], ambient_light=[0.5, 0.5, 0.5])
    _scene_add(scene, intrinsics_camera(cam.K), pose=gl_camera_pose(cam.cam_from_floor))
    _scene_add(scene, pyrender.Mesh.from_trimesh(trimesh.creation.box((0.4, 0.4, 0.4))), pose=translate(0.3, 0.2, 0.2))
    with Renderer(96, 72) as r:
        for msaa in (0, 4):
            col, dep = r.render_raw(scene, (96, 72), pyrender.RenderFlags.RGBA, msaa=msaa)
            col_only, none = r.render_raw(scene, (96, 72), pyrender.RenderFlags.RGBA, msaa=msaa, depth=False)
            assert none is None and dep.shape == (72, 96) and (dep < 1).any()
            assert (col[..., 3] > 0).any() and np.array_equal(col_only, col)


def test_lights_are_summed_in_insertion_order_whatever_the_memory_layout():
    from pipeline.render.gl import _pyrender, _scene_add

    pyrender = _pyrender()
    orders = []
    for trial in range(4):
        padding = [object() for _ in range(trial * 37)]  # shifts where the nodes are allocated
        scene = pyrender.Scene()
        for k in range(6):
            _scene_add(scene, pyrender.PointLight(color=np.ones(3), intensity=float(k + 1)), np.eye(4))
        _scene_add(scene, pyrender.DirectionalLight(color=np.ones(3), intensity=10.0), np.eye(4))
        orders.append([n.light.intensity for n in scene.light_nodes])
        del padding
    assert all(o == orders[0] for o in orders)


_DETERMINISM_SCRIPT = """
import hashlib, sys
import numpy as np
from pipeline.composite import composite
from pipeline.render import RenderObject, render_objects
from pipeline.meshes import furniture_mesh
from models.synthroom import random_camera, random_room_spec, render_room
rng = np.random.default_rng(3)
spec = random_room_spec(rng)
cam = random_camera(rng, (320, 240), room=spec)
photo = render_room(spec, cam)
T = np.eye(4)
T[:2, 3] = spec.board[0] * spec.board[2] / 2, 0.9
rr = render_objects(cam, [RenderObject(furniture_mesh("armchair", (0.8, 0.8, 0.9)), T)], ssaa=2)
out = composite(photo.image, rr, photo.floor_mask)
print(hashlib.sha256(photo.image.tobytes() + out.tobytes()).hexdigest())
"""


def test_two_processes_render_and_composite_the_same_bytes():
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    digests = [
        subprocess.run([sys.executable, "-c", _DETERMINISM_SCRIPT], cwd=REPO, env=env, capture_output=True,
                       text=True, timeout=120, check=True).stdout.strip()
        for _ in range(2)
    ]
    assert len(digests[0]) == 64 and digests[0] == digests[1]
