"""End-to-end behaviour of solve_layout."""

import math

import numpy as np
import pytest
import shapely.geometry
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from synth import (
    Distance,
    Facing,
    FocalPoint,
    LayoutInputError,
    LayoutItem,
    TrafficLane,
    VisualBalance,
    check_layout,
    footprints,
    solve_layout,
)
from synth.families.registry import CONSTRAINT_TYPES

ROOM = shapely.geometry.box(0, 0, 5, 4)
ROOM_WALLS = np.array([[[0, 0], [5, 0]], [[5, 0], [5, 4]], [[5, 4], [0, 4]], [[0, 4], [0, 0]]], dtype=float)
L_SHAPE = shapely.geometry.Polygon([(0, 0), (5, 0), (5, 2), (2, 2), (2, 5), (0, 5)])
HOLED = shapely.geometry.box(0, 0, 5, 5).difference(shapely.geometry.box(2, 2, 3, 3))


def living_room():
    return [
        LayoutItem("sofa", "sofa", (2.0, 0.9, 0.8), against_wall=True, clearance_front_m=0.8),
        LayoutItem("tv", "tv_stand", (1.6, 0.45, 0.6), against_wall=True),
        LayoutItem("coffee_table", "table", (1.0, 0.6, 0.4)),
        LayoutItem("armchair_1", "armchair", (0.8, 0.8, 0.8)),
        LayoutItem("armchair_2", "armchair", (0.8, 0.8, 0.8)),
        LayoutItem("bookcase", "shelf", (1.2, 0.4, 2.0), against_wall=True),
        LayoutItem("plant_1", "plant", (0.4, 0.4, 1.0), against_wall=True),
        LayoutItem("plant_2", "plant", (0.4, 0.4, 1.0), against_wall=True),
        LayoutItem("desk", "desk", (1.2, 0.6, 0.75), against_wall=True),
        LayoutItem("office_chair", "chair", (0.5, 0.5, 0.9)),
    ]


def _assert_valid(res, items, container, forbidden=()):
    idx = np.flatnonzero(res.placed)
    assert np.all(np.isfinite(res.pos_m[idx])) and np.all(np.isfinite(res.yaw_rad[idx]))
    size = np.array([it.size_m for it in items])
    chk = check_layout(res.pos_m[idx], res.yaw_rad[idx], size[idx], container, forbidden)
    assert chk["overlaps"] == []
    assert np.all(chk["outside_m2"] <= 1e-6)
    assert np.all(chk["forbidden_m2"] <= 1e-6)
    assert res.report["collisions"] == 0
    assert res.report["out_of_floor"] == 0


def test_two_overlapping_boxes_end_apart():
    items = [
        LayoutItem("a", "box", (1.0, 1.0, 1.0), pinned=(2.0, 2.0, 0.0)),
        LayoutItem("b", "box", (1.0, 1.0, 1.0)),
    ]
    # b starts wherever the seed puts it; force it onto a by a tiny room around both
    res = solve_layout(items, ROOM, ROOM_WALLS, seed=3)
    a, b = footprints(res.pos_m, res.yaw_rad, np.array([it.size_m for it in items]))
    assert a.intersection(b).area < 1e-9
    np.testing.assert_array_equal(res.pos_m[0], [2.0, 2.0])  # pinned stays put
    assert res.yaw_rad[0] == 0.0


def test_overlapping_start_is_resolved():
    # two boxes in a corridor just wide enough: they must end side by side
    corridor = shapely.geometry.box(0, 0, 3.0, 1.2)
    items = [LayoutItem("a", "box", (1.0, 1.0, 1.0)), LayoutItem("b", "box", (1.0, 1.0, 1.0))]
    for seed in range(5):
        res = solve_layout(items, corridor, np.zeros((0, 2, 2)), seed=seed)
        assert res.placed.all()
        _assert_valid(res, items, corridor)


@pytest.mark.parametrize("container", [L_SHAPE, HOLED], ids=["L", "holed"])
def test_objects_end_inside_non_convex_containers(container):
    items = [LayoutItem(f"o{i}", "box", (0.9, 0.6, 0.5)) for i in range(8)]
    for seed in range(3):
        res = solve_layout(items, container, np.zeros((0, 2, 2)), seed=seed)
        assert res.placed.all(), res.report
        _assert_valid(res, items, container)
        for fp in footprints(res.pos_m, res.yaw_rad, np.array([it.size_m for it in items])):
            assert container.buffer(1e-9).contains(fp)


