"""The visibility family: an occluder between the viewer and a target moves out of its sight wedge.

Values on hand-worked geometry (viewer at the origin, eye 1.5 m up; a
2 x 1 x 0.8 m target 4 m ahead; a 0.5 x 0.5 m occluder 2 m ahead, where
the wedge is 1 m wide, the sight line to the target's top 1.15 m up and to
its base 0.75 m up),
the projection's decrease, the request's checks and a solve.
"""

import math

import numpy as np
import pytest
import shapely.geometry

from synth import LayoutItem, LayoutInputError, solve_layout
from synth.families.registry import CONSTRAINT_TYPES
from synth.families.visibility import T_VISIBLE, Visible, project_visible, visible_value

EYE = (0.0, 0.0, 1.5)


def _scene(occ_xy, occ_h):
    """State arrays of (occluder 0, target 1); z holds the centres' heights."""
    pos = np.array([occ_xy, (0.0, 4.0)], dtype=np.float64)
    yaw = np.zeros(2)
    half = np.array([(0.25, 0.25), (1.0, 0.5)])
    height = np.array([occ_h, 0.8])
    z = 0.5 * height
    return pos, yaw, z, half, height


def _value(occ_xy, occ_h, min_frac=0.7):
    pos, yaw, z, half, height = _scene(occ_xy, occ_h)
    return visible_value(pos, yaw, z, half, height, 0, 1, *EYE, min_frac)[0]


def test_the_family_is_the_last_type():
    assert CONSTRAINT_TYPES[T_VISIBLE] == "visible" and T_VISIBLE == len(CONSTRAINT_TYPES) - 1


def test_values_on_hand_worked_geometry():
    # in front and tall: 0.5 m of the 1 m wedge covered, 0.3 m allowed: it must move 0.5 - 0.3 + 0.25 = 0.45 m
    assert _value((0.0, 2.0), 2.0) == pytest.approx(0.45)
    # straddling the wedge's edge: the overlap beyond the allowance, 0.35 - 0.3
    assert _value((0.4, 2.0), 2.0) == pytest.approx(0.05)
    # 1 m tall: the line over its top meets the target 0.5 m up, hiding 0.625 of its height where it overlaps;
    # the allowance grows to 0.3 / 0.625 = 0.48 m: it must move 0.5 - 0.48 + 0.25 = 0.27 m
    assert _value((0.0, 2.0), 1.0) == pytest.approx(0.27)
    assert _value((0.0, 2.0), 0.4) == 0.0  # low: below the sight line to the target's base
    assert _value((0.0, 5.0), 2.0) == 0.0  # behind the target
    assert _value((0.0, -1.0), 2.0) == 0.0  # behind the viewer
    assert _value((1.5, 2.0), 2.0) == 0.0  # off the wedge
    assert _value((0.6, 2.0), 2.0) == 0.0  # 0.15 m of overlap is within the allowance
    assert _value((0.0, 2.0), 2.0, min_frac=0.0) == 0.0  # nothing need be seen


def test_the_projection_lowers_the_value():
    c, nx, ny, ratio = visible_value(*_scene((0.1, 2.0), 2.0), 0, 1, *EYE, 0.7)
    assert c > 0 and ratio == pytest.approx(0.5) and (nx, ny) == pytest.approx((1.0, 0.0))  # out of the nearer side
    rng = np.random.default_rng(0)
    tested = 0
    for _ in range(300):
        pos, yaw, z, half, height = _scene(rng.uniform((-1.0, 0.5), (1.0, 3.5)), rng.uniform(1.2, 2.2))
        yaw[:] = rng.uniform(-math.pi, math.pi, 2)
        inv_mass = rng.uniform(0.0, 2.0, 2)
        c0 = visible_value(pos, yaw, z, half, height, 0, 1, *EYE, 0.7)[0]
        if c0 < 1e-3 or inv_mass[0] < 0.05:
            continue
        tested += 1
        assert project_visible(pos, yaw, z, half, height, inv_mass, 0, 1, *EYE, 0.7, 1.0) == c0
        assert visible_value(pos, yaw, z, half, height, 0, 1, *EYE, 0.7)[0] < c0
    assert tested > 50


@pytest.mark.parametrize("kw, match", [
    ({"viewer_xy_m": (0.0, math.nan)}, r"`viewer_xy_m` must be a finite \(x, y\)"),
    ({"viewer_height_m": 0.0}, r"`viewer_height_m` must be a positive height"),
    ({"min_fraction": 1.5}, r"`min_fraction` must be in \[0, 1\]"),
    ({"items": ()}, r"name at least one item"),
    ({"weight": -1.0}, r"`weight` must be a positive number"),
])
def test_bad_requests_are_refused(kw, match):
    args = dict(items=("sofa",), viewer_xy_m=(0.0, 0.0), viewer_height_m=1.5) | kw
    with pytest.raises(LayoutInputError, match=match):
        Visible(**args)


def test_a_solve_moves_a_tall_piece_out_of_the_sight_line():
    room = shapely.geometry.box(0.0, 0.0, 4.0, 5.0)
    walls = np.array([[(0, 0), (4, 0)], [(4, 0), (4, 5)], [(4, 5), (0, 5)], [(0, 5), (0, 0)]], dtype=np.float64)
    items = [LayoutItem("sofa", "sofa", (2.0, 0.9, 0.8), pinned=(2.0, 4.4, math.pi)),
             LayoutItem("wardrobe", "wardrobe", (1.0, 0.6, 2.0))]
    init = (np.array([(2.0, 4.4), (2.0, 2.5)]), np.zeros(2))  # the wardrobe right in the sight line
    view = Visible(("sofa",), viewer_xy_m=(2.0, -1.0), viewer_height_m=1.5, label="keep the sofa seen")
    res = solve_layout(items, room, walls, constraints=[view], init=init, seed=0, starts=1)
    (entry,) = res.report["constraints"]
    assert entry["type"] == "Visible" and entry["met"] and entry["label"] == "keep the sofa seen"
    assert res.report["collisions"] == 0 and res.report["out_of_floor"] == 0 and res.placed.all()
    assert res.report["residuals"]["visible"]["count"] == 1
    # the wardrobe left the 2 m wide wedge: at least 1.7 m of the sofa's width shows past it, seen from the viewer
    assert abs(res.pos_m[1, 0] - 2.0) > 0.5
    # without the request the same start keeps the wardrobe in the way
    still = solve_layout(items, room, walls, init=init, seed=0, starts=1)
    assert abs(still.pos_m[1, 0] - 2.0) < 0.5
