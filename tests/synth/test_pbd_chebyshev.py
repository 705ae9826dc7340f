"""Chebyshev acceleration of the PBD sweeps (issue 5's solver speed): same problem, same checks, a shorter path."""

import math
import statistics

import numpy as np
import pytest
import shapely.geometry

from synth import LayoutInputError, LayoutItem, solve_layout
from synth.scenes import build_scene

from pbd_helpers import rope_of_chairs


def _solve(scene, seed, **kw):
    return solve_layout(scene.items, scene.container, scene.walls_m, constraints=scene.constraints,
                        groups=scene.groups, seed=seed, starts=1, on_failure="report", **scene.options, **kw)


def test_off_and_a_delay_past_the_last_iteration_are_the_plain_sweeps():
    scene = build_scene("living-room")
    plain = _solve(scene, 0, chebyshev_rho=0.0)
    late = _solve(scene, 0, chebyshev_rho=0.95, chebyshev_delay=10_000)
    assert plain.iterations == late.iterations
    np.testing.assert_array_equal(plain.pos_m, late.pos_m)
    np.testing.assert_array_equal(plain.yaw_rad, late.yaw_rad)
    assert plain.energy == late.energy


def test_a_rope_projected_link_by_link_gets_further_in_the_same_sweeps():
    # 20 chairs 0.6 m apart between two pins 11.4 m apart, links one by one: the slow mode of
    # Gauss-Seidel on a chain (about m^2 sweeps) is what the Chebyshev weights shorten: after 400
    # sweeps the energy is 3 to 6 times lower (seeds 0 and 1)
    items, room, walls, cons = rope_of_chairs()
    for seed in (0, 1):
        runs = {rho: solve_layout(items, room, walls, constraints=cons, seed=seed, starts=1, collision="off",
                                  on_failure="report", distance_chains=False, max_iters=400, patience=400,
                                  rel_tol=0.0, abs_tol=0.0, stop_residual=0.0, chebyshev_rho=rho)
                for rho in (0.0, 0.95)}
        assert runs[0.95].energy < 0.5 * runs[0.0].energy, (runs[0.95].energy, runs[0.0].energy)
        assert runs[0.95].report["out_of_floor"] == 0


@pytest.mark.parametrize("key", ["living-room", "tp-bedroom", "tp-picnic"])
def test_paper_scenes_stay_valid_and_need_fewer_sweeps(key):
    # iteration counts, not seconds: the same seeds give the same counts on any machine
    scene = build_scene(key)
    fast = [_solve(scene, seed) for seed in range(4)]
    plain = [_solve(scene, seed, chebyshev_rho=0.0) for seed in range(4)]
    for r in fast:
        assert r.report["collisions"] == 0 and r.report["out_of_floor"] == 0 and not r.report["unplaced"]
        assert math.isfinite(r.energy) and np.isfinite(r.pos_m).all()
    med = statistics.median
    assert med(r.iterations for r in fast) < med(r.iterations for r in plain)
    # both end where the stop rule sees a plateau, at energies of 1e-3 to 1e-1 here; over 12 seeds the
    # accelerated medians are the lower ones on these scenes, over 4 living-room's is 0.011 against 0.003
    assert med(r.energy for r in fast) <= 2 * med(r.energy for r in plain) + 0.01


@pytest.mark.parametrize("kw", [{"chebyshev_rho": 1.0}, {"chebyshev_rho": -0.1}, {"chebyshev_rho": float("nan")},
                                {"chebyshev_rho": "0.9"}, {"chebyshev_delay": 1}, {"chebyshev_delay": 2.5},
                                {"chebyshev_delay": True}])
def test_chebyshev_settings_must_be_valid(kw):
    room = shapely.geometry.box(0, 0, 4, 4)
    with pytest.raises(LayoutInputError, match="chebyshev"):
        solve_layout([LayoutItem("a", "chair", (0.5, 0.5, 0.9))], room, np.zeros((0, 2, 2)), **kw)
