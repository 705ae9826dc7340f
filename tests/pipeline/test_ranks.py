"""Ranks: the list's constraints outrank the catalogue's defaults, which give way and are reported."""

from __future__ import annotations

from pathlib import Path

import pytest

from pipeline.furniture import parse_furniture_list
from pipeline.ranks import _candidates, _released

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
