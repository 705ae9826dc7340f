"""solve_layout meets each family's constraints (gaps, lanes, heat points, symmetry, stacks, groups) and
its options (sphere collisions, batch projection, variants, simplified floors)."""

import math

import numpy as np
import pytest
import shapely.geometry
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from synth import (
    ArcGroup,
    Distance,
    Facing,
    HeatPoint,
    LayoutInputError,
    LayoutItem,
    RigidGroup,
    SegmentGroup,
    Stack,
    Symmetry,
    TrafficLane,
    check_layout,
    footprints,
    navigability,
    solve_layout,
    solve_variants,
)
from synth.families.group import curve_of, curve_point

ROOM = shapely.geometry.box(0, 0, 6, 5)
WALLS = np.array([[[0, 0], [6, 0]], [[6, 0], [6, 5]], [[6, 5], [0, 5]], [[0, 5], [0, 0]]], dtype=float)


def _valid(res, items, container=ROOM):
    idx = np.flatnonzero(res.placed)
    size = np.array([it.size_m for it in items])
    chk = check_layout(res.pos_m[idx], res.yaw_rad[idx], size[idx], container, z_m=res.z_m[idx])
    assert chk["overlaps"] == [] and np.all(chk["outside_m2"] <= 1e-6)
    assert res.report["collisions"] == 0 and res.report["out_of_floor"] == 0


def test_energy_is_eq1_with_the_paper_weights():
    items = [LayoutItem("a", "box", (0.5, 0.5, 0.5), pinned=(1, 1, 0)),
             LayoutItem("b", "box", (0.5, 0.5, 0.5), pinned=(4, 1, 0))]
    res = solve_layout(items, ROOM, WALLS, constraints=[Distance("a", "b", 0.0, 2.0)], starts=1)
    assert math.isclose(res.energy, 1.0, abs_tol=1e-9)  # sqrt(1 * (3 - 2)^2)
    res = solve_layout(items, ROOM, WALLS, constraints=[Distance("a", "b", 0.0, 2.0)], weights={"distance": 4.0},
                       starts=1)
    assert math.isclose(res.energy, 2.0, abs_tol=1e-9)
    assert res.report["residuals"]["distance"] == {"rms": 1.0, "count": 1, "max": 1.0, "violated": 1}


def test_terminates_after_patience_iterations_without_improvement():
    items = [LayoutItem("a", "box", (0.5, 0.5, 0.5), pinned=(1, 1, 0)),
             LayoutItem("b", "box", (0.5, 0.5, 0.5), pinned=(4, 1, 0))]
    for patience in (5, 17):
        res = solve_layout(items, ROOM, WALLS, constraints=[Distance("a", "b", 0.0, 2.0)], starts=1,
                           patience=patience)
        assert res.iterations == patience


def test_footprint_gap_distance_holds():
    items = [LayoutItem("sofa", "sofa", (2.0, 0.9, 0.8), against_wall=True),
             LayoutItem("table", "table", (1.0, 0.6, 0.4))]
    res = solve_layout(items, ROOM, WALLS, constraints=[Distance("table", "sofa", 0.4, 0.5, between="footprints")])
    _valid(res, items)
    a, b = footprints(res.pos_m, res.yaw_rad, np.array([it.size_m for it in items]))
    assert 0.4 - 1e-3 <= a.distance(b) <= 0.5 + 1e-3


def test_traffic_lane_is_kept_clear():
    items = [LayoutItem("stage", "stage", (2.0, 1.0, 0.5), pinned=(3.0, 4.4, math.pi))]
    items += [LayoutItem(f"c{k}", "chair", (0.5, 0.5, 0.9)) for k in range(12)]
    ids = tuple(it.id for it in items[1:])
    cons = [TrafficLane(ids, "stage", (0.0, 4.0), 0.5)]  # the stage faces -y: the lane runs down the middle
    res = solve_layout(items, ROOM, WALLS, constraints=cons, seed=3)
    _valid(res, items)
    lane = shapely.geometry.LineString([(3.0, 4.4), (3.0, 0.4)])
    polys = footprints(res.pos_m, res.yaw_rad, np.array([it.size_m for it in items]))
    assert min(lane.distance(p) for p in polys[1:]) >= 0.5 - 0.02
    assert res.report["residuals"]["traffic_lane"]["count"] == 12


