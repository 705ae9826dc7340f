"""Tests of pipeline/layout.py: a furniture list's constraints become the floor solver's requests.

One list per registered constraint type gives the synth request (or group,
or item flag) it stands for; a type the layout cannot convert is refused by
name; and a type registered at run time together with its conversion is laid
out on a floor with no change to pipeline/layout.py.
"""

from __future__ import annotations

import math

import pytest
import shapely.geometry
from synth import (
    ArcGroup, Distance, Facing, FocalPoint, HeatPoint, RigidGroup, SegmentGroup, Stack, Symmetry, TrafficLane,
    VisualBalance,
)

from pipeline.furniture import (
    CONSTRAINT_TYPES,
    ConstraintSpec,
    ConstraintType,
    FurnitureList,
    ParamField,
    RefField,
    SolverPlan,
    UnsupportedConstraintType,
    describe_constraint_types,
    parse_furniture_list,
    register_constraint_type,
)
from pipeline.furniture.bridge import FROM_REQUESTS
from pipeline.layout import layout_items, solve_furniture_layout
from pipeline.scene import Floor

ROOM = Floor(shapely.geometry.box(0.0, 0.0, 4.0, 5.0), ("wall",) * 4)  # 4 x 5 m, four walls
LABEL = "t.yaml, line 3, constraints[0]"
STOOLS = "{class: stool_x, size: [0.4, 0.35, 0.45], count: 3}"  # a custom class, ids stool_x-1 .. stool_x-3
STOOL_IDS = ("stool_x-1", "stool_x-2", "stool_x-3")


def _layout(items: str, constraint: str, **kw):
    fl = parse_furniture_list(f"items: {items}\nconstraints:\n  - {constraint}\n", source="t.yaml")
    items_out, constraints, pins, groups = layout_items(fl, **kw)
    return {it.id: it for it in items_out}, constraints, pins, groups


# type -> (items, the constraint, requests it gives, groups it gives, LayoutItem fields it sets)
CASES = {
    "distance": ("[sofa, coffee_table]", "{type: distance, a: sofa, b: coffee_table, min: 0.4, max: 0.6, weight: 2}",
                 [Distance("sofa", "coffee_table", 0.4, 0.6, between="footprints", weight=2.0)], [], {}),
    "near": ("[sofa, armchair]", "{type: near, subject: armchair, target: sofa}",
             [Distance("armchair", "sofa", 0.0, 1.0, between="footprints")], [], {}),
    "away": ("[sofa, plant]", "{type: away, subject: plant, target: sofa, min: 200 cm}",
             [Distance("plant", "sofa", 2.0, math.inf, between="footprints")], [], {}),
    "face": ("[sofa, tv_stand]", "{type: face, subject: sofa, target: tv_stand, tolerance: 10, weight: 3}",
             [Facing("sofa", "tv_stand", weight=3.0, tolerance_rad=math.radians(10))], [],
             {"sofa": {"parallel_to_wall": False}}),
    "against_wall": ("[armchair]", "{type: against_wall, subject: armchair, gap: 0.1}", [], [],
                     {"armchair": {"against_wall": True, "wall_gap_m": (0.0, 0.1), "parallel_to_wall": False}}),
    "at": ("[desk]", "{type: at, subject: desk, xy: [1.0, 2.0], yaw: 90}", [], [],
           {"desk": {"pinned": (1.0, 2.0, math.radians(90)), "parallel_to_wall": False}}),
    "heat_point": ("[{class: chair, count: 2}]", "{type: heat_point, subject: chair, xy: [1, 2]}",
                   [HeatPoint(("chair-1", "chair-2"), (1.0, 2.0))], [], {}),
    "focal_point": ("[tv_stand, {class: armchair, count: 2}]",
                    "{type: focal_point, subject: armchair, focus: tv_stand, distance: 1.8, tolerance: 0.2}",
                    [FocalPoint("tv_stand", ("armchair-1", "armchair-2"), 1.8, 0.2)], [],
                    {"armchair-1": {"parallel_to_wall": False}}),
    "traffic_lane": ("[tv_stand, chair]",
                     "{type: traffic_lane, subject: chair, origin: tv_stand, vector: [0, 2.5], width: 0.8, side: left}",
                     [TrafficLane(("chair",), "tv_stand", (0.0, 2.5), 0.4, sides=(1,))], [], {}),
    "symmetry": ("[tv_stand, {class: armchair, count: 2}]", "{type: symmetry, subject: armchair, focus: tv_stand}",
                 [Symmetry(("armchair-1", "armchair-2"), "tv_stand")], [], {}),
    "visual_balance": ("[sofa]", "{type: visual_balance, weight: 0.5}", [VisualBalance(weight=0.5)], [], {}),
    "parallel_to_wall": ("[plant]", "{type: parallel_to_wall, subject: plant}", [], [],
                         {"plant": {"parallel_to_wall": True}}),
    "wall_distance": ("[sofa]", "{type: wall_distance, subject: sofa, min: 0.2, max: 0.4}", [], [],
                      {"sofa": {"against_wall": True, "wall_gap_m": (0.2, 0.4)}}),
    "stack": ("[{class: crate, size: [0.5, 0.5, 0.5]}, {class: box, size: [0.3, 0.3, 0.3]}]",
              "{type: stack, subject: box, target: crate}", [Stack("box", "crate")], [],
              {"box": {"parallel_to_wall": False}, "crate": {"parallel_to_wall": False}}),
    # three stools 0.4 m wide with 0.1 m gaps: a pitch of 0.5 m, 1.5 m in all
    "row": (f"[{STOOLS}]", "{type: row, subject: stool_x, gap: 0.1}", [],
            [SegmentGroup("row-1", STOOL_IDS, 1.5, spacing_m=0.5)], {"stool_x-1": {"parallel_to_wall": False}}),
    "arc": (f"[{STOOLS}]", "{type: arc, subject: stool_x, radius: 2, gap: 0.1}", [],
            [ArcGroup("arc-1", STOOL_IDS, 2.0, 0.75, spacing_m=0.5)], {"stool_x-2": {"parallel_to_wall": False}}),
}


