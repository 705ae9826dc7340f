"""The first run on a machine: numba compiles the layout solver once, and arlayout says so before the wait."""

from __future__ import annotations

import synth
from tests.bad_input_helpers import LIVING, cli_env, run_cli


def test_warm_up_leaves_the_solver_compiled():
    assert synth.warm_up() > 0.0
    assert synth.solver_compiled()


def test_cli_says_so_when_the_solver_is_not_compiled_yet(tmp_path):
    synth.warm_up()
    args = [tmp_path / "missing.jpg", "--furniture", LIVING]
    # an empty numba cache folder is what a fresh install has (the photo is missing: the run stops at once)
    cold = run_cli(args, env=cli_env(NUMBA_CACHE_DIR=str(tmp_path / "empty-cache")))
    assert "note: first run on this machine: numba compiles the layout solver" in cold.stderr
    assert cold.rc == 1 and "error: " in cold.stderr  # the note adds to the input check, it does not replace it
    quiet = run_cli([*args, "-q"], env=cli_env(NUMBA_CACHE_DIR=str(tmp_path / "empty-cache")))
    assert "note:" not in quiet.stderr
    warm = run_cli(args, env=cli_env())
    assert "note:" not in warm.stderr and warm.rc == 1
