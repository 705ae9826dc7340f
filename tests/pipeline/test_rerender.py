"""``arlayout render``: re-render a hand-edited scene.json, re-checking hard constraints, through the API and the CLI."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import shapely.geometry

from pipeline.rerender import (
    FloorMaskError,
    PhotoMismatch,
    PhotoNotFound,
    RerenderError,
    check_placements,
    check_supports,
    find_photo,
    rerender_scene,
)
from pipeline.run import RunOptions, run_photo
from pipeline.scene import Floor, Placement, SceneFileError, read_scene, replace, write_scene

ROOT = Path(__file__).resolve().parents[2]
CLI = [sys.executable, str(ROOT / "cli.py")]
LIST = """\
items:
  - class: sofa
  - class: armchair
"""


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A finished run: ``base/room.png`` and its outputs in ``base/out/room/``."""
    from pipeline.imageio import write_image_atomic
    from models.synthroom import random_camera, random_room_spec, render_room

    base = tmp_path_factory.mktemp("rerender")
    lst = base / "list.yaml"
    lst.write_text(LIST)
    for seed in (42, 45, 46, 47):  # a room where both pieces fit (the first one does, as of writing)
        rng = np.random.default_rng(seed)
        spec = random_room_spec(rng, board=(9, 6, 0.04), shape="rect", size_m=(4.5, 6.5))
        cam = random_camera(rng, (640, 480), room=spec, board_distance_m=(2.0, 2.6))
        photo = write_image_atomic(base / "room.png", render_room(spec, cam).image)
        res = run_photo(photo, lst, out_dir=base / "out" / "room", options=RunOptions(seed=3, square="40mm"))
        if res.scene.report["placed"] == 2:
            break
    else:
        pytest.fail("no synthetic room held a sofa and an armchair; the layout or the room generator changed")
    assert res.scene.report["collisions"] == 0
    return base, base / "out" / "room"


def _edit(scene_path: Path, **moves) -> dict:
    """Set ``pos_m`` of the placements named in ``moves``; returns the old positions."""
    d = json.loads(scene_path.read_text())
    old = {}
    for p in d["placements"]:
        if p["id"] in moves:
            old[p["id"]] = p["pos_m"]
            p["pos_m"] = list(moves[p["id"]])
    scene_path.write_text(json.dumps(d, indent=2))
    return old


def _image_box(camera, placement: Placement, margin_px: int) -> tuple[slice, slice]:
    """Rows and columns of the picture around where ``placement`` is drawn (its 3D box projected)."""
    fp = np.asarray(placement.footprint_m().exterior.coords)[:-1]
    z0, z1 = placement.pos_m[2], placement.pos_m[2] + placement.size_m[2]
    corners = np.r_[np.c_[fp, np.full(4, z0)], np.c_[fp, np.full(4, z1)]]
    uv = camera.project(corners)
    w, h = camera.size_wh
    u0, v0 = np.clip(np.floor(uv.min(0)) - margin_px, 0, [w, h]).astype(int)
    u1, v1 = np.clip(np.ceil(uv.max(0)) + margin_px, 0, [w, h]).astype(int)
    return slice(v0, v1), slice(u0, u1)


def _box_mask(camera, placement: Placement, shape) -> np.ndarray:
    m = np.zeros(shape, bool)
    m[_image_box(camera, placement, margin_px=0)] = True
    return m


def test_unedited_scene_rerenders_like_the_run(run_dir, tmp_path):
    base, folder = run_dir
    res = rerender_scene(folder / "scene.json", out_dir=tmp_path / "same")
    assert res.photo_path == base / "room.png"  # found by name two folders up
    assert res.scene.report["collisions"] == 0 and res.scene.report["out_of_floor"] == 0 and res.problems == []
    a = cv2.imread(str(folder / "composite.png")).astype(int)
    b = cv2.imread(str(tmp_path / "same" / "composite.png")).astype(int)
    assert np.abs(a - b).mean() < 0.5
    for name in ("composite.png", "plan.png", "overlay.png", "scene.json", "mask.png"):
        assert (tmp_path / "same" / name).stat().st_size > 0
    assert read_scene(tmp_path / "same" / "scene.json").placements == read_scene(folder / "scene.json").placements