def test_every_built_in_type_has_a_case():
    # a type a synth request declares (LIST_SCHEMA) is converted generically: tests/pipeline/test_furniture_bridge.py
    built_in = {name for name in CONSTRAINT_TYPES if name not in FROM_REQUESTS}
    assert set(CASES) | {"around"} == built_in, "add a case for each new constraint type"


@pytest.mark.parametrize("name", sorted(CASES))
def test_each_type_gives_its_solver_request(name):
    items_yaml, constraint, want, want_groups, flags = CASES[name]
    items, constraints, pins, groups = _layout(items_yaml, constraint)
    assert constraints == want and groups == want_groups
    assert all(c.label == LABEL for c in constraints)
    for iid, fields in flags.items():
        for key, value in fields.items():
            want_value = pytest.approx(value) if isinstance(value, tuple) else value
            assert getattr(items[iid], key) == want_value, f"{iid}.{key}"
    assert pins == ({"desk"} if name == "at" else set())


def test_a_rigid_row_stands_side_by_side_with_backs_aligned():
    _, _, _, groups = _layout(f"[{STOOLS}]", "{type: row, subject: stool_x, gap: 0.1, rigid: true}")
    (g,) = groups
    assert isinstance(g, RigidGroup) and g.id == "row-1" and g.members == STOOL_IDS
    for got, exp in zip(g.offsets, ((-0.5, 0.0, 0.0), (0.0, 0.0, 0.0), (0.5, 0.0, 0.0)), strict=True):
        assert got == pytest.approx(exp, abs=1e-12)


def test_around_puts_the_chairs_on_the_tables_sides_facing_it():
    _, _, _, groups = _layout("[dining_table, {class: chair, count: 4}]",
                              "{type: around, subject: chair, target: dining_table, gap: 0.1}")
    (g,) = groups
    assert isinstance(g, RigidGroup) and g.id == "around-1"
    assert g.members == ("dining_table", "chair-1", "chair-2", "chair-3", "chair-4")
    w, d, seat = 0.8, 0.45, 0.1 + 0.26  # half the table's width and depth; gap plus half a chair's depth
    want = [(0.0, 0.0, 0.0), (0.0, -(d + seat), 0.0), (w + seat, 0.0, math.pi / 2), (0.0, d + seat, math.pi),
            (-(w + seat), 0.0, -math.pi / 2)]
    for got, exp in zip(g.offsets, want, strict=True):
        assert got == pytest.approx(exp, abs=1e-9)


def test_group_ids_carry_the_constraints_place_and_excluded_items_are_dropped():
    fl = parse_furniture_list(f"items: [sofa, armchair, {STOOLS}]\nconstraints:\n  - {{type: visual_balance}}\n"
                              "  - {type: row, subject: stool_x}\n  - {type: near, subject: armchair, target: sofa}\n")
    items, constraints, _, groups = layout_items(fl, exclude={"sofa", "stool_x-2"})
    assert [it.id for it in items] == ["armchair", "stool_x-1", "stool_x-3"]
    assert [g.id for g in groups] == ["row-2"] and groups[0].members == ("stool_x-1", "stool_x-3")
    assert constraints == [VisualBalance()]  # the near names the excluded sofa


def test_an_unknown_type_is_refused_by_name():
    spec = ConstraintSpec("levitate", {"subject": ("sofa",)}, {"weight": 1.0}, where="t.yaml, line 3, constraints[0]")
    fl = parse_furniture_list("items: [sofa]")
    fl = FurnitureList(fl.items, (spec,), fl.source)
    with pytest.raises(UnsupportedConstraintType,
                       match=r"t\.yaml, line 3, constraints\[0\]: constraint type `levitate` is not registered"):
        layout_items(fl)


@pytest.fixture
def scratch():
    names = []
    yield names
    for name in names:
        CONSTRAINT_TYPES.pop(name, None)


