"""The furniture list's constraint types and group forms added for the full solver (issue 5).

Every registered type has an example in ``examples/constraints/``; each
example loads, maps to the solver and is laid out on a 4 x 5 m room with
the constraint met.
"""

import math
from pathlib import Path

import numpy as np
import pytest
import shapely.geometry

from pipeline.errors import FurnitureListError
from pipeline.furniture import CONSTRAINT_TYPES, load_furniture_list, parse_furniture_list
from pipeline.layout import layout_items, solve_furniture_layout
from pipeline.scene import Floor

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "constraints"
ROOM = Floor(shapely.geometry.box(-1, -4, 3, 1), ("wall",) * 4)  # 4 x 5 m, holding the examples' pins for room.jpg


def _solve(name, seed=0):
    fl = load_furniture_list(EXAMPLES / f"{name}.yaml")
    placements, report = solve_furniture_layout(fl, ROOM, seed=seed)
    assert report["collisions"] == 0 and report["out_of_floor"] == 0 and report["unplaced"] == []
    return fl, {p.id: p for p in placements}, report


def _poly(p):
    return p.footprint_m()


def test_every_constraint_type_has_an_example():
    names = {p.stem for p in EXAMPLES.glob("*.yaml")}
    for t in CONSTRAINT_TYPES:
        assert t in names, f"examples/constraints/{t}.yaml is missing"


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.yaml")), ids=lambda p: p.stem)
def test_examples_load_map_and_solve(path):
    fl = load_furniture_list(path)
    kind = path.stem.split("_rigid")[0]
    assert kind in {c.type for c in fl.constraints}
    items, constraints, pins, groups = layout_items(fl)
    assert len(items) == len(fl.items)
    _solve(path.stem)


def test_distance_near_away_are_footprint_gaps():
    _, p, _ = _solve("distance")
    assert 0.35 - 0.01 <= _poly(p["sofa"]).distance(_poly(p["coffee_table"])) <= 0.5 + 0.01
    _, p, _ = _solve("near")
    assert _poly(p["side_table"]).distance(_poly(p["armchair"])) <= 0.2 + 0.01
    _, p, _ = _solve("away")
    assert _poly(p["plant"]).distance(_poly(p["tv_stand"])) >= 1.5 - 0.01


def _wall_gap(pl):
    walls = [shapely.geometry.LineString(w) for w in ROOM.wall_segments_m()]
    return min(w.distance(_poly(pl)) for w in walls)


def test_wall_types():
    _, p, _ = _solve("against_wall")
    assert _wall_gap(p["bookshelf"]) <= 0.05 + 0.005
    _, p, _ = _solve("wall_distance")
    assert 0.2 - 0.01 <= _wall_gap(p["sofa"]) <= 0.4 + 0.01
    _, p, _ = _solve("parallel_to_wall")
    assert abs(math.remainder(p["dining_table"].yaw_rad, math.pi / 2)) < 1e-3


def test_pins_heat_focal_symmetry_lane_balance():
    _, p, _ = _solve("at")
    assert np.allclose(p["desk"].pos_m[:2], (1.0, -2.0)) and math.isclose(p["desk"].yaw_rad, math.pi / 2)
    _, p, _ = _solve("heat_point")
    assert np.linalg.norm((p["chair-1"].pos_m[:2] + p["chair-2"].pos_m[:2]) / 2 - (0.5, -2.0)) < 0.05
    _, p, _ = _solve("focal_point")
    for a in ("armchair-1", "armchair-2"):
        assert abs(np.linalg.norm(p[a].pos_m[:2] - p["tv_stand"].pos_m[:2]) - 1.8) <= 0.2 + 0.02
    _, p, _ = _solve("symmetry")
    tv = p["tv_stand"]
    axis = np.array([-math.sin(tv.yaw_rad), math.cos(tv.yaw_rad)])
    m = (p["armchair-1"].pos_m[:2] + p["armchair-2"].pos_m[:2]) / 2 - tv.pos_m[:2]
    assert abs(m[0] * axis[1] - m[1] * axis[0]) < 0.05
    _, p, _ = _solve("traffic_lane")
    # the lane: 0.8 m wide along (0, 2.5) from the pinned stand, a rectangle; beyond its far end the
    # constraint (eq. 7-8, centre to segment against half width plus the across-lane extent) lets
    # a footprint's corner come nearer the end point than 0.4 m, outside the rectangle
    lane = shapely.geometry.LineString([(1.1, -3.2), (1.1, -0.7)]).buffer(0.4 - 0.02, cap_style="flat")
    for k in (1, 2, 3):
        assert not lane.intersects(_poly(p[f"chair-{k}"]))
    # side: left makes every chair that finds itself in the lane leave it by its left side
    from synth import TrafficLane

    for side, want in (("left", (1, 1, 1)), ("right", (-1, -1, -1)), ("either", ())):
        fl = parse_furniture_list((EXAMPLES / "traffic_lane.yaml").read_text().replace(
            "width: 0.8}", f"width: 0.8, side: {side}}}"))
        _, cons, _, _ = layout_items(fl)
        assert [c.sides for c in cons if isinstance(c, TrafficLane)] == [want]
    _, _, rep = _solve("visual_balance")
    assert rep["residuals"]["visual_balance"]["count"] == 1