def test_against_wall_objects_end_back_to_wall_and_parallel():
    items = living_room()
    walls4 = ROOM_WALLS.reshape(-1, 4)
    for seed in range(4):
        res = solve_layout(items, ROOM, ROOM_WALLS, seed=seed)
        _assert_valid(res, items, ROOM)
        for i, it in enumerate(items):
            if not (it.against_wall and res.placed[i]):
                continue
            p, yaw = res.pos_m[i], res.yaw_rad[i]
            w, d = it.size_m[0], it.size_m[1]
            c, s = math.cos(yaw), math.sin(yaw)
            back = [p + (-d / 2) * np.array([-s, c]) + t * np.array([c, s]) for t in (-w / 2, 0.0, w / 2)]
            # the back edge's corners and middle all lie within 2 cm of one wall line segment
            dists = []
            for x0, y0, x1, y1 in walls4:
                seg = shapely.geometry.LineString([(x0, y0), (x1, y1)])
                dists.append(max(seg.distance(shapely.geometry.Point(q)) for q in back))
            k = int(np.argmin(dists))
            assert dists[k] < 0.02, (it.id, dists)
            # parallel: the back edge direction matches the wall direction
            x0, y0, x1, y1 = walls4[k]
            wall_dir = np.array([x1 - x0, y1 - y0]) / math.hypot(x1 - x0, y1 - y0)
            assert abs(abs(wall_dir @ np.array([c, s])) - 1.0) < 1e-6
            # facing away from the wall: the front points into the room
            front_pt = shapely.geometry.Point(p + 0.5 * np.array([-s, c]))
            assert ROOM.contains(front_pt)


def test_walls_given_in_short_pieces_behave_like_whole_walls():
    # each wall as 10 pieces whose inner joints zigzag 1 cm into the room, as a traced outline does
    pieces = []
    centre = np.array([2.5, 2.0])
    for a, b in ROOM_WALLS:
        joints = [a + k / 10 * (b - a) for k in range(11)]
        for k in range(1, 10, 2):
            inward = centre - joints[k]
            joints[k] = joints[k] + 0.01 * inward / np.linalg.norm(inward)
        pieces += [[joints[k], joints[k + 1]] for k in range(10)]
    pieces = np.array(pieces)
    items = [LayoutItem("sofa", "sofa", (2.2, 0.9, 0.8), against_wall=True),
             LayoutItem("bed", "bed", (1.6, 2.0, 0.5), against_wall=True)]
    for seed in range(3):
        res = solve_layout(items, ROOM, pieces, seed=seed)
        _assert_valid(res, items, ROOM)
        assert res.placed.all()
        assert res.report["residuals"]["wall_distance"]["max"] < 0.02
        assert res.report["residuals"]["wall_orientation"]["max"] < 1e-6
        assert res.report["residuals"]["wall_orientation"]["count"] == 2
        off_axis = np.abs(((res.yaw_rad + np.pi / 4) % (np.pi / 2)) - np.pi / 4)
        assert off_axis.max() < 1e-6  # parallel to the true walls
    # kept as pieces, the objects line up with a zigzag piece (2.3 degrees off) instead
    tilts = []
    for seed in range(3):
        res = solve_layout(items, ROOM, pieces, seed=seed, wall_merge_m=0.0)
        tilts.append(np.abs(((res.yaw_rad + np.pi / 4) % (np.pi / 2)) - np.pi / 4).max())
    assert max(tilts) > math.radians(1.0)


def test_living_room_places_everything():
    items = living_room()
    placed = 0
    for seed in range(10):
        res = solve_layout(items, ROOM, ROOM_WALLS, seed=seed)
        _assert_valid(res, items, ROOM)
        placed += res.placed.all()
        assert set(res.report["residuals"]) == set(CONSTRAINT_TYPES)
        for name in CONSTRAINT_TYPES:
            assert set(res.report["residuals"][name]) == {"rms", "count", "max", "violated"}
        assert res.report["energy"] == res.energy and res.report["iterations"] == res.iterations
    assert placed >= 9


