"""Broad phase, early stop and warm start of the PBD solver (the speed work of issue 5)."""

import math

import numpy as np
import pytest
import shapely.geometry

from synth import FocalPoint, HeatPoint, LayoutInputError, LayoutItem, solve_layout
from synth.warmstart import warm_start
from synth.broadphase import candidate_pairs, grid_pairs, typical_radius
from synth.scenes import theater1

ROOM = shapely.geometry.box(0, 0, 6, 5)
WALLS = np.array([[[0, 0], [6, 0]], [[6, 0], [6, 5]], [[6, 5], [0, 5]], [[0, 5], [0, 0]]], dtype=float)


def _brute(pos, radius):
    d = np.linalg.norm(pos[:, None] - pos[None], axis=-1)
    n = len(pos)
    return {(i, j) for i in range(n) for j in range(i + 1, n)
            if radius[i] > 0 and radius[j] > 0 and d[i, j] < radius[i] + radius[j]}


@pytest.mark.parametrize("case", ["mixed", "line", "clustered", "skin"])
def test_grid_pairs_match_brute_force_with_big_and_ghost_particles(case):
    rng = np.random.default_rng(hash(case) % 1000)
    n = 400
    if case == "line":  # all on one line: a degenerate grid
        pos = np.column_stack([rng.uniform(0, 50, n), np.full(n, 2.0)])
    elif case == "clustered":
        pos = rng.normal(0, 0.3, (n, 2))
    else:
        pos = rng.uniform(0, 15, (n, 2))
    radius = rng.uniform(0.1, 0.4, n)
    radius[rng.choice(n, 5, replace=False)] = rng.uniform(2.0, 4.0, 5)  # a few stages and carousels
    radius[rng.choice(n, 20, replace=False)] = 0.0  # group particles
    got = candidate_pairs(pos, radius)
    pairs = [tuple(p) for p in got.tolist()]
    assert len(pairs) == len(set(pairs))  # each pair once
    assert all(i < j for i, j in pairs)
    assert set(pairs) == _brute(pos, radius)
    if case == "skin":  # a larger typical radius than the true one only coarsens the grid
        assert {tuple(p) for p in grid_pairs(pos, radius, 3.0 * typical_radius(radius)).tolist()} == set(pairs)


def test_typical_radius_ignores_ghosts():
    assert typical_radius(np.zeros(4)) == 0.0
    assert typical_radius(np.array([0.0, 0.0, 1.0, 2.0, 3.0])) == 3.0


def _focal_scene():
    items = [LayoutItem("tv", "tv", (1.6, 0.4, 0.6), pinned=(3.0, 0.3, 0.0))]
    items += [LayoutItem(f"c{k}", "chair", (0.5, 0.5, 0.9)) for k in range(6)]
    cons = [FocalPoint("tv", tuple(it.id for it in items[1:]), 2.5, 0.1),
            HeatPoint(("c0",), (1.0, 3.0))]
    return items, cons


def test_stop_residual_ends_early_with_every_residual_below_it():
    items = [LayoutItem("tv", "tv", (1.6, 0.4, 0.6), pinned=(3.0, 0.3, 0.0))]
    items += [LayoutItem(f"c{k}", "chair", (0.5, 0.5, 0.9)) for k in range(10)]
    items += [LayoutItem("sofa", "sofa", (2.0, 0.9, 0.8), against_wall=True)]
    cons = [FocalPoint("tv", tuple(f"c{k}" for k in range(10)), 2.5, 0.05)]
    kw = dict(constraints=cons, seed=1, starts=1, warm_start=False)
    full = solve_layout(items, ROOM, WALLS, stop_residual=0.0, **kw)
    early = solve_layout(items, ROOM, WALLS, stop_residual=1e-3, **kw)
    for r in (full, early):
        assert r.report["collisions"] == 0 and r.report["out_of_floor"] == 0 and not r.report["unplaced"]
    assert early.iterations < full.iterations
    assert max(v["max"] for v in early.report["residuals"].values()) <= 1e-3
    assert early.energy > full.energy  # it stopped before the paper's rule would have


def test_stop_residual_must_be_a_number_at_least_zero():
    items, cons = _focal_scene()
    with pytest.raises(LayoutInputError, match=r"`stop_residual` must be a finite number >= 0"):
        solve_layout(items, ROOM, WALLS, stop_residual=-1.0)
    with pytest.raises(LayoutInputError, match=r"`stop_residual` must be a finite number >= 0"):
        solve_layout(items, ROOM, WALLS, stop_residual=math.nan)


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


def test_default_starts_follow_the_scene_size():
    s = theater1(60)  # 61 objects: two starts
    kw = dict(constraints=s.constraints, seed=2, stop_residual=0.0)  # no start settles: all are run
    auto = solve_layout(s.items, s.container, s.walls_m, **kw)
    two = solve_layout(s.items, s.container, s.walls_m, starts=2, **kw)
    three = solve_layout(s.items, s.container, s.walls_m, starts=3, **kw)
    assert np.array_equal(auto.pos_m, two.pos_m) and auto.iterations == two.iterations
    assert auto.report["solves"] == 2 and three.report["solves"] == 3


def test_a_start_that_settles_ends_the_search():
    s = theater1(60)  # settles (every residual under stop_residual) from its first start
    kw = dict(constraints=s.constraints, seed=2)
    one = solve_layout(s.items, s.container, s.walls_m, starts=1, **kw)
    five = solve_layout(s.items, s.container, s.walls_m, starts=5, **kw)
    assert five.report["solves"] == 1 and np.array_equal(one.pos_m, five.pos_m)
    assert max(r["max"] for r in five.report["residuals"].values()) <= 1e-3
