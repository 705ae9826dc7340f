"""Ranks of constraints: what the list says outranks the catalogue's defaults, and a default gives way.

Three ranks, highest first:

1. the list's own constraints (its ``constraints:`` and item shortcuts
   ``face:``, ``near:``, ``away:``, ``at:``, ``on:``, and an item's own
   ``against_wall:``);
2. the catalogue's defaults (a class against a wall, clearances by class);
3. aesthetic terms (balance, symmetry), weighed but never bargained for.

Hard constraints (no overlap, on the floor, kept-clear zones) are not
ranked: they never give way. The layout is solved as written first; when
some of the list's constraints are not met, they are first made to weigh
more (the defaults kept, two starts); if that is not enough, the catalogue's defaults of the
pieces those constraints name are released, one piece at a time (the
turning subject of a ``face`` first), then all of them, then their
clearances too (a constraint on the whole layout names every piece), then
every catalogue wall default of the list, and each
variant is solved again with the same seed; if the list's constraints are
still not met, the best variant is solved with the list's unmet
constraints weighing more, from the run's seed and a few fresh starts. A variant is kept
when it meets more of the list's constraints without leaving out more
pieces; the report says which default gave way to which constraint.
"""

from __future__ import annotations

import dataclasses

__all__ = ["solve_with_ranks", "unmet_entries", "DEFAULT_KINDS"]

#: The catalogue defaults that may give way, in the order they are released.
DEFAULT_KINDS = ("against_wall", "clearance", "visible")


def unmet_entries(report) -> list[dict]:
    """The list's constraints a solver report says are not met (``met is False``)."""
    return [e for e in report.get("constraints", []) if e.get("met") is False]


def _score(report) -> tuple[int, int, float]:
    """Smaller is better: pieces left out, list constraints not met, energy."""
    return len(report.get("unplaced", [])), len(unmet_entries(report)), float(report.get("energy", 0.0))


def _released(furniture, ids, kinds):
    """``furniture`` with the catalogue defaults ``kinds`` of items ``ids`` switched off."""
    items = []
    for it in furniture.items:
        if it.id in ids:
            if "against_wall" in kinds and it.against_wall and not it.wall_from_list:
                it = dataclasses.replace(it, against_wall=False)
            if "clearance" in kinds:
                it = dataclasses.replace(it, min_clearance_front_m=0.0, min_clearance_back_m=0.0)
            if "visible" in kinds:  # the camera's default visibility of the piece
                it = dataclasses.replace(it, seen_by_default=False)
        items.append(it)
    return dataclasses.replace(furniture, items=tuple(items))


#: How much more the list's unmet constraints weigh in the last variants (against the defaults' fixed weights).
STRENGTHEN = 4.0


def _strengthened(furniture, unmet):
    """``furniture`` with the list's unmet soft constraints weighing :data:`STRENGTHEN` times more."""
    from pipeline.layout import _label

    labels = {e.get("label") for e in unmet}
    cons = []
    for c in furniture.constraints:
        if _label(c) in labels and "weight" in c.params:
            c = dataclasses.replace(c, params={**c.params, "weight": float(c.params["weight"]) * STRENGTHEN})
        cons.append(c)
    return dataclasses.replace(furniture, constraints=tuple(cons))


def _candidates(furniture, unmet) -> list[tuple[tuple[str, ...], tuple[str, ...]]]:
    """``(item ids, default kinds)`` to try, in order: one piece's wall, then the clearances too."""
    by_id = {it.id: it for it in furniture.items}
    order: list[str] = []
    for e in sorted(unmet, key=lambda e: e.get("type") != "Facing"):  # a face's subject turns: release it first
        for iid in e.get("items") or list(by_id):  # a constraint on the whole layout (balance) names them all
            if iid in by_id and iid not in order:
                order.append(iid)
    walls = [i for i in order if by_id[i].against_wall and not by_id[i].wall_from_list]
    out = [((i,), ("against_wall",)) for i in walls[:3]]
    if len(walls) > 1:
        out.append((tuple(walls), ("against_wall",)))
    clear = [i for i in order if by_id[i].min_clearance_front_m > 0 or by_id[i].min_clearance_back_m > 0]
    if clear:
        out.append((tuple(dict.fromkeys(walls + clear)), DEFAULT_KINDS))
    # the pieces in the way may be others: every catalogue wall of the list
    every = [it.id for it in furniture.items if it.against_wall and not it.wall_from_list]
    if set(every) - set(walls):
        out.append((tuple(every), ("against_wall",)))
    return out


