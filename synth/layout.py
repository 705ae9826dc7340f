"""Furniture layout on a floor polygon: :func:`solve_layout`.

The solver is position-based dynamics (Weiss et al., "Fast and Scalable
Position-Based Layout Synthesis", Algorithm 1): random initial poses, then
iterated constraint projections, keeping the best state by the energy of
eq. (1). Hard: collision of oriented footprints (SAT), containment in the
floor (holes and forbidden zones are outside). Soft, per item: back against
a wall, parallel to a wall, clearance on any face (accessibility); between
items, through ``constraints=``, the request types of :mod:`synth.families`.
The hard constraints are then checked exactly (:mod:`synth.checker`);
objects that cannot all fit are dropped one at a time and the rest
re-solved (:mod:`synth.policy`), so a returned layout never has a silent
overlap.

One call reads as its verbs: check the request and put it in arrays
(:func:`synth.problem.prepare_request`), run the starts, restarts and
drops (:class:`synth.policy.SolvePolicy`), report
(:func:`synth.report.layout_report`). Its settings are one
:class:`synth.config.SolveConfig`.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .checker import AREA_TOL_M2, check_layout, footprint_corners, footprints, navigability
from .config import SolveConfig
from .families import (ArcGroup, Distance, Facing, FocalPoint, HeatPoint, RigidGroup, SegmentGroup, Stack, Symmetry,
                       TrafficLane, VisualBalance)
from .items import LayoutInputError, LayoutItem
from .policy import SolvePolicy
from .problem import prepare_request
from .report import MET_TOL_M, MET_TOL_RAD, layout_report

__all__ = [
    "LayoutInputError",
    "LayoutItem",
    "LayoutResult",
    "SolveConfig",
    "Distance",
    "Facing",
    "FocalPoint",
    "VisualBalance",
    "TrafficLane",
    "HeatPoint",
    "Symmetry",
    "Stack",
    "RigidGroup",
    "SegmentGroup",
    "ArcGroup",
    "solve_layout",
    "solve_variants",
    "solve_layout_sa",
    "check_layout",
    "footprints",
    "footprint_corners",
    "navigability",
    "AREA_TOL_M2",
    "MET_TOL_M",
    "MET_TOL_RAD",
]


@dataclass(frozen=True, eq=False)
class LayoutResult:
    """What :func:`solve_layout` found.

    Attributes
    ----------
    pos_m : ndarray of shape (n, 2), float64
        Footprint centres in the floor frame; NaN for unplaced items.
    yaw_rad : ndarray of shape (n,), float64
        Yaws; NaN for unplaced items.
    placed : ndarray of shape (n,), bool
    energy : float
        Energy (eq. 1) of the placed objects' final layout.
    iterations : int
        PBD iterations summed over all solves (restarts and re-solves after drops).
    report : dict
        ``collisions`` (overlapping pairs among placed, by the exact check),
        ``out_of_floor`` (placed objects not wholly on the container),
        ``in_forbidden`` (placed objects touching forbidden zones),
        ``unplaced`` (ids), ``energy``, ``iterations``, ``solves``,
        ``unplaced_reasons`` (id -> why), ``residuals`` (per constraint
        type of :data:`synth.families.registry.CONSTRAINT_TYPES`: ``count`` of
        constraints, ``rms`` and ``max`` of their values in metres or
        radians, number ``violated`` by more than 1e-6) and ``warnings``
        (list of str), ``navigability`` (share of the free floor, eroded by
        ``navigability_erode_m``, in its largest connected piece; 1.0 when
        it is all one piece, 0.0 when nothing is left), ``unsatisfied``
        (constraint type -> number of its constraints violated by more than
        1e-6), ``collision_mode`` and ``constraints``: one entry per soft
        constraint passed in, in that order, with ``index``, ``type`` (its
        class name), its ``label``, the ``items`` it names, its largest
        residual ``max_m`` (distances, lanes, heat points, symmetry,
        balance, stacks) and ``max_rad`` (facing), None where it has none,
        and ``met`` (no residual above :data:`MET_TOL_M` /
        :data:`MET_TOL_RAD`; None when none of its items was placed).
    ids : tuple of str
        Item ids, in the order of ``items``.
    z_m : ndarray of shape (n,), float64
        Height of each item's base (0 on the floor, the top of what it
        stands on when stacked); NaN for unplaced items.
    groups : dict
        Group id -> ``(x_m, y_m, yaw_rad)`` of the group particle.
    seconds : dict
        Wall-clock time of the call, by part: ``setup`` (checking the
        input, building the problem arrays, drawing the starts), ``solve``
        (the solver: :func:`synth.pbd.run_pbd`, or :func:`synth.sa.run_sa`
        with its units and start energy; every solve summed), ``check`` (the exact
        checks of the hard constraints that decide restarts and drops),
        ``report`` (the final energy, residuals and navigability) and
        ``total``. Kept apart from ``report``, which is deterministic.
    """

    pos_m: np.ndarray
    yaw_rad: np.ndarray
    placed: np.ndarray
    energy: float
    iterations: int
    report: dict = field(default_factory=dict)
    ids: tuple[str, ...] = ()
    z_m: np.ndarray | None = None
    groups: dict = field(default_factory=dict)
    seconds: dict = field(default_factory=dict)


def _check_items(items) -> list:
    items = list(items)
    for k, it in enumerate(items):
        if not isinstance(it, LayoutItem):
            raise LayoutInputError(f"`items[{k}]` must be a LayoutItem, got {type(it).__name__}")
    ids = [it.id for it in items]
    seen_ids: set = set()
    dup = sorted({i for i in ids if i in seen_ids or seen_ids.add(i)})
    if dup:
        raise LayoutInputError(f"item ids must be unique; repeated: {dup}")
    return items


def solve_layout(
    items: Sequence[LayoutItem],
    container,
    walls_m,
    *,
    constraints: Sequence = (),
    groups: Sequence = (),
    forbidden=(),
    init=None,
    config: SolveConfig | None = None,
    **overrides,
) -> LayoutResult:
    """Lay ``items`` out on ``container`` with position-based dynamics.

    Parameters
    ----------
    items : sequence of LayoutItem
        What to place; ids must be unique.
    container : shapely Polygon
        The floor in metres, floor frame; may be non-convex; holes are obstacles.
    walls_m : ndarray of shape (k, 2, 2)
        Wall segments. Only these count as walls (``against_wall`` items go to
        the nearest one); other parts of the container boundary are image
        borders: nothing is pushed against them, but objects stay inside.
    constraints : sequence
        Soft constraints: :class:`Distance`, :class:`Facing`, :class:`FocalPoint`,
        :class:`VisualBalance`, :class:`TrafficLane`, :class:`HeatPoint`,
        :class:`Symmetry`, :class:`Stack` (:data:`synth.families.REQUEST_TYPES`);
        they may name items and groups; those naming an unplaced item are left out.
    groups : sequence of RigidGroup, SegmentGroup or ArcGroup
        Groups (Sec. 3.2); each is a particle of its own that constraints may
        name, and members may be groups (nesting).
    forbidden : sequence of shapely Polygon
        Zones no footprint may touch (hard).
    init : (pos (n, 2), yaw (n,)) or None
        Initial item poses instead of random ones (pinned items keep theirs);
        a rigid group starts where its first member is given (its other
        members are put at their offsets from it).
    config : SolveConfig, optional
        The solver's settings (default ``SolveConfig()``).
    **overrides
        Fields of :class:`SolveConfig` that replace ``config``'s (``seed=1``,
        ``max_iters=500``, ...); any other name is a TypeError.

    Returns
    -------
    LayoutResult

    Examples
    --------
    >>> import numpy as np, shapely.geometry
    >>> room = shapely.geometry.box(0, 0, 4, 3)
    >>> walls = np.array([[[0, 0], [4, 0]], [[4, 0], [4, 3]]], dtype=float)
    >>> res = solve_layout([LayoutItem("sofa", "sofa", (2.0, 0.9, 0.8), against_wall=True),
    ...                     LayoutItem("table", "table", (1.0, 0.6, 0.4))], room, walls)
    >>> res.report["collisions"], res.report["out_of_floor"], res.report["unplaced"]
    (0, 0, [])
    """
    t_start = time.perf_counter()
    items = _check_items(items)
    cfg = config if config is not None else SolveConfig()
    if overrides:
        cfg = dataclasses.replace(cfg, **overrides)
    req = prepare_request(items, container, walls_m, forbidden, constraints, groups, cfg)
    policy = SolvePolicy(req, init)
    out = policy.run()
    t_report = time.perf_counter()
    report, z_base = layout_report(req, policy, out)
    n = req.n
    pos, yaw = out.pos, out.yaw
    gposes = {g.id: (float(pos[n + k, 0]), float(pos[n + k, 1]), float(yaw[n + k]))
              for k, g in enumerate(req.groups.groups) if np.isfinite(pos[n + k, 0])}
    placed = out.active.copy()
    out_pos = np.ascontiguousarray(pos[:n])
    out_yaw = np.ascontiguousarray(yaw[:n])
    out_z = np.ascontiguousarray(z_base)
    for a in (out_pos, out_yaw, out_z, placed):
        a.setflags(write=False)
    t_end = time.perf_counter()
    seconds = {"setup": t_report - t_start - out.t_solve - out.t_check, "solve": out.t_solve, "check": out.t_check,
               "report": t_end - t_report, "total": t_end - t_start}
    return LayoutResult(out_pos, out_yaw, placed, report["energy"], out.iterations, report, ids=tuple(req.ids),
                        z_m=out_z, groups=gposes, seconds=seconds)


def solve_layout_sa(items, container, walls_m, **kwargs) -> LayoutResult:
    """The simulated-annealing baseline: :func:`solve_layout` with ``solver="sa"`` (same arguments)."""
    kwargs["solver"] = "sa"
    return solve_layout(items, container, walls_m, **kwargs)


def solve_variants(items, container, walls_m, *, seeds: Sequence[int] = (0, 1, 2, 3), **kwargs) -> list[LayoutResult]:
    """Several layout suggestions from different random starts, best first (the paper's Fig. 15).

    Runs :func:`solve_layout` once per seed (with ``starts=1`` unless given)
    and sorts the results: fewer unplaced items first, then lower energy.

    Returns
    -------
    list of LayoutResult, one per seed.
    """
    seeds = list(seeds)
    if not seeds:
        raise LayoutInputError("`seeds` must hold at least one seed")
    kwargs.setdefault("starts", 1)
    res = [solve_layout(items, container, walls_m, seed=int(s), **kwargs) for s in seeds]
    order = sorted(range(len(res)), key=lambda k: (len(res[k].report["unplaced"]), res[k].energy, k))
    out = []
    for k in order:
        res[k].report["seed"] = seeds[k]
        out.append(res[k])
    return out
