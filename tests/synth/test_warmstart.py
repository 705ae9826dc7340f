"""synth.warmstart: initial poses near heat points and on focal-point rings, spread over the free arcs."""

import math

import numpy as np
import pytest
import shapely.geometry

from synth import FocalPoint, HeatPoint, LayoutItem, solve_layout
from synth.scenes import theater1
from synth.warmstart import ring_runs, spread, warm_start

ROOM = shapely.geometry.box(0, 0, 6, 5)


def _front(yaw):
    return np.array([-math.sin(yaw), math.cos(yaw)])


def _focal_scene():
    items = [LayoutItem("tv", "tv", (1.6, 0.4, 0.6), pinned=(3.0, 0.3, 0.0))]
    items += [LayoutItem(f"c{k}", "chair", (0.5, 0.5, 0.9)) for k in range(6)]
    cons = [FocalPoint("tv", tuple(it.id for it in items[1:]), 2.5, 0.1),
            HeatPoint(("c0",), (1.0, 3.0))]
    return items, cons


def test_warm_start_puts_focal_members_on_their_ring_facing_the_focus():
    items, cons = _focal_scene()
    index = {it.id: k for k, it in enumerate(items)}
    p = np.zeros((len(items), 2))
    y = np.zeros(len(items))
    p[0] = (3.0, 0.3)
    free = {it.id for it in items[1:]}
    warm_start(p, y, index, free, {"tv"}, [cons[1]], [cons[0]], ROOM, np.random.default_rng(0))
    assert np.linalg.norm(p[1] - (1.0, 3.0)) < 1e-12  # the heat point's object, alone: on its target
    ring = p[2:]
    np.testing.assert_allclose(np.linalg.norm(ring - (3.0, 0.3), axis=1), 2.5, atol=1e-9)
    assert all(ROOM.contains(shapely.geometry.Point(q)) for q in ring)
    d = (3.0, 0.3) - ring
    facing = (y[2:] - np.arctan2(-d[:, 0], d[:, 1]) + math.pi) % (2 * math.pi) - math.pi
    np.testing.assert_allclose(facing, 0.0, atol=1e-9)
    gaps = np.linalg.norm(np.diff(ring, axis=0), axis=1)
    assert gaps.min() > 0.5  # spread over the arc, not piled up


def test_warm_start_leaves_members_of_an_unplaced_focus_random():
    items, cons = _focal_scene()
    index = {it.id: k for k, it in enumerate(items)}
    p = np.full((len(items), 2), 7.0)
    y = np.zeros(len(items))
    warm_start(p, y, index, {it.id for it in items}, set(), [], [cons[0]], ROOM, np.random.default_rng(0))
    assert (p == 7.0).all()  # the focus is neither pinned nor placed by a heat point


def test_warm_started_theater_is_deterministic_and_valid():
    s = theater1(60)
    a = solve_layout(s.items, s.container, s.walls_m, constraints=s.constraints, seed=4, starts=1)
    b = solve_layout(s.items, s.container, s.walls_m, constraints=s.constraints, seed=4, starts=1)
    cold = solve_layout(s.items, s.container, s.walls_m, constraints=s.constraints, seed=4, starts=1,
                        warm_start=False)
    assert np.array_equal(a.pos_m, b.pos_m) and np.array_equal(a.yaw_rad, b.yaw_rad)
    assert a.report["collisions"] == 0 and a.report["out_of_floor"] == 0 and not a.report["unplaced"]
    assert a.report["residuals"]["distance"]["max"] < 0.01
    assert a.iterations < cold.iterations


def test_ring_runs_and_spread_split_a_circular_ring_in_order():
    ok = np.array([1, 1, 0, 0, 1, 1, 1, 0, 1, 1], dtype=bool)  # the last run wraps into the first
    assert ring_runs(ok) == [(4, 3), (8, 4)]
    assert ring_runs(np.ones(6, dtype=bool)) == [(0, 6)]
    assert spread(4, [3, 4]) == [2, 2] and spread(5, [1, 1, 2]) == [1, 1, 3] and sum(spread(7, [5, 1, 3])) == 7
    assert ring_runs(np.zeros(5, dtype=bool)) == []


def _runs_by_walking(ok):
    """The circular runs of True found by walking the ring from just after its first False."""
    ok = [bool(v) for v in ok]
    n = len(ok)
    if all(ok):
        return [(0, n)]
    k0 = ok.index(False) + 1
    runs, a = [], None
    for t in range(n):
        i = (k0 + t) % n
        if ok[i] and a is None:
            a = [i, 0]
        if ok[i]:
            a[1] += 1
        elif a is not None:
            runs.append(tuple(a))
            a = None
    if a is not None:
        runs.append(tuple(a))
    return runs


@pytest.mark.parametrize("seed", range(30))
def test_ring_runs_match_a_walk_round_the_ring(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 60))
    ok = rng.random(n) < rng.uniform(0.1, 0.95)
    assert ring_runs(ok) == _runs_by_walking(ok)


def test_focal_members_start_on_the_ring_clear_of_a_long_focus():
    """Four chairs on a 0.85 m ring round a 1.8 x 0.8 table start two by two along its long sides, where the
    ring is clear of the table: at its ends a chair would stand inside the table and be pushed off the ring."""
    room = shapely.geometry.box(0, 0, 8, 6)
    chairs = [f"c{k}" for k in range(4)]
    index = {"table": 0, **{c: k + 1 for k, c in enumerate(chairs)}}
    half = np.array([[0.9, 0.4]] + [[0.225, 0.225]] * 4)
    fp = FocalPoint("table", tuple(chairs), 0.85, 0.25)
    for seed in range(10):
        rng = np.random.default_rng(seed)
        p = np.zeros((5, 2))
        y = np.zeros(5)
        p[0] = (4.0, 3.0)
        y[0] = rng.uniform(0, 2 * np.pi)
        warm_start(p, y, index, set(chairs), {"table"}, [], [fp], room, rng, half)
        c, s = math.cos(y[0]), math.sin(y[0])
        d = p[1:] - p[0]
        u, v = c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]
        assert np.allclose(np.hypot(u, v), 0.85)
        assert np.all(np.abs(v) >= 0.4 + 0.225) and sorted(np.sign(v)) == [-1, -1, 1, 1]
        for k in range(4):  # facing the table
            assert _front(y[k + 1]) @ (-d[k]) / 0.85 > 0.999
