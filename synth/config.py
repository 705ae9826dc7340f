"""The solver's settings: :class:`SolveConfig`, one frozen record of every tuning knob of :func:`synth.solve_layout`."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .families.collision import COLLIDE_OBB, COLLIDE_OFF, COLLIDE_SPHERE
from .families.registry import CONSTRAINT_TYPES
from .items import LayoutInputError

__all__ = ["SolveConfig", "COLLISION_MODES"]

#: ``collision`` setting -> ``Problem.collide``.
COLLISION_MODES = {"obb": COLLIDE_OBB, "sphere": COLLIDE_SPHERE, "off": COLLIDE_OFF}


def _is_int(v) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, np.integer))


@dataclass(frozen=True)
class SolveConfig:
    """How :func:`synth.solve_layout` solves: every field is a keyword of it (``solve_layout(..., max_iters=500)``
    overrides one field of ``config``).

    Attributes
    ----------
    seed : int
        Seed of the numpy Generator drawing the initial poses; same inputs and
        seed give bit-identical results.
    max_iters, patience : int
        Iteration cap per solve; stop when the best energy has not improved
        for ``patience`` iterations (the paper's 50).
    rel_tol, abs_tol : float
        What counts as an improvement: the solve ends when the best energy
        has not dropped by more than ``rel_tol`` (1 %) of its value
        ``patience`` iterations earlier plus ``abs_tol`` (1e-4) within those
        ``patience`` iterations (the decreasing stiffnesses make the energy
        fall roughly as 1/l late in a solve, never flat); 0 and 0 count any
        decrease (the paper's rule as written).
    energy_every : int
        PBD evaluates the energy, and considers the state for the best
        layout, before every ``energy_every``-th iteration (1: every
        iteration, as Algorithm 1 is written).
    polish_iters : int
        When a PBD solve ends without a state that meets the hard
        constraints, up to this many more sweeps from its best state with
        the stiffness schedules at their limits (decreasing ones 0,
        increasing ones 1: only the hard constraints act) before the exact
        check. 0 keeps the restart, which usually ends at a lower energy.
    margin_m : float
        Gap the projections aim for between footprints and from the floor's
        boundary; an ``against_wall`` back ends this far from its wall.
    restarts : int
        Fresh random starts tried after a failed exact check before dropping an object.
    starts : int or None
        Independent random starts whose valid results compete on energy
        (before any object is dropped); the lowest-energy valid one wins.
        A valid start that meets every constraint to ``stop_residual`` ends
        the search. None: 3 below 50 objects, 2 below 200, 1 from 200 on.
    weights : mapping, optional
        Energy weights per constraint type (defaults:
        :data:`synth.families.registry.ENERGY_WEIGHTS`).
    stiffness : mapping, optional
        Stiffness schedules ``{type: (k0, M, mode)}`` (defaults:
        :data:`synth.families.registry.STIFFNESS`).
    wall_merge_m : float
        Consecutive wall segments within this distance of one straight line
        are joined into one wall (:func:`synth.geometry.merge_walls`); 0 keeps them.
    collision : {"obb", "sphere", "off"}
        Collision constraints between the oriented footprints (SAT), between
        their bounding circles (the paper's eq. 15), or none (the paper's
        Theater-2). The exact check and the report always use footprints.
    batch : bool
        Project collisions as a batch (Jacobi, averaged, x1.2) instead of
        sequentially (Gauss-Seidel).
    distance_chains : bool
        Project every chain of centre distances as one linearised system per
        sweep (:func:`synth.families.distance.project_distance_chain`)
        instead of link by link; the energy is the same either way.
    chebyshev_rho, chebyshev_delay : float, int
        Chebyshev semi-iterative acceleration of the PBD sweeps (Wang 2015):
        from iteration ``chebyshev_delay`` on, each sweep's result is
        over-relaxed against the state two sweeps back with the weight of a
        Chebyshev recurrence for spectral radius ``chebyshev_rho`` (see
        :func:`synth.pbd.run_pbd`). 0 turns it off (plain Gauss-Seidel).
    simplify_m : float
        Simplify the free floor for the solver to this tolerance (after
        shrinking it by as much, so the simplified floor lies inside); the
        exact check still uses the container.
    navigability_erode_m : float
        Erosion for ``report["navigability"]``.
    solver : {"pbd", "sa"}
        Position-based dynamics, or the simulated-annealing baseline
        (:mod:`synth.sa`) over the same energy and state.
    on_failure : {"drop", "report"}
        When the exact check still fails after ``restarts``: drop objects
        (see :mod:`synth.policy`), or keep the best layout as it is and
        report its collisions and out-of-floor objects (benchmarks).
    sa_iters, sa_window, sa_tol
        The baseline's step cap, and its early stop (less than ``sa_tol``
        relative improvement of the best energy over ``sa_window`` steps).
    stop_residual : float
        PBD also stops as soon as the hard constraints hold and no
        constraint's residual exceeds this many metres (or radians; for heat
        point, symmetry and balance the distance of the centre of mass from
        its target); 0 keeps only the paper's rule. The default, 1 mm, is
        ten times tighter than what the report counts as met.
    warm_start : bool
        Random starts begin with heat-point objects near their targets and
        focal-point members spread on their rings
        (:func:`synth.warmstart.warm_start`); False samples every pose
        uniformly (the paper's initialisation).
    """

    seed: int = 0
    max_iters: int = 2000
    patience: int = 50
    margin_m: float = 0.005
    restarts: int = 4
    starts: int | None = None
    weights: Mapping | None = None
    stiffness: Mapping | None = None
    rel_tol: float = 1e-2
    abs_tol: float = 1e-4
    energy_every: int = 2
    polish_iters: int = 0
    wall_merge_m: float = 0.05
    collision: str = "obb"
    batch: bool = False
    simplify_m: float = 0.0
    navigability_erode_m: float = 0.2
    solver: str = "pbd"
    on_failure: str = "drop"
    sa_iters: int = 20000
    sa_window: int = 1500
    sa_tol: float = 1e-3
    stop_residual: float = 1e-3
    warm_start: bool = True
    distance_chains: bool = True
    chebyshev_rho: float = 0.95
    chebyshev_delay: int = 10

    def __post_init__(self):
        self._check_counts()
        self._check_numbers()
        if self.solver not in ("pbd", "sa"):
            raise LayoutInputError(f"`solver` must be 'pbd' or 'sa', got {self.solver!r}")
        if self.on_failure not in ("drop", "report"):
            raise LayoutInputError(f"`on_failure` must be 'drop' or 'report', got {self.on_failure!r}")
        if self.collision not in COLLISION_MODES:
            raise LayoutInputError(f"`collision` must be 'obb', 'sphere' or 'off', got {self.collision!r}")
        unknown = (sorted(set(self.weights or {}) - set(CONSTRAINT_TYPES))
                   + sorted(set(self.stiffness or {}) - set(CONSTRAINT_TYPES)))
        if unknown:
            raise LayoutInputError(f"unknown constraint types {unknown}; known: {list(CONSTRAINT_TYPES)}")

    def _check_counts(self):
        starts, restarts = self.starts, self.restarts
        if (starts is not None and int(starts) < 1) or int(restarts) < 0:
            raise LayoutInputError(f"`starts` must be >= 1 and `restarts` >= 0, got {starts} and {restarts}")
        if int(self.max_iters) < 1 or int(self.patience) < 1:
            raise LayoutInputError(f"`max_iters` and `patience` must be >= 1, got {self.max_iters} and {self.patience}")
        if not _is_int(self.energy_every) or self.energy_every < 1:
            raise LayoutInputError(f"`energy_every` must be an integer >= 1 (iterations), got {self.energy_every!r}")
        if not _is_int(self.polish_iters) or self.polish_iters < 0:
            raise LayoutInputError(f"`polish_iters` must be an integer >= 0 (iterations), got {self.polish_iters!r}")
        rho = self.chebyshev_rho
        if isinstance(rho, bool) or not (isinstance(rho, (int, float, np.integer, np.floating)) and 0 <= rho < 1):
            raise LayoutInputError(f"`chebyshev_rho` must be a number in [0, 1) (0: off), got {rho!r}")
        if not _is_int(self.chebyshev_delay) or self.chebyshev_delay < 2:
            raise LayoutInputError(f"`chebyshev_delay` must be an integer >= 2 (iterations), "
                                   f"got {self.chebyshev_delay!r}")

    def _check_numbers(self):
        if not (math.isfinite(self.stop_residual) and self.stop_residual >= 0):
            raise LayoutInputError(f"`stop_residual` must be a finite number >= 0 (metres), got {self.stop_residual}")
        if not (math.isfinite(self.rel_tol) and 0 <= self.rel_tol < 1):
            raise LayoutInputError(f"`rel_tol` must be in [0, 1), got {self.rel_tol}")
        if not (math.isfinite(self.abs_tol) and self.abs_tol >= 0):
            raise LayoutInputError(f"`abs_tol` must be a finite number >= 0 (energy units), got {self.abs_tol}")
        for name in ("wall_merge_m", "margin_m", "simplify_m"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise LayoutInputError(f"`{name}` must be a finite number >= 0, got {v}")

    def starts_for(self, n_items: int) -> int:
        """Independent starts for a request of ``n_items`` objects (``starts``, or its default by size)."""
        if self.starts is None:
            return 3 if n_items < 50 else (2 if n_items < 200 else 1)
        return int(self.starts)
