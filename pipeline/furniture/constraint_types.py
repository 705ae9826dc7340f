"""The built-in constraint types of the furniture list, each declared once.

One block per type: its cross-field check (if any), its conversion to the
floor solver's requests (``to_solver``, see :class:`SolverPlan`) and its
registration with its fields and doc. The order of registration is the
order the reference and the error messages list the types in. To add a
type, see the recipe in :mod:`pipeline.furniture.schema`.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from pipeline.errors import FurnitureListError
from pipeline.furniture.model import ConstraintSpec
from pipeline.furniture.schema import ConstraintType, ParamField, RefField, SolverPlan, register_constraint_type

# --- helpers shared by the conversions ------------------------------------------


def _weight(c: ConstraintSpec) -> float:
    """The constraint's ``weight`` (1 for a type that takes none)."""
    return float(c.params.get("weight", 1.0))


def _footprint_gaps(c: ConstraintSpec, plan: SolverPlan, a_ids, b_ids, lo_m: float | None, hi_m: float | None) -> None:
    """A footprint-gap ``synth.Distance`` in ``[lo_m, hi_m]`` (None: open) for each kept pair of two different items."""
    from synth import Distance

    lo_c = 0.0 if lo_m is None else float(lo_m)
    hi_c = math.inf if hi_m is None else float(hi_m)
    for a in plan.keep(a_ids):
        for b in plan.keep(b_ids):
            if a != b:
                plan.constraints.append(Distance(a, b, min_m=lo_c, max_m=max(hi_c, lo_c), between="footprints",
                                                 weight=_weight(c), label=plan.label(c)))


def _hold(c: ConstraintSpec, plan: SolverPlan) -> None:
    """Mark the items of a group or stack as held by it (they do not turn to a wall by themselves)."""
    plan.grouped.update(c.refs["subject"])
    plan.grouped.update(c.refs.get("target", ()))


def _spacing(c: ConstraintSpec, plan: SolverPlan, subj) -> tuple[float, float, float]:
    """``(gap_m, pitch_m, length_m)`` of a row or arc of ``subj``: the widest member plus the gap, per member."""
    gap = float(c.params.get("gap_m", 0.05))
    widths = [plan.by_id[i].size_m[0] for i in subj]
    pitch = max(widths) + gap
    return gap, pitch, pitch * len(subj)


def _row_offsets(sizes, gap: float) -> tuple:
    """Local poses ``(x, y, yaw)`` of a rigid row: side by side along x, ``gap`` between footprints, backs aligned.

    Members face the group's front (+y) and their backs lie on one line, so
    a row of a bed between two nightstands stands against a wall as one.

    >>> _row_offsets([(0.45, 0.4, 0.5), (1.0, 2.0, 0.9), (0.45, 0.4, 0.5)], 0.05)
    ((-0.775, -0.8, 0.0), (0.0, 0.0, 0.0), (0.775, -0.8, 0.0))
    """
    widths = [float(s[0]) for s in sizes]
    depths = [float(s[1]) for s in sizes]
    x = -0.5 * (sum(widths) + gap * (len(widths) - 1))
    out = []
    for w, d in zip(widths, depths):
        out.append((round(x + 0.5 * w, 12), round(0.5 * (d - max(depths)), 12), 0.0))
        x += w + gap
    return tuple(out)


def _around_offsets(target, members) -> tuple:
    """Rigid offsets: ``target`` at the origin, ``members`` evenly round it facing it (on its sides)."""
    w, d = 0.5 * target.size_m[0], 0.5 * target.size_m[1]
    out = [(0.0, 0.0, 0.0)]
    n = len(members)
    for k, (m, gap) in enumerate(members):
        phi = -0.5 * math.pi + 2.0 * math.pi * k / n  # the first one in front (-y side)
        ux, uy = math.cos(phi), math.sin(phi)
        # where the ray from the centre leaves the table's rectangle
        t = min(w / abs(ux) if abs(ux) > 1e-9 else math.inf, d / abs(uy) if abs(uy) > 1e-9 else math.inf)
        r = t + gap + 0.5 * m.size_m[1]
        out.append((r * ux, r * uy, math.atan2(ux, -uy)))
    return tuple(out)


# --- the types ------------------------------------------------------------------


def _check_min_max(params: Mapping[str, Any]) -> str | None:
    lo, hi = params.get("min_m"), params.get("max_m")
    if lo is None and hi is None:
        return "give `min`, `max` or both (metres between the two footprints)"
    if lo is not None and hi is not None and lo > hi:
        return f"`min` ({lo:g} m) is more than `max` ({hi:g} m); swap them"
    return None


