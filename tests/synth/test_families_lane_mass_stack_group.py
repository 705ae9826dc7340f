"""The constraint types added for issue 5: equation, finite-difference gradient, projection."""

import math

import numpy as np
import pytest
import shapely.geometry

from synth.families.collision import project_sphere_collision, sphere_collision_value
from synth.families.distance import gap_value, project_gap
from synth.families.group import curve_point, curve_values, project_curve, project_rigid, rigid_residual
from synth.families.lane import lane_value, project_lane
from synth.families.mass_centre import mass_centre_value, project_mass_centre
from synth.families.stack import project_stack, stack_value, stack_yaw_value
from synth.families.wall import project_wall, wall_values
from synth.geometry import rect_corners, rect_gap_s, wall_normals


def _poly(p, y, h):
    return shapely.geometry.Polygon(rect_corners(np.asarray(p, float), float(y), np.asarray(h, float)))


def test_rect_gap_matches_shapely_distance_and_overlap_depth():
    rng = np.random.default_rng(1)
    for _ in range(300):
        pa, pb = rng.uniform(0, 3, 2), rng.uniform(0, 3, 2)
        ya, yb = rng.uniform(-np.pi, np.pi, 2)
        ha, hb = rng.uniform(0.1, 0.7, 2), rng.uniform(0.1, 0.7, 2)
        g, nx, ny = rect_gap_s(pa[0], pa[1], ya, ha[0], ha[1], pb[0], pb[1], yb, hb[0], hb[1])
        A, B = _poly(pa, ya, ha), _poly(pb, yb, hb)
        if A.intersects(B):
            assert g <= 1e-9
        else:
            assert math.isclose(g, A.distance(B), abs_tol=1e-9)
            # moving B along n by the gap makes them touch
            Bt = _poly(pb - g * np.array([nx, ny]), yb, hb)
            assert A.distance(Bt) < 1e-6


def test_gap_constraint_gradient_and_projection():
    rng = np.random.default_rng(2)
    tested = 0
    for _ in range(200):
        pos = rng.uniform(0, 3, (2, 2))
        yaw = rng.uniform(-np.pi, np.pi, 2)
        half = rng.uniform(0.1, 0.5, (2, 2))
        lo = rng.uniform(0, 0.5)
        hi = lo + rng.uniform(0, 0.5)
        c0, ux, uy = gap_value(pos, yaw, half, 0, 1, lo, hi)
        if abs(c0) < 1e-3:
            continue
        h = 1e-7
        for ax in range(2):
            p = pos.copy()
            p[0, ax] += h
            fd = (gap_value(p, yaw, half, 0, 1, lo, hi)[0] - c0) / h
            if abs(fd - (ux, uy)[ax]) > 1e-4:  # non-smooth switch of the closest feature
                continue
            tested += 1
        p = pos.copy()
        project_gap(p, yaw, half, np.ones(2), 0, 1, lo, hi, False, 1.0)
        for _ in range(20):  # the first-order step is exact for translations of separated boxes
            project_gap(p, yaw, half, np.ones(2), 0, 1, lo, hi, False, 1.0)
        assert abs(gap_value(p, yaw, half, 0, 1, lo, hi)[0]) < 1e-6
    assert tested > 100


def test_sphere_collision_is_eq15():
    pos = np.array([[0.0, 0.0], [1.0, 0.0]])
    r = np.array([0.7, 0.5])
    c, ux, uy = sphere_collision_value(pos, r, 0, 1)
    assert math.isclose(c, 1.0 - 1.2) and (ux, uy) == (-1.0, 0.0)
    p = pos.copy()
    project_sphere_collision(p, r, np.array([1.0, 0.0]), 0, 1, 1.0)
    assert math.isclose(np.linalg.norm(p[0] - p[1]), 1.2) and np.array_equal(p[1], pos[1])
    assert sphere_collision_value(p, r, 0, 1)[0] == 0.0