def test_same_seed_gives_identical_arrays():
    items = living_room()
    a = solve_layout(items, ROOM, ROOM_WALLS, seed=11)
    b = solve_layout(items, ROOM, ROOM_WALLS, seed=11)
    assert a.pos_m.tobytes() == b.pos_m.tobytes()
    assert a.yaw_rad.tobytes() == b.yaw_rad.tobytes()
    assert a.report == b.report
    c = solve_layout(items, ROOM, ROOM_WALLS, seed=12)
    assert c.pos_m.tobytes() != a.pos_m.tobytes()


@pytest.mark.parametrize("solver", ["pbd", "sa"])
def test_seconds_split_the_call_into_its_parts(solver):
    res = solve_layout(living_room(), ROOM, ROOM_WALLS, seed=3, solver=solver, sa_iters=3000)
    sec = res.seconds
    assert set(sec) == {"setup", "solve", "check", "report", "total"}
    assert all(v >= 0.0 for v in sec.values())
    assert sec["solve"] > 0.0 and sec["check"] > 0.0 and sec["report"] > 0.0
    parts = sec["setup"] + sec["solve"] + sec["check"] + sec["report"]
    assert parts == pytest.approx(sec["total"], rel=1e-9, abs=1e-12)
    assert "seconds" not in res.report  # the report stays deterministic


def test_infeasible_request_reports_unplaced_and_never_overlaps():
    small = shapely.geometry.box(0, 0, 3, 2.5)
    items = [LayoutItem(f"bed{i}", "bed", (1.6, 2.0, 0.5), against_wall=True) for i in range(6)]
    items += [LayoutItem(f"box{i}", "box", (0.6, 0.6, 0.6)) for i in range(6)]
    walls = np.array([[[0, 0], [3, 0]], [[3, 2.5], [0, 2.5]]], dtype=float)
    res = solve_layout(items, small, walls, seed=0)
    assert 0 < len(res.report["unplaced"]) < len(items)
    assert set(res.report["unplaced"]) == {it.id for it, p in zip(items, res.placed) if not p}
    assert set(res.report["unplaced_reasons"]) == set(res.report["unplaced"])
    assert np.all(np.isnan(res.pos_m[~res.placed]))
    _assert_valid(res, items, small)


def test_priority_decides_who_stays():
    small = shapely.geometry.box(0, 0, 2.0, 1.1)
    items = [
        LayoutItem("low", "box", (1.0, 1.0, 1.0), priority=0.0),
        LayoutItem("high", "box", (1.5, 1.0, 1.0), priority=5.0),
    ]
    res = solve_layout(items, small, np.zeros((0, 2, 2)), seed=0)
    assert res.report["unplaced"] == ["low"]
    _assert_valid(res, items, small)


def test_pinned_objects_outside_the_floor_are_dropped():
    items = [LayoutItem("a", "box", (1.0, 1.0, 1.0), pinned=(-3.0, 0.0, 0.0)), LayoutItem("b", "box", (1.0, 1.0, 1.0))]
    res = solve_layout(items, ROOM, ROOM_WALLS)
    assert res.report["unplaced"] == ["a"]
    _assert_valid(res, items, ROOM)


def test_forbidden_zones_are_kept_clear():
    door = shapely.geometry.box(0, 0, 2.5, 4)  # half the room is a no-go zone
    items = [LayoutItem(f"o{i}", "box", (0.8, 0.5, 0.5)) for i in range(5)]
    for seed in range(3):
        res = solve_layout(items, ROOM, ROOM_WALLS, forbidden=[door], seed=seed)
        assert res.placed.all()
        _assert_valid(res, items, ROOM, [door])
        assert np.all(res.pos_m[:, 0] > 2.5)


def test_no_walls_gives_warning_not_error():
    items = [LayoutItem("sofa", "sofa", (2.0, 0.9, 0.8), against_wall=True)]
    res = solve_layout(items, ROOM, np.zeros((0, 2, 2)))
    assert res.placed.all()
    assert any("against_wall" in w for w in res.report["warnings"])


def test_empty_request():
    res = solve_layout([], ROOM, ROOM_WALLS)
    assert res.pos_m.shape == (0, 2) and res.report["unplaced"] == [] and res.energy == 0.0


def _front(yaw):
    return np.array([-math.sin(yaw), math.cos(yaw)])