def test_stacks_and_groups():
    _, p, _ = _solve("stack")
    assert p["book-a"].support == "base" and p["book-b"].support == "book-a"
    assert math.isclose(p["book-a"].pos_m[2], p["base"].size_m[2], abs_tol=1e-4)
    assert np.allclose(p["book-b"].pos_m[:2], p["base"].pos_m[:2], atol=2e-3)
    _, p, rep = _solve("row_rigid")
    d1 = np.linalg.norm(p["left"].pos_m[:2] - p["single_bed"].pos_m[:2])
    d2 = np.linalg.norm(p["right"].pos_m[:2] - p["single_bed"].pos_m[:2])
    assert math.isclose(d1, d2, abs_tol=1e-4) and rep["residuals"]["group"]["max"] < 1e-4
    for seed in range(3):  # the bed and its nightstands stand against one wall, side by side, 0.05 m apart
        _, p, rep = _solve("row_rigid", seed)
        assert rep["energy"] < 0.01
        for k in ("left", "single_bed", "right"):
            assert _wall_gap(p[k]) <= 0.05 + 0.005
        for k in ("left", "right"):
            assert _poly(p[k]).distance(_poly(p["single_bed"])) == pytest.approx(0.05, abs=2e-3)
    _, p, rep = _solve("around")
    table = p["dining_table"]
    for k in range(1, 5):
        c = p[f"chair-{k}"]
        to_table = table.pos_m[:2] - c.pos_m[:2]
        front = np.array([-math.sin(c.yaw_rad), math.cos(c.yaw_rad)])
        assert front @ to_table / np.linalg.norm(to_table) > 0.999
    for name in ("row", "arc"):
        _, p, rep = _solve(name)
        assert rep["residuals"]["group"]["max"] < 0.05


def test_free_items_turn_parallel_to_walls_but_round_ones_do_not():
    fl = parse_furniture_list("items: [coffee_table, plant, armchair, tv_stand]\n"
                              "constraints: [{type: face, subject: armchair, target: tv_stand}]\n")
    items, *_ = layout_items(fl)
    flags = {it.id: it.parallel_to_wall for it in items}
    assert flags == {"coffee_table": True, "plant": False, "armchair": False, "tv_stand": False}


@pytest.mark.parametrize("entry,match", [
    ("{type: wall_distance, subject: sofa, min: 0.5, max: 0.2}", r"`min` \(0.5 m\) is more than `max`"),
    ("{type: wall_distance, subject: sofa}", r"`wall_distance` needs `max`"),
    ("{type: heat_point, subject: sofa}", r"`heat_point` needs `xy`"),
    ("{type: focal_point, subject: sofa, focus: sofa, distance: 1}", r"`subject` and `focus` both name `sofa`"),
    ("{type: traffic_lane, subject: sofa, origin: [sofa, plant], vector: [0, 1]}", r"takes one item in `origin`"),
    ("{type: traffic_lane, subject: sofa, origin: plant, vector: [0, 1], side: up}",
     r"must be left, right or either, got 'up'"),
    ("{type: stack, subject: plant, target: plant}", r"`subject` and `target` both name `plant`"),
    ("{type: arc, subject: sofa}", r"`arc` needs `radius`"),
    ("{type: around, subject: plant, target: sofa, gap: -1}", r"gap"),
])
def test_new_constraint_errors(entry, match):
    with pytest.raises(FurnitureListError, match=match):
        parse_furniture_list(f"items: [sofa, plant]\nconstraints:\n  - {entry}\n")


def test_pinned_items_keep_their_yaw_and_bad_pins_are_named():
    fl = parse_furniture_list("items: [desk, office_chair]\nconstraints:\n"
                              "  - {type: at, subject: desk, xy: [1.0, -2.0], yaw: 30}\n")
    items, *_ = layout_items(fl)
    assert {it.id: it.parallel_to_wall for it in items}["desk"] is False  # a pin cannot turn to a wall
    _, p, rep = _solve_list(fl)
    assert rep["energy"] < 1e-6 and math.isclose(p["desk"].yaw_rad, math.radians(30))
    # off the floor: left out at once, the pin and the overhang named
    fl = parse_furniture_list("items: [desk, office_chair]\nconstraints:\n"
                              "  - {type: at, subject: desk, xy: [2.9, -3.0]}\n")
    placements, rep = solve_furniture_layout(fl, ROOM, seed=0)
    assert [q.id for q in placements] == ["office_chair"] and rep["unplaced"] == ["desk"]
    why = rep["unplaced_reasons"]["desk"]
    assert "pinned at (2.90, -3.00) m" in why and "off the floor" in why
    # in the zone kept clear in front of the camera
    fl = parse_furniture_list("items: [desk]\nconstraints:\n  - {type: at, subject: desk, xy: [1.0, -3.0]}\n")
    zone = shapely.geometry.Point(1.0, -4.0).buffer(1.2)
    placements, rep = solve_furniture_layout(fl, ROOM, seed=0, keep_clear=(zone,))
    assert placements == [] and "below the camera" in rep["unplaced_reasons"]["desk"]


