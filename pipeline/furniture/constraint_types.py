"""The built-in constraint types of the furniture list, each declared once: its fields, its check and its doc."""

from __future__ import annotations

from typing import Any, Mapping

from pipeline.furniture.schema import ConstraintType, ParamField, RefField, register_constraint_type


def _check_min_max(params: Mapping[str, Any]) -> str | None:
    lo, hi = params.get("min_m"), params.get("max_m")
    if lo is None and hi is None:
        return "give `min`, `max` or both (metres between the two footprints)"
    if lo is not None and hi is not None and lo > hi:
        return f"`min` ({lo:g} m) is more than `max` ({hi:g} m); swap them"
    return None


register_constraint_type(ConstraintType(
    "distance",
    refs=(RefField("a"), RefField("b")),
    params=(ParamField("min", "length", doc="least gap, metres"), ParamField("max", "length", doc="largest gap, metres")),
    check=_check_min_max,
    distinct=(("a", "b"),),
    doc="the footprints of `a` and `b` between `min` and `max` metres apart",
))
register_constraint_type(ConstraintType(
    "near",
    refs=(RefField("subject"), RefField("target")),
    params=(ParamField("max", "length", default=1.0, doc="largest gap, metres (default 1)"),),
    distinct=(("subject", "target"),),
    doc="`subject` within `max` metres of `target`",
))
register_constraint_type(ConstraintType(
    "away",
    refs=(RefField("subject"), RefField("target")),
    params=(ParamField("min", "length", default=1.5, doc="least gap, metres (default 1.5)"),),
    distinct=(("subject", "target"),),
    doc="`subject` at least `min` metres from `target`",
))
register_constraint_type(ConstraintType(
    "face",
    refs=(RefField("subject"), RefField("target")),
    params=(ParamField("tolerance", "angle", default=15.0, doc="allowed error, degrees (default 15)"),),
    distinct=(("subject", "target"),),
    doc="`subject`'s front turned towards `target`",
))
register_constraint_type(ConstraintType(
    "against_wall",
    refs=(RefField("subject"),),
    params=(ParamField("gap", "length", default=0.05, doc="largest gap to the wall, metres (default 0.05)"),),
    doc="`subject`'s back within `gap` metres of a wall",
    weighted=False,
))
register_constraint_type(ConstraintType(
    "at",
    refs=(RefField("subject", single=True),),
    params=(ParamField("xy", "xy", required=True, doc="[x, y] on the floor, metres"),
            ParamField("yaw", "angle", doc="degrees counter-clockwise, 0 = front faces +y (optional)")),
    doc="pins `subject` at `xy` (and `yaw`, if given)",
    weighted=False,
))



def _check_wall_distance(params: Mapping[str, Any]) -> str | None:
    if params.get("min_m", 0.0) > params["max_m"]:
        return f"`min` ({params['min_m']} m) is more than `max` ({params['max_m']} m); swap them"
    return None


register_constraint_type(ConstraintType(
    "heat_point",
    refs=(RefField("subject"), RefField("relative_to", required=False, single=True)),
    params=(ParamField("xy", "xy", required=True, doc="[x, y] target of the centre of mass, metres"),),
    doc="the centre of mass of `subject` at `xy` (floor frame, or an offset in `relative_to`'s frame)",
))
register_constraint_type(ConstraintType(
    "focal_point",
    refs=(RefField("subject"), RefField("focus", single=True)),
    params=(ParamField("distance", "length", required=True, doc="distance of the centres from the focus, metres"),
            ParamField("tolerance", "length", default=0.1, doc="allowed error, metres (default 0.1)"),
            ParamField("face", "bool", default=True, doc="also turn to face the focus (default true)")),
    distinct=(("subject", "focus"),),
    doc="`subject` gathers at `distance` around `focus` (which stays put) and faces it",
))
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
))
register_constraint_type(ConstraintType(
    "symmetry",
    refs=(RefField("subject"), RefField("focus", single=True)),
    distinct=(("subject", "focus"),),
    doc="the centre of mass of `subject` on the axis straight in front of `focus`",
))
register_constraint_type(ConstraintType(
    "visual_balance",
    refs=(),
    doc="the area-weighted centre of all furniture near the centre of the floor",
))
register_constraint_type(ConstraintType(
    "parallel_to_wall",
    refs=(RefField("subject"),),
    doc="`subject`'s sides parallel to the nearest wall, its back or a side to it (never its front)",
    weighted=False,
))
register_constraint_type(ConstraintType(
    "wall_distance",
    refs=(RefField("subject"),),
    params=(ParamField("min", "length", default=0.0, doc="least gap of the back to a wall, metres (default 0)"),
            ParamField("max", "length", required=True, doc="largest gap, metres")),
    check=_check_wall_distance,
    doc="`subject`'s back between `min` and `max` metres from a wall, facing away from it",
    weighted=False,
))
register_constraint_type(ConstraintType(
    "stack",
    refs=(RefField("subject", single=True), RefField("target", single=True)),
    distinct=(("subject", "target"),),
    doc="`subject` stands on top of `target` (same floor position)",
    weighted=False,
))
register_constraint_type(ConstraintType(
    "row",
    refs=(RefField("subject"),),
    params=(ParamField("gap", "length", default=0.05, doc="gap between neighbours, metres (default 0.05)"),
            ParamField("rigid", "bool", default=False,
                       doc="a rigid row instead of members sliding along it: side by side, `gap` between them, "
                           "backs on one line")),
    doc="group: `subject` in a row (a line segment), in list order",
    weighted=False,
))
register_constraint_type(ConstraintType(
    "arc",
    refs=(RefField("subject"),),
    params=(ParamField("radius", "length", required=True, doc="radius of the arc, metres"),
            ParamField("gap", "length", default=0.05, doc="gap between neighbours, metres (default 0.05)")),
    doc="group: `subject` along a circular arc, in list order, bulging away from its centre",
    weighted=False,
))
register_constraint_type(ConstraintType(
    "around",
    refs=(RefField("subject"), RefField("target", single=True)),
    params=(ParamField("gap", "length", default=0.1, doc="gap to the target's sides, metres (default 0.1)"),),
    distinct=(("subject", "target"),),
    doc="rigid group: `subject` evenly around `target`, facing it (chairs round a table)",
    weighted=False,
))
