"""synth.policy: starts, the early stop on every residual and when a start that settles ends the search."""

import math

import numpy as np
import pytest
import shapely.geometry

from synth import FocalPoint, LayoutInputError, LayoutItem, solve_layout
from synth.scenes import theater1

ROOM = shapely.geometry.box(0, 0, 6, 5)
WALLS = np.array([[[0, 0], [6, 0]], [[6, 0], [6, 5]], [[6, 5], [0, 5]], [[0, 5], [0, 0]]], dtype=float)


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
    items = [LayoutItem("a", "box", (1.0, 1.0, 1.0))]
    with pytest.raises(LayoutInputError, match=r"`stop_residual` must be a finite number >= 0"):
        solve_layout(items, ROOM, WALLS, stop_residual=-1.0)
    with pytest.raises(LayoutInputError, match=r"`stop_residual` must be a finite number >= 0"):
        solve_layout(items, ROOM, WALLS, stop_residual=math.nan)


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
