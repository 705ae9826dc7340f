"""The paper's scenes (Fig. 10, Table 1) build with the paper's object counts and solve."""

import math

import numpy as np
import pytest

from synth import solve_layout
from synth.scenes import SCENES, build_scene

COUNTS = {"theater-1": 201, "theater-2-arc-0": 181, "theater-2-arc-1": 181, "theater-2-arc-2": 181,
          "theater-2-seg-0": 169, "theater-2-seg-1": 169, "theater-2-seg-2": 246, "picnic": 77, "living-room": 10,
          "desk": 21, "tp-bedroom": 12, "tp-picnic": 53}


@pytest.mark.parametrize("key", list(SCENES))
def test_scene_counts_and_paper_times(key):
    s = build_scene(key)
    assert len(s.items) == COUNTS[key]
    assert s.paper_pbd_s > 0 and (s.paper_sa_s > s.paper_pbd_s)
    assert s.collisions_enabled == (not key.startswith("theater-2"))
    assert math.isinf(s.paper_sa_s) == key.startswith("theater-2")


def test_picnic_has_the_papers_mix():
    s = build_scene("picnic")
    kinds = [it.cls for it in s.items]
    assert (kinds.count("picnic_table"), kinds.count("chair"), kinds.count("trash_can"), kinds.count("bbq_grill"),
            kinds.count("carousel")) == (14, 48, 8, 6, 1)


def test_unknown_scene_names_the_keys():
    with pytest.raises(KeyError, match="known: theater-1"):
        build_scene("theater-3")


@pytest.mark.parametrize("key", ["living-room", "desk"])
def test_small_scenes_solve_cleanly(key):
    s = build_scene(key)
    r = solve_layout(s.items, s.container, s.walls_m, constraints=s.constraints, groups=s.groups, **s.options)
    assert r.report["collisions"] == 0 and r.report["out_of_floor"] == 0 and r.placed.all()
    assert np.all(np.isfinite(r.pos_m))
