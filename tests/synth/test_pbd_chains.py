"""Chains of centre distances projected as one linearised system (issue 5's Theater-2 rows)."""

import numpy as np
import pytest

from synth import solve_layout
from synth.families.distance import distance_chains, project_distance, project_distance_chain

from pbd_helpers import rope_of_chairs


def _chain(rng, m, lo, hi):
    pos = rng.uniform(-2, 2, (m + 1, 2))
    w = rng.uniform(0.2, 2.0, m + 1)
    lim = np.column_stack([np.full(m, lo), np.full(m, hi)])
    return pos, w, np.arange(m + 1, dtype=np.int64), lim


def _lengths(pos, nodes):
    return np.linalg.norm(pos[nodes[1:]] - pos[nodes[:-1]], axis=1)


def test_one_link_is_the_pairwise_projection():
    rng = np.random.default_rng(0)
    for _ in range(20):
        pos, w, nodes, lim = _chain(rng, 1, 0.6, 0.9)
        a, b = pos.copy(), pos.copy()
        k = rng.uniform(0.2, 1.0)
        assert project_distance_chain(a, w, nodes, lim, k)
        project_distance(b, w, 1, 0, lim[0, 0], lim[0, 1], False, k)
        np.testing.assert_allclose(a, b, atol=1e-13)


def test_a_straight_chain_is_solved_in_one_projection():
    # along a line the constraints are linear in the motion along it: the linearised system is exact
    rng = np.random.default_rng(1)
    for _ in range(10):
        m = int(rng.integers(2, 30))
        x = np.cumsum(rng.uniform(0.1, 2.0, m + 1))
        pos = np.column_stack([x, np.zeros(m + 1)])
        w = rng.uniform(0.2, 2.0, m + 1)
        nodes = np.arange(m + 1, dtype=np.int64)
        lim = np.full((m, 2), 0.6)
        before = (pos / w[:, None]).sum(0)
        assert project_distance_chain(pos, w, nodes, lim, 1.0)
        np.testing.assert_allclose(_lengths(pos, nodes), 0.6, atol=1e-12)
        # internal corrections: the mass-weighted centre stays where it was
        np.testing.assert_allclose((pos / w[:, None]).sum(0), before, atol=1e-9)


def test_a_bent_chain_converges_in_a_few_projections_where_link_by_link_needs_many():
    rng = np.random.default_rng(2)
    m = 20
    pos0, w, nodes, lim = _chain(rng, m, 0.6, 0.6)
    chain, single = pos0.copy(), pos0.copy()
    n_chain = n_single = None
    for sweep in range(1, 2001):
        if n_chain is None:
            project_distance_chain(chain, w, nodes, lim, 1.0)
            if np.abs(_lengths(chain, nodes) - 0.6).max() < 1e-6:
                n_chain = sweep
        if n_single is None:
            for a in range(m):
                project_distance(single, w, a + 1, a, 0.6, 0.6, False, 1.0)
            if np.abs(_lengths(single, nodes) - 0.6).max() < 1e-6:
                n_single = sweep
    assert n_chain is not None and n_chain <= 10, n_chain
    assert n_single is None or n_single > 5 * n_chain, (n_single, n_chain)


def test_links_inside_their_range_and_pinned_particles_do_not_move():
    pos = np.array([[0.0, 0.0], [1.0, 0.0], [1.5, 0.0], [4.0, 0.0], [4.1, 0.3]])
    w = np.array([1.0, 1.0, 1.0, 0.0, 1.0])
    nodes = np.arange(5, dtype=np.int64)
    lim = np.array([[0.5, 2.0], [0.4, 0.6], [1.0, 1.5], [0.2, 0.5]])  # links 0, 1 and 3 hold; link 2 is too long
    out = pos.copy()
    assert project_distance_chain(out, w, nodes, lim, 1.0)
    np.testing.assert_array_equal(out[[0, 1, 3, 4]], pos[[0, 1, 3, 4]])  # node 3 is pinned
    assert np.linalg.norm(out[3] - out[2]) == pytest.approx(1.5, abs=1e-12)