def test_traffic_lane_equation_gradient_and_projection():
    rng = np.random.default_rng(3)
    for _ in range(200):
        pos = rng.uniform(0, 3, (2, 2))
        yaw = rng.uniform(-np.pi, np.pi, 2)
        half = rng.uniform(0.1, 0.4, (2, 2))
        v = rng.uniform(-2, 2, 2)
        width = rng.uniform(0.1, 0.5)
        c0, ux, uy = lane_value(pos, yaw, half, 0, 1, v[0], v[1], width)
        # the equation: distance to the segment from p_j along R(yaw_j) v, minus width + extent
        c, s = math.cos(yaw[1]), math.sin(yaw[1])
        seg = shapely.geometry.LineString([pos[1], pos[1] + (c * v[0] - s * v[1], s * v[0] + c * v[1])])
        d = seg.distance(shapely.geometry.Point(pos[0]))
        w = np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])
        nrm = np.array([-w[1], w[0]]) / np.linalg.norm(w)
        ui = np.array([math.cos(yaw[0]), math.sin(yaw[0])])
        vi = np.array([-math.sin(yaw[0]), math.cos(yaw[0])])
        r = half[0, 0] * abs(ui @ nrm) + half[0, 1] * abs(vi @ nrm)
        assert math.isclose(c0, min(0.0, d - width - r), abs_tol=1e-9)
        if c0 >= 0:
            continue
        # gradient w.r.t. p_i by finite differences (yaw_i fixed, so the extent is constant)
        h = 1e-7
        for ax in range(2):
            p = pos.copy()
            p[0, ax] += h
            assert math.isclose((lane_value(p, yaw, half, 0, 1, v[0], v[1], width)[0] - c0) / h,
                                (ux, uy)[ax], abs_tol=1e-4)
        p = pos.copy()
        project_lane(p, yaw, half, np.ones(2), 0, 1, v[0], v[1], width, 0.0, True, 1.0)
        np.testing.assert_array_equal(p[1], pos[1])
        assert lane_value(p, yaw, half, 0, 1, v[0], v[1], width)[0] > c0
        for _ in range(5):
            project_lane(p, yaw, half, np.ones(2), 0, 1, v[0], v[1], width, 0.0, True, 1.0)
        assert lane_value(p, yaw, half, 0, 1, v[0], v[1], width)[0] > -1e-9


def test_a_lane_with_sides_pushes_a_member_on_across_to_its_side():
    # lane along floor +y from j at the origin, half width 0.5; its left normal is -x
    pos = np.array([[0.2, 1.0], [0.0, 0.0]])  # i inside, right of the lane's axis
    yaw = np.zeros(2)
    half = np.array([[0.25, 0.25], [0.5, 0.5]])
    assert lane_value(pos, yaw, half, 0, 1, 0.0, 3.0, 0.5, 0.0) == lane_value(pos, yaw, half, 0, 1, 0.0, 3.0, 0.5)
    right = lane_value(pos, yaw, half, 0, 1, 0.0, 3.0, 0.5, -1.0)  # it belongs right: out the near side
    left, ux, uy = lane_value(pos, yaw, half, 0, 1, 0.0, 3.0, 0.5, 1.0)  # it belongs left: on across
    assert math.isclose(right[0], 0.2 - 0.75) and right[1] > 0.0
    assert math.isclose(left, -(0.2 + 0.75)) and (ux, uy) == (-1.0, 0.0)
    h = 1e-7  # the gradient, by finite differences
    for ax in range(2):
        p = pos.copy()
        p[0, ax] += h
        assert math.isclose((lane_value(p, yaw, half, 0, 1, 0.0, 3.0, 0.5, 1.0)[0] - left) / h, (ux, uy)[ax],
                            abs_tol=1e-4)
    p = pos.copy()
    project_lane(p, yaw, half, np.ones(2), 0, 1, 0.0, 3.0, 0.5, 1.0, True, 1.0)
    assert math.isclose(p[0, 0], -0.75) and lane_value(p, yaw, half, 0, 1, 0.0, 3.0, 0.5, 1.0)[0] == 0.0
    beyond = np.array([[0.2, -0.3], [0.0, 0.0]])  # behind the origin: the lane's round end pushes it away
    assert lane_value(beyond, yaw, half, 0, 1, 0.0, 3.0, 0.5, 1.0) == lane_value(beyond, yaw, half, 0, 1, 0.0,
                                                                                  3.0, 0.5)


def test_lane_distance_term_matches_the_segment_distance():
    pos = np.array([[1.0, 0.3], [0.0, 0.0]])
    yaw = np.array([0.0, -math.pi / 2])  # j turned: its +y points along floor +x
    half = np.array([[0.1, 0.2], [0.5, 0.5]])
    c, ux, uy = lane_value(pos, yaw, half, 0, 1, 0.0, 3.0, 0.5)  # lane along floor +x
    assert math.isclose(c, 0.3 - (0.5 + 0.2)) and math.isclose(uy, 1.0)


