"""synth.broadphase: the uniform grid finds exactly the pairs whose bounding circles overlap."""

import numpy as np
import pytest

from synth.broadphase import candidate_pairs, grid_pairs, typical_radius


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