def test_a_singular_chain_is_refused_untouched():
    # a free particle between two pinned ones on a line: two links, one degree of freedom along them
    pos = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    out = pos.copy()
    assert not project_distance_chain(out, np.array([0.0, 1.0, 0.0]), np.arange(3, dtype=np.int64),
                                      np.full((2, 2), 0.6), 1.0)
    np.testing.assert_array_equal(out, pos)


def test_a_chain_with_nothing_to_correct_is_left_alone():
    pos = np.array([[0.0, 0.0], [3.0, 0.0], [3.5, 0.0]])
    out = pos.copy()
    assert project_distance_chain(out, np.zeros(3), np.arange(3, dtype=np.int64), np.full((2, 2), 1.0), 1.0)
    np.testing.assert_array_equal(out, pos)


def _idx(pairs):
    return np.array(pairs, dtype=np.int64).reshape(-1, 2)


def test_only_simple_paths_of_free_centre_distances_become_chains():
    # 0-1-2-3 a path; 4-5-6-4 a cycle; 7-8, 7-9, 7-10 a star; 11-12 a lone link; 13-14-15 with an anchored link;
    # 16-17-18 with a footprint gap; 19-20 twice
    idx = _idx([(0, 1), (2, 1), (2, 3), (4, 5), (5, 6), (6, 4), (7, 8), (7, 9), (7, 10), (11, 12), (13, 14),
                (14, 15), (16, 17), (17, 18), (19, 20), (20, 19), (21, 22), (22, 23)])
    anchor = np.zeros(len(idx), bool)
    anchor[11] = True
    mode = np.zeros(len(idx), np.int64)
    mode[13] = 1
    lim = np.column_stack([np.arange(len(idx)), np.arange(len(idx)) + 0.5]).astype(float)  # row q: (q, q + 0.5)
    chained, ptr, mem, chain_lim = distance_chains(idx, lim, anchor, mode)
    chains = [list(mem[a:b]) for a, b in zip(ptr[:-1], ptr[1:])]
    assert chains == [[0, 1, 2, 3], [21, 22, 23]]
    assert list(np.flatnonzero(chained)) == [0, 1, 2, 16, 17]
    # each link's limits, aligned with the particle it leaves; a chain's last row is unused
    np.testing.assert_array_equal(chain_lim[:, 0], [0, 1, 2, 0, 16, 17, 0])
    np.testing.assert_array_equal(chain_lim[[0, 1, 2, 4, 5], 1], [0.5, 1.5, 2.5, 16.5, 17.5])
    off = distance_chains(idx, lim, anchor, mode, enabled=False)
    assert not off[0].any() and list(off[1]) == [0] and len(off[2]) == 0 and off[3].shape == (0, 2)


def _chains_by_the_rule(idx, lim, anchor, mode):
    """The chain rule written out on Python sets and lists: the reference for the compiled search."""
    idx = idx.tolist()
    adj: dict = {}
    for q, (i, j) in enumerate(idx):
        if mode[q] == 0 and not anchor[q] and i != j:
            adj.setdefault(i, []).append((j, q))
            adj.setdefault(j, []).append((i, q))
    seen, chains, rows = set(), [], []
    for start in sorted(adj):
        if start in seen:
            continue
        comp, stack = {start}, [start]
        while stack:
            for v, _ in adj[stack.pop()]:
                if v not in comp:
                    comp.add(v)
                    stack.append(v)
        seen |= comp
        edges = {q for v in comp for _, q in adj[v]}
        ends = [v for v in comp if len(adj[v]) == 1]
        pairs = {tuple(sorted(idx[q])) for q in edges}
        if len(edges) < 2 or len(edges) != len(comp) - 1 or len(pairs) != len(edges) or len(ends) != 2 \
                or any(len(adj[v]) > 2 for v in comp):
            continue
        v, prev, chain = min(ends), -1, []
        while True:
            chain.append(v)
            nxt = [(u, q) for u, q in adj[v] if u != prev]
            if not nxt:
                rows.append(-1)
                break
            rows.append(nxt[0][1])
            prev, v = v, nxt[0][0]
        chains.append(chain)
    rows = np.array(rows, dtype=np.int64)
    chain_lim = np.zeros((len(rows), 2))
    chain_lim[rows >= 0] = lim[rows[rows >= 0]]
    return chains, sorted(int(q) for q in rows if q >= 0), chain_lim