def test_heat_point_and_symmetry_are_met():
    items = [LayoutItem("tv", "tv", (1.6, 0.4, 0.6), pinned=(3.0, 0.3, 0.0)),
             LayoutItem("a1", "armchair", (0.8, 0.8, 0.8)), LayoutItem("a2", "armchair", (0.8, 0.8, 0.8)),
             LayoutItem("lamp", "lamp", (0.3, 0.3, 1.5))]
    cons = [Symmetry(("a1", "a2"), "tv"), Distance("a1", "a2", 1.5, 1.6), HeatPoint(("lamp",), (5.2, 4.2))]
    res = solve_layout(items, ROOM, WALLS, constraints=cons)
    _valid(res, items)
    m = res.pos_m[1:3].mean(axis=0)  # equal masses
    assert abs(m[0] - 3.0) < 0.02  # on the TV's axis (x = 3)
    assert np.linalg.norm(res.pos_m[3] - (5.2, 4.2)) < 0.02


def test_stacks_give_heights_and_no_collisions():
    items = [LayoutItem(f"book{k}", "book", (0.3 - 0.02 * k, 0.2, 0.04)) for k in range(4)]
    items.append(LayoutItem("mug", "mug", (0.1, 0.1, 0.1)))
    desk = shapely.geometry.box(0, 0, 1.2, 0.6)
    cons = [Stack(f"book{k + 1}", f"book{k}") for k in range(3)]
    res = solve_layout(items, desk, np.zeros((0, 2, 2)), constraints=cons)
    _valid(res, items, desk)
    np.testing.assert_allclose(res.z_m[:4], [0.0, 0.04, 0.08, 0.12], atol=1e-6)
    assert np.ptp(res.pos_m[:4], axis=0).max() < 1e-3
    assert res.z_m[4] == 0.0
    assert res.report["residuals"]["stacking"]["max"] < 1e-3


def test_rigid_group_keeps_its_shape():
    items = [LayoutItem("table", "table", (1.0, 1.0, 0.75))]
    items += [LayoutItem(f"c{k}", "chair", (0.45, 0.45, 0.9)) for k in range(4)]
    offs = ((0, 0, 0), (0, -0.8, 0), (0.8, 0, math.pi / 2), (0, 0.8, math.pi), (-0.8, 0, -math.pi / 2))
    g = RigidGroup("set", tuple(it.id for it in items), offs)
    others = [LayoutItem("sofa", "sofa", (2.0, 0.9, 0.8), against_wall=True)]
    res = solve_layout(items + others, ROOM, WALLS, groups=[g])
    _valid(res, items + others)
    gx, gy, gyaw = res.groups["set"]
    c, s = math.cos(gyaw), math.sin(gyaw)
    for k, (lx, ly, lyaw) in enumerate(offs):
        np.testing.assert_allclose(res.pos_m[k], (gx + c * lx - s * ly, gy + s * lx + c * ly), atol=1e-6)
        assert abs(math.remainder(res.yaw_rad[k] - gyaw - lyaw, 2 * math.pi)) < 1e-6


@pytest.mark.parametrize("make", [
    lambda ids: SegmentGroup("row", ids, 4.0, spacing_m=0.6),
    lambda ids: ArcGroup("row", ids, 3.0, 1.6, spacing_m=0.6),
])
def test_groups_on_segments_and_arcs_keep_their_order(make):
    items = [LayoutItem(f"c{k}", "chair", (0.5, 0.5, 0.9)) for k in range(6)]
    g = make(tuple(it.id for it in items))
    res = solve_layout(items, ROOM, WALLS, groups=[g], seed=1)
    _valid(res, items)
    gx, gy, gyaw = res.groups["row"]
    kind, par = curve_of(g)
    gp, gy_ = np.array([[gx, gy]]), np.array([gyaw])
    svals = []
    for k in range(6):
        x, y, sv, *_ = curve_point(gp, gy_, 0, kind, np.array(par), res.pos_m[k, 0], res.pos_m[k, 1])
        assert math.hypot(x - res.pos_m[k, 0], y - res.pos_m[k, 1]) <= g.tolerance_m + 1e-3
        svals.append(sv)
    assert all(b - a >= 0.6 - 1e-3 for a, b in zip(svals, svals[1:]))


def test_groups_nest():
    items = [LayoutItem(f"c{k}", "chair", (0.5, 0.5, 0.9)) for k in range(8)]
    rows = [SegmentGroup(f"row{r}", tuple(f"c{4 * r + k}" for k in range(4)), 2.6, spacing_m=0.6) for r in range(2)]
    block = RigidGroup("block", ("row0", "row1"), ((0.0, 0.0, 0.0), (0.0, -1.0, 0.0)))
    res = solve_layout(items, ROOM, WALLS, groups=[*rows, block], seed=2)
    _valid(res, items)
    (x0, y0, a0), (x1, y1, a1) = res.groups["row0"], res.groups["row1"]
    assert math.isclose(math.hypot(x1 - x0, y1 - y0), 1.0, abs_tol=1e-3)
    assert abs(math.remainder(a1 - a0, 2 * math.pi)) < 1e-3
    assert res.report["residuals"]["group"]["max"] < 1e-2


