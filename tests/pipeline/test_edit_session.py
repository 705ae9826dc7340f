"""The editor's session and re-solve, the checks it shares with ``arlayout render``, and the CLI's ``edit``."""

from __future__ import annotations

import math
import subprocess
import sys
import threading

import numpy as np
import pytest
import shapely.geometry

from edit_helpers import ROOT, make_run
from pipeline.edit import EditRefused, EditSession
from pipeline.edit.resolve import carry_piles, resolve_drop
from pipeline.furniture import parse_furniture_list
from pipeline.rerender import (
    RerenderError,
    check_placements,
    find_furniture_list,
    recheck_scene,
    write_outputs_keeping_prev,
)
from pipeline.scene import Floor, Placement, read_scene, replace

CLI = [sys.executable, str(ROOT / "cli.py")]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return make_run(tmp_path_factory.mktemp("edit-session"))


@pytest.fixture()
def session(run_dir):
    return EditSession(run_dir)


def _by_id(placements):
    return {p.id: p for p in placements}


def test_a_dropped_sofa_stays_where_it_was_put_and_nothing_overlaps(session):
    old = _by_id(session.placements)
    sofa = old["sofa"]
    poly = session.scene.floor.polygon.buffer(-0.05)
    refused = []
    for a in np.linspace(0, 2 * math.pi, 16, endpoint=False):  # somewhere half a metre away that is floor
        xy = sofa.pos_m[:2] + 0.5 * np.array([math.cos(a), math.sin(a)])
        if not poly.contains(Placement("s", "sofa", sofa.size_m, (*xy, 0.0), sofa.yaw_rad + 0.3).footprint_m()):
            continue
        try:  # a drop that leaves the others no room is refused, the scene unchanged
            moved = session.drop("sofa", xy, sofa.yaw_rad + 0.3)
            break
        except EditRefused as e:
            assert "cannot go there" in str(e)
            assert _by_id(session.placements) == old
            refused.append(a)
    else:
        pytest.fail(f"no floor half a metre from the sofa takes it (refused at {len(refused)} angles)")
    new = _by_id(session.placements)
    assert "sofa" in moved
    assert new["sofa"].pos_m[:2] == pytest.approx(xy) and new["sofa"].yaw_rad == pytest.approx(sofa.yaw_rad + 0.3)
    check, problems = check_placements(list(session.placements), session.scene.floor)
    assert check["collisions"] == 0, problems
    # the books kept their place on the coffee table, wherever it went
    t0, t1 = old["coffee_table"], new["coffee_table"]
    for b in ("book-1", "book-2", "book-3"):
        rel0 = np.linalg.inv(t0.floor_from_object()) @ old[b].floor_from_object()
        rel1 = np.linalg.inv(t1.floor_from_object()) @ new[b].floor_from_object()
        assert np.allclose(rel0, rel1, atol=1e-9)
    assert session.undo() and _by_id(session.placements) == old
    assert session.redo() and _by_id(session.placements) == new
    assert not session.redo()


def test_a_book_moves_on_its_table_but_not_off_it(session):
    book = _by_id(session.placements)["book-1"]
    table = _by_id(session.placements)["coffee_table"]
    session.drop("book-1", (float(book.pos_m[0]) + 0.01, float(book.pos_m[1])), book.yaw_rad)
    assert _by_id(session.placements)["book-1"].pos_m[0] == pytest.approx(book.pos_m[0] + 0.01)
    version = session.version
    with pytest.raises(EditRefused, match="`book-1` cannot go there: .*overhangs `coffee_table`"):
        session.drop("book-1", (float(table.pos_m[0]) + 3.0, float(table.pos_m[1])), 0.0)
    assert session.version == version


def test_delete_takes_the_pile_and_add_finds_a_free_spot(session):
    assert session.delete("coffee_table") == ["book-1", "book-2", "book-3", "coffee_table"]
    assert session.to_dict()["constraints"] == []
    oid = session.add("armchair")
    assert oid == "armchair-2"
    check, problems = check_placements(list(session.placements), session.scene.floor)
    assert check["collisions"] == 0, problems
    assert session.add("rug") == "rug"
    with pytest.raises(EditRefused, match="not a class of the catalogue"):
        session.add("spaceship")
    with pytest.raises(EditRefused, match="is not in the scene"):
        session.delete("coffee_table")
    d = session.to_dict()
    assert d["can_undo"] and not d["can_redo"] and not d["saved"]


