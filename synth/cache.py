"""Numba cache introspection: whether the solver still has to compile (:func:`solver_compiled`)."""

from __future__ import annotations

import os

from .pbd import run_pbd

__all__ = ["solver_compiled"]


def solver_compiled() -> bool:
    """Whether numba's on-disk cache already holds the PBD solver for this source.

    False means the next solve compiles it first (a minute or two on a
    2-core machine, once per install; ``.ci/setup.sh`` does it ahead of
    time). Best effort: True when the cache cannot be inspected, so that
    nothing warns without cause.
    """
    try:
        folder = run_pbd._cache.cache_path  # numba's cache of this dispatcher (private, hence the guard)
        stem = f"{os.path.splitext(os.path.basename(run_pbd.py_func.__code__.co_filename))[0]}.run_pbd-"
        return any(f.startswith(stem) and f.endswith(".nbi") for f in os.listdir(folder))
    except Exception:  # noqa: BLE001 (any failure to look means: do not claim it is cold)
        return True
