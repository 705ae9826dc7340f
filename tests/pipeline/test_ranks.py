"""Ranks: the list's constraints outrank the catalogue's defaults, which give way and are reported."""

from __future__ import annotations

from pathlib import Path

import pytest

from pipeline.furniture import parse_furniture_list
from pipeline.ranks import _candidates, _released, solve_with_ranks

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_only_the_catalogues_wall_default_is_released():
    fl = parse_furniture_list("items:\n  - sofa\n  - {class: tv_stand, id: tv, against_wall: true}\n"
                              "  - bookshelf\nconstraints:\n  - {type: against_wall, subject: bookshelf}\n",
                              source="t.yaml")
    assert all(it.against_wall for it in fl.items)
    out = {it.id: it for it in _released(fl, {"sofa", "tv", "bookshelf"}, ("against_wall",)).items}
    assert not out["sofa"].against_wall and out["tv"].against_wall and out["bookshelf"].against_wall


def test_a_faces_subject_is_released_first():
    fl = parse_furniture_list("items:\n  - sofa\n  - {class: tv_stand, id: tv}\n", source="t.yaml")
    unmet = [{"type": "Distance", "items": ["tv", "sofa"]}, {"type": "Facing", "items": ["sofa", "tv"]}]
    cands = _candidates(fl, unmet)
    assert cands[0] == (("sofa",), ("against_wall",)) and cands[1] == (("tv",), ("against_wall",))


@pytest.mark.skipif(not (EXAMPLES / "room.jpg").is_file(), reason="examples/room.jpg is absent")
def test_readme_example_meets_the_lists_constraints():
    from pipeline.layout import unmet_constraints
    from pipeline.run import RunOptions, run_photo

    res = run_photo(EXAMPLES / "room.jpg", EXAMPLES / "living-room.yaml", options=RunOptions(), write=False)
    r = res.scene.report
    assert unmet_constraints(r) == [] and r["collisions"] == 0 and r["unplaced"] == []
    # a default gives way only to a constraint of the list, and the report says which to which
    assert len(r["gave_way_text"]) == len(r["gave_way"])
    for g, t in zip(r["gave_way"], r["gave_way_text"]):
        assert g["default"] in ("against_wall", "clearance", "visible") and f"default of {g['item']} gave way to" in t


def test_retries_that_stop_where_a_piece_would_go_give_the_same_layout():
    """While the best variant leaves nothing out, the retries run the solve that stops at the first piece it
    would drop; the chosen layout and report are those of the retries solved to the end, and a retry that
    repeats an earlier variant and attempt is not solved again."""
    import shapely.geometry

    from pipeline.layout import solve_furniture_layout
    from pipeline.scene import Floor

    fl = parse_furniture_list("items:\n  - sofa\n  - {class: tv_stand, id: tv}\n  - armchair\n  - bookshelf\n"
                              "  - {class: coffee_table, id: table}\nconstraints:\n"
                              "  - {type: distance, a: sofa, b: tv, max: 0.3}\n"
                              "  - {type: distance, a: sofa, b: bookshelf, max: 0.2}\n"
                              "  - {type: face, subject: armchair, target: tv}\n", source="t.yaml")
    floor = Floor(shapely.geometry.box(0, 0, 3.6, 2.6), ("wall",) * 4)
    calls = []

    def solve(f, attempt, **kw):
        calls.append((kw.get("on_failure", "drop"), attempt, f))
        return solve_furniture_layout(f, floor, seed=7919 * attempt, **kw)

    p1, r1 = solve_with_ranks(fl, solve)
    full = list(calls)
    calls.clear()
    p2, r2 = solve_with_ranks(fl, solve, solve_whole=lambda f, attempt: solve(f, attempt, on_failure="report"))
    assert p1 == p2 and r1 == r2
    assert calls[0][0] == "drop" and len(calls) > 1 and all(c[0] == "report" for c in calls[1:])
    assert len(calls) <= len(full)
    assert all(not (a == b) for i, a in enumerate(calls) for b in calls[:i])  # nothing solved twice
