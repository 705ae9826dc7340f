"""Numba helpers every constraint family shares: angle wrapping, the inverse-mass pair correction, weighted stiffness.
"""

from __future__ import annotations

import math

import numba


@numba.njit(cache=True, inline="always")
def mod_tau(x):
    """``x % (2 pi)`` (Python's modulo, the same float) without the call numba makes for a float modulo.

    On ``[-2 pi, 4 pi)``, where the angles the solver wraps nearly always
    lie (yaws are not wrapped in the state, so one that has turned further
    takes the fallback), one subtraction or addition gives the same float:
    ``fmod`` is exact, ``x - 2 pi`` is exact for ``x`` in ``[2 pi, 4 pi)``
    (Sterbenz), and below 0 Python's modulo is ``fmod(x, 2 pi) + 2 pi =
    x + 2 pi``.
    Anything else (zeros, NaN) takes the modulo itself.
    """
    tau = 2.0 * math.pi
    if 0.0 < x < tau:  # not 0: Python's modulo gives +0.0 for -0.0
        return x
    if tau <= x < 2.0 * tau:
        return x - tau
    if -tau <= x < 0.0:
        return x + tau
    return x % tau


@numba.njit(cache=True)
def wrap_angle(a):
    """Angle wrapped to [-pi, pi)."""
    return mod_tau(a + math.pi) - math.pi


@numba.njit(cache=True)
def correct_pair(pos, i, j, wi, wj, s, ux, uy):
    """Eq. (2)-(3) for a pair along the unit axis ``u`` (from j to i): i moves by ``-s w_i u``, j by ``+s w_j u``."""
    pos[i, 0] -= s * wi * ux
    pos[i, 1] -= s * wi * uy
    pos[j, 0] += s * wj * ux
    pos[j, 1] += s * wj * uy


@numba.njit(cache=True, inline="always")
def weighted_stiffness(k, w):
    """Stiffness ``k`` of a constraint of weight ``w``: ``1 - (1 - k)^w`` (``w`` projections' worth; ``k`` at 1)."""
    if w == 1.0:
        return k
    return 1.0 - (1.0 - k) ** w
