"""The problem builder: a checked layout request (:class:`LayoutRequest`) and, per active set of
objects, the flat arrays of :class:`synth.pbd.Problem` the solvers run on.

The families of :mod:`synth.families` give their own rows
(``rows(request, particles)``) and counts (``counts(problem)``), in the
order of :data:`synth.families.registry.TABLE`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely
import shapely.geometry
import shapely.ops

from .broadphase import bounding_radius
from .checker import AREA_TOL_M2
from .config import COLLISION_MODES, SolveConfig
from .families import REQUEST_TYPES, modules
from .families.facing import Facing
from .families.group import Groups
from .families.registry import CONSTRAINT_TYPES, ENERGY_WEIGHTS, STIFFNESS, T_COLLISION, schedule_arrays
from .families.collision import COLLIDE_OFF
from .geometry import merge_walls, region_arrays, wall_normals
from .items import LayoutInputError
from .pbd import Problem

__all__ = ["LayoutRequest", "Particles", "Built", "prepare_request", "build_problem", "expand_constraints"]


@dataclass
class LayoutRequest:
    """One :func:`synth.solve_layout` call, checked and in arrays (items indexed as given, groups after them).

    Attributes
    ----------
    items, ids : list
        The items and their ids; ``n`` of them.
    groups : synth.families.group.Groups
        Group bookkeeping (particles ``n .. n + G - 1``).
    size : ndarray of shape (n, 3)
        Width, depth, height in metres; ``height`` its last column, ``area`` width times depth.
    pinned, stacked, against, parallel : ndarray of shape (n,), bool
    inv_mass : ndarray of shape (n,)
        Inverse masses of the items (from their volumes, mean 1 over the free ones; 0 pinned).
    clear : ndarray of shape (n, 4)
    wall_gap : ndarray of shape (n, 2)
    priority : ndarray of shape (n,)
    constraints : tuple
        The soft constraints as passed; ``cons`` them expanded and sorted by
        the ``bucket`` of their type (see :func:`expand_constraints`).
    balance, balance_c
        The visual balance request (or None) and its centre, metres.
    below, stack_depth : dict
        Item id -> the id it stands on; item id -> how many it stands above the floor.
    region, solver_region, fpolys
        The free floor, the one the solver sees (simplified), the forbidden polygons.
    container
        The floor polygon as passed (the exact check uses it).
    walls, walls4, wall_n, segs, reflex : ndarray
        Walls ``(k, 2, 2)`` and ``(k, 4)``, their inward normals, the solver
        region's boundary edges and reflex vertices.
    weights, k0, m_rate, mode : ndarray of shape (T,)
        Energy weights and stiffness schedules per constraint type.
    collide : int
        ``Problem.collide``.
    config : SolveConfig
    warnings : list of str
    """

    items: list
    ids: list
    n: int
    groups: Groups
    size: np.ndarray
    height: np.ndarray
    area: np.ndarray
    pinned: np.ndarray
    inv_mass: np.ndarray
    clear: np.ndarray
    against: np.ndarray
    parallel: np.ndarray
    wall_gap: np.ndarray
    priority: np.ndarray
    constraints: tuple
    cons: dict
    balance: object
    balance_c: np.ndarray
    below: dict
    stack_depth: dict
    stacked: np.ndarray
    container: object
    region: object
    solver_region: object
    fpolys: list
    walls: np.ndarray
    walls4: np.ndarray
    wall_n: np.ndarray
    segs: np.ndarray
    reflex: np.ndarray
    weights: np.ndarray
    k0: np.ndarray
    m_rate: np.ndarray
    mode: np.ndarray
    collide: int
    config: SolveConfig
    warnings: list = field(default_factory=list)


@dataclass
class Particles:
    """The particles of one problem: active items (their indices ``idx`` into the request), then the
    ``groups`` with an active leaf; ``local`` maps an id to its particle, ``inv`` the particles' inverse masses."""

    idx: list
    groups: list
    local: dict
    inv: np.ndarray


@dataclass
class Built:
    """A built problem: ``P``, ``part`` (request index of each particle), the constraint ``counts`` per
    type and ``rows`` (the request behind each row, by the report's keys)."""

    P: Problem
    part: np.ndarray
    counts: dict
    rows: dict


