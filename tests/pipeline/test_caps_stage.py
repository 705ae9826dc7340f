"""The CAPS stage in the pipeline: small objects from the furniture list onto the placed furniture."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import shapely

from pipeline.caps_stage import caps_requests, caps_semantics, place_small_objects, split_furniture, support_objects
from pipeline.errors import FurnitureListError
from pipeline.furniture import parse_furniture_list
from pipeline.run import RunOptions, layout_stage, run_photo
from pipeline.scene import Floor, Placement
from synth.caps import CapsError, RequestError, UnknownScenarioError

ROOT = Path(__file__).resolve().parents[2]

BOOKS_AND_PLATES = """\
items:
  - sofa
  - {class: bookshelf, id: shelf}
  - {class: dining_table, id: table}
  - {class: book, count: 30, on: shelf}
  - {class: plate, count: 8, on: table}
constraints:
  - {type: against_wall, subject: shelf}
"""


def _floor(w=6.0, d=5.0):
    return Floor(shapely.box(-1.0, -1.0, w - 1.0, d - 1.0), ("wall",) * 4, "test")


def _place(fl, placements, **kw):
    return place_small_objects(fl, placements, _floor(), **kw)


# --- the list -----------------------------------------------------------------------


def test_on_key_resolves_ids_classes_and_floor():
    fl = parse_furniture_list(
        "items:\n  - {class: side_table, count: 2}\n  - bookshelf\n"
        "  - {class: book, count: 2, on: side_table}\n  - {class: cup, on: [bookshelf, side_table-1]}\n"
        "  - {class: vase, on: floor}\n  - {class: plant, on: Floor}\n  - {class: laptop}\n"
    )
    on = {it.id: it.on for it in fl.items}
    assert on["book-1"] == ("side_table-1", "side_table-2") and on["cup"] == ("side_table-1", "bookshelf")
    assert on["vase"] == ("floor",) and on["plant"] == ("floor",) and on["laptop"] is None
    caps = {it.id for it in fl.items if it.on_surface}
    assert caps == {"book-1", "book-2", "cup", "vase", "laptop"}  # the floor plant goes to the floor solver
    floor_list, items = split_furniture(fl)
    assert [it.id for it in items] == ["book-1", "book-2", "cup", "vase", "laptop"]
    assert floor_list.ids == ("side_table-1", "side_table-2", "bookshelf", "plant")


@pytest.mark.parametrize(
    "text, match",
    [
        ("items:\n  - bookshelf\n  - {class: book, on: shelve}\n", r"line 3, items\[1\]\.on: `shelve` names no item"),
        ("items:\n  - {class: table_lamp, count: 2, on: table_lamp}\n", r"items\[0\]\.on: names the entry's own item"),
        ("items:\n  - desk\n  - {class: book, on: desk}\n  - {class: cup, on: book}\n",
         r"line 4, items\[2\]\.on: names book, which is itself placed on a surface \(book\)"),
        ("items:\n  - desk\n  - {class: cup, on: desk, at: [1, 1]}\n", r"items\[1\]\.at: `at` pins an item on the floor"),
        ("items: [desk]\nsemantics:\n  shapes: {}\n", r"line 3, semantics\.shapes: unknown key `shapes`"),
        ("items: [desk]\nsemantics:\n  classes:\n    teapot: {is_a: small_object}\n    jug: {colour: red}\n",
         r"line 5, semantics\.classes\.jug: class `jug`: unknown field\(s\) \['colour'\]"),
        ("items: [desk]\nsemantics:\n  classes: [teapot]\n", r"line 3, semantics\.classes: must be a mapping"),
        ("items: [desk]\nsemantics:\n  classes:\n    Teapot: {}\n", r"semantics\.classes\.Teapot: class names are lower case"),
        ("items: [desk]\nsemantics:\n  classes:\n    teapot: 3\n", r"semantics\.classes\.teapot: must be a mapping of fields"),
        ("items: [desk]\nsemantics:\n  scenarios:\n    tea: {teapot: {desk: 1}}\n",
         r"line 4, semantics\.scenarios\.tea: scenario `tea`: unknown class `teapot`"),
    ],
)
def test_on_and_semantics_mistakes_name_file_line_and_field(text, match):
    with pytest.raises(FurnitureListError, match=match):
        parse_furniture_list(text, source="list.yaml")


def test_semantics_section_adds_small_classes_and_overrides():
    fl = parse_furniture_list(
        "items:\n  - coffee_table\n  - {class: teapot, on: coffee_table}\n  - {class: piano_stool, size: [0.5, 0.35, 0.5]}\n"
        "semantics:\n  classes:\n    teapot: {is_a: small_object, size_m: [0.2, 0.15, 0.18], parents: {table: 1}}\n"
        "    piano_stool: {is_a: furniture, size_m: [0.5, 0.35, 0.5]}\n"
        "  scenarios:\n    tea time: {teapot: {coffee_table: 1}}\n"
    )
    (tea,) = [it for it in fl.items if it.cls == "teapot"]
    assert tea.small and tea.size_m == (0.2, 0.15, 0.18) and not tea.custom
    assert fl.semantics["scenarios"]["tea time"] == {"teapot": {"coffee_table": 1}}
    db = caps_semantics(fl)
    assert db.may_rest_directly("teapot", "coffee_table") and "tea_time" in db.scenarios
    with pytest.raises(FurnitureListError, match=r"unknown class `piano_stool`"):
        # a furniture class from `semantics:` is not small: it still needs its size in `items`
        parse_furniture_list("items: [piano_stool]\nsemantics:\n  classes:\n"
                             "    piano_stool: {is_a: furniture, size_m: [0.5, 0.35, 0.5]}\n")


def test_unknown_classes_join_the_database():
    fl = parse_furniture_list(
        "items:\n  - bench\n  - {class: console_table}\n  - {class: plinth, size: [0.4, 0.4, 1.0]}\n"
        "  - {class: bust, size: [0.2, 0.2, 0.35], on: plinth}\n"
    )
    db = caps_semantics(fl)
    assert db.is_a("console_table", "surface") and db.is_a("bench", "furniture") and not db.is_a("bench", "surface")
    assert db.may_rest_directly("bust", "plinth") and db.info("bust").size_m == (0.2, 0.2, 0.35)


@pytest.mark.parametrize("name", ["bookshelf-room", "dinner-scenarios"])
def test_examples_load_with_their_small_objects(name):
    from pipeline.furniture import load_furniture_list

    fl = load_furniture_list(ROOT / "examples" / f"{name}.yaml")
    floor_list, items = split_furniture(fl)
    assert len(items) >= 10 and len(floor_list.items) >= 4
    db = caps_semantics(fl)
    assert all(it.cls in db.class_names for it in fl.items)


# --- requests and placement ----------------------------------------------------------


def _placed(fl, poses):
    by = {it.id: it for it in fl.items}
    return [Placement(i, by[i].cls, by[i].size_m, (x, y, 0.0), yaw, by[i].color_rgb, None, "floor")
            for i, (x, y, yaw) in poses.items()]


def test_requests_carry_ids_on_and_proximity():
    fl = parse_furniture_list(
        "items:\n  - desk\n  - {class: laptop, on: desk}\n  - {class: mug, count: 2, on: desk, near: laptop}\n"
        "  - {class: cup, on: desk, away: laptop}\n  - {class: vase, on: desk, face: laptop}\n"
    )
    _, items = split_furniture(fl)
    reqs, skipped, ignored = caps_requests(items, fl.constraints, {"desk"})
    assert [(r.cls, r.count, r.ids, r.on) for r in reqs] == [
        ("laptop", 1, ("laptop",), ("desk",)), ("mug", 2, ("mug-1", "mug-2"), ("desk",)),
        ("cup", 1, ("cup",), ("desk",)), ("vase", 1, ("vase",), ("desk",))]
    assert reqs[1].near[0].anchor == "laptop" and reqs[1].near[0].distance_m == 1.0
    assert reqs[2].away[0].anchor == "laptop" and reqs[2].away[0].distance_m == 1.5
    assert not skipped and len(ignored) == 1 and ignored[0].startswith("face at <string>, line 6")
    reqs, skipped, _ = caps_requests(items, fl.constraints, set())
    assert reqs == [] and skipped["laptop"] == "what it goes on (desk) was not placed"


def test_books_and_plates_rest_on_what_their_support_names():
    fl = parse_furniture_list(BOOKS_AND_PLATES)
    floor = _placed(fl, {"sofa": (0.0, 0.0, 0.0), "shelf": (3.0, 3.5, math.pi), "table": (3.0, 1.0, 0.3)})
    small, rep = _place(fl, floor, seed=3)
    assert rep["placed"] == 38 and not rep["unplaced"] and rep["surfaces"] >= 8
    by = {p.id: p for p in [*floor, *small]}
    shelf_fp = by["shelf"].footprint_m().buffer(1e-9)
    for p in small:
        sup = by[p.support]
        assert p.pos_m[2] > 0
        if p.cls == "book":
            assert shelf_fp.contains(p.footprint_m().centroid) and rep["on"][p.id].startswith("shelf/")
        if p.support in ("shelf", "table"):  # on a board or the table top
            assert sup.cls in ("bookshelf", "dining_table")
        else:  # on the object below it: its base is that object's top
            assert sup.cls == p.cls and p.pos_m[2] == pytest.approx(sup.pos_m[2] + sup.size_m[2])
    plates = [p for p in small if p.cls == "plate"]
    assert all(p.pos_m[2] >= 0.75 - 1e-9 for p in plates)


def test_books_on_the_shelf_stand_turned_and_render_spines_out():
    from pipeline.render import objects_from_placements

    fl = parse_furniture_list(BOOKS_AND_PLATES)
    floor = _placed(fl, {"sofa": (0.0, 0.0, 0.0), "shelf": (3.0, 3.5, math.pi), "table": (3.0, 1.0, 0.3)})
    small, _ = _place(fl, floor, seed=3)
    books = [p for p in small if p.cls == "book"]
    assert len(books) == 30
    for p in books:  # 30 books fit the rows: every one stands, its spine (-x) to the shelf's front, its head up
        assert (p.mesh_front, p.mesh_up) == ("-x", "+y") and p.support == "shelf"
        assert p.size_m.tolist() == pytest.approx([0.035, 0.15, 0.22]) and p.yaw_rad == pytest.approx(math.pi)
    plates = {p.id: p for p in small if p.cls == "plate"}
    assert all(p.mesh_front is None and p.mesh_up is None for p in plates.values())
    for p in plates.values():
        if p.support in plates:
            assert p.pos_m[:2] == pytest.approx(plates[p.support].pos_m[:2])
    (obj,) = objects_from_placements(books[:1])
    local = np.asarray(obj.mesh.vertices)
    assert np.ptp(local, axis=0) == pytest.approx([0.035, 0.15, 0.22], abs=1e-6)  # drawn standing, as placed


def test_on_floor_keeps_off_furniture_and_forbidden_zones():
    fl = parse_furniture_list("items:\n  - {class: dining_table, id: table}\n  - {class: small_plant, count: 12, on: floor}\n"
                              "  - {class: vase, count: 3, on: [table, floor]}\n"
                              "semantics:\n  classes:\n    vase: {parents: {floor: 1, table: 1}}\n")
    assert fl.item("vase-1").on == ("table", "floor") and fl.item("small_plant-1").on == ("floor",)
    floor = _placed(fl, {"table": (1.0, 1.0, 0.4)})
    zone = shapely.box(2.0, -1.0, 5.0, 4.0)
    small, rep = place_small_objects(fl, floor, _floor(), seed=5, keep_clear=(zone,))
    assert rep["placed"] == 15
    table_fp = floor[0].footprint_m()
    for p in small:
        if p.cls == "small_plant" or p.support == "floor":
            assert p.support == "floor" and p.pos_m[2] == 0.0
            fp = shapely.Point(p.pos_m[:2]).buffer(p.size_m[0] / 2 - 1e-6)  # both classes are round
            assert fp.intersection(table_fp).area < 1e-9 and fp.intersection(zone).area < 1e-9
            assert _floor().polygon.buffer(1e-9).contains(fp)
        else:
            assert p.support == "table" and p.pos_m[2] == pytest.approx(0.75)


def test_shelf_heights_match_the_drawn_bookshelf():
    from pipeline.meshes import bookshelf_shelf_tops_m, furniture_mesh

    fl = parse_furniture_list("items: [bookshelf]\n")
    (so,) = support_objects(_placed(fl, {"bookshelf": (1.0, 2.0, 0.5)}), caps_semantics(fl))
    from synth.caps import surfaces_of

    db = caps_semantics(fl)
    z = sorted(s.z_m for s in surfaces_of(so, db.info("bookshelf").surfaces))
    assert np.allclose(z, bookshelf_shelf_tops_m(so.size_m[2]))  # where the mesh draws its boards' tops
    mesh = furniture_mesh("bookshelf", so.size_m)
    assert mesh.bounds[1][2] == pytest.approx(z[-1])  # the top surface is the mesh's top


def test_scenario_sends_plates_to_the_counter():
    fl = parse_furniture_list(
        "items:\n  - {class: dining_table, size: [2.0, 1.0, 0.75]}\n  - {class: counter, size: [2.4, 0.6, 0.9]}\n"
        "  - {class: plate, count: 16}\n"
    )
    floor = _placed(fl, {"dining_table": (1.0, 1.0, 0.0), "counter": (1.0, 3.0, 0.0)})
    share = {}
    for scen in ("before supper", "after supper"):
        on_counter = total = 0
        for seed in range(3):
            small, rep = _place(fl, floor, scenario=scen, seed=seed)
            on_counter += sum(rep["on"][p.id] == "counter/top" for p in small)
            total += len(small)
        share[scen] = on_counter / total
    assert share["before supper"] < 0.45 < share["after supper"]


def test_caps_errors_reach_the_user():
    from pipeline.errors import USER_ERRORS

    assert issubclass(CapsError, USER_ERRORS) or CapsError in USER_ERRORS
    fl = parse_furniture_list("items:\n  - bookshelf\n  - {class: cushion, on: bookshelf}\n")
    floor = _placed(fl, {"bookshelf": (1.0, 1.0, 0.0)})
    with pytest.raises(RequestError, match=r"class `cushion` may not rest on `bookshelf`.*Add `bookshelf`"):
        _place(fl, floor)
    with pytest.raises(UnknownScenarioError, match=r"unknown scenario `tea party`.*after_supper"):
        _place(fl, floor, scenario="tea party")


def test_layout_stage_runs_both_solvers():
    from pipeline.scene import Camera

    fl = parse_furniture_list(BOOKS_AND_PLATES)
    cam_from_floor = np.eye(4)
    cam_from_floor[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]  # looking along +y from above the origin
    cam_from_floor[:3, 3] = [0.0, 1.6, 3.0]
    cam = Camera(np.array([[800.0, 0, 640], [0, 800, 480], [0, 0, 1]]), np.zeros(5), (1280, 960), cam_from_floor, "test")
    placements, report = layout_stage(fl, _floor(), cam, RunOptions(seed=2, camera_clearance_m=0.0))
    floor_ids = [p.id for p in placements if p.support == "floor"]
    assert set(floor_ids) | set(report["unplaced"]) >= {"sofa", "shelf", "table"}
    assert report["caps"]["placed"] == len([p for p in placements if p.support != "floor"])
    assert report["caps"]["placed"] + len([u for u in report["unplaced"] if u.startswith(("book", "plate"))]) == 38


def test_cli_scenario_option():
    import cli

    args = cli._build_main_parser().parse_args(["room.jpg", "-f", "l.yaml", "--scenario", "after supper"])
    assert cli._options(args).scenario == "after supper" and RunOptions().scenario is None


# --- through the whole pipeline ---------------------------------------------------------


@pytest.fixture(scope="module")
def books_run(tmp_path_factory):
    from pipeline.imageio import write_image_atomic
    from models.synthroom import random_camera, random_room_spec, render_room

    rng = np.random.default_rng(21)
    spec = random_room_spec(rng, board=(9, 6, 0.04), shape="rect", size_m=(4.5, 6.5))
    cam = random_camera(rng, (1280, 960), room=spec, hfov_deg=(70, 70), pitch_down_deg=(25, 25), height_m=(1.6, 1.6),
                        board_distance_m=(2.4, 2.4))
    shot = render_room(spec, cam)
    d = tmp_path_factory.mktemp("caps")
    photo = write_image_atomic(d / "room.png", shot.image)
    lst = d / "books.yaml"
    lst.write_text(BOOKS_AND_PLATES)
    res = run_photo(photo, lst, out_dir=d / "out", options=RunOptions(board="9x6", square="0.04", seed=1))
    return res, shot, d / "out"


def test_scene_json_holds_the_books_on_the_shelf(books_run):
    res, _, out = books_run
    scene = json.loads((out / "scene.json").read_text())
    objs = scene["placements"]
    by = {o["id"]: o for o in objs}
    books = [o for o in objs if o["class"] == "book"]
    assert len(books) == 30 and "caps" in scene["report"] and scene["config"]["scenario"] is None
    for b in books:
        assert b["pos_m"][2] > 0
        root, hops = b, 0
        while root["support"] != "shelf":  # a pile of books ends on the shelf
            root = by[root["support"]]
            assert root["class"] == "book" and hops < 30
            hops += 1
    assert any(b["support"] == "shelf" for b in books)
    plates = [o for o in objs if o["class"] == "plate"]
    assert len(plates) == 8 and all(p["pos_m"][2] >= 0.75 - 1e-6 for p in plates)


def test_books_are_rendered_inside_the_bookshelf(books_run):
    from pipeline.render import objects_from_placements, render_objects
    from pipeline.run import render_stage

    import cv2

    res, shot, out = books_run
    scene = res.scene
    (shelf,) = [p for p in scene.placements if p.id == "shelf"]
    sil = render_objects(scene.camera, objects_from_placements([shelf]), shadows=False).alpha > 0.5
    assert sil.sum() > 2000, "the bookshelf is out of view in this photo"
    mask = cv2.imread(str(out / "mask.png"), cv2.IMREAD_GRAYSCALE) > 127
    without = render_stage(shot.image, scene.camera, [p for p in scene.placements if p.cls != "book"], mask)
    without = without[0] if isinstance(without, tuple) else without  # (composite, report) or composite
    differs = np.abs(res.composite.astype(int) - without.astype(int)).max(axis=2) > 12
    assert differs[sil].mean() > 0.02


def test_stacked_small_objects_stay_with_the_floor_solver():
    """A ``stack`` of books on an ottoman is the floor solver's pile, not CAPS's: the run places all three."""
    from pipeline.scene import Camera

    fl = parse_furniture_list((ROOT / "examples" / "constraints" / "stack.yaml").read_text())
    floor_list, caps = split_furniture(fl)
    assert caps == () and [it.id for it in floor_list.items] == ["base", "book-a", "book-b"]
    assert [c.type for c in floor_list.constraints] == ["stack", "stack"]
    cam_from_floor = np.eye(4)
    cam_from_floor[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
    cam_from_floor[:3, 3] = [0.0, 1.6, 3.0]
    cam = Camera(np.array([[800.0, 0, 640], [0, 800, 480], [0, 0, 1]]), np.zeros(5), (1280, 960), cam_from_floor,
                 "test")
    placements, report = layout_stage(fl, _floor(), cam, RunOptions(seed=0, camera_clearance_m=0.0))
    p = {q.id: q for q in placements}
    assert report["unplaced"] == [] and p["book-a"].support == "base" and p["book-b"].support == "book-a"
    assert math.isclose(p["book-b"].pos_m[2], p["base"].size_m[2] + p["book-a"].size_m[2], abs_tol=1e-3)
    # an explicit `on:` in the pile leaves it to CAPS, as before
    fl = parse_furniture_list("items:\n  - {class: dining_table, id: t}\n  - {class: book, id: a, on: t}\n"
                              "  - {class: book, id: b}\nconstraints:\n  - {type: stack, subject: b, target: a}\n")
    assert {it.id for it in split_furniture(fl)[1]} == {"a", "b"}
