"""synth.sa: the simulated-annealing baseline anneals the energy of eq. (1) that PBD measures."""

import math

import numpy as np
import shapely.geometry

from synth import Distance, HeatPoint, LayoutItem, SolveConfig, solve_layout, solve_layout_sa
from synth.pbd import evaluate
from synth.problem import build_problem, prepare_request
from synth.sa import run_sa, sa_units

ROOM = shapely.geometry.box(0, 0, 6, 5)
WALLS = np.array([[[0, 0], [6, 0]], [[6, 0], [6, 5]], [[6, 5], [0, 5]], [[0, 5], [0, 0]]], dtype=float)


def _overlapping_pair():
    """Two free 1 m boxes 0.6 m apart (0.4 m overlap) with a centre distance of at most 0.2 m."""
    items = [LayoutItem("a", "box", (1.0, 1.0, 0.5)), LayoutItem("b", "box", (1.0, 1.0, 0.5))]
    req = prepare_request(items, ROOM, WALLS, (), [Distance("a", "b", 0.0, 0.2)], (), SolveConfig())
    P = build_problem(req, np.ones(2, dtype=bool)).P
    pos = np.array([[1.0, 1.0], [1.6, 1.0]])
    return P, pos, np.zeros(2), 0.25 * np.ones(2)


def _anneal(P, pos, yaw, z, iters, seed):
    units, sub_ptr, sub_mem = sa_units(P)
    return run_sa(pos, yaw, z, P, units, sub_ptr, sub_mem, 0.5, 1.0, iters, 1500, 1e-3, seed)


def test_sa_measures_eq1_on_a_fixed_state():
    P, pos, yaw, z = _overlapping_pair()
    bp, by, e, iters, accepted = _anneal(P, pos, yaw, z, 0, 0)  # no step: the start's energy
    # eq. (1) by hand: collision depth 0.4 (weight 150), distance 0.6 - 0.2 = 0.4 (weight 1)
    assert iters == 0 and accepted == 0
    assert math.isclose(e, math.sqrt(150.0 * 0.4**2 + 1.0 * 0.4**2), rel_tol=1e-12)
    assert e == evaluate(pos, yaw, z, P)[0]  # PBD's energy, to the bit
    assert np.array_equal(bp, pos) and np.array_equal(by, yaw)


def test_sa_lowers_the_energy_and_returns_the_state_it_scores():
    P, pos, yaw, z = _overlapping_pair()
    e0 = evaluate(pos, yaw, z, P)[0]
    bp, by, e, iters, accepted = _anneal(P, pos, yaw, z, 3000, 1)
    assert 0 < iters <= 3000 and accepted > 0
    assert e < 0.5 * e0
    assert e == evaluate(bp, by, z, P)[0]
    assert np.array_equal(pos, [[1.0, 1.0], [1.6, 1.0]])  # the start is copied, not moved


def test_sa_is_deterministic_per_seed():
    P, pos, yaw, z = _overlapping_pair()
    a = _anneal(P, pos, yaw, z, 500, 7)
    b = _anneal(P, pos, yaw, z, 500, 7)
    c = _anneal(P, pos, yaw, z, 500, 8)
    assert a[0].tobytes() == b[0].tobytes() and a[1].tobytes() == b[1].tobytes() and a[2:] == b[2:]
    assert a[0].tobytes() != c[0].tobytes()


def test_sa_units_carry_what_stands_on_them_and_skip_the_pinned():
    items = [LayoutItem("t", "table", (1.0, 1.0, 0.7)), LayoutItem("v", "vase", (0.2, 0.2, 0.3)),
             LayoutItem("p", "pillar", (0.3, 0.3, 2.0), pinned=(5.0, 4.0, 0.0))]
    from synth import Stack

    req = prepare_request(items, ROOM, WALLS, (), [Stack("v", "t")], (), SolveConfig())
    P = build_problem(req, np.ones(3, dtype=bool)).P
    units, sub_ptr, sub_mem = sa_units(P)
    assert units.tolist() == [0, 1]  # the pinned pillar never moves
    assert sorted(sub_mem[sub_ptr[0]:sub_ptr[1]].tolist()) == [0, 1]  # moving the table carries the vase


def test_sa_baseline_runs_on_the_same_energy():
    items = [LayoutItem("sofa", "sofa", (2.0, 0.9, 0.8), against_wall=True),
             LayoutItem("table", "table", (1.0, 0.6, 0.4)), LayoutItem("lamp", "lamp", (0.3, 0.3, 1.5))]
    cons = [Distance("table", "sofa", 0.4, 0.6, between="footprints"), HeatPoint(("lamp",), (5.0, 4.0))]
    sa = solve_layout_sa(items, ROOM, WALLS, constraints=cons, starts=1, sa_iters=3000, on_failure="report")
    pbd = solve_layout(items, ROOM, WALLS, constraints=cons, starts=1)
    assert np.all(np.isfinite(sa.pos_m)) and sa.iterations <= 3000
    assert pbd.energy <= sa.energy + 1e-9
    assert sa.report["residuals"].keys() == pbd.report["residuals"].keys()
    again = solve_layout_sa(items, ROOM, WALLS, constraints=cons, starts=1, sa_iters=3000, on_failure="report")
    assert again.pos_m.tobytes() == sa.pos_m.tobytes() and again.energy == sa.energy
