"""Each constraint's projection reduces its own value; gradients match finite differences."""

import math

import numpy as np
import pytest
import shapely.geometry

from synth.families.accessibility import accessibility_value, project_accessibility
from synth.families.balance import balance_value, project_balance
from synth.families.base import mod_tau, wrap_angle
from synth.families.collision import collision_value, project_collision, project_wall_collision
from synth.families.containment import containment_value, project_containment
from synth.families.distance import distance_value, project_distance
from synth.families.facing import facing_value, project_facing
from synth.families.registry import CONSTRAINT_TYPES, STIFFNESS, schedule_arrays, stiffness
from synth.families.wall import nearest_wall, parallel_value, project_parallel, project_wall, wall_values
from synth.geometry import region_arrays, wall_normals


def _state(rng, n):
    pos = rng.uniform(0.0, 1.5, (n, 2))
    yaw = rng.uniform(-np.pi, np.pi, n)
    half = rng.uniform(0.1, 0.6, (n, 2))
    inv_mass = rng.uniform(0.5, 2.0, n)
    return pos, yaw, half, inv_mass


def test_stiffness_schedules():
    # the paper's decreasing schedule: k0 at l = M, towards 0 later, towards 1 earlier
    assert math.isclose(stiffness(0.3, 10.0, 10, 1), 0.3)
    ks = [stiffness(0.3, 10.0, l, 1) for l in range(1, 200)]
    assert all(a > b for a, b in zip(ks, ks[1:])) and ks[-1] < 0.05
    ks = [stiffness(0.3, 10.0, l, 2) for l in range(1, 200)]
    assert all(a < b for a, b in zip(ks, ks[1:])) and ks[-1] > 0.99
    assert stiffness(0.3, 10.0, 57, 0) == 0.3
    k0, m, mode = schedule_arrays(STIFFNESS)
    assert k0.shape == m.shape == mode.shape == (len(CONSTRAINT_TYPES),)


def test_collision_projection_reduces_depth_and_gradient_matches_fd():
    rng = np.random.default_rng(0)
    n_tested = 0
    for _ in range(200):
        pos, yaw, half, w = _state(rng, 2)
        c0, nx, ny = collision_value(pos, yaw, half, 0, 1, 0.0)
        if c0 < 1e-3:
            continue
        n_tested += 1
        # gradient wrt p_1 is -n (central differences; depth is piecewise linear)
        h = 1e-7
        fd = []
        for ax in range(2):
            p = pos.copy()
            p[1, ax] += h
            cp = collision_value(p, yaw, half, 0, 1, 0.0)[0]
            p[1, ax] -= 2 * h
            cm = collision_value(p, yaw, half, 0, 1, 0.0)[0]
            fd.append((cp - cm) / (2 * h))
        if abs(np.hypot(*fd) - 1.0) < 1e-4:  # not on a kink where the min axis switches
            np.testing.assert_allclose(fd, [-nx, -ny], atol=1e-5)
        for k in (0.5, 1.0):
            p = pos.copy()
            project_collision(p, yaw, half, w, 0, 1, k, 0.0)
            c1 = collision_value(p, yaw, half, 0, 1, 0.0)[0]
            assert c1 < c0
            if k == 1.0:
                assert c1 < 1e-9
            # momentum-like split: the heavier object moves less
            d0 = np.linalg.norm(p[0] - pos[0])
            d1 = np.linalg.norm(p[1] - pos[1])
            assert math.isclose(d0 * w[1], d1 * w[0], rel_tol=1e-9)
    assert n_tested > 50


def test_collision_projection_leaves_pinned_object():
    pos = np.array([[0.0, 0.0], [0.5, 0.1]])
    half = np.full((2, 2), 0.5)
    yaw = np.zeros(2)
    w = np.array([0.0, 1.0])
    project_collision(pos, yaw, half, w, 0, 1, 1.0, 0.01)
    np.testing.assert_array_equal(pos[0], [0.0, 0.0])
    assert collision_value(pos, yaw, half, 0, 1, 0.01)[0] < 1e-12


def test_wall_collision_slides_along_the_wall():
    walls = np.array([[0.0, 0.0, 4.0, 0.0]])
    pos = np.array([[1.0, 0.3], [1.4, 0.3]])
    half = np.array([[0.5, 0.3], [0.5, 0.3]])
    yaw = np.zeros(2)
    w = np.ones(2)
    c0 = project_wall_collision(pos, yaw, half, w, 0, 1, walls, 0, 1.0, 0.0)
    assert c0 > 0
    np.testing.assert_allclose(pos[:, 1], [0.3, 0.3])  # nobody left the wall
    assert collision_value(pos, yaw, half, 0, 1, 0.0)[0] < 1e-9


