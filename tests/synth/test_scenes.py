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


@pytest.mark.parametrize("key", ["theater-2-arc-1", "theater-2-arc-2", "theater-2-seg-1", "theater-2-seg-2"])
def test_theater_2_pathways_open_an_aisle_in_every_tier(key):
    # each pathway crosses each tier where the scene planned its aisle: the tiers settle with every
    # lane clear, chairs 0.6 m apart but for the aisles, and the tiers on the stage's axis
    s = build_scene(key)
    r = solve_layout(s.items, s.container, s.walls_m, constraints=s.constraints, groups=s.groups, seed=0, starts=1,
                     on_failure="report", **s.options)
    assert r.energy < 1e-2 and r.report["out_of_floor"] == 0, r.report["residuals"]
    assert r.report["residuals"]["traffic_lane"]["max"] <= 1e-6
    ids = list(r.ids)
    lanes = int(key[-1])
    for g in s.groups[:-1]:
        p = r.pos_m[[ids.index(m) for m in g.members]]
        gaps = np.linalg.norm(np.diff(p, axis=0), axis=1)
        assert np.sum(gaps > 1.5) == lanes, np.round(gaps, 2)
        np.testing.assert_allclose(gaps[gaps < 1.5], 0.6, atol=0.01)
    stage = r.pos_m[0]
    axis = np.array([-np.sin(r.yaw_rad[0]), np.cos(r.yaw_rad[0])])  # the stage's front
    off = np.subtract(r.groups["tiers"][:2], stage)
    assert abs(off[0] * axis[1] - off[1] * axis[0]) < 0.01  # centred before the stage


def test_picnic_chairs_find_room_at_their_tables():
    """A chair at a table's end would stand 1.125 m from its centre, past the ring's 1.1 m: the ring warm start
    puts the four chairs along the long sides, and most seeds then meet every constraint (0 of 10 did when
    they started evenly round the whole ring)."""
    s = build_scene("picnic")
    met = 0
    for seed in range(5):
        r = solve_layout(s.items, s.container, s.walls_m, constraints=s.constraints, groups=s.groups, seed=seed,
                         starts=1, **s.options)
        assert r.report["collisions"] == 0 and r.report["out_of_floor"] == 0
        met += all(c["met"] is not False for c in r.report["constraints"])
    assert met >= 4