def test_distance_constraints_hold():
    items = [LayoutItem("sofa", "sofa", (2.0, 0.9, 0.8)), LayoutItem("table", "table", (1.0, 0.6, 0.4)),
             LayoutItem("lamp", "lamp", (0.3, 0.3, 1.5))]
    cons = [Distance("table", "sofa", 1.6, 1.8), Distance("lamp", "sofa", 1.5, 1.5)]
    for seed in range(3):
        res = solve_layout(items, ROOM, ROOM_WALLS, seed=seed, constraints=cons)
        _assert_valid(res, items, ROOM)
        d_ts = np.linalg.norm(res.pos_m[1] - res.pos_m[0])
        d_ls = np.linalg.norm(res.pos_m[2] - res.pos_m[0])
        assert 1.6 - 0.02 <= d_ts <= 1.8 + 0.02
        assert abs(d_ls - 1.5) < 0.02
        assert res.report["residuals"]["distance"]["count"] == 2


def test_focal_point_members_gather_and_face_the_focus():
    items = [LayoutItem("tv", "tv", (1.6, 0.45, 0.6), against_wall=True),
             LayoutItem("sofa", "sofa", (2.0, 0.9, 0.8)),
             LayoutItem("arm", "armchair", (0.8, 0.8, 0.8))]
    cons = [FocalPoint("tv", ("sofa", "arm"), 2.5, 0.15)]
    for seed in range(3):
        res = solve_layout(items, ROOM, ROOM_WALLS, seed=seed, constraints=cons)
        _assert_valid(res, items, ROOM)
        for m in (1, 2):
            to_tv = res.pos_m[0] - res.pos_m[m]
            assert abs(np.linalg.norm(to_tv) - 2.5) < 0.15 + 0.02
            cos = _front(res.yaw_rad[m]) @ to_tv / np.linalg.norm(to_tv)
            assert cos > math.cos(math.radians(5))


def test_report_gives_each_constraints_residual():
    """One report entry per constraint passed in: a focal point's distances and facings in one, labels kept,
    what cannot be met measured and named, a constraint whose items were not placed marked as not applied."""
    items = [LayoutItem("tv", "tv", (1.6, 0.45, 0.6), against_wall=True),
             LayoutItem("sofa", "sofa", (2.0, 0.9, 0.8)), LayoutItem("arm", "armchair", (0.8, 0.8, 0.8)),
             LayoutItem("plant", "plant", (0.4, 0.4, 1.0)),
             LayoutItem("lamp", "lamp", (0.3, 0.3, 1.5), pinned=(9.0, 9.0, 0.0))]  # off the floor: dropped
    cons = [FocalPoint("tv", ("sofa", "arm"), 2.5, 0.15, label="list.yaml, line 3"),
            Distance("plant", "tv", 8.0, 9.0, anchor_b=True),  # farther than the room allows
            Facing("lamp", "tv")]
    res = solve_layout(items, ROOM, ROOM_WALLS, seed=0, constraints=cons)
    fp, far, lamp = res.report["constraints"]
    assert (fp["index"], fp["type"], fp["label"], fp["items"]) == (0, "FocalPoint", "list.yaml, line 3",
                                                                 ["sofa", "arm", "tv"])
    assert fp["met"] and fp["max_m"] <= 0.01 and fp["max_rad"] <= math.radians(1)
    d = np.linalg.norm(res.pos_m[3] - res.pos_m[0])
    assert far["met"] is False and far["max_rad"] is None and far["max_m"] == pytest.approx(8.0 - d, abs=1e-9)
    assert lamp["met"] is None and lamp["max_m"] is None and lamp["max_rad"] is None


def test_constraint_weights_decide_conflicts():
    """Two distances between the same pair that cannot both hold: the heavier one wins in proportion."""
    items = [LayoutItem("a", "box", (0.3, 0.3, 0.5)), LayoutItem("b", "box", (0.3, 0.3, 0.5), pinned=(2.5, 2.0, 0.0))]
    got = {}
    for w in (1.0, 9.0):
        cons = [Distance("a", "b", 1.0, 1.0), Distance("a", "b", 2.0, 2.0, weight=w)]
        res = solve_layout(items, ROOM, ROOM_WALLS, seed=0, constraints=cons)
        got[w] = float(np.linalg.norm(res.pos_m[0] - res.pos_m[1]))
    assert got[1.0] == pytest.approx(1.5, abs=0.05)  # the energy's minimum: 1.5, and (1 + 9 * 2) / 10 = 1.9
    assert 1.8 < got[9.0] < 2.0
    with pytest.raises(LayoutInputError, match="`weight` must be a positive number"):
        Distance("a", "b", 1.0, 2.0, weight=0)


