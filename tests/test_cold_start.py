"""The first run on a machine: numba compiles the layout solver once, and arlayout says so before the wait."""

from __future__ import annotations

import numpy as np
import shapely.geometry

import synth
from tests.bad_input_helpers import LIVING, cli_env, run_cli


def _solve_once():
    """A two-item solve: compiles the solver into numba's cache (or loads it)."""
    walls = np.array([[[0.0, 0.0], [4.0, 0.0]]])
    synth.solve_layout([synth.LayoutItem("sofa", "sofa", (2.0, 0.9, 0.8), against_wall=True),
                        synth.LayoutItem("table", "table", (1.0, 0.6, 0.4))], shapely.geometry.box(0, 0, 4, 3), walls,
                       starts=1, max_iters=20)


def test_a_solve_leaves_the_solver_compiled():
    _solve_once()
    assert synth.solver_compiled()


def test_cli_says_so_when_the_solver_is_not_compiled_yet(tmp_path):
    _solve_once()
    args = [tmp_path / "missing.jpg", "--furniture", LIVING]
    # an empty numba cache folder is what a fresh install has (the photo is missing: the run stops at once)
    cold = run_cli(args, env=cli_env(NUMBA_CACHE_DIR=str(tmp_path / "empty-cache")))
    assert "note: first run on this machine: numba compiles the layout solver" in cold.stderr
    assert cold.rc == 1 and "error: " in cold.stderr  # the note adds to the input check, it does not replace it
    quiet = run_cli([*args, "-q"], env=cli_env(NUMBA_CACHE_DIR=str(tmp_path / "empty-cache")))
    assert "note:" not in quiet.stderr
    warm = run_cli(args, env=cli_env())
    assert "note:" not in warm.stderr and warm.rc == 1