def as_region(container, forbidden):
    if not isinstance(container, (shapely.geometry.Polygon, shapely.geometry.MultiPolygon)):
        raise LayoutInputError(
            f"`container` must be a shapely Polygon in metres, got {type(container).__name__}"
        )
    if not container.is_valid:
        raise LayoutInputError(
            f"`container` is not a valid polygon ({shapely.is_valid_reason(container)}); "
            "repair it with shapely.make_valid or simplify it before solving"
        )
    if container.area <= 0:
        raise LayoutInputError("`container` has zero area; pass the floor polygon in metres")
    fpolys = []
    for k, f in enumerate(forbidden):
        if not isinstance(f, (shapely.geometry.Polygon, shapely.geometry.MultiPolygon)) or not f.is_valid:
            raise LayoutInputError(
                f"`forbidden[{k}]` must be a valid shapely Polygon, got "
                f"{type(f).__name__}{'' if not hasattr(f, 'is_valid') else ' (invalid)'}"
            )
        fpolys.append(f)
    region = container.difference(shapely.ops.unary_union(fpolys)) if fpolys else container
    region = shapely.make_valid(region)
    region = shapely.geometry.MultiPolygon(
        [g for g in getattr(region, "geoms", [region]) if g.geom_type == "Polygon" and g.area > 0]
    )
    return region, fpolys


def as_walls(walls_m) -> np.ndarray:
    w = np.asarray(walls_m if walls_m is not None else np.zeros((0, 2, 2)), dtype=np.float64)
    if w.size == 0:
        return np.zeros((0, 2, 2))
    if w.ndim != 3 or w.shape[1:] != (2, 2) or not np.all(np.isfinite(w)):
        raise LayoutInputError(
            f"`walls_m` must be a finite array of shape (k, 2, 2) (segments [[x0, y0], [x1, y1]]), got shape {w.shape}"
        )
    length = np.hypot(*(w[:, 1] - w[:, 0]).T)
    return w[length > 1e-9]


def expand_constraints(constraints, items, groups) -> dict:
    """Sort ``constraints`` (plus ``LayoutItem.facing``) by the ``bucket`` of their type, checking every id
    they name.

    Returns ``{bucket: [request, ...], "balance": the last VisualBalance or None, "source": {id(expanded
    request): index in constraints}}``; a request with an ``expand()`` (a focal point) joins as its parts.
    """
    names = {it.id for it in items} | {g.id for g in groups}
    out: dict = {t.bucket: [] for t in REQUEST_TYPES if t.bucket is not None}
    out["source"] = {}  # id of each expanded constraint -> index of the constraint it came from
    flat: list = []
    for k, c in enumerate(constraints):
        if isinstance(c, REQUEST_TYPES) and hasattr(c, "expand"):
            parts = c.expand()
            flat.extend(parts)
            out["source"].update((id(p), k) for p in parts)
        elif isinstance(c, REQUEST_TYPES):
            flat.append(c)
            out["source"][id(c)] = k
        else:
            raise LayoutInputError(f"`constraints[{k}]` must be one of {', '.join(t.__name__ for t in REQUEST_TYPES)}, "
                                   f"got {type(c).__name__}")
    flat.extend(Facing(it.id, it.facing) for it in items if it.facing is not None)
    item_ids = {it.id for it in items}
    for c in flat:
        refs = c.named()
        if getattr(c, "items_only", False):
            bad = [x for x in refs if x in names and x not in item_ids]
            if bad:
                raise LayoutInputError(f"{c!r}: only items can be stacked, {bad} are groups")
        missing = [x for x in refs if x not in names]
        if missing:
            raise LayoutInputError(f"{c!r} names unknown item or group id(s) {missing}; known ids: {sorted(names)}")
        out[c.bucket].append(c)
    out["balance"] = out["balance"][-1] if out["balance"] else None
    return out


def _stacks(cons, items) -> tuple[dict, dict]:
    """Stacks: one support per item, no cycles. Returns ``(below, stack_depth)`` by item id."""
    below: dict[str, str] = {}
    for c in cons["stack"]:
        if c.top in below and below[c.top] != c.bottom:
            raise LayoutInputError(f"{c.top!r} is stacked on both {below[c.top]!r} and {c.bottom!r}")
        below[c.top] = c.bottom
    stack_depth = {}
    for t in below:
        d, cur, seen = 0, t, {t}
        while cur in below:
            cur = below[cur]
            if cur in seen:
                raise LayoutInputError(f"stacks form a cycle through {t!r}")
            seen.add(cur)
            d += 1
        stack_depth[t] = d
    return below, stack_depth


