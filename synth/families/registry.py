"""The one table of constraint types: name, energy weight, stiffness schedule and family module.

:data:`TABLE`'s order is the order of the solver's per-type arrays
(:data:`CONSTRAINT_TYPES`, the ``T_*`` indices the numba loops read as
constants). Energy weights are the paper's Sec. 4 (150 collision and
accessibility, 20 the wall terms, 1 the rest); containment, hard here
because the floor ends at image borders and holes, weighs like collisions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np


@dataclass(frozen=True)
class Entry:
    """One constraint type.

    Attributes
    ----------
    name : str
        Key of the type in weights, stiffness schedules and the report's residuals.
    weight : float
        Energy weight gamma of eq. (1).
    stiffness : (k0, M, mode)
        Schedule evaluated by :func:`stiffness`; mode ``"constant"``, ``"decrease"`` or ``"increase"``.
    family : str
        Module of :mod:`synth.families` holding its request, rows and kernels.
    """

    name: str
    weight: float
    stiffness: tuple[float, float, str]
    family: str


TABLE = (
    Entry("collision", 150.0, (0.5, 5.0, "increase"), "collision"),
    Entry("containment", 150.0, (1.0, 1.0, "constant"), "containment"),
    Entry("wall_distance", 20.0, (0.8, 1.0, "constant"), "wall"),
    Entry("wall_orientation", 20.0, (1.0, 1.0, "constant"), "wall"),
    Entry("accessibility", 150.0, (0.5, 10.0, "increase"), "accessibility"),
    Entry("distance", 1.0, (0.5, 50.0, "decrease"), "distance"),
    Entry("orientation", 1.0, (0.5, 50.0, "decrease"), "facing"),
    Entry("visual_balance", 1.0, (0.2, 50.0, "decrease"), "balance"),
    Entry("traffic_lane", 1.0, (0.5, 5.0, "increase"), "lane"),
    Entry("heat_point", 1.0, (0.5, 50.0, "decrease"), "mass_centre"),
    Entry("symmetry", 1.0, (0.5, 50.0, "decrease"), "mass_centre"),
    Entry("stacking", 1.0, (1.0, 1.0, "constant"), "stack"),
    Entry("group", 1.0, (1.0, 1.0, "constant"), "group"),
    Entry("visible", 1.0, (0.5, 50.0, "decrease"), "visibility"),
)

#: Constraint types, in the order of the solver's per-type arrays.
CONSTRAINT_TYPES = tuple(e.name for e in TABLE)
(
    T_COLLISION,
    T_CONTAINMENT,
    T_WALL_DISTANCE,
    T_WALL_ORIENTATION,
    T_ACCESSIBILITY,
    T_DISTANCE,
    T_ORIENTATION,
    T_BALANCE,
    T_LANE,
    T_HEAT,
    T_SYMMETRY,
    T_STACKING,
    T_GROUP,
) = (CONSTRAINT_TYPES.index(name) for name in (
    "collision", "containment", "wall_distance", "wall_orientation", "accessibility", "distance", "orientation",
    "visual_balance", "traffic_lane", "heat_point", "symmetry", "stacking", "group"))

#: Weights gamma of eq. (1), per constraint type.
ENERGY_WEIGHTS = {e.name: e.weight for e in TABLE}

MODE_CONSTANT, MODE_DECREASE, MODE_INCREASE = 0, 1, 2
_MODES = {"constant": MODE_CONSTANT, "decrease": MODE_DECREASE, "increase": MODE_INCREASE}

#: Stiffness schedule per type: (k0, M, mode). ``decrease`` is the paper's
#: k_l = 1 - (1 - k0)^(M / l); ``increase`` mirrors it, k_l = 1 - (1 - k0)^(l / M)
#: (soft first, rigid later: a continuation that lets objects pass each other
#: early on); ``constant`` keeps k0 (hard constraints).
STIFFNESS = {e.name: e.stiffness for e in TABLE}


@numba.njit(cache=True)
def stiffness(k0, m, l, mode):
    """Stiffness at iteration ``l >= 1`` of a schedule ``(k0, m, mode)``.

    >>> round(stiffness(0.5, 10.0, 10, 1), 6), round(stiffness(0.5, 10.0, 20, 1), 6)
    (0.5, 0.292893)
    >>> stiffness(0.5, 5.0, 1000, 2) > 0.99
    True
    """
    if k0 >= 1.0:
        return 1.0
    if k0 <= 0.0:
        return 0.0
    if mode == MODE_DECREASE:
        return 1.0 - (1.0 - k0) ** (m / l)
    if mode == MODE_INCREASE:
        return 1.0 - (1.0 - k0) ** (l / m)
    return k0


def schedule_arrays(schedules: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-type arrays ``(k0, M, mode)`` from a ``{type: (k0, M, mode_name)}`` dict."""
    k0 = np.zeros(len(CONSTRAINT_TYPES))
    m = np.ones(len(CONSTRAINT_TYPES))
    mode = np.zeros(len(CONSTRAINT_TYPES), dtype=np.int64)
    for t, name in enumerate(CONSTRAINT_TYPES):
        a, b, c = schedules[name]
        k0[t], m[t], mode[t] = float(a), float(b), _MODES[c]
    return k0, m, mode