def test_carry_piles_turns_a_pile_with_its_support():
    table = Placement("t", "coffee_table", (1.0, 0.6, 0.4), (0.0, 0.0, 0.0), 0.0, support="floor")
    book = Placement("b", "book", (0.2, 0.15, 0.03), (0.3, 0.0, 0.4), 0.0, support="t")
    top = Placement("c", "book", (0.2, 0.15, 0.03), (0.3, 0.1, 0.43), 0.2, support="b")
    t, b, c = carry_piles([table, book, top], {"t": (1.0, 1.0, math.pi / 2)})
    assert b.pos_m.tolist() == pytest.approx([1.0, 1.3, 0.4])
    assert c.pos_m.tolist() == pytest.approx([0.9, 1.3, 0.43]) and c.yaw_rad == pytest.approx(0.2 + math.pi / 2)


def test_a_rug_is_only_moved_and_an_unknown_piece_is_refused():
    floor = Floor(shapely.geometry.box(0, 0, 5, 5), ("wall",) * 4)
    fl = parse_furniture_list("items: [sofa, rug]")
    sofa = Placement("sofa", "sofa", fl.items[0].size_m, (2.5, 1.0, 0.0), 0.0, support="floor")
    rug = Placement("rug", "rug", fl.items[1].size_m, (2.5, 2.5, 0.0), 0.0, support="floor")
    res = resolve_drop(fl, [sofa, rug], floor, "rug", (2.5, 1.2), 0.5)
    assert res.moved == ["rug"] and res.placements[0] == sofa
    with pytest.raises(EditRefused, match="`piano` is not in the scene"):
        resolve_drop(fl, [sofa, rug], floor, "piano", (0, 0), 0)


def test_recheck_measures_the_lists_constraints_as_the_run_did(run_dir):
    scene = read_scene(run_dir / "scene.json")
    fl = find_furniture_list(run_dir / "scene.json", scene)
    assert fl is not None and fl.source.endswith("list.yaml")
    from pipeline.run import camera_keep_clear

    report, problems = recheck_scene(list(scene.placements), scene.floor, furniture=fl,
                                     keep_clear=camera_keep_clear(scene.camera, 1.6))
    run = {e["label"]: e for e in scene.report["constraints"]}
    assert [e["label"] for e in report["constraints"]] == list(run)
    for e in report["constraints"]:
        assert e["met"] == run[e["label"]]["met"] and e["max_m"] == pytest.approx(run[e["label"]]["max_m"], abs=1e-9)
    # moved far from the sofa, the coffee table no longer meets its constraint, and the line says where it was written
    moved = [p if p.id != "coffee_table" else Placement(p.id, p.cls, p.size_m, (*(p.pos_m[:2] + 5.0), 0.0), p.yaw_rad,
                                                         support="floor") for p in scene.placements]
    report, problems = recheck_scene(moved, scene.floor, furniture=fl)
    assert report["unmet"] and report["unmet"][0].startswith("list.yaml, line 7, constraints[0] (sofa, coffee_table)")
    assert any(q.startswith("constraint not met: list.yaml, line 7") for q in problems)


def test_a_list_of_the_same_name_with_other_constraints_is_not_used(run_dir, tmp_path):
    import shutil

    work = tmp_path / "a" / "b"
    shutil.copytree(run_dir, work)
    (tmp_path / "list.yaml").write_text("items: [sofa]\n")  # no constraint of that label
    assert find_furniture_list(work / "scene.json", read_scene(work / "scene.json")) is None


def test_outputs_are_put_back_when_writing_the_new_ones_fails(tmp_path):
    (tmp_path / "a.png").write_bytes(b"old a")
    (tmp_path / "b.json").write_bytes(b"old b")

    def failing():
        (tmp_path / "a.png").write_bytes(b"new a")
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError, match="No space left"):
        write_outputs_keeping_prev(tmp_path, failing, ["a.png", "b.json", "c.glb"])
    assert (tmp_path / "a.png").read_bytes() == b"old a" and (tmp_path / "b.json").read_bytes() == b"old b"
    assert not list(tmp_path.glob("*.prev"))
    seen = []

    def writing():
        seen.append(sorted(p.name for p in tmp_path.glob("*.prev")))
        (tmp_path / "a.png").write_bytes(b"new a")

    write_outputs_keeping_prev(tmp_path, writing, ["a.png", "b.json"])
    assert seen == [["a.png.prev", "b.json.prev"]] and (tmp_path / "a.png").read_bytes() == b"new a"
    assert not list(tmp_path.glob("*.prev"))