@pytest.mark.parametrize("kind,ref", [(0, -1), (0, 2), (1, 2)])
def test_heat_point_and_symmetry_gradient_and_projection(kind, ref):
    rng = np.random.default_rng(4 + kind + ref)
    for _ in range(50):
        pos = rng.uniform(0, 3, (3, 2))
        yaw = rng.uniform(-np.pi, np.pi, 3)
        mem = np.array([0, 1], dtype=np.int64)
        wt = rng.uniform(0.2, 2.0, 2)
        tx, ty = rng.uniform(-1, 1, 2)
        inv = np.array([1.0, 0.5, 1.0])
        c0, ex, ey = mass_centre_value(pos, yaw, mem, wt, kind, tx, ty, ref)
        m = (wt[:, None] * pos[:2]).sum(0) / wt.sum()
        if kind == 0:
            q = np.array([tx, ty]) if ref < 0 else pos[2] + np.array(
                [math.cos(yaw[2]) * tx - math.sin(yaw[2]) * ty, math.sin(yaw[2]) * tx + math.cos(yaw[2]) * ty])
            assert math.isclose(c0, 0.5 * np.sum((m - q) ** 2), abs_tol=1e-12)
        h = 1e-7
        for a in range(2):
            for ax in range(2):
                p = pos.copy()
                p[a, ax] += h
                fd = (mass_centre_value(p, yaw, mem, wt, kind, tx, ty, ref)[0] - c0) / h
                assert math.isclose(fd, wt[a] / wt.sum() * (ex, ey)[ax], abs_tol=1e-5)  # eq. (10)
        p = pos.copy()
        for _ in range(60):
            project_mass_centre(p, yaw, inv, mem, wt, kind, tx, ty, ref, 1.0)
        assert mass_centre_value(p, yaw, mem, wt, kind, tx, ty, ref)[0] < 1e-10 * max(1.0, c0)
        np.testing.assert_array_equal(p[2], pos[2])


def test_stacking_equation_and_projection():
    pos = np.array([[1.0, 1.0], [1.4, 0.8]])
    z = np.array([0.05, 0.5])
    height = np.array([0.1, 0.04])
    cz, cx, cy = stack_value(pos, z, height, 0, 1)
    assert math.isclose(cz, 0.5 - (0.05 + 0.07)) and math.isclose(cx, 0.4) and math.isclose(cy, -0.2)
    yaw = np.array([0.3, 0.3 + 0.5 * math.pi - 0.2])  # turned nearly across the one below
    assert math.isclose(stack_yaw_value(yaw, 0, 1), 0.5 * math.pi - 0.2)
    assert math.isclose(stack_yaw_value(yaw + np.array([0.0, 0.4]), 0, 1), 0.5 * math.pi + 0.2 - math.pi)
    y = yaw + np.array([0.0, 1e-7])  # d C / d yaw_j = 1
    assert math.isclose((stack_yaw_value(y, 0, 1) - stack_yaw_value(yaw, 0, 1)) / 1e-7, 1.0, abs_tol=1e-6)
    project_stack(pos, yaw, z, height, np.array([1.0, 1.0]), np.array([0.0, 1.0]), 0, 1, 1.0)
    assert np.allclose(stack_value(pos, z, height, 0, 1), 0.0)
    assert z[0] == 0.05 and np.allclose(pos[0], pos[1]) and np.allclose(pos[0], (1.2, 0.9))
    # square on the one below, both turned half way: equal inverse masses
    assert math.isclose(yaw[0], 0.3 + 0.5 * (0.5 * math.pi - 0.2)) and math.isclose(yaw[1], yaw[0])
    # reversed counts as square: no turn
    yaw = np.array([0.3, 0.3 + math.pi])
    assert abs(stack_yaw_value(yaw, 0, 1)) < 1e-12
    project_stack(pos, yaw, z, height, np.array([1.0, 1.0]), np.array([0.0, 1.0]), 0, 1, 1.0)
    np.testing.assert_allclose(yaw, (0.3, 0.3 + math.pi))


def test_wall_distance_inequality():
    walls = np.array([[0.0, 0.0, 4.0, 0.0]])
    wn = wall_normals(walls.reshape(-1, 2, 2), shapely.geometry.box(0, 0, 4, 4))
    half = np.array([[0.5, 0.25]])
    yaw = np.zeros(1)
    for y, want in [(0.25 + 0.05, 0.0), (0.25 + 0.2, 0.2 - 0.1), (0.25 + 0.01, 0.01 - 0.02)]:
        pos = np.array([[2.0, y]])
        cd, ce, cyaw = wall_values(pos, yaw, half, 0, walls, wn, 0, 0.02, 0.1)
        assert math.isclose(cd, want, abs_tol=1e-12)
        project_wall(pos, yaw, half, np.ones(1), 0, walls, wn, 0, 1.0, 1.0, 0.02, 0.1)
        assert abs(wall_values(pos, yaw, half, 0, walls, wn, 0, 0.02, 0.1)[0]) < 1e-12