def _distance_to_solver(c: ConstraintSpec, plan: SolverPlan) -> None:
    _footprint_gaps(c, plan, c.refs["a"], c.refs["b"], c.params.get("min_m"), c.params.get("max_m"))


register_constraint_type(ConstraintType(
    "distance",
    refs=(RefField("a"), RefField("b")),
    params=(ParamField("min", "length", doc="least gap, metres"), ParamField("max", "length", doc="largest gap, metres")),
    check=_check_min_max,
    distinct=(("a", "b"),),
    doc="the footprints of `a` and `b` between `min` and `max` metres apart",
    to_solver=_distance_to_solver,
))


def _near_to_solver(c: ConstraintSpec, plan: SolverPlan) -> None:
    _footprint_gaps(c, plan, c.refs["subject"], c.refs["target"], None, c.params.get("max_m", 1.0))


register_constraint_type(ConstraintType(
    "near",
    refs=(RefField("subject"), RefField("target")),
    params=(ParamField("max", "length", default=1.0, doc="largest gap, metres (default 1)"),),
    distinct=(("subject", "target"),),
    doc="`subject` within `max` metres of `target`",
    to_solver=_near_to_solver,
))


def _away_to_solver(c: ConstraintSpec, plan: SolverPlan) -> None:
    _footprint_gaps(c, plan, c.refs["subject"], c.refs["target"], c.params.get("min_m", 1.5), None)


register_constraint_type(ConstraintType(
    "away",
    refs=(RefField("subject"), RefField("target")),
    params=(ParamField("min", "length", default=1.5, doc="least gap, metres (default 1.5)"),),
    distinct=(("subject", "target"),),
    doc="`subject` at least `min` metres from `target`",
    to_solver=_away_to_solver,
))


def _face_to_solver(c: ConstraintSpec, plan: SolverPlan) -> None:
    from synth import Facing

    plan.faces.update(c.refs["subject"])
    tol = float(c.params.get("tolerance_rad", 0.0))
    plan.constraints += [Facing(a, b, weight=_weight(c), tolerance_rad=tol, label=plan.label(c))
                         for a in plan.keep(c.refs["subject"]) for b in plan.keep(c.refs["target"]) if a != b]


register_constraint_type(ConstraintType(
    "face",
    refs=(RefField("subject"), RefField("target")),
    params=(ParamField("tolerance", "angle", default=15.0, doc="allowed error, degrees (default 15)"),),
    distinct=(("subject", "target"),),
    doc="`subject`'s front turned towards `target`",
    to_solver=_face_to_solver,
))


def _against_wall_to_solver(c: ConstraintSpec, plan: SolverPlan) -> None:
    for sid in c.refs["subject"]:
        plan.wall[sid] = True
        plan.wall_gap_m[sid] = (0.0, float(c.params.get("gap_m", 0.05)))


register_constraint_type(ConstraintType(
    "against_wall",
    refs=(RefField("subject"),),
    params=(ParamField("gap", "length", default=0.05, doc="largest gap to the wall, metres (default 0.05)"),),
    doc="`subject`'s back within `gap` metres of a wall",
    weighted=False,
    to_solver=_against_wall_to_solver,
))


def _at_to_solver(c: ConstraintSpec, plan: SolverPlan) -> None:
    (sid,) = c.refs["subject"]
    x, y = c.params["xy_m"]
    plan.pins[sid] = (float(x), float(y), float(c.params.get("yaw_rad") or 0.0))


register_constraint_type(ConstraintType(
    "at",
    refs=(RefField("subject", single=True),),
    params=(ParamField("xy", "xy", required=True, doc="[x, y] on the floor, metres"),
            ParamField("yaw", "angle", doc="degrees counter-clockwise, 0 = front faces +y (optional)")),
    doc="pins `subject` at `xy` (and `yaw`, if given)",
    weighted=False,
    to_solver=_at_to_solver,
))


def _heat_point_to_solver(c: ConstraintSpec, plan: SolverPlan) -> None:
    from synth import HeatPoint

    rel = c.refs.get("relative_to", (None,))[0]
    subj = plan.keep(c.refs["subject"])
    if subj and (rel is None or rel in plan.kept):
        plan.constraints.append(HeatPoint(subj, tuple(c.params["xy_m"]), relative_to=rel, weight=_weight(c),
                                          label=plan.label(c)))