def _floor(container, walls_m, forbidden, cfg, busy) -> dict:
    """The free floor, the solver's (simplified) copy of it and the walls, checked."""
    region, fpolys = as_region(container, forbidden)
    if region.area <= AREA_TOL_M2 and busy:
        raise LayoutInputError(
            f"no floor is left to lay furniture out on: the {container.area:.2f} m2 of `container` lie wholly in "
            f"`forbidden` zones; shrink or remove them, or pass a larger container"
        )
    solver_region = region
    if cfg.simplify_m > 0:
        shrunk = region.buffer(-cfg.simplify_m, join_style="mitre").simplify(cfg.simplify_m)
        shrunk = shapely.make_valid(shrunk)
        parts = [g for g in getattr(shrunk, "geoms", [shrunk]) if g.geom_type == "Polygon" and g.area > 0]
        if parts:
            solver_region = shapely.geometry.MultiPolygon(parts)
    walls = as_walls(walls_m)
    if cfg.wall_merge_m > 0:
        walls = merge_walls(walls, cfg.wall_merge_m)
    wall_n = wall_normals(walls, container)
    walls4 = np.ascontiguousarray(walls.reshape(-1, 4))
    segs, reflex = region_arrays(solver_region)
    return dict(container=container, region=region, solver_region=solver_region, fpolys=fpolys, walls=walls,
                walls4=walls4, wall_n=wall_n, segs=segs, reflex=reflex)


def _schedules(cfg) -> dict:
    """Energy weights and stiffness schedules per type, the defaults updated by ``cfg``'s."""
    gam = dict(ENERGY_WEIGHTS)
    gam.update(cfg.weights or {})
    sch = dict(STIFFNESS)
    sch.update(cfg.stiffness or {})
    collide = COLLISION_MODES[cfg.collision]
    weights_arr = np.array([float(gam[t]) for t in CONSTRAINT_TYPES])
    if collide == COLLIDE_OFF:
        weights_arr[T_COLLISION] = 0.0
    k0, m_rate, mode = schedule_arrays(sch)
    return dict(weights=weights_arr, k0=k0, m_rate=m_rate, mode=mode, collide=collide)


def _item_arrays(items, margin_m) -> dict:
    """Per-item arrays: sizes, inverse masses (from volumes), clearances, wall flags and gaps, priorities."""
    n = len(items)
    size = np.array([it.size_m for it in items], dtype=np.float64).reshape(n, 3)
    pinned = np.array([it.pinned is not None for it in items], dtype=bool)
    vol = size.prod(axis=1)
    inv_mass_items = np.where(pinned, 0.0, 1.0 / np.maximum(vol, 1e-12))
    if (~pinned).any():
        inv_mass_items = inv_mass_items / inv_mass_items[~pinned].mean()
    return dict(
        size=size, height=size[:, 2], area=size[:, 0] * size[:, 1], pinned=pinned, inv_mass=inv_mass_items,
        clear=np.array([it.clearances() for it in items], dtype=np.float64).reshape(n, 4),
        against=np.array([it.against_wall for it in items], dtype=bool),
        parallel=np.array([it.parallel_to_wall and not it.against_wall for it in items], dtype=bool),
        wall_gap=np.array([it.wall_gap_m if it.wall_gap_m is not None else (margin_m, -1.0) for it in items],
                          dtype=np.float64).reshape(n, 2),
        priority=np.array([it.priority for it in items], dtype=np.float64),
    )