def test_a_folder_without_a_scene_is_refused(tmp_path):
    with pytest.raises(RerenderError, match="holds no scene.json"):
        EditSession(tmp_path)


def test_rendering_in_another_thread_after_this_one(run_dir):
    """The editor renders in its worker thread; each thread gets its own renderer (an EGL context is per thread)."""
    from pipeline.render import get_renderer

    main = get_renderer()
    out = {}

    def work():
        out["r"] = get_renderer()
        out["img"] = EditSession(run_dir).preview_jpeg()

    t = threading.Thread(target=work)
    t.start()
    t.join()
    assert out["r"] is not main and out["img"][:2] == b"\xff\xd8"
    assert get_renderer() is main


def test_cli_edit_usage_errors(run_dir, tmp_path):
    r = subprocess.run([*CLI, "edit", str(tmp_path / "nothing")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "no such file or folder" in r.stderr
    r = subprocess.run([*CLI, "edit", str(ROOT / "examples" / "room.jpg")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "--furniture LIST.yaml is required" in r.stderr
    r = subprocess.run([*CLI, "edit", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "holds no scene.json" in r.stderr
    r = subprocess.run([*CLI, "edit", str(run_dir), "--port", "70000"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "--port must be" in r.stderr


def test_cli_edit_furnishes_a_photo_warns_about_another_host_and_stops_on_ctrl_c(run_dir, tmp_path):
    import os
    import re
    import signal

    env = dict(os.environ, PYTHONUNBUFFERED="1")
    (tmp_path / "list.yaml").write_text("items: [sofa, armchair]\n")
    proc = subprocess.Popen([*CLI, "edit", str(ROOT / "examples" / "room.jpg"), "--furniture", str(tmp_path / "list.yaml"),
                             "--out", str(tmp_path / "out"), "--host", "0.0.0.0"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = proc.stdout.readline()
        assert re.search(r"http://0\.0\.0\.0:\d+/\?token=", line), line
    finally:
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(timeout=60)
    err = proc.stderr.read()
    assert rc == 0, err
    assert "warning: listening on 0.0.0.0" in err and "room.jpg: placed 2 objects" in err
    assert read_scene(tmp_path / "out" / "scene.json").report["placed"] == 2


def test_a_scene_without_floor_or_with_another_photo_is_refused(run_dir, tmp_path):
    import json
    import shutil

    from pipeline.rerender import PhotoMismatch
    from pipeline.scene import replace, write_scene

    work = tmp_path / "nofloor"
    shutil.copytree(run_dir, work)
    write_scene(replace(read_scene(work / "scene.json"), floor=None), work / "scene.json")
    with pytest.raises(RerenderError, match="holds no floor"):
        EditSession(work, photo=ROOT / "examples" / "room.jpg")
    work = tmp_path / "otherphoto"
    shutil.copytree(run_dir, work)
    d = json.loads((work / "scene.json").read_text())
    d["photo"].pop("sha256")
    (work / "scene.json").write_text(json.dumps(d))
    import cv2

    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.zeros((48, 64, 3), np.uint8))
    with pytest.raises(PhotoMismatch, match="is not the size of"):
        EditSession(work, photo=small)


def test_the_editor_says_how_to_install_its_extra(monkeypatch):
    from pipeline.edit import server

    monkeypatch.setitem(sys.modules, "uvicorn", None)
    with pytest.raises(server.EditorUnavailable, match=r"pip install 'arlayout\[edit\]'"):
        server._require()


def test_a_mesh_rendered_again_keeps_its_pyrender_mesh_and_the_same_picture(run_dir):
    import gc

    from pipeline.meshes import furniture_mesh
    from pipeline.render import RenderObject, get_renderer, render_objects

    cam = read_scene(run_dir / "scene.json").camera
    sofa = next(p for p in read_scene(run_dir / "scene.json").placements if p.id == "sofa")
    mesh = furniture_mesh("sofa", sofa.size_m, None)
    obj = RenderObject(mesh, sofa.floor_from_object())
    a = render_objects(cam, [obj])
    cache = get_renderer()._mesh_cache
    n = len(cache)
    b = render_objects(cam, [RenderObject(mesh, sofa.floor_from_object())])
    assert len(cache) == n and np.array_equal(a.alpha, b.alpha) and np.array_equal(a.color, b.color)
    key = (id(mesh), None)
    assert key in cache
    del obj, mesh
    gc.collect()
    assert key not in cache  # gone with its mesh


# --- piles: CAPS's direct manipulation of small objects -------------------------------------


def _overlaps_3d(placements, ids):
    """Pairs of ``ids`` whose boxes share volume (footprints and height ranges overlapping)."""
    ps = [p for p in placements if p.id in ids]
    out = []
    for i, a in enumerate(ps):
        for b in ps[i + 1:]:
            za = (float(a.pos_m[2]), float(a.pos_m[2] + a.size_m[2]))
            zb = (float(b.pos_m[2]), float(b.pos_m[2] + b.size_m[2]))
            shared_z = min(za[1], zb[1]) - max(za[0], zb[0])
            if shared_z > 1e-4 and a.footprint_m().intersection(b.footprint_m()).area > 1e-6:
                out.append((a.id, b.id))
    return out


def _pile_on_a_table():
    floor = Floor(shapely.geometry.box(0, 0, 5, 5), ("wall",) * 4)
    fl = parse_furniture_list("items: [coffee_table, {class: book, count: 3, on: coffee_table}]")
    t = fl.items[0]
    table = Placement(t.id, t.cls, t.size_m, (2.5, 2.5, 0.0), 0.0, support="floor")
    books, under = [], t.id
    for k, it in enumerate(fl.items[1:]):  # a slightly sheared pile, each book on the one below
        books.append(Placement(it.id, it.cls, it.size_m, (2.3 + 0.01 * k, 2.5, t.size_m[2] + k * it.size_m[2]),
                               0.1 * k, support=under))
        under = it.id
    return fl, floor, [table, *books]


def test_moving_the_bottom_book_takes_it_out_of_the_pile_and_the_others_fall():
    fl, floor, pl = _pile_on_a_table()
    old = _by_id(pl)
    thick = float(old["book-1"].size_m[2])
    res = resolve_drop(fl, pl, floor, "book-1", (2.75, 2.55), 0.4)
    new = _by_id(res.placements)
    assert new["book-1"].pos_m.tolist() == pytest.approx([2.75, 2.55, old["book-1"].pos_m[2]])
    assert new["book-1"].support == "coffee_table"
    for b in ("book-2", "book-3"):  # each fell by the bottom book's thickness, straight down
        assert new[b].pos_m[2] == pytest.approx(old[b].pos_m[2] - thick)
        assert new[b].pos_m[:2].tolist() == pytest.approx(old[b].pos_m[:2].tolist())
    assert new["book-2"].support == "coffee_table" and new["book-3"].support == "book-2"
    assert _overlaps_3d(res.placements, {"book-1", "book-2", "book-3"}) == []
    assert sorted(res.moved) == ["book-1", "book-2", "book-3"] and new["coffee_table"] == old["coffee_table"]
    report, problems = recheck_scene(res.placements, floor, furniture=fl)
    assert problems == [] and report["collisions"] == 0


def test_a_book_dropped_on_another_book_rests_on_it():
    fl, floor, pl = _pile_on_a_table()
    pl = resolve_drop(fl, pl, floor, "book-1", (2.75, 2.55), 0.0).placements  # book-1 alone, book-2 and 3 a pile
    res = resolve_drop(fl, pl, floor, "book-3", (2.77, 2.53), 0.1)  # onto book-1
    new = _by_id(res.placements)
    assert new["book-3"].support == "book-1"
    assert new["book-3"].pos_m[2] == pytest.approx(new["book-1"].pos_m[2] + new["book-1"].size_m[2])
    assert _overlaps_3d(res.placements, {"book-1", "book-2", "book-3"}) == []
    # off the table it is still refused, nothing changed
    with pytest.raises(EditRefused, match="`book-2` cannot go there: .*overhangs `coffee_table`"):
        resolve_drop(fl, pl, floor, "book-2", (4.5, 2.5), 0.0)


def test_in_the_session_the_pile_re_settles_undo_restores_and_the_saved_scene_rechecks(run_dir, tmp_path):
    import shutil

    shutil.copytree(run_dir.parents[1], tmp_path / "base")  # the run with its photo and list, saved apart
    work = tmp_path / "base" / run_dir.relative_to(run_dir.parents[1])
    s = EditSession(work)
    books = ("book-1", "book-2", "book-3")
    b1 = _by_id(s.placements)["book-1"]
    s.drop("book-2", b1.pos_m[:2], b1.yaw_rad)  # a pile of three, made in the editor
    s.drop("book-3", b1.pos_m[:2], b1.yaw_rad)
    piled = _by_id(s.placements)
    thick = float(b1.size_m[2])
    assert piled["book-2"].support == "book-1" and piled["book-3"].support == "book-2"
    assert piled["book-3"].pos_m[2] == pytest.approx(b1.pos_m[2] + 2 * thick)
    table = piled["coffee_table"]
    spots = [(dx, dy) for dx in (-0.4, 0.4, -0.25, 0.25) for dy in (-0.18, 0.18, 0.0)]
    for dx, dy in spots:  # a free spot of the table's top, away from the pile
        c, sn = math.cos(table.yaw_rad), math.sin(table.yaw_rad)
        xy = (float(table.pos_m[0] + c * dx - sn * dy), float(table.pos_m[1] + sn * dx + c * dy))
        try:
            moved = s.drop("book-1", xy, b1.yaw_rad)
            break
        except EditRefused:
            continue
    else:
        pytest.fail("no free spot on the coffee table for book-1")
    now = _by_id(s.placements)
    assert set(moved) == set(books)
    for b in ("book-2", "book-3"):
        assert now[b].pos_m[2] == pytest.approx(piled[b].pos_m[2] - thick)
    assert _overlaps_3d(list(s.placements), set(books)) == []
    assert s.undo() and _by_id(s.placements) == piled
    assert s.redo() and _by_id(s.placements) == now
    out = s.save()
    assert out["problems"] == []
    scene = read_scene(work / "scene.json")
    saved = _by_id(scene.placements)
    for b in books:
        assert saved[b].pos_m.tolist() == pytest.approx(now[b].pos_m.tolist()) and saved[b].support == now[b].support
    report, problems = recheck_scene(list(scene.placements), scene.floor, furniture=find_furniture_list(
        work / "scene.json", scene))
    assert problems == [] and report["collisions"] == 0


def test_caps_refusals_leave_the_scene_unchanged():
    fl, floor, pl = _pile_on_a_table()
    pl = resolve_drop(fl, pl, floor, "book-1", (2.75, 2.55), 0.0).placements  # book-1 alone, book-2 and 3 a pile
    b1 = _by_id(pl)["book-1"]
    # half on book-1, its centre off it: CAPS finds no stable rest there
    with pytest.raises(EditRefused, match="`book-3` cannot go there: .*no stable resting position"):
        resolve_drop(fl, pl, floor, "book-3", (float(b1.pos_m[0]) + 0.12, float(b1.pos_m[1])), 0.0)
    # a book left (by hand) hanging off the one below: CAPS cannot take it up, so it is not moved
    b2 = _by_id(pl)["book-2"]
    hanging = [replace(p, pos_m=(float(b2.pos_m[0]) + 0.12, *p.pos_m[1:])) if p.id == "book-3" else p for p in pl]
    with pytest.raises(EditRefused, match="`book-3` cannot be moved: CAPS cannot take up its pile .*`book-3`"):
        resolve_drop(fl, hanging, floor, "book-3", (2.3, 2.35), 0.0)
    # and the room it takes is kept free of the others: collisions stay on
    h3 = _by_id(hanging)["book-3"]
    with pytest.raises(EditRefused, match="`book-1` cannot go there: .*is not safe there"):
        resolve_drop(fl, hanging, floor, "book-1", (float(h3.pos_m[0]), float(h3.pos_m[1])), 0.0)