def test_facing_tolerance_is_slack_in_the_energy_and_the_report():
    """An armchair pinned 30 degrees off facing the TV: met within a 40 degree tolerance, 10 degrees short of a
    20 degree one, 30 degrees short of none."""
    arm_at = (1.0, 1.0)
    tv = (3.0, 3.0)
    facing_yaw = math.atan2(-(tv[0] - arm_at[0]), tv[1] - arm_at[1])
    items = [LayoutItem("arm", "armchair", (0.8, 0.8, 0.8), pinned=(*arm_at, facing_yaw + math.radians(30))),
             LayoutItem("tv", "tv", (1.0, 0.4, 0.5), pinned=(*tv, 0.0))]
    for tol_deg, off_deg in ((40, 0), (20, 10), (0, 30)):
        cons = [Facing("arm", "tv", tolerance_rad=math.radians(tol_deg))]
        (e,) = solve_layout(items, ROOM, ROOM_WALLS, seed=0, constraints=cons).report["constraints"]
        assert math.degrees(e["max_rad"]) == pytest.approx(off_deg, abs=1e-6)
        assert e["met"] is (off_deg == 0)


def test_item_facing_field_turns_it():
    items = [LayoutItem("chair", "chair", (0.5, 0.5, 0.9), facing="desk"),
             LayoutItem("desk", "desk", (1.2, 0.6, 0.75), against_wall=True)]
    res = solve_layout(items, ROOM, ROOM_WALLS, seed=1)
    to_desk = res.pos_m[1] - res.pos_m[0]
    assert _front(res.yaw_rad[0]) @ to_desk / np.linalg.norm(to_desk) > math.cos(math.radians(5))
    assert res.report["residuals"]["orientation"]["count"] == 1


def test_parallel_to_wall_items_end_axis_aligned():
    items = [LayoutItem(f"t{i}", "table", (1.0, 0.6, 0.5), parallel_to_wall=True) for i in range(4)]
    for seed in range(3):
        res = solve_layout(items, ROOM, ROOM_WALLS, seed=seed)
        _assert_valid(res, items, ROOM)
        frac = np.abs(((res.yaw_rad + np.pi / 4) % (np.pi / 2)) - np.pi / 4)
        assert frac.max() < 1e-3
        assert res.report["residuals"]["wall_orientation"]["count"] == 4


def test_visual_balance_pulls_the_mass_to_the_centre():
    items = [LayoutItem(f"o{i}", "box", (0.6, 0.6, 0.6)) for i in range(4)]
    off, on = [], []
    for seed in range(4):
        for cons, acc in (((), off), ((VisualBalance(),), on)):
            res = solve_layout(items, ROOM, ROOM_WALLS, seed=seed, constraints=cons)
            _assert_valid(res, items, ROOM)
            acc.append(np.linalg.norm(res.pos_m.mean(axis=0) - [2.5, 2.0]))
    assert max(on) < 0.05
    assert np.mean(on) < np.mean(off)


def _side_intrusion_m2(res, items):
    """Footprint area of items[1:] inside the left, front and right 0.6 m bands of the 1.6 x 2.0 bed items[0]."""
    p, yaw = res.pos_m[0], res.yaw_rad[0]
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s], [s, c]])
    others = footprints(res.pos_m[1:], res.yaw_rad[1:], np.array([it.size_m for it in items[1:]]))
    total = 0.0
    for cx, cy, hx, hy in [(-1.1, 0.0, 0.3, 1.0), (0.0, 1.3, 0.8, 0.3), (1.1, 0.0, 0.3, 1.0)]:
        local = np.array([[cx - hx, cy - hy], [cx + hx, cy - hy], [cx + hx, cy + hy], [cx - hx, cy + hy]])
        band = shapely.geometry.Polygon(local @ rot.T + p)
        total += sum(band.intersection(fp).area for fp in others)
    return total