def prepare_request(items, container, walls_m, forbidden, constraints, groups, cfg: SolveConfig) -> LayoutRequest:
    """Check a layout request and put it in arrays (everything but the active set and the poses)."""
    items = list(items)
    floor = _floor(container, walls_m, forbidden, cfg, bool(len(items) or len(groups)))
    gb = Groups(groups, items)
    arr = _item_arrays(items, cfg.margin_m)
    warnings: list[str] = []
    if (arr["against"] | arr["parallel"]).any() and len(floor["walls"]) == 0:
        warnings.append("no wall segments given: `against_wall` / `parallel_to_wall` are ignored for "
                        + ", ".join(it.id for it in items if it.against_wall or it.parallel_to_wall))
    constraints = tuple(constraints)
    cons = expand_constraints(constraints, items, gb.groups)
    balance = cons["balance"]
    balance_c = np.zeros(2)
    if balance is not None:
        balance_c = np.asarray(balance.centre_m if balance.centre_m is not None
                               else floor["region"].centroid.coords[0], dtype=np.float64)
    below, stack_depth = _stacks(cons, items)
    stacked = np.array([it.id in below for it in items], dtype=bool)
    return LayoutRequest(items=items, ids=[it.id for it in items], n=len(items), groups=gb, **arr,
                         constraints=constraints, cons=cons, balance=balance, balance_c=balance_c, below=below,
                         stack_depth=stack_depth, stacked=stacked, **floor, **_schedules(cfg), config=cfg,
                         warnings=warnings)


def _particles(req: LayoutRequest, active) -> Particles:
    """Particles of a problem: the active items, then the groups with an active leaf, and their inverse masses."""
    gb, n = req.groups, req.n
    by_id = {g.id: g for g in gb.groups}

    def leaf_items(gid):
        return [gb.index[x] for x in gb.leaves(gid, by_id)]

    idx = [int(i) for i in np.flatnonzero(active)]
    gl = [g for g in gb.groups if any(active[i] for i in leaf_items(g.id))]
    part = idx + [gb.index[g.id] for g in gl]
    local = {(req.ids[i] if i < n else gb.groups[i - n].id): k for k, i in enumerate(part)}
    inv = np.zeros(len(part))
    inv[: len(idx)] = req.inv_mass[idx]
    for k, g in enumerate(gl):
        lv = [i for i in leaf_items(g.id) if active[i]]
        inv[len(idx) + k] = 0.0 if req.pinned[lv].any() else 1.0 / np.sum(1.0 / req.inv_mass[lv])
    return Particles(idx=idx, groups=gl, local=local, inv=inv)


def build_problem(req: LayoutRequest, active) -> Built:
    """The :class:`synth.pbd.Problem` of the active items (bool mask over ``req.items``) and their groups."""
    pt = _particles(req, active)
    idx = pt.idx
    m = len(pt.local)
    ni = len(idx)

    def pad(a, shape_tail, dtype=np.float64):
        out = np.zeros((m, *shape_tail), dtype=dtype)
        out[:ni] = a[idx]
        return out

    half = np.zeros((m, 2))
    half[:ni] = 0.5 * req.size[idx, :2]
    hgt = np.zeros(m)
    hgt[:ni] = req.height[idx]
    solid = np.zeros(m, dtype=bool)
    solid[:ni] = True
    z_inv = np.zeros(m)
    z_inv[:ni] = req.stacked[idx].astype(float)
    fields: dict = {}
    rows: dict = {}
    for mod in modules():
        if hasattr(mod, "rows"):
            f, r = mod.rows(req, pt)
            fields.update(f)
            rows.update(r)
    cfg = req.config
    radius = bounding_radius(np.ascontiguousarray(half), pad(req.clear, (4,)), float(cfg.margin_m))
    radius[ni:] = 0.0
    P = Problem(
        half=half, height=hgt, inv_mass=pt.inv, z_inv=z_inv, solid=solid, clear=pad(req.clear, (4,)),
        against=pad(req.against & (len(req.walls) > 0), (), bool), parallel=pad(req.parallel, (), bool),
        wall_gap=pad(req.wall_gap, (2,)), **fields,
        weights=req.weights, k0=req.k0, m_rate=req.m_rate, mode=req.mode, radius=radius,
        sphere_r=np.hypot(half[:, 0], half[:, 1]), collide=int(req.collide), jacobi=bool(cfg.batch),
        margin=float(cfg.margin_m),
    )
    counts: dict = {}
    for mod in modules():
        counts.update(mod.counts(P))
    part = np.array(idx + [req.groups.index[g.id] for g in pt.groups], dtype=np.int64)
    return Built(P, part, {t: counts[t] for t in CONSTRAINT_TYPES}, rows)
