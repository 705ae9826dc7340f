"""Layout synthesis: position-based dynamics on the floor polygon (no images, no files, no GL).

Public entry point: :func:`solve_layout` with :class:`LayoutItem` requests,
returning a :class:`LayoutResult`; :func:`solve_variants` for several
suggestions; :func:`solve_layout_sa` for the simulated-annealing baseline
over the same energy; :func:`solver_compiled` tells whether numba still has
to compile the solver. Imports only numpy, shapely and numba.
"""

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
    solver_compiled,
)

__all__ = [
    "ArcGroup",
    "Distance",
    "Facing",
    "FocalPoint",
    "HeatPoint",
    "LayoutInputError",
    "LayoutItem",
    "LayoutResult",
    "RigidGroup",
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