def _solve_list(fl, seed=0):
    placements, report = solve_furniture_layout(fl, ROOM, seed=seed)
    assert report["collisions"] == 0 and report["out_of_floor"] == 0 and report["unplaced"] == []
    return fl, {p.id: p for p in placements}, report


def test_unmet_constraints_are_named_by_where_they_were_written(tmp_path):
    from pipeline.layout import unmet_constraints

    path = tmp_path / "lists" / "lounge.yaml"
    path.parent.mkdir()
    path.write_text("items: [sofa, armchair, plant]\n"
                    "constraints:\n"
                    "  - {type: near, subject: armchair, target: sofa, max: 0.5}\n"
                    "  - {type: away, subject: plant, target: sofa, min: 9}\n")  # more than a 4 x 5 m room holds
    fl = load_furniture_list(path)
    _, report = solve_furniture_layout(fl, ROOM, seed=0)
    near, away = report["constraints"]
    assert near["label"] == "lounge.yaml, line 3, constraints[0]" and near["met"] is True
    assert away["label"] == "lounge.yaml, line 4, constraints[1]" and away["met"] is False
    (line,) = unmet_constraints(report)
    assert line.startswith("lounge.yaml, line 4, constraints[1] (plant, sofa): off by ") and line.endswith(" m")
    assert float(line.split("off by ")[1].split()[0]) == pytest.approx(away["max_m"], abs=0.01)


def test_placed_yaws_are_wrapped_to_a_half_turn_either_way():
    for name in ("row_rigid", "around", "arc"):
        for seed in range(3):
            _, p, _ = _solve(name, seed)
            assert all(-math.pi <= q.yaw_rad <= math.pi for q in p.values())


def test_weights_and_face_tolerance_reach_the_solver():
    from synth import Distance, Facing, FocalPoint

    fl = parse_furniture_list(
        "items: [sofa, tv_stand, armchair, plant]\nconstraints:\n"
        "  - {type: face, subject: sofa, target: tv_stand, tolerance: 30, weight: 5}\n"
        "  - {type: near, subject: plant, target: sofa, weight: 0.5}\n"
        "  - {type: focal_point, subject: armchair, focus: tv_stand, distance: 2, weight: 3}\n")
    _, cons, _, _ = layout_items(fl)
    face = next(c for c in cons if isinstance(c, Facing))
    assert face.weight == 5.0 and face.tolerance_rad == pytest.approx(math.radians(30))
    assert next(c for c in cons if isinstance(c, Distance)).weight == 0.5
    assert next(c for c in cons if isinstance(c, FocalPoint)).weight == 3.0
    # the default tolerance of a face is the documented 15 degrees
    _, cons, _, _ = layout_items(parse_furniture_list(
        "items: [sofa, tv_stand]\nconstraints: [{type: face, subject: sofa, target: tv_stand}]\n"))
    assert cons[0].tolerance_rad == pytest.approx(math.radians(15)) and cons[0].weight == 1.0


@pytest.mark.parametrize("entry", [
    "{type: stack, subject: book, target: ottoman, weight: 2}",
    "{type: against_wall, subject: ottoman, weight: 2}",
    "{type: row, subject: [book, ottoman], weight: 2}",
])
def test_rules_take_no_weight(entry):
    with pytest.raises(FurnitureListError, match=r"constraints\[0\]\.weight: unknown key `weight`"):
        parse_furniture_list(f"items: [ottoman, book]\nconstraints:\n  - {entry}\n")


def test_an_office_chair_can_be_tucked_at_its_desk():
    """The desk keeps no free floor of its own and the chair wants its free floor behind it (room to roll back),
    so a chair asked to be within 0.15 m of the desk, facing it, gets there (it was held 0.3 m off)."""
    fl = parse_furniture_list("items: [desk, office_chair]\nconstraints:\n"
                              "  - {type: near, subject: office_chair, target: desk, max: 0.15}\n"
                              "  - {type: face, subject: office_chair, target: desk}\n")
    for seed in range(3):
        _, p, rep = _solve_list(fl, seed)
        assert _poly(p["office_chair"]).distance(_poly(p["desk"])) <= 0.15 + 0.005
        assert all(e["met"] for e in rep["constraints"])
