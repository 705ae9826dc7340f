"""``solve_layout(init=...)``: a warm start keeps the given layout, rigid groups included (the editor's re-solve)."""

import math

import numpy as np
import shapely.geometry

from synth import LayoutItem, RigidGroup, solve_layout


def test_a_rigid_group_starts_where_its_members_are_given():
    room = shapely.geometry.box(0, 0, 6, 6)
    walls = np.array([[[0, 0], [6, 0]]], dtype=float)
    items = [LayoutItem("table", "table", (1.2, 0.8, 0.75)), LayoutItem("chair", "chair", (0.45, 0.5, 0.85)),
             LayoutItem("plant", "plant", (0.4, 0.4, 1.0))]
    group = RigidGroup("g", ("table", "chair"), ((0.0, 0.0, 0.0), (0.0, -0.75, 0.0)))
    yaw = 0.3
    chair_xy = np.array([4.0, 3.0]) + 0.75 * np.array([math.sin(yaw), -math.cos(yaw)])
    pos = np.array([[4.0, 3.0], chair_xy, [1.0, 1.0]])
    yaws = np.array([yaw, yaw, 0.0])
    for seed in range(4):  # the group's own pose is not drawn at random any more
        res = solve_layout(items, room, walls, groups=[group], init=(pos, yaws), seed=seed, starts=1, restarts=0,
                           max_iters=1, on_failure="report")
        assert np.allclose(res.pos_m, pos, atol=1e-3), res.pos_m
        assert np.allclose(res.yaw_rad, yaws, atol=1e-3)
