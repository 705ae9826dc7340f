"""Layout synthesis: position-based dynamics on the floor polygon (no images, no files, no GL).

Public entry point: :func:`solve_layout` with :class:`LayoutItem` requests,
returning a :class:`LayoutResult`; :func:`solve_variants` for several
suggestions; :func:`solve_layout_sa` for the simulated-annealing baseline
over the same energy; :func:`solver_compiled` tells whether numba still has
to compile the solver; :class:`SolveConfig` holds the solver's settings.
Imports only numpy, shapely and numba.

Modules, by concept: :mod:`synth.items` (what to place), :mod:`synth.families`
(one module per constraint family and the registry of types),
:mod:`synth.problem` (the problem builder), :mod:`synth.config`,
:mod:`synth.policy` (starts, restarts, drops), :mod:`synth.checker` (the exact
check), :mod:`synth.report`, :mod:`synth.warmstart`, :mod:`synth.pbd` and
:mod:`synth.sa` (the solvers' loops), :mod:`synth.broadphase`,
:mod:`synth.geometry`, :mod:`synth.cache`.
"""

from .cache import solver_compiled
from .families.registry import CONSTRAINT_TYPES
from .layout import (
    ArcGroup,
    Distance,
    Facing,
    FocalPoint,
    HeatPoint,
    LayoutInputError,
    LayoutItem,
    LayoutResult,
    RigidGroup,
    SolveConfig,
    SegmentGroup,
    Stack,
    Symmetry,
    TrafficLane,
    VisualBalance,
    check_layout,
    footprints,
    navigability,
    solve_layout,
    solve_layout_sa,
    solve_variants,
)

__all__ = [
    "ArcGroup",
    "CONSTRAINT_TYPES",
    "Distance",
    "Facing",
    "FocalPoint",
    "HeatPoint",
    "LayoutInputError",
    "LayoutItem",
    "LayoutResult",
    "RigidGroup",
    "SolveConfig",
    "SegmentGroup",
    "Stack",
    "Symmetry",
    "TrafficLane",
    "VisualBalance",
    "check_layout",
    "footprints",
    "navigability",
    "solve_layout",
    "solve_layout_sa",
    "solve_variants",
    "solver_compiled",
]