def test_clearance_on_three_faces_is_kept_free():
    # accessibility is soft (a box can get stuck between a band and a wall), so compare with and without
    boxes = [LayoutItem(f"box{i}", "box", (0.5, 0.5, 0.5)) for i in range(6)]
    with_c = [LayoutItem("bed", "bed", (1.6, 2.0, 0.5), clearance_m=(0.0, 0.6, 0.6, 0.6), against_wall=True), *boxes]
    without = [LayoutItem("bed", "bed", (1.6, 2.0, 0.5), against_wall=True), *boxes]
    on, off = [], []
    for seed in range(10):
        res = solve_layout(with_c, ROOM, ROOM_WALLS, seed=seed)
        _assert_valid(res, with_c, ROOM)
        on.append(_side_intrusion_m2(res, with_c))
        off.append(_side_intrusion_m2(solve_layout(without, ROOM, ROOM_WALLS, seed=seed), without))
        if on[-1] == 0.0:
            assert res.report["residuals"]["accessibility"]["max"] < 1e-6
    assert sum(a < 1e-6 for a in on) >= 8
    assert sum(on) < 0.2 * sum(off)


@st.composite
def scenes(draw):
    w = draw(st.floats(2.0, 8.0))
    h = draw(st.floats(2.0, 8.0))
    if draw(st.booleans()):
        cx = draw(st.floats(0.4, 0.7)) * w
        cy = draw(st.floats(0.4, 0.7)) * h
        poly = shapely.geometry.Polygon([(0, 0), (w, 0), (w, cy), (cx, cy), (cx, h), (0, h)])
    else:
        poly = shapely.geometry.box(0, 0, w, h)
    coords = np.asarray(poly.exterior.coords)
    walls = np.stack([coords[:-1], coords[1:]], axis=1)
    walls = walls[: draw(st.integers(0, len(walls)))]
    n = draw(st.integers(1, 8))
    items = []
    area = 0.0
    # objects against a wall go to their nearest one: easy only while their widths fill at most half of
    # the longest wall (a 7 m room with one 2.7 m wall cannot take four 0.7-1.1 m wide cabinets along it)
    longest = max((float(np.linalg.norm(s[1] - s[0])) for s in walls), default=0.0)
    along = 0.0
    for i in range(n):
        ow = draw(st.floats(0.2, 1.2))
        od = draw(st.floats(0.2, 1.2))
        if area + ow * od > 0.25 * poly.area or max(ow, od) > 0.4 * min(w, h):
            continue
        area += ow * od
        against = draw(st.booleans()) and along + ow <= 0.5 * longest
        along += ow if against else 0.0
        items.append(LayoutItem(f"o{i}", "box", (ow, od, 0.5), against_wall=against))
    return poly, walls, items, draw(st.integers(0, 2**31 - 1))


