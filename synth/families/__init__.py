"""Constraint families of the layout solver, one module each (Weiss et al., Sec. 3.3).

A family module holds everything of one kind of constraint: its request
type (what a caller writes), ``FIELDS`` (the arrays it adds to
:class:`synth.pbd.Problem`), how its requests become those rows, and its
numba kernels: a value ``C`` (0 when met; inequalities count only their
violated side) and a projection that moves the state in place
(Gauss-Seidel) and returns ``C`` measured before the move. Its name,
energy weight and stiffness schedule are one row of
:data:`synth.families.registry.TABLE`, whose order is
:data:`CONSTRAINT_TYPES`.

State arrays: ``pos (n, 2)`` metres, ``yaw (n,)`` radians, ``half (n, 2)``
half width / half depth, ``inv_mass (n,)`` with 0 meaning pinned,
``clear (n, 4)`` clearance depths on the faces back, left, front, right.

Adding a constraint type (at most three files):

1. ``synth/families/<name>.py``: the request dataclass (with ``bucket``,
   the list :func:`synth.problem.expand_constraints` sorts it into, and
   ``named()``, the ids it names), ``REQUESTS``, ``FIELDS``,
   ``rows(request, particles)`` giving those fields (and the request behind
   each row) from the requests, ``counts(problem)``, ``REPORT_ROWS`` and its
   numba kernels: ``<name>_value`` and ``project_<name>``;
2. one :class:`~synth.families.registry.Entry` line in
   :data:`~synth.families.registry.TABLE` (name, energy weight, stiffness
   schedule, module): the type's index, the Problem's fields, the problem
   builder, the request types and the report all follow from the table;
3. ``synth/pbd.py``: one loop over its rows in :func:`synth.pbd.evaluate_pairs`
   (energy), :func:`synth.pbd.project_all_pairs` (projection) and
   :func:`synth.pbd.row_values` (the report's residuals). numba cannot
   dispatch on a table at run time, so the loops call the families in a
   fixed order.

A request class may declare its list form as plain data, ``LIST_SCHEMA``
(the list type's name, its reference fields, its parameters with kinds,
defaults and doc, and the request fields filled from the layout's context,
such as the viewer): ``pipeline.furniture.bridge`` then registers it as a
list type with no pipeline edit (see :class:`synth.families.visibility.Visible`).
"""

import functools
import importlib

from .registry import CONSTRAINT_TYPES, ENERGY_WEIGHTS, STIFFNESS, TABLE, Entry


@functools.cache
def modules() -> tuple:
    """The family modules of :data:`~synth.families.registry.TABLE`, each once, in its order."""
    out: list = []
    for entry in TABLE:
        mod = importlib.import_module(f"{__name__}.{entry.family}")
        if mod not in out:
            out.append(mod)
    return tuple(out)


#: Every request type a caller may pass in ``constraints=``, in the order of :func:`modules`.
REQUEST_TYPES = tuple(t for mod in modules() for t in getattr(mod, "REQUESTS", ()))

from .balance import VisualBalance  # noqa: E402 (the modules import the registry first)
from .distance import Distance  # noqa: E402
from .facing import Facing, FocalPoint  # noqa: E402
from .group import GROUP_TYPES, ArcGroup, RigidGroup, SegmentGroup  # noqa: E402
from .lane import TrafficLane  # noqa: E402
from .mass_centre import HeatPoint, Symmetry  # noqa: E402
from .stack import Stack  # noqa: E402

__all__ = ["CONSTRAINT_TYPES", "ENERGY_WEIGHTS", "STIFFNESS", "TABLE", "Entry", "REQUEST_TYPES", "modules",
           "Distance", "Facing", "FocalPoint", "VisualBalance", "TrafficLane", "HeatPoint", "Symmetry", "Stack",
           "RigidGroup", "SegmentGroup", "ArcGroup", "GROUP_TYPES"]