def test_rigid_group_projection_restores_the_shape():
    rng = np.random.default_rng(8)
    local = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.3], [0.0, 1.0, -0.2]])
    mem = np.array([0, 1, 2], dtype=np.int64)
    for _ in range(20):
        th = rng.uniform(-np.pi, np.pi)
        g = rng.uniform(0, 3, 2)
        c, s = math.cos(th), math.sin(th)
        pos = np.zeros((4, 2))
        yaw = np.zeros(4)
        for a in range(3):
            pos[a] = g + (c * local[a, 0] - s * local[a, 1], s * local[a, 0] + c * local[a, 1])
            yaw[a] = th + local[a, 2]
        pos[3], yaw[3] = g, th
        inv = np.ones(4)
        assert rigid_residual(pos, yaw, inv, 3, mem, local) < 1e-20
        pos[:3] += rng.normal(0, 0.1, (3, 2))  # disturb: one projection makes the group rigid again
        yaw[:3] += rng.normal(0, 0.05, 3)
        project_rigid(pos, yaw, inv, 3, mem, local, 1.0, np.array([True, True, True, False]))
        assert rigid_residual(pos, yaw, inv, 3, mem, local) < 1e-20
        assert np.linalg.norm(pos[3] - g) < 0.2


def test_rigid_group_moves_as_a_whole_when_one_member_is_pushed():
    local = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    pos = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
    yaw = np.zeros(3)
    pos[0, 1] += 0.3  # push one member
    project_rigid(pos, yaw, np.array([1.0, 1.0, 0.5]), 2, np.array([0, 1]), local, 1.0, np.array([True, True, False]))
    # the group takes the push as a rigid motion: its centre rises, it turns, the pushed one gives way
    assert pos[2, 1] > 0.0 and yaw[2] < 0.0 and pos[0, 1] < 0.3 and math.isclose(yaw[0], yaw[2])
    assert math.isclose(np.linalg.norm(pos[0] - pos[1]), 2.0)


def test_a_pushed_light_member_moves_its_heavy_group_as_one_body():
    # a 0.1 kg nightstand beside a 2 kg bed, pushed 0.3 m by a wall: the group follows as a body (the pushed
    # item weighs as much as the whole group in the fit); members that are groups themselves keep their mass
    local = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    inv = np.array([10.0, 0.5, 1.0 / 2.1])
    rise = {}
    for items in (True, False):
        pos = np.array([[-1.0, 0.3], [1.0, 0.0], [0.0, 0.0]])
        yaw = np.zeros(3)
        project_rigid(pos, yaw, inv, 2, np.array([0, 1]), local, 1.0, np.array([items, items, False]))
        assert math.isclose(np.linalg.norm(pos[0] - pos[1]), 2.0)
        rise[items] = pos[2, 1]
    assert rise[True] > 0.09 and rise[False] < 0.02


@pytest.mark.parametrize("kind,par", [(0, (-2.0, 0.0, 2.0, 0.0, 0.0)),
                                      (1, (0.0, 3.0, 3.0, -0.5 * math.pi - 0.6, -0.5 * math.pi + 0.6))])
def test_curve_point_is_the_nearest_point_and_projection_orders(kind, par):
    rng = np.random.default_rng(9)
    par = np.array(par)
    gp = np.array([[0.0, 0.0]])
    gy = np.array([0.4])
    # sample the curve densely and compare the nearest point
    if kind == 0:
        loc = np.column_stack([np.linspace(par[0], par[2], 4001), np.zeros(4001)])
    else:
        ang = np.linspace(par[3], par[4], 4001)
        loc = np.column_stack([par[0] + par[2] * np.cos(ang), par[1] + par[2] * np.sin(ang)])
    c, s = math.cos(gy[0]), math.sin(gy[0])
    world = np.column_stack([c * loc[:, 0] - s * loc[:, 1], s * loc[:, 0] + c * loc[:, 1]])
    for _ in range(50):
        q = rng.uniform(-3, 3, 2)
        x, y, sv, tx, ty, length = curve_point(gp, gy, 0, kind, par, q[0], q[1])
        d = np.min(np.linalg.norm(world - q, axis=1))
        assert math.isclose(math.hypot(x - q[0], y - q[1]), d, abs_tol=2e-3)
        assert 0 <= sv <= length + 1e-9
    # members out of order and off the curve: projections restore order and contact
    pos = np.vstack([world[3000] + (0.3, 0.2), world[1000] - (0.1, 0.3), world[2000] + (0.2, 0.0), gp])
    yaw = np.concatenate([np.zeros(3), gy])
    inv = np.array([1.0, 1.0, 1.0, 0.0])
    mem = np.array([0, 1, 2], dtype=np.int64)
    sq0, _ = curve_values(pos, yaw, 3, kind, par, mem, 0.01, 0.5)
    for _ in range(100):
        project_curve(pos, yaw, inv, 3, kind, par, mem, 0.01, 0.5, 1.0)
    sq, mx = curve_values(pos, yaw, 3, kind, par, mem, 0.01, 0.5)
    assert sq0 > 0.1 and mx < 1e-3
    svals = [curve_point(pos, yaw, 3, kind, par, pos[a, 0], pos[a, 1])[2] for a in range(3)]
    assert svals[0] < svals[1] < svals[2]
