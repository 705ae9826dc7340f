"""synth.config: SolveConfig holds the solver's settings; solve_layout's keywords override its fields."""

import dataclasses

import numpy as np
import pytest
import shapely.geometry

from synth import LayoutInputError, LayoutItem, SolveConfig, solve_layout

ROOM = shapely.geometry.box(0, 0, 4, 3)
WALLS = np.array([[[0, 0], [4, 0]], [[4, 0], [4, 3]]], dtype=float)
ITEMS = [LayoutItem("sofa", "sofa", (2.0, 0.9, 0.8), against_wall=True), LayoutItem("table", "table", (1.0, 0.6, 0.4))]


def test_a_config_and_its_keywords_give_the_same_layout():
    cfg = SolveConfig(seed=3, max_iters=300, starts=1)
    a = solve_layout(ITEMS, ROOM, WALLS, config=cfg)
    b = solve_layout(ITEMS, ROOM, WALLS, seed=3, max_iters=300, starts=1)
    c = solve_layout(ITEMS, ROOM, WALLS, config=dataclasses.replace(cfg, seed=0), seed=3)  # keywords win
    for r in (b, c):
        assert r.pos_m.tobytes() == a.pos_m.tobytes() and r.energy == a.energy


def test_config_is_frozen_and_defaults_starts_by_size():
    cfg = SolveConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.seed = 1
    assert [cfg.starts_for(n) for n in (10, 49, 50, 199, 200)] == [3, 3, 2, 2, 1]
    assert SolveConfig(starts=5).starts_for(500) == 5


def test_bad_settings_raise_where_they_are_made():
    with pytest.raises(LayoutInputError, match=r"`energy_every` must be an integer >= 1"):
        SolveConfig(energy_every=0)
    with pytest.raises(LayoutInputError, match=r"`chebyshev_delay` must be an integer >= 2"):
        SolveConfig(chebyshev_delay=1)
    with pytest.raises(LayoutInputError, match=r"`chebyshev_rho` must be a number in \[0, 1\)"):
        SolveConfig(chebyshev_rho=True)
    with pytest.raises(LayoutInputError, match=r"`solver` must be 'pbd' or 'sa'"):
        SolveConfig(solver="ga")
    with pytest.raises(LayoutInputError, match=r"`collision` must be 'obb', 'sphere' or 'off'"):
        SolveConfig(collision="aabb")
    with pytest.raises(LayoutInputError, match=r"unknown constraint types \['stiff'\]"):
        SolveConfig(stiffness={"stiff": (1.0, 1.0, "constant")})


def test_an_unknown_keyword_is_a_type_error():
    with pytest.raises(TypeError, match="max_iter"):
        solve_layout(ITEMS, ROOM, WALLS, max_iter=10)