def _violates_hard(report) -> bool:
    """Whether a solve stopped with the hard constraints still violated (``on_failure="report"``) instead of
    leaving a piece out."""
    counts = any(int(report.get(k) or 0) > 0 for k in ("collisions", "out_of_floor", "in_forbidden"))
    return counts or any("still violated" in str(w) for w in report.get("warnings", ()))


def solve_with_ranks(furniture, solve, *, max_tries: int = 6, reseeds: int = 2, solve_whole=None):
    """Lay ``furniture`` out with ``solve(furniture, attempt) -> (placements, report)``, releasing defaults by rank.

    ``attempt`` 0 is the run's own seed; ``1 .. reseeds`` ask ``solve`` for
    fresh starts (another seed) of the best variant when the list's
    constraints are still not met. ``solve`` must be deterministic: a retry
    that repeats an earlier variant and attempt reuses its result.

    ``solve_whole``, optional, is the same solve that stops with the hard
    constraints violated (its report counts them, as ``on_failure="report"``)
    where ``solve`` would leave a piece out; the path up to there is the same.
    While the best variant leaves nothing out, the retries run it: a retry
    that leaves a piece out cannot win, so it is not solved to the end.

    Returns ``(placements, report)`` of the best variant; ``report["gave_way"]``
    lists ``{"default", "item", "to"}`` (``to``: the labels of the list's
    constraints that named the item and were not met with the default), and
    ``report["gave_way_text"]`` says it in words.
    """
    placements, report = solve(furniture, 0)
    unmet = unmet_entries(report)
    best = (_score(report), placements, report, ())
    done = [(furniture, 0, (placements, report))]  # (variant, attempt, result or None: it could not win)

    def solve_once(variant, attempt):
        for f, a, res in done:
            if a == attempt and f == variant:
                return res
        if solve_whole is not None and best[0][0] == 0:
            res = solve_whole(variant, attempt)
            res = None if _violates_hard(res[1]) else res  # it would have left a piece out
        else:
            res = solve(variant, attempt)
        done.append((variant, attempt, res))
        return res

    # first the defaults kept, the unmet list constraints strengthened; then defaults released; then
    # the best variant strengthened from fresh starts
    tries = [((), (), k) for k in range(2)] if unmet else []
    tries += [(tuple(it.id for it in furniture.items), ("visible",), 0)] if unmet else []  # the camera's first
    tries += [(ids, kinds, 0) for ids, kinds in _candidates(furniture, unmet)[:max_tries]] if unmet else []
    tries += [(None, None, k) for k in range(0, reseeds + 1)] if unmet else []
    for ids, kinds, attempt in tries:
        if best[0][1] == 0:
            break
        variant = furniture
        if not ids:  # the best variant so far (or the list as is), its unmet constraints strengthened
            ids, kinds = (best[3] or ((), ())) if ids is None else ((), ())
            variant = _strengthened(furniture, unmet_entries(best[2]) or unmet)
        res = solve_once(_released(variant, set(ids), kinds), attempt)
        if res is None:
            continue
        p2, r2 = res
        s2 = _score(r2)
        if s2[0] <= best[0][0] and s2[1] < best[0][1]:
            best = (s2, p2, r2, (ids, kinds) if ids else ())
    _, placements, report, change = best
    report = dict(report)
    gave: list[dict] = []
    if change:
        ids, kinds = change
        by_id = {it.id: it for it in furniture.items}
        for iid in ids:
            it = by_id[iid]
            to = [f"{e.get('label') or e.get('type', '')}" + (f" ({', '.join(e['items'])})" if e.get("items") else "")
                  for e in unmet if iid in (e.get("items") or [iid])]
            direct = bool(to)
            if not to:  # a piece in the way of constraints on others
                to = [f"{e.get('label') or e.get('type', '')}" + (f" ({', '.join(e['items'])})" if e.get("items") else "")
                      for e in unmet]
            for k in kinds:
                if k == "against_wall" and not (it.against_wall and not it.wall_from_list):
                    continue
                if k == "clearance" and not (it.min_clearance_front_m > 0 or it.min_clearance_back_m > 0):
                    continue
                if k == "visible" and (it.floor_covering or not direct):  # said of the pieces named only
                    continue
                gave.append({"default": k, "item": iid, "to": to})
    report["gave_way"] = gave
    report["gave_way_text"] = [f"the catalogue's {g['default'].replace('_', ' ')} default of {g['item']} gave way to "
                               + "; ".join(g["to"]) for g in gave]
    return placements, report