def test_moving_an_object_onto_another_reports_the_collision_then_moving_it_back_clears_it(run_dir, tmp_path):
    base, folder = run_dir
    work = tmp_path / "edit"
    shutil.copytree(folder, work)
    orig = read_scene(work / "scene.json")
    sofa, chair = (next(p for p in orig.placements if p.id == i) for i in ("sofa", "armchair"))
    old = _edit(work / "scene.json", armchair=sofa.pos_m.tolist())

    r = subprocess.run([*CLI, "render", str(work / "scene.json"), "--photo", str(base / "room.png"), "--json",
                        "--furniture", str(base / "list.yaml")], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["collisions"] == 1 and summary["collision_pairs"] == [["sofa", "armchair"]]
    assert "`sofa` and `armchair` overlap" in r.stderr
    edited = read_scene(work / "scene.json")
    assert edited.report["collisions"] == 1 and edited.report["edited"] is True
    # the solver's own figures are kept apart; the list given is re-checked
    assert "energy" not in edited.report
    assert "constraints" in edited.report["as_solved"] and "energy" in edited.report["as_solved"]
    assert edited.report["constraints"] == [] and edited.report["unmet"] == []

    # the composite changed where the armchair was and where it went, and (shadows aside) nowhere else
    before = cv2.imread(str(folder / "composite.png")).astype(int)
    after = cv2.imread(str(work / "composite.png")).astype(int)
    changed = np.abs(after - before).sum(axis=2) > 24
    near = np.zeros_like(changed)
    moved = replace(chair, pos_m=sofa.pos_m)
    for p in (chair, moved):
        near[_image_box(orig.camera, p, margin_px=60)] = True
    old_box = np.zeros_like(changed)
    old_box[_image_box(orig.camera, chair, margin_px=0)] = True
    assert changed[old_box & ~_box_mask(orig.camera, sofa, changed.shape)].mean() > 0.2, "the armchair is still drawn where it was"
    outside = changed[~near].sum() / max(changed.sum(), 1)
    assert changed.sum() > 500 and outside < 0.1, f"{changed.sum()} pixels changed, {outside:.1%} of them away from the armchair"

    _edit(work / "scene.json", armchair=old["armchair"])
    r = subprocess.run([*CLI, "render", str(work / "scene.json"), "--photo", str(base / "room.png")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "re-rendered 2 objects, 0 collisions, 0 off the floor" in r.stdout
    assert read_scene(work / "scene.json").report["collisions"] == 0
    back = cv2.imread(str(work / "composite.png")).astype(int)
    assert np.abs(back - before).mean() < 0.5


def test_moving_off_the_floor_is_named(run_dir, tmp_path):
    base, folder = run_dir
    work = tmp_path / "off"
    shutil.copytree(folder, work)
    far = read_scene(work / "scene.json").floor.polygon.bounds[2] + 5.0
    _edit(work / "scene.json", sofa=[far, 0.0, 0.0])
    res = rerender_scene(work / "scene.json", photo=base / "room.png")
    assert res.scene.report["out_of_floor"] == 1 and res.scene.report["out_of_floor_ids"] == ["sofa"]
    assert "`sofa` is not wholly on the floor" in res.problems


def test_settle_hook_runs_before_the_checks(run_dir, tmp_path):
    base, folder = run_dir
    seen = []

    def settle(placements, floor):
        seen.append(floor)
        a, b = placements
        return [a, replace(b, pos_m=a.pos_m)]  # a stand-in pile settler: put the second on the first

    res = rerender_scene(folder / "scene.json", out_dir=tmp_path / "settled", settle=settle)
    assert len(seen) == 1 and isinstance(seen[0], Floor)
    assert res.scene.report["collisions"] == 1


def test_cli_render_quiet_usage_and_input_errors(run_dir, tmp_path):
    base, folder = run_dir
    r = subprocess.run([*CLI, "render", str(folder / "scene.json"), "--out", str(tmp_path / "q"), "-q"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and r.stdout == "" and r.stderr == ""
    r = subprocess.run([*CLI, "render"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "OUT/scene.json" in r.stderr
    bad = tmp_path / "bad" / "scene.json"
    bad.parent.mkdir()
    bad.write_text("{ not json")
    r = subprocess.run([*CLI, "render", str(bad)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "SceneFileError" in r.stderr and "not valid JSON" in r.stderr


def test_photo_not_found_and_mismatch(run_dir, tmp_path):
    base, folder = run_dir
    lonely = tmp_path / "a" / "b" / "c"
    shutil.copytree(folder, lonely)
    with pytest.raises(PhotoNotFound, match="cannot find its photo room.png; looked for .*give the original photo with --photo"):
        rerender_scene(lonely / "scene.json")
    other = tmp_path / "a" / "room.png"  # right name, other bytes, where scene.json's relative path points now
    cv2.imwrite(str(other), np.zeros((480, 640, 3), np.uint8))
    with pytest.raises(PhotoMismatch, match="room.png: is not the photo .* was made from .*give the original room.png to --photo"):
        rerender_scene(lonely / "scene.json")
    other.rename(tmp_path / "a" / "b" / "room.png")  # found by name only
    with pytest.raises(PhotoNotFound, match="has other bytes than the recorded sha256"):
        rerender_scene(lonely / "scene.json")
    other = (tmp_path / "a" / "b" / "room.png").rename(other)
    with pytest.raises(PhotoMismatch, match="is not the photo .* was made from"):
        rerender_scene(lonely / "scene.json", photo=other)
    with pytest.raises(PhotoNotFound, match="no such file"):
        find_photo(lonely / "scene.json", {"name": "room.png"}, photo=tmp_path / "nope.png")
    # a photo of other size than the camera's, with no sha256 recorded to catch it first
    d = json.loads((lonely / "scene.json").read_text())
    d["photo"].pop("sha256")
    (lonely / "scene.json").write_text(json.dumps(d))
    cv2.imwrite(str(other), np.zeros((240, 320, 3), np.uint8))
    with pytest.raises(PhotoMismatch, match="is 320x240 but .* camera is for 640x480"):
        rerender_scene(lonely / "scene.json", photo=other)


def test_mask_and_scene_errors(run_dir, tmp_path):
    base, folder = run_dir
    work = tmp_path / "m"
    shutil.copytree(folder, work)
    (work / "mask.png").unlink()
    with pytest.raises(FloorMaskError, match="no floor mask beside scene.json"):
        rerender_scene(work / "scene.json", photo=base / "room.png")
    (work / "mask.png").write_bytes(b"not a png")
    with pytest.raises(FloorMaskError, match="not a readable PNG"):
        rerender_scene(work / "scene.json", photo=base / "room.png")
    cv2.imwrite(str(work / "mask.png"), np.zeros((10, 10), np.uint8))
    with pytest.raises(FloorMaskError, match="is 10x10 but the photo is 640x480"):
        rerender_scene(work / "scene.json", photo=base / "room.png")
    with pytest.raises(RerenderError, match="no such file; give the scene.json of an arlayout run"):
        rerender_scene(tmp_path / "missing" / "scene.json")
    write_scene(replace(read_scene(work / "scene.json"), floor=None), work / "scene.json")
    with pytest.raises(RerenderError, match="holds no floor"):
        rerender_scene(work / "scene.json", photo=base / "room.png")
    (work / "scene.json").write_text(json.dumps({"schema_version": 99}))
    with pytest.raises(SceneFileError, match="schema_version 99 is not supported"):
        rerender_scene(work / "scene.json", photo=base / "room.png")


# --- the checks alone -------------------------------------------------------------

FLOOR = Floor(shapely.geometry.box(0, 0, 5, 5), ("wall",) * 4)


def _p(pid, cls, size, pos, support="floor", yaw=0.0):
    return Placement(pid, cls, size, pos, yaw, support=support)


def test_stacked_objects_collide_only_with_their_neighbours_on_the_same_surface():
    table = _p("table", "coffee_table", (1.2, 0.6, 0.45), (2.5, 2.5, 0.0))
    shelf = _p("shelf", "bookshelf", (0.8, 0.3, 1.8), (1.0, 4.5, 0.0))
    cup = _p("cup", "cup", (0.1, 0.1, 0.1), (2.4, 2.5, 0.45), "table")
    plate = _p("plate", "plate", (0.25, 0.25, 0.02), (2.45, 2.5, 0.45), "table")  # overlaps the cup
    book_low = _p("book1", "book", (0.2, 0.25, 0.03), (1.0, 4.5, 0.4), "shelf")
    book_high = _p("book2", "book", (0.2, 0.25, 0.03), (1.0, 4.5, 1.2), "shelf")  # above book1, other shelf
    rep, problems = check_placements([table, shelf, cup, plate, book_low, book_high], FLOOR)
    assert rep["collision_pairs"] == [["cup", "plate"]] and rep["collisions"] == 1
    assert rep["out_of_floor"] == 0 and rep["off_support"] == 0
    assert problems == ["`cup` and `plate` overlap"]


def test_check_supports_names_overhangs_floaters_and_missing_supports():
    table = _p("table", "coffee_table", (1.2, 0.6, 0.45), (2.5, 2.5, 0.0))
    ok = _p("ok", "cup", (0.1, 0.1, 0.1), (2.5, 2.5, 0.45), "table")
    over = _p("over", "cup", (0.1, 0.1, 0.1), (3.5, 2.5, 0.45), "table")
    high = _p("high", "cup", (0.1, 0.1, 0.1), (2.2, 2.5, 0.9), "table")
    lost = _p("lost", "cup", (0.1, 0.1, 0.1), (2.0, 2.0, 0.45), "gone")
    off, problems = check_supports([table, ok, over, high, lost])
    assert off == ["over", "high", "lost"]
    assert problems == [
        "`over` overhangs `table`, which it stands on",
        "`high` floats above the top of `table`, which it stands on",
        "`lost` stands on `gone`, which is not in the scene",
    ]


def test_a_rug_under_furniture_is_no_collision():
    rug = _p("rug", "rug", (2.0, 1.4, 0.01), (2.5, 2.5, 0.0))
    sofa = _p("sofa", "sofa", (2.0, 0.9, 0.85), (2.5, 2.5, 0.0))
    chair = _p("chair", "armchair", (0.8, 0.8, 0.9), (3.2, 2.5, 0.0))
    rep, _ = check_placements([rug, sofa, chair], FLOOR)
    assert rep["collision_pairs"] == [["sofa", "chair"]]  # the rug lies under both, which is allowed



def test_check_placements_counts_what_the_shapely_rules_count_on_random_layouts():
    # the one checker (synth.check_layout under pipeline.run.placement_violations) against the rules written out
    # in shapely: overlapping pairs (rugs only with rugs), footprints not within the floor grown by 1e-6 m,
    # (object, zone) pairs overlapping by more than 1e-6 m2
    rng = np.random.default_rng(3)
    zones = (shapely.geometry.box(0.5, 0.5, 1.5, 1.5), shapely.geometry.box(1.2, 0.5, 2.2, 1.5))
    floor = Floor(shapely.geometry.box(0, 0, 5, 5), ("wall",) * 4, forbidden=zones)
    seen = np.zeros(3, dtype=int)
    for trial in range(20):
        ps = [_p(f"o{i}", "rug" if i % 4 == 0 else "box", (*rng.uniform(0.2, 1.5, 2), 0.5),
                 (*rng.uniform(-0.3, 5.3, 2), 0.0), yaw=rng.uniform(-3.2, 3.2)) for i in range(12)]
        fps = [p.footprint_m() for p in ps]
        rug = [p.cls == "rug" for p in ps]
        want_pairs = [[ps[i].id, ps[j].id] for i in range(len(ps)) for j in range(i + 1, len(ps))
                      if rug[i] == rug[j] and fps[i].intersection(fps[j]).area > 1e-6]
        grown = floor.polygon.buffer(1e-6)
        want_out = [p.id for p, fp in zip(ps, fps) if not grown.contains(fp)]
        want_forb = sum(1 for fp in fps for z in zones if fp.intersection(z).area > 1e-6)
        rep, _ = check_placements(ps, floor, floor_coverings={p.id for p in ps if p.cls == "rug"})
        assert rep["collision_pairs"] == want_pairs, trial
        assert rep["out_of_floor_ids"] == want_out, trial
        assert rep["in_forbidden"] == want_forb, trial
        seen += (len(want_pairs), len(want_out), want_forb)
    assert np.all(seen > 0)  # the layouts exercise every rule

# --- declared mesh axes, from the furniture list to the render, scene.json, re-render and scene.glb ----------------

AXES_LIST = """\
items:
  - class: signpost
    size: [0.6, 0.5, 0.5]
    mesh: post.obj
    mesh_front: +x
    mesh_up: +y
    at: [{x:.4f}, {y:.4f}, {yaw:.3f}]
"""


def _write_post_mesh(path: Path) -> None:
    """A mesh in file axes y up, front +x (width along z): a low slab with a tall post on its front edge."""
    import trimesh

    slab = trimesh.creation.box((1.0, 0.2, 1.0))
    slab.apply_translation((0, 0.1, 0))
    post = trimesh.creation.box((0.2, 0.8, 0.2))
    post.apply_translation((0.4, 0.6, 0))
    trimesh.util.concatenate([slab, post]).export(path)


@pytest.fixture(scope="module")
def axes_run(tmp_path_factory):
    """A run whose only item is a user mesh declared ``mesh_front: +x, mesh_up: +y``, pinned side-on to the camera."""
    from pipeline.imageio import write_image_atomic
    from models.synthroom import random_camera, random_room_spec, render_room

    base = tmp_path_factory.mktemp("axes")
    rng = np.random.default_rng(42)
    spec = random_room_spec(rng, board=(9, 6, 0.04), shape="rect", size_m=(4.5, 6.5))
    cam = random_camera(rng, (640, 480), room=spec, board_distance_m=(2.0, 2.6))
    photo = write_image_atomic(base / "room.png", render_room(spec, cam).image)
    fwd = cam.R[2, :2] / np.linalg.norm(cam.R[2, :2])
    right = cam.R[0, :2] / np.linalg.norm(cam.R[0, :2])
    xy = np.array([0.16, 0.1]) + 0.6 * fwd
    yaw_deg = float(np.degrees(np.arctan2(-right[0], right[1])))  # the front (object +y) points to the camera's right
    _write_post_mesh(base / "post.obj")
    (base / "list.yaml").write_text(AXES_LIST.format(x=xy[0], y=xy[1], yaw=yaw_deg))
    res = run_photo(photo, base / "list.yaml", out_dir=base / "out" / "room", options=RunOptions(seed=3, square="40mm"))
    assert res.scene.report["placed"] == 1, res.scene.report
    return base / "out" / "room", right


def _front_and_back_alpha(scene_path: Path, **changes) -> tuple[float, float]:
    """Rendered coverage at the top of the post's side (the front) and at the same height on the back side."""
    from pipeline.render import objects_from_placements, render_objects

    scene = read_scene(scene_path)
    p = replace(scene.placements[0], **changes)
    r = render_objects(scene.camera, objects_from_placements([p]))
    T = p.floor_from_object()
    h = p.size_m[2]
    pts = (T @ np.array([[0, 0.2, 0.8 * h, 1], [0, -0.2, 0.8 * h, 1]]).T).T[:, :3]
    (uf, vf), (ub, vb) = uv = np.rint(scene.camera.project(pts)).astype(int)
    w_px, h_px = scene.camera.size_wh
    assert np.all((uv >= 0) & (uv < [w_px, h_px])), uv  # both points in the picture
    assert abs(uf - ub) > 10  # side on: the front and the back are apart in the picture
    return float(r.alpha[vf, uf]), float(r.alpha[vb, ub])


def test_declared_mesh_axes_put_the_mesh_front_at_the_placement_front(axes_run):
    folder, _ = axes_run
    d = json.loads((folder / "scene.json").read_text())["placements"][0]
    assert (d["mesh_front"], d["mesh_up"]) == ("+x", "+y")
    assert list(d) == ["id", "class", "size_m", "pos_m", "yaw_rad", "color_rgb", "mesh", "mesh_front", "mesh_up",
                       "mesh_sha256", "support"]
    assert d["mesh"] == "../../post.obj"  # relative to the output folder
    front, back = _front_and_back_alpha(folder / "scene.json")
    assert front > 0.99 and back == 0.0  # the post stands at the front
    # the same file read in the default axes of an OBJ (z up, front +y) puts nothing there: the test can tell
    front0, _ = _front_and_back_alpha(folder / "scene.json", mesh_front=None, mesh_up=None)
    assert front0 == 0.0


def test_rerender_and_scene_glb_keep_the_declared_axes(axes_run, tmp_path):
    import trimesh

    from pipeline.export import GLTF_FROM_FLOOR

    folder, right = axes_run
    res = rerender_scene(folder / "scene.json", out_dir=tmp_path / "again")
    p = res.scene.placements[0]
    assert (p.mesh_front, p.mesh_up) == ("+x", "+y")
    assert read_scene(tmp_path / "again" / "scene.json").placements == read_scene(folder / "scene.json").placements
    assert _front_and_back_alpha(tmp_path / "again" / "scene.json")[0] > 0.99
    for glb in (folder / "scene.glb", tmp_path / "again" / "scene.glb"):
        ts = trimesh.load(glb)
        node = next(n for n in ts.graph.nodes_geometry if n == p.id)
        T, geom = ts.graph[node]
        v = trimesh.transform_points(ts.geometry[geom].vertices, np.linalg.inv(GLTF_FROM_FLOOR) @ T)  # floor frame
        top = v[v[:, 2] > 0.7 * p.size_m[2]]
        assert len(top) > 0
        ahead = (top[:, :2] - p.pos_m[:2]) @ right  # the placement's front is the camera's right
        assert ahead.min() > 0.1, glb  # every vertex of the post is on the front half


def test_placement_axes_are_written_only_when_set_and_checked_when_read(tmp_path):
    from pipeline.scene import MESH_AXES, scene_from_dict, scene_to_dict

    from pipeline.meshes import AXES

    assert MESH_AXES == tuple(AXES)  # the names scene.json takes are the ones the mesh loader knows
    base = Placement("a", "chair", (0.5, 0.5, 0.9), (0, 0, 0), 0.0)
    assert Placement("a", "chair", (0.5, 0.5, 0.9), (0, 0, 0), 0.0, mesh_up="-z") != base
    with pytest.raises(ValueError, match=r"`mesh_up` must be one of \+x, -x, \+y, -y, \+z, -z or absent, got 'up'"):
        Placement("a", "chair", (0.5, 0.5, 0.9), (0, 0, 0), 0.0, mesh_up="up")
    with pytest.raises(ValueError, match=r"`mesh_front` \+z and `mesh_up` -z are parallel"):
        Placement("a", "chair", (0.5, 0.5, 0.9), (0, 0, 0), 0.0, mesh_front="+z", mesh_up="-z")
    # scene.json: the keys only when set (older files keep their bytes), and a bad value read back is named
    from tests.pipeline.test_export import _scene

    scene = _scene()
    d = scene_to_dict(scene)
    assert all("mesh_front" not in p and "mesh_up" not in p for p in d["placements"])
    turned = replace(scene, placements=(replace(scene.placements[0], mesh_front="-x", mesh_up="+y"),
                                        *scene.placements[1:]))
    d2 = scene_to_dict(turned)
    assert (d2["placements"][0]["mesh_front"], d2["placements"][0]["mesh_up"]) == ("-x", "+y")
    assert scene_from_dict(d2).placements == turned.placements
    d2["placements"][0]["mesh_front"] = "front"
    with pytest.raises(SceneFileError, match=r"scene.json: `mesh_front` must be one of \+x, .* got 'front'"):
        scene_from_dict(d2)


def test_every_variant_has_its_own_scene_and_rerenders_alone(run_dir, tmp_path):
    base, _ = run_dir
    out = tmp_path / "v"
    res = run_photo(base / "room.png", base / "list.yaml", out_dir=out, options=RunOptions(seed=3, variants=3, square="40mm"))
    main = read_scene(out / "scene.json")
    assert [v["scene"] for v in main.report["variants"]] == ["scene.json", "variant-2/scene.json", "variant-3/scene.json"]
    assert "variant" not in main.report and len(res.variant_scenes) == 2
    alone = run_photo(base / "room.png", base / "list.yaml", write=False, options=RunOptions(seed=4, square="40mm"))
    for k in (2, 3):
        folder = out / f"variant-{k}"
        vs = read_scene(folder / "scene.json")
        assert vs.config["seed"] == 3 + k - 1 and vs.report["variant"] == {"index": k, "of": 3, "seed": 3 + k - 1}
        assert vs.placements == res.variant_scenes[k - 2].placements != main.placements
        assert vs.report["placed"] == len(vs.placements) and vs.report["collisions"] == 0
        assert (folder / "composite.png").read_bytes() == (out / f"composite-{k}.png").read_bytes()
        assert (folder / "mask.png").read_bytes() == (out / "mask.png").read_bytes()
    assert read_scene(out / "variant-2" / "scene.json").placements == alone.scene.placements  # the layout of seed 4
    main_bytes = (out / "scene.json").read_bytes()
    d = json.loads((out / "variant-3" / "scene.json").read_text())
    d["placements"] = d["placements"][1:]  # edit one variant by hand
    (out / "variant-3" / "scene.json").write_text(json.dumps(d))
    r = subprocess.run([*CLI, "render", str(out / "variant-3" / "scene.json"), "--photo", str(base / "room.png")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert read_scene(out / "variant-3" / "scene.json").report["placed"] == len(d["placements"])
    assert (out / "scene.json").read_bytes() == main_bytes  # the other layouts are left as they were