@settings(max_examples=40, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_random_scenes_that_fit_easily(scene):
    poly, walls, items, seed = scene
    res = solve_layout(items, poly, walls, seed=seed)
    assert res.placed.all(), res.report
    assert not np.isnan(res.pos_m).any() and not np.isnan(res.yaw_rad).any()
    assert math.isfinite(res.energy)
    _assert_valid(res, items, poly)


# --- errors a caller can make -------------------------------------------------


def test_bad_item_sizes_raise():
    with pytest.raises(LayoutInputError, match=r"`size_m` must be three positive numbers"):
        LayoutItem("x", "box", (1.0, 0.0, 1.0))
    with pytest.raises(LayoutInputError, match=r"`size_m` must be three positive numbers"):
        LayoutItem("x", "box", (1.0, 1.0))
    with pytest.raises(LayoutInputError, match=r"`pinned` must be \(x_m, y_m, yaw_rad\)"):
        LayoutItem("x", "box", (1.0, 1.0, 1.0), pinned=(0.0, 1.0))
    with pytest.raises(LayoutInputError, match=r"`clearance_front_m` must be a finite number >= 0"):
        LayoutItem("x", "box", (1.0, 1.0, 1.0), clearance_front_m=-1)


def test_bad_requests_raise():
    a = LayoutItem("a", "box", (1.0, 1.0, 1.0))
    with pytest.raises(LayoutInputError, match=r"item ids must be unique; repeated: \['a'\]"):
        solve_layout([a, a], ROOM, ROOM_WALLS)
    with pytest.raises(LayoutInputError, match=r"`items\[0\]` must be a LayoutItem"):
        solve_layout([("a", "box")], ROOM, ROOM_WALLS)
    with pytest.raises(LayoutInputError, match=r"`container` must be a shapely Polygon"):
        solve_layout([a], [(0, 0), (1, 0), (1, 1)], ROOM_WALLS)
    bowtie = shapely.geometry.Polygon([(0, 0), (2, 2), (2, 0), (0, 2)])
    with pytest.raises(LayoutInputError, match=r"`container` is not a valid polygon .*make_valid"):
        solve_layout([a], bowtie, ROOM_WALLS)
    with pytest.raises(LayoutInputError, match=r"`container` has zero area"):
        solve_layout([a], shapely.geometry.Polygon(), ROOM_WALLS)
    with pytest.raises(LayoutInputError, match=r"`forbidden\[0\]` must be a valid shapely Polygon"):
        solve_layout([a], ROOM, ROOM_WALLS, forbidden=[shapely.geometry.Point(1, 1)])
    with pytest.raises(LayoutInputError, match=r"`walls_m` must be a finite array of shape \(k, 2, 2\)"):
        solve_layout([a], ROOM, np.zeros((3, 4)))
    with pytest.raises(LayoutInputError, match=r"`max_iters` and `patience` must be >= 1"):
        solve_layout([a], ROOM, ROOM_WALLS, patience=0)
    with pytest.raises(LayoutInputError, match=r"`margin_m` must be a finite number >= 0"):
        solve_layout([a], ROOM, ROOM_WALLS, margin_m=-0.1)
    with pytest.raises(LayoutInputError, match=r"`starts` must be >= 1 and `restarts` >= 0"):
        solve_layout([a], ROOM, ROOM_WALLS, starts=0)
    with pytest.raises(LayoutInputError, match=r"`wall_merge_m` must be a finite number >= 0"):
        solve_layout([a], ROOM, ROOM_WALLS, wall_merge_m=-1.0)
    with pytest.raises(LayoutInputError, match=r"`rel_tol` must be in \[0, 1\)"):
        solve_layout([a], ROOM, ROOM_WALLS, rel_tol=1.0)
    with pytest.raises(LayoutInputError, match=r"unknown constraint types \['colision'\]"):
        solve_layout([a], ROOM, ROOM_WALLS, weights={"colision": 1.0})
    with pytest.raises(LayoutInputError, match=r"`constraints\[0\]` must be one of Distance, Facing"):
        solve_layout([a], ROOM, ROOM_WALLS, constraints=[("a", "b", 1.0)])
    with pytest.raises(LayoutInputError, match=r"names unknown item or group id\(s\) \['b'\]; known ids: \['a'\]"):
        solve_layout([a], ROOM, ROOM_WALLS, constraints=[Distance("a", "b", 1.0, 2.0)])
    with pytest.raises(LayoutInputError, match=r"names unknown item or group id\(s\) \['tv'\]"):
        solve_layout([LayoutItem("c", "chair", (1, 1, 1), facing="tv")], ROOM, ROOM_WALLS)


def test_bad_constraints_raise():
    with pytest.raises(LayoutInputError, match=r"need 0 <= min_m <= max_m"):
        Distance("a", "b", 2.0, 1.0)
    with pytest.raises(LayoutInputError, match=r"`a` and `b` must be different items"):
        Distance("a", "a", 1.0, 2.0)
    with pytest.raises(LayoutInputError, match=r"an item cannot face itself"):
        Facing("a", "a")
    with pytest.raises(LayoutInputError, match=r"the focus cannot be one of its own members"):
        FocalPoint("tv", ("sofa", "tv"), 2.0)
    with pytest.raises(LayoutInputError, match=r"`sides` must be empty or give -1, 0 or \+1 for each of the 2"):
        TrafficLane(("a", "b"), "door", (0.0, 2.0), sides=(1,))
    with pytest.raises(LayoutInputError, match=r"`sides` must be empty"):
        TrafficLane(("a", "b"), "door", (0.0, 2.0), sides=(1, 2))
    with pytest.raises(LayoutInputError, match=r"need distance_m > 0 and 0 <= tolerance_m <= distance_m"):
        FocalPoint("tv", ("sofa",), 1.0, 2.0)
    with pytest.raises(LayoutInputError, match=r"`clearance_m` must be four numbers >= 0"):
        LayoutItem("x", "box", (1.0, 1.0, 1.0), clearance_m=(0.1, 0.2, 0.3))
    with pytest.raises(LayoutInputError, match=r"`facing` must name another item, not itself"):
        LayoutItem("x", "box", (1.0, 1.0, 1.0), facing="x")


