"""synth.borrow: views that own nothing, for the solvers' loops."""

from __future__ import annotations

import sys
from collections import namedtuple

import numba
import numpy as np

from synth.borrow import borrowed

Pair = namedtuple("Pair", ["a", "b", "k"])


@numba.njit
def _scale_through_view(owner, f):
    v = borrowed(owner)
    for i in range(v.shape[0]):
        v[i] *= f
    return v.sum()


@numba.njit
def _sum_tuple(t):
    b = borrowed(t)
    return b.a.sum() + b.b[1, 0] + b.k


@numba.njit
def _same_data(a):
    return borrowed(a).ctypes.data == a.ctypes.data


@numba.njit
def _tuple_with_a_string(reps):
    t = (np.ones(2), "abc" * 3)  # a string numba allocated itself: reference counted
    n = 0
    for _ in range(reps):
        b = borrowed(t)
        n += len(b[1]) + b[0].shape[0]
    return n


def test_other_members_of_a_tuple_are_passed_on_without_a_leak():
    from numba.core.runtime import _nrt_python as nrt, rtsys

    _tuple_with_a_string(1)
    was_on = nrt.memsys_stats_enabled()
    nrt.memsys_enable_stats()
    try:
        before = rtsys.get_allocation_stats()
        assert _tuple_with_a_string(10_000) == 10_000 * 11
        after = rtsys.get_allocation_stats()
    finally:
        if not was_on:
            nrt.memsys_disable_stats()
    # what was allocated was freed: the reference the string gains in each round is given back
    assert after.mi_alloc - before.mi_alloc == after.mi_free - before.mi_free


def test_writes_through_a_borrowed_view_reach_the_owner():
    a = np.arange(5.0)
    assert _scale_through_view(a, 2.0) == 20.0
    np.testing.assert_array_equal(a, 2.0 * np.arange(5.0))


def test_a_namedtuple_keeps_its_values_and_scalars():
    t = Pair(np.ones(3), np.arange(6.0).reshape(3, 2), 7)
    assert _sum_tuple(t) == 3.0 + 2.0 + 7
    assert _same_data(t.a)  # same data pointer


def test_borrowing_leaves_the_owners_reference_count_alone():
    a = np.zeros(4)
    before = sys.getrefcount(a)
    for _ in range(100):
        _scale_through_view(a, 1.0)
    assert sys.getrefcount(a) == before


def test_solvers_return_arrays_that_own_their_memory(monkeypatch):
    # run_pbd and run_sa lend borrowed views to their loops; the arrays they return must be owned
    # (numba hands an owned array to Python with its meminfo as base; a borrowed one would have none)
    import synth.layout as layout
    import synth.policy as policy
    from synth.scenes import build_scene

    seen = []
    for name in ("run_pbd", "run_sa"):
        original = getattr(policy, name)

        def spy(*a, _original=original):
            out = _original(*a)
            seen.append(out)
            return out

        monkeypatch.setattr(policy, name, spy)
    s = build_scene("living-room")
    kw = dict(constraints=s.constraints, groups=s.groups, seed=0, starts=1, on_failure="report")
    layout.solve_layout(s.items, s.container, s.walls_m, **kw)
    layout.solve_layout(s.items, s.container, s.walls_m, solver="sa", sa_iters=300, **kw)
    arrays = [a for out in seen for a in out if isinstance(a, np.ndarray)]
    assert len(arrays) >= 5  # run_pbd's three, run_sa's two
    for a in arrays:
        assert a.base is not None and np.isfinite(a).all()
