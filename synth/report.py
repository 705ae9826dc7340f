"""The report of a layout: per-type residuals, one entry per soft constraint, why objects were dropped."""

from __future__ import annotations

import math

import numpy as np

from .checker import AREA_TOL_M2, footprints, navigability
from .families import modules
from .families.registry import CONSTRAINT_TYPES
from .pbd import evaluate, row_values

__all__ = ["MET_TOL_M", "MET_TOL_RAD", "constraint_report", "conflict_reason", "layout_report"]

#: In the report, a soft constraint is met when no part of it is off by more than these (metres, radians).
MET_TOL_M = 0.01
MET_TOL_RAD = math.radians(1.0)


def constraint_report(constraints, source, rows, values) -> list[dict]:
    """One entry per soft constraint passed to :func:`synth.solve_layout`: its largest residual and whether it is met.

    ``source`` maps the id of each expanded constraint to its index in
    ``constraints``; ``rows`` lists the constraint behind each row of the
    problem's arrays, by the keys of the families' ``REPORT_ROWS``, and
    ``values`` are :func:`synth.pbd.row_values` for those rows, in the same
    order (the stack rows twice: offsets, then yaw). A constraint with no row (its items were
    not placed) has ``met`` None.
    """
    nc = len(constraints)
    worst = {"m": np.full(nc + 1, -1.0), "rad": np.full(nc + 1, -1.0)}  # -1: no row; index nc: rows of no source
    for (key, unit), vals in zip([r for mod in modules() for r in getattr(mod, "REPORT_ROWS", ())], values):
        src = np.array([source.get(id(c), nc) for c in rows[key]], dtype=np.int64)
        if len(src):
            np.maximum.at(worst[unit], src, np.asarray(vals, dtype=np.float64))
    out = []
    for k, c in enumerate(constraints):
        m = float(worst["m"][k]) if worst["m"][k] >= 0.0 else None
        r = float(worst["rad"][k]) if worst["rad"][k] >= 0.0 else None
        met = None if m is None and r is None else bool((m or 0.0) <= MET_TOL_M and (r or 0.0) <= MET_TOL_RAD)
        out.append({"index": k, "type": type(c).__name__, "label": c.label, "items": c.named(), "max_m": m,
                    "max_rad": r, "met": met})
    return out


def conflict_reason(chk, local, part, ids, n, solves) -> str:
    """Why object ``local`` (an index into the solved ``part``) is dropped: the pieces it overlapped, or the floor."""
    others = sorted({int(part[j if i == local else i]) for i, j, _ in chk["overlaps"] if local in (i, j)})
    names = [ids[k] if k < n else "a group" for k in others]
    what = []
    if names:
        what.append("overlapping " + ", ".join(names))
    if chk["outside_m2"][local] > AREA_TOL_M2:
        what.append("off the floor")
    if chk["forbidden_m2"][local] > AREA_TOL_M2:
        what.append("in a forbidden zone")
    head = "in conflict with the pieces kept before it" if names else "no place found on the free floor"
    return f"{head}: still {' and '.join(what) or 'in conflict'} after {solves} solve(s)"


def _residuals(req, built, pos, yaw, zc):
    """Energy and per-type residuals (count, rms, max, violated) of the placed layout, and the per-constraint
    entries."""
    P, part, counts, rows = built.P, built.part, built.counts, built.rows
    state = (np.ascontiguousarray(pos[part]), np.ascontiguousarray(yaw[part]), np.ascontiguousarray(zc[part]))
    e, sq, mx, cnt = evaluate(*state, P)
    residuals = {}
    for t, name in enumerate(CONSTRAINT_TYPES):
        residuals[name] = {
            "rms": float(np.sqrt(sq[t] / max(1, counts[name]))),
            "count": int(counts[name]),
            "max": float(mx[t]),
            "violated": int(cnt[t]),
        }
    per_constraint = constraint_report(req.constraints, req.cons["source"], rows, row_values(*state, P))
    return float(e), residuals, per_constraint


def layout_report(req, policy, out) -> tuple[dict, np.ndarray]:
    """The report of :class:`synth.LayoutResult` for the policy's outcome, and the items' base heights
    ``z_base (n,)`` (NaN where unplaced)."""
    n = req.n
    placed = out.active.copy()
    idx = np.flatnonzero(placed)
    energy = 0.0
    residuals = {t: {"rms": 0.0, "count": 0, "max": 0.0, "violated": 0} for t in CONSTRAINT_TYPES}
    z_base = out.zc[:n] - 0.5 * req.height
    chk, _ = policy.check(idx, out.pos[idx], out.yaw[idx], z_base[idx])
    erode = req.config.navigability_erode_m
    if len(idx):
        energy, residuals, per_constraint = _residuals(req, policy.problem(placed), out.pos, out.yaw, out.zc)
        on_floor = idx[np.abs(z_base[idx]) < 1e-6]
        nav = navigability(req.region, footprints(out.pos[on_floor], out.yaw[on_floor], req.size[on_floor]), erode)
    else:
        per_constraint = constraint_report(req.constraints, {}, {}, ())
        nav = navigability(req.region, [], erode)
    report = {
        "collisions": len(chk["overlaps"]),
        "out_of_floor": int((chk["outside_m2"] > AREA_TOL_M2).sum()),
        "in_forbidden": int((chk["forbidden_m2"] > AREA_TOL_M2).sum()),
        "unplaced": [req.ids[i] for i in range(n) if not placed[i]],
        "unplaced_reasons": dict(out.dropped_reason),
        "energy": energy,
        "iterations": out.iterations,
        "solves": out.solves,
        "residuals": residuals,
        "unsatisfied": {k: v["violated"] for k, v in residuals.items() if v["violated"]},
        "constraints": per_constraint,
        "navigability": float(nav),
        "collision_mode": req.config.collision,
        "warnings": req.warnings,
    }
    return report, z_base