register_constraint_type(ConstraintType(
    "heat_point",
    refs=(RefField("subject"), RefField("relative_to", required=False, single=True)),
    params=(ParamField("xy", "xy", required=True, doc="[x, y] target of the centre of mass, metres"),),
    doc="the centre of mass of `subject` at `xy` (floor frame, or an offset in `relative_to`'s frame)",
    to_solver=_heat_point_to_solver,
))


def _focal_point_to_solver(c: ConstraintSpec, plan: SolverPlan) -> None:
    from synth import FocalPoint

    p = c.params
    if p.get("face", True) is not False:
        plan.faces.update(c.refs["subject"])
    (focus,) = c.refs["focus"]
    subj = plan.keep(c.refs["subject"])
    if subj and focus in plan.kept:
        tol = min(float(p.get("tolerance_m", 0.1)), float(p["distance_m"]))
        plan.constraints.append(FocalPoint(focus, subj, float(p["distance_m"]), tol, face=bool(p.get("face", True)),
                                           weight=_weight(c), label=plan.label(c)))


register_constraint_type(ConstraintType(
    "focal_point",
    refs=(RefField("subject"), RefField("focus", single=True)),
    params=(ParamField("distance", "length", required=True, doc="distance of the centres from the focus, metres"),
            ParamField("tolerance", "length", default=0.1, doc="allowed error, metres (default 0.1)"),
            ParamField("face", "bool", default=True, doc="also turn to face the focus (default true)")),
    distinct=(("subject", "focus"),),
    doc="`subject` gathers at `distance` around `focus` (which stays put) and faces it",
    to_solver=_focal_point_to_solver,
))


def _traffic_lane_to_solver(c: ConstraintSpec, plan: SolverPlan) -> None:
    from synth import TrafficLane

    p = c.params
    (origin,) = c.refs["origin"]
    subj = plan.keep(c.refs["subject"])
    if subj and origin in plan.kept:
        side = int(p.get("side", 0))
        plan.constraints.append(TrafficLane(subj, origin, tuple(p["vector_m"]), 0.5 * float(p.get("width_m", 1.0)),
                                            sides=(side,) * len(subj) if side else (), weight=_weight(c),
                                            label=plan.label(c)))


register_constraint_type(ConstraintType(
    "traffic_lane",
    refs=(RefField("subject"), RefField("origin", single=True)),
    params=(ParamField("vector", "xy", required=True, doc="[x, y] of the lane in `origin`'s frame (y = its front), metres"),
            ParamField("width", "length", default=1.0, doc="width of the free lane, metres (default 1)"),
            ParamField("side", "side", default="either",
                       doc="left or right: `subject` in the lane leaves it by that side (looking along it "
                           "from `origin`), crossing it if need be; either (default): by the nearer side")),
    distinct=(("subject", "origin"),),
    doc="`subject` keeps out of a lane of `width` along `vector` from `origin`",
    to_solver=_traffic_lane_to_solver,
))


def _symmetry_to_solver(c: ConstraintSpec, plan: SolverPlan) -> None:
    from synth import Symmetry

    (focus,) = c.refs["focus"]
    subj = plan.keep(c.refs["subject"])
    if subj and focus in plan.kept:
        plan.constraints.append(Symmetry(subj, focus, weight=_weight(c), label=plan.label(c)))


register_constraint_type(ConstraintType(
    "symmetry",
    refs=(RefField("subject"), RefField("focus", single=True)),
    distinct=(("subject", "focus"),),
    doc="the centre of mass of `subject` on the axis straight in front of `focus`",
    to_solver=_symmetry_to_solver,
))


def _visual_balance_to_solver(c: ConstraintSpec, plan: SolverPlan) -> None:
    from synth import VisualBalance

    plan.constraints.append(VisualBalance(weight=_weight(c), label=plan.label(c)))


register_constraint_type(ConstraintType(
    "visual_balance",
    refs=(),
    doc="the area-weighted centre of all furniture near the centre of the floor",
    to_solver=_visual_balance_to_solver,
))


def _parallel_to_wall_to_solver(c: ConstraintSpec, plan: SolverPlan) -> None:
    plan.parallel.update(c.refs["subject"])


register_constraint_type(ConstraintType(
    "parallel_to_wall",
    refs=(RefField("subject"),),
    doc="`subject`'s sides parallel to the nearest wall, its back or a side to it (never its front)",
    weighted=False,
    to_solver=_parallel_to_wall_to_solver,
))


def _check_wall_distance(params: Mapping[str, Any]) -> str | None:
    if params.get("min_m", 0.0) > params["max_m"]:
        return f"`min` ({params['min_m']} m) is more than `max` ({params['max_m']} m); swap them"
    return None


