"""The layout stage: a furniture list on a floor, through ``synth``'s solver, to placements.

Floor-standing furniture is laid out by :func:`synth.solve_layout` on the
floor polygon, with only the polygon's ``wall`` edges counting as walls.
Floor coverings (rugs) do not collide with furniture: they are laid out
afterwards, centred under what they are ``near`` when that fits on the floor.

The furniture list speaks of gaps between footprints; so does the solver's
``Distance(..., between="footprints")`` (closest points of the oriented
footprints), which is what this stage uses.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import shapely.geometry

from pipeline.errors import NoFloorFound
from pipeline.furniture.schema import CONSTRAINT_TYPES, SolverPlan, UnsupportedConstraintType
from pipeline.furniture.schema import constraint_label as _label  # ranks.py and rerender.py read it here
from pipeline.scene import Floor, Placement

__all__ = ["solve_furniture_layout", "layout_items", "default_visibility", "viewer_context", "solver_compiled",
           "check_list_constraints", "check_free_floor", "MIN_FREE_FLOOR_M2"]

#: Less floor than this left for furniture (after forbidden zones and the floor kept clear round the camera) is none.
MIN_FREE_FLOOR_M2 = 0.01


#: Classes whose yaw is free even when nothing else fixes it (round, or turned by whoever uses them).
FREE_YAW_CLASSES = frozenset({"plant", "floor_lamp", "office_chair", "stool", "round_table"})


#: Seating and the focal pieces it looks at: by default they stay mostly unhidden from the camera.
SEEN_CLASSES = frozenset({"sofa", "armchair", "chair", "bench", "office_chair", "bed", "single_bed", "tv_stand",
                          "coffee_table", "dining_table", "desk", "sideboard", "dresser"})

#: A piece at least this tall (metres: wardrobes, bookshelves, tall plants, floor lamps) hides what stands behind it.
TALL_M = 1.2

#: Least unhidden share of each default visibility request's pieces, and its weight (below the list's own 1).
DEFAULT_VISIBLE_FRACTION = 0.8
DEFAULT_VISIBLE_WEIGHT = 0.5


def default_visibility(items, context, *, unseen=frozenset()) -> list:
    """The camera's default ``synth`` visibility requests for laid-out ``items`` (``synth.LayoutItem``).

    With a viewer in ``context`` (:data:`pipeline.furniture.schema.CONTEXT_KEYS`): the seating and its
    focal pieces (:data:`SEEN_CLASSES`) unhidden by every other piece, and every other piece (rugs
    aside) unhidden by the tall ones (:data:`TALL_M`). None without a viewer. The ids ``unseen`` (whose
    default gave way) are kept unhidden by neither; they still count as occluders.
    """
    from synth.families.visibility import Visible

    if "viewer_xy_m" not in context or "viewer_height_m" not in context:
        return []
    solid = [it for it in items if it.size_m[2] > 0.05]
    seen = tuple(it.id for it in solid if it.cls in SEEN_CLASSES and it.id not in unseen)
    tall = tuple(it.id for it in solid if it.size_m[2] >= TALL_M and it.cls not in SEEN_CLASSES)
    rest = tuple(it.id for it in solid if it.id not in seen and it.id not in tall and it.id not in unseen)
    kw = dict(viewer_xy_m=context["viewer_xy_m"], viewer_height_m=context["viewer_height_m"],
              min_fraction=DEFAULT_VISIBLE_FRACTION, weight=DEFAULT_VISIBLE_WEIGHT)
    out = []
    if seen and len(solid) > 1:
        out.append(Visible(seen, label="default: the seating and its focal pieces seen from the camera", **kw))
    if rest and tall:
        out.append(Visible(rest, occluders=tall, label="default: tall pieces hide nothing from the camera", **kw))
    return out


def viewer_context(camera) -> dict:
    """The layout's context from a scene camera: the viewer's floor point and eye height (metres)."""
    c = camera.center_floor_m
    return {"viewer_xy_m": (float(c[0]), float(c[1])), "viewer_height_m": float(c[2])}


def solver_compiled() -> bool:
    """Whether the floor solver is compiled on this machine already (:func:`synth.solver_compiled`): False
    on a fresh install, whose first layout then waits a minute or two for numba."""
    import synth

    return synth.solver_compiled()


def unmet_constraints(report) -> list[str]:
    """One line per constraint of the list the layout does not meet, from a floor solver report.

    Each names where the constraint was written, its items and how far off
    it is: ``"living-room.yaml, line 23, constraints[0] (sofa, tv): off by 90 deg"``.
    """
    from synth.layout import MET_TOL_M, MET_TOL_RAD

    out = []
    for e in report.get("constraints", []):
        if e.get("met") is not False:
            continue
        off = []
        if e.get("max_m") is not None and e["max_m"] > MET_TOL_M:
            off.append(f"{e['max_m']:.2f} m")
        if e.get("max_rad") is not None and e["max_rad"] > MET_TOL_RAD:
            off.append(f"{math.degrees(e['max_rad']):.0f} deg")
        where = e.get("label") or e.get("type", "constraint")
        out.append(f"{where} ({', '.join(e.get('items', []))}): off by {' and '.join(off) or 'a little'}")
    return out


def layout_items(furniture, *, exclude=(), context=None):
    """The synth request for a furniture list: ``(items, constraints, pinned_ids, groups)``.

    Each constraint goes through the ``to_solver`` its type was registered
    with (:data:`pipeline.furniture.CONSTRAINT_TYPES`, declared in
    :mod:`pipeline.furniture.constraint_types`), which adds requests,
    groups and item flags (pins, walls, facing) to a
    :class:`~pipeline.furniture.schema.SolverPlan`. Items that are neither
    against a wall nor facing anything nor in a group turn parallel to the
    nearest wall, except :data:`FREE_YAW_CLASSES`.

    Parameters
    ----------
    furniture : pipeline.furniture.FurnitureList
        Its floor items (CAPS items split off).
    exclude : collection of str
        Ids left out of the layout; requests naming them are dropped.
    context : dict or None
        What the layout knows besides the list (:data:`pipeline.furniture.schema.CONTEXT_KEYS`, e.g. the viewer).

    Returns
    -------
    items : list of synth.LayoutItem
        One per item not excluded, in list order.
    constraints : list
        The synth requests, in list order.
    pinned_ids : set of str
    groups : list
        The synth groups.

    Raises
    ------
    UnsupportedConstraintType
        A constraint's type is not registered, or has no ``to_solver``.
    """
    from synth import LayoutItem

    from pipeline.fitting import solver_priorities

    rank = solver_priorities([it for it in furniture.items if it.id not in exclude])
    plan = SolverPlan(by_id={it.id: it for it in furniture.items},
                      kept=frozenset(it.id for it in furniture.items if it.id not in exclude),
                      wall={it.id: it.against_wall for it in furniture.items}, context=dict(context or {}))
    for k, c in enumerate(furniture.constraints):
        ctype = CONSTRAINT_TYPES.get(c.type)
        if ctype is None or ctype.to_solver is None:
            why = "is not registered" if ctype is None else "was registered without a `to_solver`"
            raise UnsupportedConstraintType(
                f"{c.where}: constraint type `{c.type}` {why}, so the layout solver cannot lay it out; register it "
                "with its conversion (see pipeline/furniture/schema.py) or remove the constraint"
            )
        plan.index = k
        ctype.to_solver(c, plan)
    pins = plan.pins
    items = []
    for it in furniture.items:
        if it.id in exclude:
            continue
        on_wall = bool(plan.wall[it.id]) and it.id not in pins
        free = not on_wall and it.id not in plan.faces and it.id not in plan.grouped and it.cls not in FREE_YAW_CLASSES
        items.append(
            LayoutItem(
                id=it.id,
                cls=it.cls,
                size_m=tuple(it.size_m),
                against_wall=on_wall,
                pinned=pins.get(it.id),
                clearance_front_m=float(it.min_clearance_front_m),
                clearance_m=(float(it.min_clearance_back_m), 0.0, 0.0, 0.0) if it.min_clearance_back_m > 0 else None,
                priority=rank.get(it.id, 0.0),
                parallel_to_wall=(free or it.id in plan.parallel) and not on_wall and it.id not in pins,
                wall_gap_m=plan.wall_gap_m.get(it.id) if on_wall else None,
            )
        )
    return items, plan.constraints, set(plan.pins), plan.groups


def _covering_yaws(target: Placement | None, floor: Floor) -> list[float]:
    """Orientations worth trying for a floor covering: its target's, the walls', then the floor frame's axes.

    The floor frame follows the board, which a user may lay at any angle to
    the walls; a large rug that only fits along the walls would be missed by
    the frame's axes alone. Each yaw also stands for the one a quarter turn
    away (both are tried), and near-duplicates (within 0.5 degree, modulo a
    half turn) are dropped.
    """
    base = [] if target is None else [float(target.yaw_rad)]
    for (x0, y0), (x1, y1) in floor.wall_segments_m():
        base.append(math.atan2(y1 - y0, x1 - x0))
    base.append(0.0)
    out: list[float] = []
    for a in base:
        for yaw in (a, a + 0.5 * math.pi):
            yaw = math.remainder(yaw, math.pi)
            if all(abs(math.remainder(yaw - b, math.pi)) > math.radians(0.5) for b in out):
                out.append(yaw)
    return out


def _rug_pose(rug, target: Placement | None, free, floor: Floor, rng) -> tuple[float, float, float] | None:
    """A pose for a floor covering: under its target when that fits on the free floor, else anywhere on it.

    Every spot is tried in the orientations of :func:`_covering_yaws` (the
    target's first, then the walls', then the floor frame's axes).
    """
    yaws = _covering_yaws(target, floor)
    spots = []
    if target is not None:
        spots.append((float(target.pos_m[0]), float(target.pos_m[1])))
    if not free.is_empty:
        c = free.representative_point()
        spots.append((c.x, c.y))
    grown = free.buffer(1e-6)

    def fits(x, y, yaw):
        return grown.contains(Placement(rug.id, rug.cls, rug.size_m, (x, y, 0.0), yaw).footprint_m())

    for x, y in spots:
        for yaw in yaws:
            if fits(x, y, yaw):
                return x, y, yaw
    # search the floor for a spot that holds it
    minx, miny, maxx, maxy = free.bounds if not free.is_empty else floor.polygon.bounds
    for _ in range(400):
        x, y = rng.uniform(minx, maxx), rng.uniform(miny, maxy)
        if not grown.contains(shapely.geometry.Point(x, y)):
            continue
        for yaw in yaws:
            if fits(x, y, yaw):
                return x, y, yaw
    return None


#: Fresh random starts the floor solver tries after a failed exact check before it drops an object
#: (synth.solve_layout's ``restarts``, its own default 4): a start takes milliseconds, so more of them
#: cost little and leave fewer pieces out.
LAYOUT_RESTARTS = 12

#: Independent random starts of the floor solver whose valid layouts compete on energy (synth.solve_layout's
#: ``starts``, its own default 3 below 50 objects); the first ones are those of fewer starts, so more only lower it.
LAYOUT_STARTS = 16


def _unplaceable_pins(furniture, floor: Floor, keep_clear=()) -> dict[str, str]:
    """``{id: reason}`` for the items pinned (``at``) where they cannot stand: off the floor or in a no-go zone.

    A pinned item does not move, so no solve can mend it; it is left out of
    the layout at once, with what is wrong with its pin.
    """
    from synth.layout import AREA_TOL_M2

    by_id = {it.id: it for it in furniture.items}
    out = {}
    for c in furniture.constraints:
        if c.type != "at":
            continue
        (sid,) = c.refs["subject"]
        it = by_id[sid]
        x, y = (float(v) for v in c.params["xy_m"])
        yaw = float(c.params.get("yaw_rad") or 0.0)
        fp = Placement(it.id, it.cls, it.size_m, (x, y, 0.0), yaw).footprint_m()
        where = f"pinned at ({x:.2f}, {y:.2f}) m ({_label(c)})"
        off = fp.difference(floor.polygon).area
        if off > AREA_TOL_M2:
            out[sid] = (f"{where}, but {off:.2g} m2 of its {fp.area:.2f} m2 footprint lies off the floor found in the "
                        "photo (plan.png draws it); pins are metres on the board's axes from its first inner corner")
        elif any(fp.intersection(z).area > AREA_TOL_M2 for z in keep_clear):
            out[sid] = (f"{where}, but that is in the floor kept clear around the point below the camera (it would "
                        "fill the picture); pin it further from the camera")
        elif any(fp.intersection(z).area > AREA_TOL_M2 for z in floor.forbidden):
            out[sid] = f"{where}, but that is in one of the floor's forbidden zones"
    return out


def check_free_floor(floor: Floor, keep_clear=(), *, clearance_m: float = 0.0) -> float:
    """The floor left for furniture, m2; :class:`NoFloorFound` when it is under :data:`MIN_FREE_FLOOR_M2`.

    Parameters
    ----------
    floor : Floor
    keep_clear : sequence of shapely Polygon
        The floor kept clear round the point below the camera (:func:`pipeline.run.camera_keep_clear`).
    clearance_m : float
        Its radius, metres, for the message.

    Raises
    ------
    NoFloorFound
        Saying how much floor the photo shows, what took it, and what to change.
    """
    seen = float(floor.polygon.area)
    allowed = floor.polygon
    for z in floor.forbidden:
        allowed = allowed.difference(z)
    free = allowed
    for z in keep_clear:
        free = free.difference(z)
    if free.area >= MIN_FREE_FLOOR_M2:
        return float(free.area)
    if seen < MIN_FREE_FLOOR_M2:
        raise NoFloorFound(f"the floor seen is {seen:.2g} m2, too little for any furniture: photograph more of the floor")
    if allowed.area >= MIN_FREE_FLOOR_M2:
        raise NoFloorFound(
            f"the floor seen is {seen:.1f} m2, all within {clearance_m:g} m of the point below the camera, which is "
            "kept clear of furniture (it would fill the picture): step back so that more floor is in view, or lower "
            f"--camera-clearance (now {clearance_m:g} m)"
        )
    raise NoFloorFound(
        f"the floor seen is {seen:.1f} m2, all of it in the floor's forbidden zones: no furniture can stand on it; "
        "photograph more of the floor"
    )


def _cannot_fit(furniture, floor: Floor, keep_clear, exclude) -> dict[str, str]:
    """``{id: reason}`` for floor pieces that no solve can place (:func:`pipeline.fitting.pre_drop`)."""
    from pipeline.fitting import pre_drop

    free = floor.polygon
    for z in tuple(floor.forbidden) + tuple(keep_clear):
        free = free.difference(z)
    on_top = {c.refs["subject"][0] for c in furniture.constraints if c.type == "stack"}
    pinned = {c.refs["subject"][0] for c in furniture.constraints if c.type == "at"}
    ground = [it for it in furniture.items if it.id not in exclude and it.id not in on_top]
    return pre_drop(ground, free, placeable={it.id for it in ground} - pinned)


def solve_furniture_layout(furniture, floor: Floor, *, seed: int = 0, keep_clear=(), context=None,
                           on_failure: str = "drop"):
    """Lay ``furniture`` out on ``floor``.

    ``keep_clear`` are extra polygons no furniture may touch (for example the
    floor right in front of the camera, where furniture would fill the picture).
    ``context`` (:func:`viewer_context`) gives the viewer: the list's ``visible``
    constraints read it, and a list without any gets :func:`default_visibility`,
    whose entries the report keeps apart (``visibility``) from the list's.
    ``on_failure="report"`` stops where the solver would leave a piece out (:func:`synth.solve_layout`).

    Returns
    -------
    placements : list of Placement
        The placed objects, in the list's order.
    report : dict
        The solver's report (``unplaced`` lists what did not fit, with reasons).
    """
    from synth import solve_layout

    coverings = [it for it in furniture.items if it.floor_covering]
    pin_reasons = _unplaceable_pins(furniture, floor, keep_clear)
    pin_reasons.update(_cannot_fit(furniture, floor, keep_clear, {it.id for it in coverings} | set(pin_reasons)))
    items, constraints, _, groups = layout_items(furniture, exclude={it.id for it in coverings} | set(pin_reasons),
                                                 context=context)
    n_list = len(constraints)
    if not any(c.type == "visible" for c in furniture.constraints):
        unseen = {it.id for it in furniture.items if not it.seen_by_default}
        constraints = list(constraints) + default_visibility(items, context or {}, unseen=unseen)
    res = solve_layout(
        items,
        floor.polygon,
        floor.wall_segments_m(),
        forbidden=tuple(floor.forbidden) + tuple(keep_clear),
        seed=seed,
        constraints=constraints,
        groups=groups,
        restarts=LAYOUT_RESTARTS,
        starts=LAYOUT_STARTS,
        on_failure=on_failure,
    )
    below = {c.refs["subject"][0]: c.refs["target"][0] for c in furniture.constraints if c.type == "stack"}
    by_id = {it.id: it for it in furniture.items}
    placed: dict[str, Placement] = {}
    for k, li in enumerate(items):
        if not res.placed[k]:
            continue
        it = by_id[li.id]
        placed[li.id] = Placement(
            id=it.id,
            cls=it.cls,
            size_m=it.size_m,
            pos_m=(float(res.pos_m[k, 0]), float(res.pos_m[k, 1]), float(res.z_m[k])),
            yaw_rad=math.remainder(float(res.yaw_rad[k]), 2.0 * math.pi),  # in [-pi, pi]: scene.json is edited by hand
            color_rgb=it.color_rgb,
            mesh=it.mesh,
            support=below.get(li.id, "floor"),
            mesh_front=it.mesh_front,
            mesh_up=it.mesh_up,
        )
    report = dict(res.report)
    report["visibility"] = list(report.get("constraints", []))[n_list:]
    report["constraints"] = list(report.get("constraints", []))[:n_list]
    unplaced = list(report.get("unplaced", [])) + list(pin_reasons)
    reasons = dict(report.get("unplaced_reasons", {}))
    reasons.update(pin_reasons)
    rng = np.random.default_rng(seed)
    free = floor.polygon
    for z in keep_clear:
        free = free.difference(z)
    near = {}
    for c in furniture.constraints:
        if c.type in ("near", "distance"):
            subj = c.refs.get("subject", c.refs.get("a", ()))
            tgt = c.refs.get("target", c.refs.get("b", ()))
            for s in subj:
                if tgt:
                    near.setdefault(s, tgt[0])
    for rug in coverings:
        target = placed.get(near.get(rug.id, ""))
        pose = _rug_pose(rug, target, free, floor, rng)
        if pose is None:
            unplaced.append(rug.id)
            reasons[rug.id] = "no spot on the floor holds it"
            continue
        placed[rug.id] = Placement(rug.id, rug.cls, rug.size_m, (pose[0], pose[1], 0.0), pose[2], rug.color_rgb, rug.mesh,
                                   "floor", mesh_front=rug.mesh_front, mesh_up=rug.mesh_up)
    report["unplaced"] = unplaced
    report["unplaced_reasons"] = reasons
    ordered = [placed[it.id] for it in furniture.items if it.id in placed]
    return ordered, report


def check_list_constraints(furniture, placements, floor: Floor, *, keep_clear=()) -> list[dict]:
    """Each floor constraint of ``furniture`` measured on ``placements`` as they stand, without moving anything.

    The floor solver is handed every floor-standing placement pinned where it
    is and stopped after one sweep, so its report (the same entries as a
    run's ``report["constraints"]``: ``label``, ``items``, ``max_m``,
    ``max_rad``, ``met``) describes this layout. Items of the list that are
    not placed, floor coverings and CAPS items are left out, as in a run.

    Parameters
    ----------
    furniture : pipeline.furniture.FurnitureList
        The whole list (its CAPS items are split off here).
    placements : sequence of Placement
    floor : Floor
    keep_clear : sequence of shapely Polygon

    Returns
    -------
    list of dict
    """
    from synth import solve_layout

    from pipeline.caps_stage import split_furniture

    floor_list, _ = split_furniture(furniture)
    by_id = {p.id: p for p in placements}
    exclude = {it.id for it in floor_list.items if it.floor_covering or it.id not in by_id}
    items, constraints, _, groups = layout_items(floor_list, exclude=exclude)
    if not items:
        return []
    pinned = [dataclasses.replace(li, pinned=(float(by_id[li.id].pos_m[0]), float(by_id[li.id].pos_m[1]),
                                              float(by_id[li.id].yaw_rad))) for li in items]
    res = solve_layout(pinned, floor.polygon, floor.wall_segments_m(), forbidden=tuple(floor.forbidden) + tuple(keep_clear),
                       constraints=constraints, groups=groups, starts=1, restarts=0, max_iters=1, on_failure="report")
    return list(res.report.get("constraints", []))