def test_containment_projection_reduces_violation():
    L = shapely.geometry.Polygon([(0, 0), (4, 0), (4, 2), (2, 2), (2, 4), (0, 4)])
    holed = shapely.geometry.box(0, 0, 4, 4).difference(shapely.geometry.box(1.5, 1.5, 2.5, 2.5))
    rng = np.random.default_rng(1)
    for region in (L, holed):
        segs, reflex = region_arrays(region)
        n_tested = 0
        for _ in range(100):
            pos = rng.uniform(-0.5, 4.5, (1, 2))
            yaw = rng.uniform(-np.pi, np.pi, 1)
            half = rng.uniform(0.1, 0.5, (1, 2))
            sq0, mx0 = containment_value(pos, yaw, half, 0, segs, reflex, 0.0)
            if mx0 < 1e-3:
                continue
            n_tested += 1
            rotate = n_tested % 2 == 0
            p, y = pos.copy(), yaw.copy()
            project_containment(p, y, half, np.ones(1), 0, segs, reflex, 1.0, 0.0, rotate)
            sq1, mx1 = containment_value(p, y, half, 0, segs, reflex, 0.0)
            assert sq1 < sq0
        assert n_tested > 30


def test_containment_projection_fixes_objects_near_a_wall():
    segs, reflex = region_arrays(shapely.geometry.box(0, 0, 4, 3))
    pos = np.array([[0.2, 1.5]])
    yaw = np.array([0.4])
    half = np.array([[0.5, 0.3]])
    project_containment(pos, yaw, half, np.ones(1), 0, segs, reflex, 1.0, 0.01, False)
    assert containment_value(pos, yaw, half, 0, segs, reflex, 0.0)[1] == 0.0


def test_wall_projection_and_gradients():
    room = shapely.geometry.box(0, 0, 4, 3)
    walls2 = np.array([[[0, 0], [4, 0]], [[4, 0], [4, 3]], [[4, 3], [0, 3]], [[0, 3], [0, 0]]], dtype=float)
    wn = wall_normals(walls2, room)
    walls = walls2.reshape(-1, 4)
    rng = np.random.default_rng(2)
    for _ in range(100):
        pos = rng.uniform(0.2, 2.8, (1, 2))
        yaw = rng.uniform(-np.pi, np.pi, 1)
        half = rng.uniform(0.1, 0.6, (1, 2))
        w = nearest_wall(pos[0], walls, 0.0)
        cd, ce, cy = wall_values(pos, yaw, half, 0, walls, wn, w, 0.0)
        # gradient of c_dist wrt p is the inward normal
        h = 1e-6
        for ax in range(2):
            p = pos.copy()
            p[0, ax] += h
            fd = (wall_values(p, yaw, half, 0, walls, wn, w, 0.0)[0] - cd) / h
            assert math.isclose(fd, wn[w, ax], abs_tol=1e-6)
        # gradient of c_yaw wrt yaw is 1 (away from the wrap)
        if abs(cy) < 3.0:
            y = yaw.copy()
            y[0] += h
            assert math.isclose((wall_values(pos, y, half, 0, walls, wn, w, 0.0)[2] - cy) / h, 1.0, abs_tol=1e-6)
        p, y = pos.copy(), yaw.copy()
        project_wall(p, y, half, np.ones(1), 0, walls, wn, w, 0.5, 0.5, 0.0)
        cd1, ce1, cy1 = wall_values(p, y, half, 0, walls, wn, w, 0.0)
        assert abs(cd1) <= abs(cd) * 0.5 + 1e-12
        assert abs(ce1) <= abs(ce) * 0.5 + 1e-12
        assert abs(cy1) <= abs(cy) * 0.5 + 1e-12
        project_wall(p, y, half, np.ones(1), 0, walls, wn, w, 1.0, 1.0, 0.0)
        np.testing.assert_allclose(wall_values(p, y, half, 0, walls, wn, w, 0.0), 0.0, atol=1e-12)
        # front faces away from the wall
        front = np.array([-math.sin(y[0]), math.cos(y[0])])
        np.testing.assert_allclose(front, wn[w], atol=1e-12)