def _wall_distance_to_solver(c: ConstraintSpec, plan: SolverPlan) -> None:
    for sid in c.refs["subject"]:
        plan.wall[sid] = True
        plan.wall_gap_m[sid] = (float(c.params.get("min_m", 0.0)), float(c.params["max_m"]))


register_constraint_type(ConstraintType(
    "wall_distance",
    refs=(RefField("subject"),),
    params=(ParamField("min", "length", default=0.0, doc="least gap of the back to a wall, metres (default 0)"),
            ParamField("max", "length", required=True, doc="largest gap, metres")),
    check=_check_wall_distance,
    doc="`subject`'s back between `min` and `max` metres from a wall, facing away from it",
    weighted=False,
    to_solver=_wall_distance_to_solver,
))


def _stack_to_solver(c: ConstraintSpec, plan: SolverPlan) -> None:
    from synth import Stack

    _hold(c, plan)
    (top,), (bottom,) = c.refs["subject"], c.refs["target"]
    if top in plan.kept and bottom in plan.kept:
        plan.constraints.append(Stack(top, bottom, label=plan.label(c)))


register_constraint_type(ConstraintType(
    "stack",
    refs=(RefField("subject", single=True), RefField("target", single=True)),
    distinct=(("subject", "target"),),
    doc="`subject` stands on top of `target` (same floor position)",
    weighted=False,
    to_solver=_stack_to_solver,
))


def _row_to_solver(c: ConstraintSpec, plan: SolverPlan) -> None:
    from synth import RigidGroup, SegmentGroup

    _hold(c, plan)
    subj = plan.keep(c.refs["subject"])
    if not subj:
        return
    gap, pitch, length = _spacing(c, plan, subj)
    gid = f"{c.type}-{plan.index + 1}"
    if c.params.get("rigid"):
        plan.groups.append(RigidGroup(gid, subj, _row_offsets([plan.by_id[i].size_m for i in subj], gap)))
    else:
        plan.groups.append(SegmentGroup(gid, subj, length, spacing_m=pitch))


register_constraint_type(ConstraintType(
    "row",
    refs=(RefField("subject"),),
    params=(ParamField("gap", "length", default=0.05, doc="gap between neighbours, metres (default 0.05)"),
            ParamField("rigid", "bool", default=False,
                       doc="a rigid row instead of members sliding along it: side by side, `gap` between them, "
                           "backs on one line")),
    doc="group: `subject` in a row (a line segment), in list order",
    weighted=False,
    to_solver=_row_to_solver,
))


def _arc_to_solver(c: ConstraintSpec, plan: SolverPlan) -> None:
    from synth import ArcGroup

    _hold(c, plan)
    subj = plan.keep(c.refs["subject"])
    if not subj:
        return
    _, pitch, length = _spacing(c, plan, subj)
    r = float(c.params["radius_m"])
    if r <= 0:
        raise FurnitureListError(f"{c.where}: `radius` must be a positive length, got {r}")
    plan.groups.append(ArcGroup(f"{c.type}-{plan.index + 1}", subj, r, min(2.0 * math.pi, length / r),
                                spacing_m=pitch))


register_constraint_type(ConstraintType(
    "arc",
    refs=(RefField("subject"),),
    params=(ParamField("radius", "length", required=True, doc="radius of the arc, metres"),
            ParamField("gap", "length", default=0.05, doc="gap between neighbours, metres (default 0.05)")),
    doc="group: `subject` along a circular arc, in list order, bulging away from its centre",
    weighted=False,
    to_solver=_arc_to_solver,
))


def _around_to_solver(c: ConstraintSpec, plan: SolverPlan) -> None:
    from synth import RigidGroup

    _hold(c, plan)
    (target,) = c.refs["target"]
    subj = tuple(i for i in plan.keep(c.refs["subject"]) if i != target)
    if subj and target in plan.kept:
        offs = _around_offsets(plan.by_id[target], [(plan.by_id[i], float(c.params.get("gap_m", 0.1))) for i in subj])
        plan.groups.append(RigidGroup(f"around-{plan.index + 1}", (target,) + subj, offs))


register_constraint_type(ConstraintType(
    "around",
    refs=(RefField("subject"), RefField("target", single=True)),
    params=(ParamField("gap", "length", default=0.1, doc="gap to the target's sides, metres (default 0.1)"),),
    distinct=(("subject", "target"),),
    doc="rigid group: `subject` evenly around `target`, facing it (chairs round a table)",
    weighted=False,
    to_solver=_around_to_solver,
))