def test_sphere_collisions_and_collisions_off():
    items = [LayoutItem(f"b{k}", "box", (0.6, 0.3, 0.5)) for k in range(6)]
    res = solve_layout(items, ROOM, WALLS, collision="sphere")
    _valid(res, items)
    r = math.hypot(0.3, 0.15)
    d = np.linalg.norm(res.pos_m[:, None] - res.pos_m[None], axis=2) + 10 * np.eye(6)
    assert d.min() >= 2 * r - 1e-3
    pinned = [LayoutItem("a", "box", (1, 1, 1), pinned=(2, 2, 0)), LayoutItem("b", "box", (1, 1, 1), pinned=(2.5, 2, 0))]
    res = solve_layout(pinned, ROOM, WALLS, collision="off")
    assert res.placed.all() and res.report["collisions"] == 1 and res.report["collision_mode"] == "off"


def test_batch_jacobi_projection_separates_objects():
    items = [LayoutItem(f"b{k}", "box", (0.7, 0.5, 0.5)) for k in range(10)]
    res = solve_layout(items, ROOM, WALLS, batch=True)
    _valid(res, items)


def test_variants_are_sorted_by_energy():
    items = [LayoutItem("sofa", "sofa", (2.0, 0.9, 0.8), against_wall=True),
             LayoutItem("tv", "tv", (1.6, 0.4, 0.6), against_wall=True),
             LayoutItem("table", "table", (1.0, 0.6, 0.4))]
    out = solve_variants(items, ROOM, WALLS, seeds=(0, 1, 2), constraints=[Facing("sofa", "tv")])
    assert len(out) == 3 and sorted(r.report["seed"] for r in out) == [0, 1, 2]
    assert [r.energy for r in out] == sorted(r.energy for r in out)
    with pytest.raises(LayoutInputError, match="at least one seed"):
        solve_variants(items, ROOM, WALLS, seeds=())


def test_navigability():
    room = shapely.geometry.box(0, 0, 4, 2)
    assert navigability(room, []) == 1.0
    assert math.isclose(navigability(room, [shapely.geometry.box(1.9, 0, 2.1, 2)]), 0.5)
    assert navigability(room, [room]) == 0.0
    res = solve_layout([LayoutItem("a", "box", (0.5, 0.5, 0.5))], ROOM, WALLS)
    assert 0.9 < res.report["navigability"] <= 1.0


def test_simplified_floor_still_checked_against_the_original():
    disk = shapely.geometry.Point(3, 3).buffer(2.5, quad_segs=200)  # 800 vertices
    items = [LayoutItem(f"b{k}", "box", (0.8, 0.5, 0.5)) for k in range(5)]
    res = solve_layout(items, disk, np.zeros((0, 2, 2)), simplify_m=0.05)
    _valid(res, items, disk)


def test_infeasible_groups_and_stacks_report_instead_of_raising():
    items = [LayoutItem(f"b{k}", "box", (1.0, 1.0, 0.5)) for k in range(40)]
    items += [LayoutItem("top", "box", (0.5, 0.5, 0.2))]
    g = RigidGroup("pair", ("b0", "b1"), ((0, 0, 0), (1.2, 0, 0)))
    res = solve_layout(items, ROOM, WALLS, groups=[g], constraints=[Stack("top", "b2")], restarts=1, starts=1)
    _valid(res, items)
    assert len(res.report["unplaced"]) >= 10
    assert all(res.report["unplaced_reasons"][u] for u in res.report["unplaced"])


@st.composite
def _scene(draw):
    k = draw(st.integers(3, 7))
    ang = np.sort(np.array(draw(st.lists(st.floats(0, 2 * math.pi), min_size=k, max_size=k, unique=True))))
    rad = np.array(draw(st.lists(st.floats(2.0, 4.0), min_size=k, max_size=k)))
    poly = shapely.geometry.Polygon(np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])).buffer(0)
    n = draw(st.integers(1, 4))
    return poly, n, draw(st.integers(0, 1000))


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_scene())
def test_random_non_convex_containers_with_groups(scene):
    poly, n, seed = scene
    if poly.geom_type != "Polygon" or poly.area < 4.0:
        return
    items = [LayoutItem(f"c{k}", "chair", (0.4, 0.4, 0.9)) for k in range(2 * n)]
    g = SegmentGroup("row", tuple(f"c{k}" for k in range(n)), 0.5 * n + 0.5, spacing_m=0.45)
    res = solve_layout(items, poly, np.zeros((0, 2, 2)), groups=[g], seed=seed)
    idx = np.flatnonzero(res.placed)
    assert np.all(np.isfinite(res.pos_m[idx])) and np.all(np.isfinite(res.yaw_rad[idx]))
    _valid(res, items, poly)


