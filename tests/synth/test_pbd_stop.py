"""The PBD stop rule (plateau against the window's start), energy every k-th iteration, and the
exact-check / report shortcuts of the speed work (issue 5)."""

import math

import numpy as np
import pytest
import shapely.geometry
import shapely.ops

from synth import Distance, LayoutInputError, LayoutItem, solve_layout
from synth.families.group import curve_values, project_curve
from synth.geometry import rect_corners
from synth.checker import check_layout, footprints, navigability

ROOM = shapely.geometry.box(0, 0, 6, 5)
WALLS = np.array([[[0, 0], [6, 0]], [[6, 0], [6, 5]], [[6, 5], [0, 5]], [[0, 5], [0, 0]]], dtype=float)


def _tug_of_war():
    """One box pulled by two pinned ones 4 m apart, each wanting it within 1 m: unsatisfiable, and
    with decreasing stiffnesses the energy creeps down for ever (every state is feasible)."""
    items = [LayoutItem("a", "box", (0.5, 0.5, 0.5), pinned=(1.0, 2.5, 0.0)),
             LayoutItem("b", "box", (0.5, 0.5, 0.5), pinned=(5.0, 2.5, 0.0)),
             LayoutItem("m", "box", (0.5, 0.5, 0.5))]
    cons = [Distance("m", "a", 0.0, 1.0), Distance("m", "b", 0.0, 1.0)]
    return items, cons


def _solve(max_iters, patience, rel_tol, abs_tol, energy_every=1):
    # the two distances form a chain a-m-b; projected link by link (not as one system, which settles
    # the box on the line between the pins within a few sweeps) the energy creeps, as these tests need
    items, cons = _tug_of_war()
    return solve_layout(items, ROOM, WALLS, constraints=cons, seed=3, starts=1, restarts=0, stop_residual=0.0,
                        max_iters=max_iters, patience=patience, rel_tol=rel_tol, abs_tol=abs_tol,
                        energy_every=energy_every, on_failure="report", distance_chains=False)


@pytest.mark.parametrize("rel_tol,abs_tol", [(1e-2, 0.0), (0.0, 1e-4), (1e-3, 1e-5)])
def test_stops_at_the_first_window_whose_best_energy_fell_by_less_than_the_tolerance(rel_tol, abs_tol):
    patience = 10
    run = _solve(2000, patience, rel_tol, abs_tol)
    b = run.iterations
    assert patience < b < 2000
    assert run.report["collisions"] == 0 and run.report["out_of_floor"] == 0

    def best(m):  # the best energy over the states before iterations 1 .. m + 1 (the same trajectory)
        return _solve(m, 10**6, 0.0, 0.0).energy

    assert math.isclose(best(b), run.energy, rel_tol=0, abs_tol=1e-15)  # the returned layout is that best
    assert best(b) >= best(b - patience) * (1 - rel_tol) - abs_tol  # the window that stopped it
    assert best(b - 1) < best(b - 1 - patience) * (1 - rel_tol) - abs_tol  # the one before still improved
    # the paper's rule as written (any decrease is an improvement) runs on through the creep
    assert _solve(2000, patience, 0.0, 0.0).iterations > b


@pytest.mark.parametrize("energy_every", [1, 2, 3])
def test_a_constant_energy_stops_after_patience_iterations_whatever_energy_every(energy_every):
    items = [LayoutItem("a", "box", (0.5, 0.5, 0.5), pinned=(1, 1, 0)),
             LayoutItem("b", "box", (0.5, 0.5, 0.5), pinned=(4, 1, 0))]
    for patience in (5, 17):
        res = solve_layout(items, ROOM, WALLS, constraints=[Distance("a", "b", 0.0, 2.0)], starts=1,
                           patience=patience, energy_every=energy_every)
        assert res.iterations == patience
        assert math.isclose(res.energy, 1.0, abs_tol=1e-9)


@pytest.mark.parametrize("energy_every", [1, 2])
def test_energy_every_k_gives_valid_repeatable_layouts(energy_every):
    items = [LayoutItem("sofa", "sofa", (2.0, 0.9, 0.8), against_wall=True),
             LayoutItem("table", "table", (1.0, 0.6, 0.4))]
    items += [LayoutItem(f"c{k}", "chair", (0.5, 0.5, 0.9)) for k in range(6)]
    cons = [Distance("table", "sofa", 0.4, 0.6, between="footprints")]
    runs = [solve_layout(items, ROOM, WALLS, constraints=cons, seed=5, energy_every=energy_every) for _ in range(2)]
    a, b = runs
    assert np.array_equal(a.pos_m, b.pos_m) and np.array_equal(a.yaw_rad, b.yaw_rad) and a.energy == b.energy
    assert a.report["collisions"] == 0 and a.report["out_of_floor"] == 0 and not a.report["unplaced"]


def test_stop_tolerances_and_energy_every_must_be_valid():
    items, cons = _tug_of_war()
    with pytest.raises(LayoutInputError, match=r"`abs_tol` must be a finite number >= 0"):
        solve_layout(items, ROOM, WALLS, abs_tol=-1e-3)
    with pytest.raises(LayoutInputError, match=r"`abs_tol` must be a finite number >= 0"):
        solve_layout(items, ROOM, WALLS, abs_tol=math.inf)
    for bad in (0, -2, 1.5, True):
        with pytest.raises(LayoutInputError, match=r"`energy_every` must be an integer >= 1"):
            solve_layout(items, ROOM, WALLS, energy_every=bad)