def test_parallel_to_wall_projection_and_gradient():
    wn = np.array([[0.0, 1.0], [-1.0, 0.0]])
    rng = np.random.default_rng(8)
    for _ in range(100):
        yaw = rng.uniform(-10, 10, 1)
        w = int(rng.integers(0, 2))
        c0 = parallel_value(yaw, 0, wn, w)
        front = np.array([-math.sin(yaw[0]), math.cos(yaw[0])])
        if front @ wn[w] < -math.cos(math.pi / 4):  # within 45 degrees of facing the wall: to a side-on yaw
            assert math.pi / 4 <= abs(c0) <= math.pi / 2
        else:
            assert -math.pi / 4 <= c0 <= math.pi / 4
        if 1e-6 < abs(c0) < math.pi / 2 - 1e-6 and abs(abs(c0) - math.pi / 4) > 1e-6:
            y = yaw + 1e-7
            assert math.isclose((parallel_value(y, 0, wn, w) - c0) / 1e-7, 1.0, abs_tol=1e-5)
        y = yaw.copy()
        project_parallel(y, np.ones(1), 0, wn, w, 0.5)
        assert abs(parallel_value(y, 0, wn, w)) <= 0.5 * abs(c0) + 1e-12
        project_parallel(y, np.ones(1), 0, wn, w, 1.0)
        # an edge of the footprint is now parallel to the wall (normal along an object axis)
        u = np.array([math.cos(y[0]), math.sin(y[0])])
        assert min(abs(u @ wn[w]), abs(abs(u @ wn[w]) - 1.0)) < 1e-9
        # ... and its front does not face the wall
        assert np.array([-math.sin(y[0]), math.cos(y[0])]) @ wn[w] > -1e-9


def test_nearest_wall_prefers_walls_the_back_fits_on():
    walls = np.array([[0.0, 0.0, 0.3, 0.0], [0.0, 0.5, 4.0, 0.5]])
    p = np.array([0.2, 0.1])
    assert nearest_wall(p, walls, 0.0) == 0
    assert nearest_wall(p, walls, 1.0) == 1
    assert nearest_wall(p, walls, 5.0) == 0  # nothing long enough: the nearest of all
    assert nearest_wall(p, np.zeros((0, 4)), 0.0) == -1


def test_accessibility_projection_clears_the_front():
    pos = np.array([[1.0, 1.0], [1.0, 1.9]])
    yaw = np.zeros(2)
    half = np.array([[0.8, 0.4], [0.3, 0.3]])
    clear = np.array([[0.0, 0.0, 0.8, 0.0], [0.0, 0.0, 0.0, 0.0]])
    c0 = accessibility_value(pos, yaw, half, clear, 0, 1, 2)[0]
    assert math.isclose(c0, 0.8 - 0.2, abs_tol=1e-12)  # box spans y 1.4 .. 2.2, object 1.6 .. 2.2
    assert accessibility_value(pos, yaw, half, clear, 1, 0, 2)[0] == 0.0  # object 1 asks for no clearance
    assert accessibility_value(pos, yaw, half, clear, 0, 1, 0)[0] == 0.0  # nor does 0's back
    p = pos.copy()
    project_accessibility(p, yaw, half, clear, np.ones(2), 0, 1, 2, 0.5)
    c1 = accessibility_value(p, yaw, half, clear, 0, 1, 2)[0]
    assert math.isclose(c1, 0.5 * c0, rel_tol=1e-9)
    project_accessibility(p, yaw, half, clear, np.ones(2), 0, 1, 2, 1.0)
    assert accessibility_value(p, yaw, half, clear, 0, 1, 2)[0] < 1e-12


@pytest.mark.parametrize("face, direction", [(0, (0, -1)), (1, (-1, 0)), (2, (0, 1)), (3, (1, 0))])
def test_clearance_boxes_sit_on_their_faces(face, direction):
    # rotated object: face directions turn with it
    yaw = np.array([0.7, 0.0])
    c, s = math.cos(0.7), math.sin(0.7)
    rot = np.array([[c, -s], [s, c]])
    half = np.array([[0.6, 0.3], [0.1, 0.1]])
    clear = np.zeros((2, 4))
    clear[0, face] = 0.5
    reach = (half[0, 0] if face in (1, 3) else half[0, 1]) + 0.25
    inside = np.array([[0.0, 0.0], rot @ (reach * np.array(direction, dtype=float))])
    assert accessibility_value(inside, yaw, half, clear, 0, 1, face)[0] > 0.1
    behind = np.array([[0.0, 0.0], rot @ (-reach * np.array(direction, dtype=float))])
    assert accessibility_value(behind, yaw, half, clear, 0, 1, face)[0] == 0.0
    p = inside.copy()
    project_accessibility(p, yaw, half, clear, np.ones(2), 0, 1, face, 1.0)
    assert accessibility_value(p, yaw, half, clear, 0, 1, face)[0] < 1e-12


def test_distance_projection_and_gradient():
    rng = np.random.default_rng(5)
    for _ in range(100):
        pos = rng.uniform(0, 3, (2, 2))
        w = rng.uniform(0.2, 2.0, 2)
        lo = rng.uniform(0.0, 1.5)
        hi = lo + rng.uniform(0.0, 1.0)
        c0, ux, uy = distance_value(pos, 0, 1, lo, hi)
        if abs(c0) < 1e-6:
            continue
        h = 1e-7
        for ax in range(2):
            p = pos.copy()
            p[0, ax] += h
            assert math.isclose((distance_value(p, 0, 1, lo, hi)[0] - c0) / h, (ux, uy)[ax], abs_tol=1e-5)
        for anchor in (False, True):
            p = pos.copy()
            project_distance(p, w, 0, 1, lo, hi, anchor, 0.5)
            assert abs(distance_value(p, 0, 1, lo, hi)[0]) <= 0.5 * abs(c0) + 1e-12
            if anchor:
                np.testing.assert_array_equal(p[1], pos[1])
            project_distance(p, w, 0, 1, lo, hi, anchor, 1.0)
            assert abs(distance_value(p, 0, 1, lo, hi)[0]) < 1e-12