def test_bad_new_inputs_raise():
    a = LayoutItem("a", "box", (1, 1, 1))
    b = LayoutItem("b", "box", (1, 1, 1))
    cases = [
        (lambda: Distance("a", "b", 0, 1, between="edges"), r"`between` must be one of"),
        (lambda: TrafficLane(("a",), "b", (0, 0), 0.5), r"non-zero `vector_m`"),
        (lambda: TrafficLane(("a",), "b", (0, 1, 2)), r"`vector_m` must be two finite numbers"),
        (lambda: HeatPoint((), (0, 0)), r"`members` must be at least 1"),
        (lambda: HeatPoint(("a", "a"), (0, 0)), r"`members` repeats an id"),
        (lambda: Symmetry(("a",), "b", (0, 0)), r"`direction` must be non-zero"),
        (lambda: Stack("a", "a"), r"cannot stand on itself"),
        (lambda: RigidGroup("g", ("a", "b"), ((0, 0, 0),)), r"one finite \(x_m, y_m, yaw_rad\) per member"),
        (lambda: SegmentGroup("g", ("a", "b", "c"), 1.0, spacing_m=0.6), r"more than length_m"),
        (lambda: SegmentGroup("g", ("a",), -1.0), r"need length_m > 0"),
        (lambda: ArcGroup("g", ("a",), 1.0, 7.0), r"0 < span_rad <= 2 pi"),
        (lambda: LayoutItem("c", "box", (1, 1, 1), wall_gap_m=(0.2, 0.1)), r"`wall_gap_m` must be \(lo, hi\)"),
        (lambda: solve_layout([a, b], ROOM, WALLS, groups=[RigidGroup("a", ("b",), ((0, 0, 0),))]),
         r"group ids must be unique and differ from item ids"),
        (lambda: solve_layout([a], ROOM, WALLS, groups=[SegmentGroup("g", ("zz",), 1.0)]), r"unknown member 'zz'"),
        (lambda: solve_layout([a, b], ROOM, WALLS, groups=[SegmentGroup("g", ("a",), 1.0),
                                                          SegmentGroup("h", ("a", "b"), 2.0)]),
         r"'a' is a member of both 'g' and 'h'"),
        (lambda: solve_layout([a], ROOM, WALLS, groups=[SegmentGroup("g", ("h",), 1.0), SegmentGroup("h", ("g",), 1.0)]),
         r"nest in a cycle"),
        (lambda: solve_layout([a], ROOM, WALLS, groups=["row"]), r"`groups\[0\]` must be a RigidGroup"),
        (lambda: solve_layout([a, b, LayoutItem("c", "box", (1, 1, 1))], ROOM, WALLS,
                              constraints=[Stack("a", "b"), Stack("a", "c")]), r"stacked on both 'b' and 'c'"),
        (lambda: solve_layout([a, b], ROOM, WALLS, constraints=[Stack("a", "b"), Stack("b", "a")]),
         r"stacks form a cycle"),
        (lambda: solve_layout([a, b], ROOM, WALLS, groups=[SegmentGroup("g", ("b",), 1.0)],
                              constraints=[Stack("a", "g")]), r"only items can be stacked"),
        (lambda: solve_layout([a], ROOM, WALLS, solver="ga"), r"`solver` must be 'pbd' or 'sa'"),
        (lambda: solve_layout([a], ROOM, WALLS, on_failure="ignore"), r"`on_failure` must be 'drop' or 'report'"),
        (lambda: solve_layout([a], ROOM, WALLS, collision="aabb"), r"`collision` must be 'obb', 'sphere' or 'off'"),
        (lambda: solve_layout([a], ROOM, WALLS, simplify_m=-1), r"`simplify_m` must be a finite number >= 0"),
        (lambda: solve_layout([a], ROOM, WALLS, constraints=[HeatPoint(("q",), (0, 0))]),
         r"names unknown item or group id\(s\) \['q'\]"),
        (lambda: check_layout(np.zeros((1, 2)), np.zeros(1), np.ones((1, 2)), ROOM, z_m=np.zeros(1)),
         r"needs sizes of shape \(n, 3\)"),
    ]
    for fn, pat in cases:
        with pytest.raises(LayoutInputError, match=pat):
            fn()


def test_wall_gap_inequality_on_items():
    items = [LayoutItem("shelf", "shelf", (1.2, 0.4, 2.0), against_wall=True, wall_gap_m=(0.1, 0.3))]
    res = solve_layout(items, ROOM, WALLS)
    _valid(res, items)
    poly = footprints(res.pos_m, res.yaw_rad, np.array([items[0].size_m]))[0]
    gap = min(shapely.geometry.LineString(w).distance(poly) for w in WALLS)
    assert 0.1 - 1e-3 <= gap <= 0.3 + 1e-3