@pytest.mark.parametrize("seed", range(40))
def test_chains_match_the_rule_on_random_graphs(seed):
    # sparse random graphs over a few particles: paths, cycles, stars, repeated pairs, self links, anchors, gaps
    rng = np.random.default_rng(seed)
    nodes = int(rng.integers(2, 30))
    d = int(rng.integers(0, 2 * nodes))
    idx = rng.integers(0, nodes, (d, 2)).astype(np.int64)
    if seed % 2:  # plus a long path through shuffled particles, so that chains are common
        perm = rng.permutation(nodes)
        idx = np.concatenate([idx, np.column_stack([perm[:-1], perm[1:]])]).astype(np.int64)
    anchor = rng.random(len(idx)) < 0.1
    mode = (rng.random(len(idx)) < 0.1).astype(np.int64)
    lim = rng.uniform(0.0, 2.0, (len(idx), 2))
    chained, ptr, mem, chain_lim = distance_chains(idx, lim, anchor, mode)
    want_chains, want_rows, want_lim = _chains_by_the_rule(idx, lim, anchor, mode)
    assert [mem[a:b].tolist() for a, b in zip(ptr[:-1], ptr[1:])] == want_chains
    assert np.flatnonzero(chained).tolist() == want_rows
    np.testing.assert_array_equal(chain_lim, want_lim)
    assert chained.dtype == bool and ptr.dtype == mem.dtype == np.int64


def test_a_rope_of_chairs_settles_in_fewer_sweeps_and_to_a_lower_energy_with_chains():
    # 20 chairs 0.6 m apart between two pinned ones 11.4 m apart: the one layout is a straight row
    items, room, walls, cons = rope_of_chairs()
    for seed in (0, 1):
        runs = {chains: solve_layout(items, room, walls, constraints=cons, seed=seed, starts=1, collision="off",
                                     on_failure="report", distance_chains=chains, chebyshev_rho=0.0)
                for chains in (True, False)}
        assert runs[True].energy < 0.1 * runs[False].energy, (runs[True].energy, runs[False].energy)
        assert runs[True].iterations < runs[False].iterations, (runs[True].iterations, runs[False].iterations)
        gaps = np.linalg.norm(np.diff(runs[True].pos_m, axis=0), axis=1)
        np.testing.assert_allclose(gaps, 0.6, atol=1e-3)
        assert runs[True].report["out_of_floor"] == 0


def test_theater_2_tiers_settle_with_chains():
    # the paper's Theater-2 (arcs, no pathway): nine tiers of 20 chairs, each a chain of equal spacings;
    # link by link seeds 0 and 2 run to (nearly) max_iters with energies 0.04-0.06, as one system they
    # settle below 1e-3 in 552 and 256 (plain sweeps: the Chebyshev weights speed up both,
    # test_pbd_chebyshev.py)
    from synth.scenes import build_scene

    scene = build_scene("theater-2-arc-0")
    for seed in (0, 2):
        runs = {chains: solve_layout(scene.items, scene.container, scene.walls_m, constraints=scene.constraints,
                                     groups=scene.groups, seed=seed, starts=1, on_failure="report",
                                     distance_chains=chains, chebyshev_rho=0.0, **scene.options)
                for chains in (True, False)}
        assert runs[True].energy < 1e-3 < runs[False].energy, (runs[True].energy, runs[False].energy)
        assert runs[True].iterations < 0.5 * runs[False].iterations, (runs[True].iterations, runs[False].iterations)
        assert runs[True].report["out_of_floor"] == 0