def test_facing_projection_and_gradient():
    rng = np.random.default_rng(6)
    for _ in range(100):
        pos = rng.uniform(0, 3, (2, 2))
        yaw = rng.uniform(-np.pi, np.pi, 2)
        c0 = facing_value(pos, yaw, 0, 1)
        if abs(c0) < 3.0:
            y = yaw.copy()
            y[0] += 1e-7
            assert math.isclose((facing_value(pos, y, 0, 1) - c0) / 1e-7, 1.0, abs_tol=1e-5)
        y = yaw.copy()
        project_facing(pos, y, np.ones(2), 0, 1, 0.5)
        assert abs(facing_value(pos, y, 0, 1)) <= 0.5 * abs(c0) + 1e-12
        project_facing(pos, y, np.ones(2), 0, 1, 1.0)
        front = np.array([-math.sin(y[0]), math.cos(y[0])])
        to_b = (pos[1] - pos[0]) / np.linalg.norm(pos[1] - pos[0])
        np.testing.assert_allclose(front, to_b, atol=1e-9)
        assert y[1] == yaw[1]


def test_balance_projection_and_gradient():
    rng = np.random.default_rng(7)
    for _ in range(50):
        pos = rng.uniform(0, 3, (4, 2))
        area = rng.uniform(0.1, 2.0, 4)
        w = rng.uniform(0.0, 2.0, 4)
        centre = np.array([1.5, 1.5])
        c0, ex, ey = balance_value(pos, area, centre)
        for j in range(4):
            for ax in range(2):
                p = pos.copy()
                p[j, ax] += 1e-7
                fd = (balance_value(p, area, centre)[0] - c0) / 1e-7
                assert math.isclose(fd, area[j] / area.sum() * (ex, ey)[ax], abs_tol=1e-5)
        p = pos.copy()
        project_balance(p, w, area, centre, 0.5)
        assert balance_value(p, area, centre)[0] < c0


@pytest.mark.parametrize("a", [-7.0, -math.pi, 0.0, 3.0, 10.0])
def test_wrap_angle(a):
    w = wrap_angle(a)
    assert -math.pi <= w < math.pi
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-12)
    assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-12)


def test_mod_tau_is_pythons_modulo_to_the_bit():
    tau = 2.0 * math.pi
    rng = np.random.default_rng(0)
    edges = [0.0, -0.0, tau, -tau, 2.0 * tau, 3.0 * tau, -2.0 * tau, math.pi, -math.pi, 1e-300, -1e-300,
             np.nextafter(tau, 0.0), np.nextafter(tau, 10.0), np.nextafter(2.0 * tau, 0.0),
             np.nextafter(-tau, 0.0), np.nextafter(-tau, -10.0), np.nextafter(0.0, -1.0), 1e6, -1e6, math.inf,
             -math.inf, math.nan]
    xs = np.concatenate([edges, rng.uniform(-3.0 * tau, 5.0 * tau, 20000)])
    for x in xs:
        got, want = mod_tau(float(x)), float(x) % tau
        if math.isnan(want):
            assert math.isnan(got)
        else:
            assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want), x


def test_the_registry_gives_every_type_a_weight_a_schedule_and_its_fields():
    from synth import families
    from synth.families.registry import ENERGY_WEIGHTS, TABLE
    from synth.pbd import PROBLEM_FIELDS, Problem

    assert CONSTRAINT_TYPES == tuple(e.name for e in TABLE) == tuple(ENERGY_WEIGHTS) == tuple(STIFFNESS)
    assert CONSTRAINT_TYPES[:5] == ("collision", "containment", "wall_distance", "wall_orientation", "accessibility")
    family_fields = [f for mod in families.modules() for f, _ in getattr(mod, "FIELDS", ())]
    assert set(family_fields) <= set(Problem._fields) and len(set(family_fields)) == len(family_fields)
    assert Problem._fields == tuple(f for f, _ in PROBLEM_FIELDS)
    for mod in families.modules():  # every type is counted by its family
        assert hasattr(mod, "counts")
    # the paper's request types first; a new family's follow in the table's order
    assert [t.__name__ for t in families.REQUEST_TYPES][:8] == [
        "Distance", "Facing", "FocalPoint", "VisualBalance", "TrafficLane", "HeatPoint", "Symmetry", "Stack"]