def test_a_type_without_a_conversion_parses_but_is_not_laid_out(scratch):
    scratch.append(register_constraint_type(ConstraintType("hover_test", refs=(RefField("subject"),))).name)
    fl = parse_furniture_list("items: [sofa]\nconstraints:\n  - {type: hover_test, subject: sofa}\n", source="t.yaml")
    with pytest.raises(UnsupportedConstraintType, match=r"`hover_test` was registered without a `to_solver`"):
        layout_items(fl)


def _beside_to_solver(c: ConstraintSpec, plan: SolverPlan) -> None:
    """``beside``: footprints of ``subject`` and ``target`` at most ``max`` metres apart (a synth Distance)."""
    for a in plan.keep(c.refs["subject"]):
        for b in plan.keep(c.refs["target"]):
            if a != b:
                plan.constraints.append(Distance(a, b, 0.0, c.params["max_m"], between="footprints",
                                                 weight=c.params["weight"], label=plan.label(c)))


def test_a_type_registered_at_run_time_is_laid_out(scratch):
    scratch.append(register_constraint_type(ConstraintType(
        "beside",
        refs=(RefField("subject"), RefField("target")),
        params=(ParamField("max", "length", default=0.3, doc="largest gap, metres (default 0.3)"),),
        distinct=(("subject", "target"),),
        doc="`subject` right beside `target`",
        to_solver=_beside_to_solver,
    )).name)
    assert "- `beside`: `subject` right beside `target`." in describe_constraint_types()
    fl = parse_furniture_list("items: [sofa, side_table, bookshelf]\nconstraints:\n"
                              "  - {type: beside, subject: side_table, target: sofa}\n", source="t.yaml")
    _, constraints, _, _ = layout_items(fl)
    assert constraints == [Distance("side_table", "sofa", 0.0, 0.3, between="footprints")]
    for seed in range(3):
        placements, report = solve_furniture_layout(fl, ROOM, seed=seed)
        p = {q.id: q for q in placements}
        assert report["unplaced"] == [] and report["collisions"] == 0
        assert p["side_table"].footprint_m().distance(p["sofa"].footprint_m()) <= 0.3 + 0.01
        (entry,) = report["constraints"]
        assert entry["label"] == LABEL and entry["met"] is True


# --- the camera as a viewer -----------------------------------------------------

VIEWER = {"viewer_xy_m": (2.0, -1.5), "viewer_height_m": 1.5}


def test_the_camera_gives_default_visibility_requests():
    from synth.families.visibility import Visible

    from pipeline.layout import default_visibility

    fl = parse_furniture_list("items: [sofa, tv_stand, wardrobe, plant, side_table, rug]\n")
    items, _, _, _ = layout_items(fl, exclude={"rug"})
    seen, by_tall = default_visibility(items, VIEWER)
    assert isinstance(seen, Visible) and seen.items == ("sofa", "tv_stand") and seen.occluders == ()
    assert by_tall.items == ("side_table",) and by_tall.occluders == ("wardrobe", "plant")
    assert seen.viewer_xy_m == (2.0, -1.5) and seen.min_fraction == 0.8 and seen.weight == 0.5
    assert default_visibility(items, {}) == []  # no camera, no viewer
    (only,) = default_visibility(items, VIEWER, unseen={"sofa", "tv_stand"})  # their default gave way
    assert only.items == ("side_table",)


def test_a_layout_with_a_viewer_keeps_the_defaults_apart_from_the_lists_constraints():
    fl = parse_furniture_list("items: [sofa, tv_stand, wardrobe, side_table]\n"
                              "constraints:\n  - {type: near, subject: side_table, target: sofa}\n", source="t.yaml")
    placements, report = solve_furniture_layout(fl, ROOM, seed=0, context=VIEWER)
    assert [e["label"] for e in report["constraints"]] == [LABEL]
    assert [e["type"] for e in report["visibility"]] == ["Visible", "Visible"]
    assert report["collisions"] == 0 and len(placements) == 4
    _, plain = solve_furniture_layout(fl, ROOM, seed=0)
    assert plain["visibility"] == []


def test_a_visible_constraint_of_the_list_replaces_the_defaults():
    from synth.families.visibility import Visible

    fl = parse_furniture_list("items: [sofa, wardrobe]\nconstraints:\n"
                              "  - {type: visible, items: sofa, min_fraction: 0.9, weight: 2}\n", source="t.yaml")
    _, cons, _, _ = layout_items(fl, context=VIEWER)
    assert cons == [Visible(("sofa",), (2.0, -1.5), 1.5, min_fraction=0.9, weight=2.0)]
    _, report = solve_furniture_layout(fl, ROOM, seed=0, context=VIEWER)
    assert report["visibility"] == [] and [e["type"] for e in report["constraints"]] == ["Visible"]


def test_ranks_release_the_default_visibility():
    from pipeline.ranks import _released

    fl = parse_furniture_list("items: [sofa, tv_stand]\n")
    assert [it.seen_by_default for it in _released(fl, {"sofa"}, ("visible",)).items] == [False, True]