def _random_layouts(count):
    rng = np.random.default_rng(11)
    l_room = shapely.geometry.Polygon([(0, 0), (5, 0), (5, 4), (3, 4), (3, 2), (0, 2)])
    holed = shapely.geometry.box(0, 0, 5, 4).difference(shapely.geometry.box(2, 1.5, 3, 2.5))
    for t in range(count):
        n = int(rng.integers(1, 25))
        yield (rng.uniform(-1, 6, (n, 2)), rng.uniform(-4, 4, n), rng.uniform(0.2, 2.0, (n, 3)),
               l_room if t % 2 else holed, [shapely.geometry.box(1, 0.5, 1.6, 1.4)] if t % 3 else [])


def test_exact_check_matches_a_plain_shapely_overlay():
    for pos, yaw, size, container, forbidden in _random_layouts(120):
        got = check_layout(pos, yaw, size, container, forbidden)
        polys = [shapely.geometry.Polygon(rect_corners(pos[i], float(yaw[i]), 0.5 * size[i, :2]))
                 for i in range(len(pos))]
        forb = shapely.ops.unary_union(forbidden) if forbidden else None
        np.testing.assert_array_equal(got["outside_m2"], [p.difference(container).area for p in polys])
        np.testing.assert_array_equal(got["forbidden_m2"],
                                      [p.intersection(forb).area if forb is not None else 0.0 for p in polys])


def test_footprints_are_the_rect_corners_of_each_row():
    for pos, yaw, size, _, _ in _random_layouts(20):
        for poly, i in zip(footprints(pos, yaw, size), range(len(pos))):
            want = rect_corners(pos[i], float(yaw[i]), 0.5 * size[i, :2])
            np.testing.assert_array_equal(np.asarray(poly.exterior.coords)[:4], want)
    assert footprints(np.zeros((0, 2)), np.zeros(0), np.zeros((0, 3))) == []


def test_navigability_matches_the_union_of_all_footprints():
    for pos, yaw, size, container, _ in _random_layouts(40):
        polys = footprints(pos, yaw, size)
        free = container.difference(shapely.ops.unary_union(polys))
        walk = free.buffer(-0.2, join_style="mitre")
        parts = [g for g in getattr(walk, "geoms", [walk]) if g.area > 0]
        want = max(g.area for g in parts) / sum(g.area for g in parts) if parts else 0.0
        assert math.isclose(navigability(container, polys), want, rel_tol=1e-9, abs_tol=1e-12)


@pytest.mark.parametrize("kind", [0, 1])
def test_curve_projection_without_measuring_moves_the_same(kind):
    rng = np.random.default_rng(kind)
    n = 8
    pos = rng.uniform(0, 3, (n + 1, 2))
    yaw = rng.uniform(-1, 1, n + 1)
    inv = np.ones(n + 1)
    mem = np.arange(n, dtype=np.int64)
    par = np.array([-1.5, 0.0, 1.5, 0.0, 0.0]) if kind == 0 else np.array([0.0, 0.0, 2.0, 0.2, 2.5])
    p1, y1, p2, y2 = pos.copy(), yaw.copy(), pos.copy(), yaw.copy()
    before = curve_values(pos, yaw, n, kind, par, mem, 0.01, 0.5)
    assert project_curve(p1, y1, inv, n, kind, par, mem, 0.01, 0.5, 0.7) == before
    assert project_curve(p2, y2, inv, n, kind, par, mem, 0.01, 0.5, 0.7, False) == (0.0, 0.0)
    assert before[0] > 0.0  # something was projected
    np.testing.assert_array_equal(p1, p2)
    np.testing.assert_array_equal(y1, y2)


def test_polish_clears_a_millimetre_violation_instead_of_a_restart():
    from synth.scenes import tp_picnic

    s = tp_picnic()
    # plain sweeps, no restart: this start ends a hair off (one overlap), which 3 polish sweeps clear
    kw = dict(constraints=s.constraints, groups=s.groups, seed=2, starts=1, restarts=0, on_failure="report",
              chebyshev_rho=0.0)
    plain = solve_layout(s.items, s.container, s.walls_m, **kw)
    polished = solve_layout(s.items, s.container, s.walls_m, polish_iters=20, **kw)
    assert plain.report["out_of_floor"] + plain.report["collisions"] > 0  # the first start ends a hair off
    assert polished.report["out_of_floor"] == 0 and polished.report["collisions"] == 0
    assert plain.iterations < polished.iterations <= plain.iterations + 20
    # a solve that ends feasible is left alone
    items, cons = _tug_of_war()
    a = solve_layout(items, ROOM, WALLS, constraints=cons, seed=1, starts=1)
    b = solve_layout(items, ROOM, WALLS, constraints=cons, seed=1, starts=1, polish_iters=20)
    assert np.array_equal(a.pos_m, b.pos_m) and a.iterations == b.iterations


def test_polish_iters_must_be_an_integer_at_least_zero():
    items, cons = _tug_of_war()
    for bad in (-1, 2.5, False):
        with pytest.raises(LayoutInputError, match=r"`polish_iters` must be an integer >= 0"):
            solve_layout(items, ROOM, WALLS, polish_iters=bad)
