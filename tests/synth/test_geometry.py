"""Geometry kernels of the layout solver against shapely."""

import math

import numpy as np
import pytest
import shapely
import shapely.affinity
import shapely.geometry

from synth.geometry import (
    point_in_region,
    point_rect_push,
    rect_corners,
    rect_polygon,
    region_arrays,
    region_signed_distance,
    sat_mtv,
    merge_walls,
    wall_normals,
)


def _random_rect(rng):
    pos = rng.uniform(-1.0, 1.0, 2)
    yaw = rng.uniform(-np.pi, np.pi)
    half = rng.uniform(0.05, 1.0, 2)
    return pos, yaw, half


def test_rect_corners_match_placement_convention():
    # yaw 90 deg: object x along floor +y, front (+y) along floor -x
    c = rect_corners(np.array([1.0, 2.0]), math.pi / 2, np.array([0.5, 0.25]))
    np.testing.assert_allclose(c, [[1.25, 1.5], [1.25, 2.5], [0.75, 2.5], [0.75, 1.5]], atol=1e-12)
    assert shapely.geometry.Polygon(c).exterior.is_ccw


def test_sat_agrees_with_shapely_on_random_pairs():
    rng = np.random.default_rng(1)
    n_overlap = 0
    for _ in range(400):
        pa, ya, ha = _random_rect(rng)
        pb, yb, hb = _random_rect(rng)
        A, B = rect_polygon(pa, ya, ha), rect_polygon(pb, yb, hb)
        area = A.intersection(B).area
        depth, nx, ny = sat_mtv(pa, ya, ha, pb, yb, hb)
        assert depth >= 0.0
        if area > 1e-9:
            n_overlap += 1
            assert depth > 0.0
            assert math.isclose(math.hypot(nx, ny), 1.0, rel_tol=1e-12)
            # the minimum translation separates ...
            moved = shapely.affinity.translate(B, (depth + 1e-9) * nx, (depth + 1e-9) * ny)
            assert A.intersection(moved).area < 1e-9
            # ... and a shorter one along the same direction does not
            short = shapely.affinity.translate(B, 0.98 * depth * nx, 0.98 * depth * ny)
            assert A.intersection(short).area > 0.0
        elif depth > 0.0:
            # touching or sliver overlaps shapely rounds away
            assert depth < 1e-6
    assert n_overlap > 100  # the sample exercised both branches


def test_sat_depth_is_minimal_over_directions():
    # penetration depth of convex shapes: no direction separates with a shorter move
    rng = np.random.default_rng(2)
    for _ in range(40):
        pa, ya, ha = _random_rect(rng)
        pb, yb, hb = _random_rect(rng)
        pb = pa + 0.3 * (pb - pa)
        depth, _, _ = sat_mtv(pa, ya, ha, pb, yb, hb)
        if depth == 0.0:
            continue
        A, B = rect_polygon(pa, ya, ha), rect_polygon(pb, yb, hb)
        for t in np.linspace(0, 2 * np.pi, 72, endpoint=False):
            moved = shapely.affinity.translate(B, 0.97 * depth * math.cos(t), 0.97 * depth * math.sin(t))
            assert A.intersection(moved).area > 0.0


def test_point_rect_push_moves_rectangle_off_point():
    rng = np.random.default_rng(3)
    for _ in range(200):
        pos, yaw, half = _random_rect(rng)
        q = pos + rng.uniform(-1.2, 1.2, 2)
        depth, nx, ny = point_rect_push(q, pos, yaw, half)
        inside = rect_polygon(pos, yaw, half).contains(shapely.geometry.Point(q))
        assert (depth > 0) == inside
        if inside:
            moved = rect_polygon(pos + (depth + 1e-9) * np.array([nx, ny]), yaw, half)
            assert not moved.contains(shapely.geometry.Point(q))
            assert moved.distance(shapely.geometry.Point(q)) < 1e-6


def test_region_arrays_l_shape_and_hole():
    L = shapely.geometry.Polygon([(0, 0), (4, 0), (4, 2), (2, 2), (2, 4), (0, 4)])
    segs, reflex = region_arrays(L)
    assert segs.shape == (6, 4)
    np.testing.assert_allclose(reflex, [[2.0, 2.0]])
    holed = shapely.geometry.box(0, 0, 4, 4).difference(shapely.geometry.box(1, 1, 2, 2))
    segs, reflex = region_arrays(holed)
    assert segs.shape == (8, 4)
    assert sorted(map(tuple, reflex.tolist())) == [(1.0, 1.0), (1.0, 2.0), (2.0, 1.0), (2.0, 2.0)]


def test_signed_distance_matches_shapely():
    region = shapely.geometry.Polygon(
        [(0, 0), (4, 0), (4, 2), (2, 2), (2, 4), (0, 4)], [[(0.5, 0.5), (1, 0.5), (1, 1)]]
    )
    segs, _ = region_arrays(region)
    rng = np.random.default_rng(4)
    n_checked = 0
    for q in rng.uniform(-1, 5, (300, 2)):
        d, gx, gy = region_signed_distance(q, segs)
        pt = shapely.geometry.Point(q)
        expected = region.exterior.distance(pt)
        expected = min(expected, *(r.distance(pt) for r in region.interiors))
        inside = region.contains(pt)
        assert point_in_region(q, segs) == inside
        assert math.isclose(abs(d), expected, abs_tol=1e-9)
        assert (d > 0) == inside
        # finite-difference gradient, where the distance is smooth (not on the medial axis)
        h = 1e-6
        fd = np.array([
            region_signed_distance(q + [h, 0], segs)[0] - region_signed_distance(q - [h, 0], segs)[0],
            region_signed_distance(q + [0, h], segs)[0] - region_signed_distance(q - [0, h], segs)[0],
        ]) / (2 * h)
        if abs(d) > 1e-3 and abs(np.hypot(*fd) - 1.0) < 1e-6:
            np.testing.assert_allclose(fd, [gx, gy], atol=1e-5)
            n_checked += 1
    assert n_checked > 250


def test_wall_normals_point_into_floor():
    room = shapely.geometry.box(0, 0, 4, 3)
    walls = np.array([[[0, 0], [4, 0]], [[4, 3], [4, 0]], [[0, 3], [4, 3]]], dtype=float)
    np.testing.assert_allclose(wall_normals(walls, room), [[0, 1], [-1, 0], [0, -1]], atol=1e-12)


@pytest.mark.parametrize("yaw", [0.0, 0.3, math.pi / 2, 2.5])
def test_sat_is_symmetric(yaw):
    pa, ha = np.zeros(2), np.array([1.0, 0.4])
    pb, hb = np.array([0.7, 0.5]), np.array([0.5, 0.5])
    d1, nx1, ny1 = sat_mtv(pa, yaw, ha, pb, -yaw, hb)
    d2, nx2, ny2 = sat_mtv(pb, -yaw, hb, pa, yaw, ha)
    assert math.isclose(d1, d2, rel_tol=1e-12)
    np.testing.assert_allclose([nx1, ny1], [-nx2, -ny2], atol=1e-12)


def test_grid_broad_phase_finds_exactly_the_overlapping_circles():
    from synth.broadphase import candidate_pairs

    rng = np.random.default_rng(9)
    for n, spread in [(2, 1.0), (30, 5.0), (200, 20.0), (50, 0.5)]:
        pos = rng.uniform(0, spread, (n, 2))
        radius = rng.uniform(0.05, 0.8, n)
        got = {tuple(p) for p in candidate_pairs(pos, radius).tolist()}
        d = np.linalg.norm(pos[:, None] - pos[None], axis=-1)
        want = {(i, j) for i in range(n) for j in range(i + 1, n) if d[i, j] < radius[i] + radius[j]}
        assert got == want
    assert candidate_pairs(np.zeros((1, 2)), np.ones(1)).shape == (0, 2)


def test_merge_walls_joins_straight_chains_and_keeps_corners():
    # a 4 x 3 room outline cut into 0.5 m pieces with 1 cm zigzag, starting mid-wall
    pts = []
    for (x0, y0), (x1, y1) in [((2, 0), (4, 0)), ((4, 0), (4, 3)), ((4, 3), (0, 3)), ((0, 3), (0, 0)), ((0, 0), (2, 0))]:
        n = max(1, int(round(math.hypot(x1 - x0, y1 - y0) / 0.5)))
        for k in range(n):
            t = k / n
            pts.append((x0 + t * (x1 - x0), y0 + t * (y1 - y0)))
    pts = np.array(pts)
    pts[1::2] += 0.01 * np.array([1.0, -1.0])
    pts[0] = [2.0, 0.0]
    walls = np.stack([pts, np.roll(pts, -1, axis=0)], axis=1)
    merged = merge_walls(walls, 0.03)
    assert len(merged) == 4  # the bottom wall's two halves join across the ring's start
    lengths = sorted(np.hypot(*(merged[:, 1] - merged[:, 0]).T))
    np.testing.assert_allclose(lengths, [3, 3, 4, 4], atol=0.03)
    assert len(merge_walls(walls, 0.0)) > 4 * 5  # no tolerance: only exactly straight chains join
    # separate walls that do not touch stay separate
    apart = np.array([[[0, 0], [1, 0]], [[1.5, 0], [2.5, 0]]], dtype=float)
    assert len(merge_walls(apart)) == 2


def test_wall_normals_on_a_ragged_outline():
    rng = np.random.default_rng(10)
    t = np.linspace(0, 4, 41)[:-1]
    bottom = np.column_stack([t, rng.normal(0, 0.01, len(t))])
    ring = np.concatenate([bottom, [[4, 0], [4, 3], [0, 3]]])
    room = shapely.geometry.Polygon(ring)
    walls = np.stack([bottom, np.concatenate([bottom[1:], [[4, 0]]])], axis=1)
    n = wall_normals(walls, room)
    assert np.all(n[:, 1] > 0.9)


def test_convex_overlap_areas_match_geos():
    from synth.geometry import convex_overlap_areas
    from synth.checker import footprint_corners

    rng = np.random.default_rng(7)
    n = 300
    pos = rng.uniform(0, 3, (n, 2))
    pos[:40] = pos[40:80]  # identical centres
    yaw = rng.uniform(-np.pi, np.pi, n)
    yaw[:20] = yaw[40:60]  # ... and identical rectangles
    size = rng.uniform(0.05, 1.5, (n, 2))
    size[:20] = size[40:60]
    pos[100:120] = pos[120:140] + np.column_stack([0.5 * (size[100:120, 0] + size[120:140, 0]), np.zeros(20)])
    yaw[100:140] = 0.0  # edge to edge: touching, area 0
    corners = footprint_corners(pos, yaw, size)
    ij = np.array([(i, j) for i in range(n) for j in range(i + 1, n)], dtype=np.int64)
    got = convex_overlap_areas(corners, ij)
    polys = shapely.polygons(corners)
    want = shapely.area(shapely.intersection(polys[ij[:, 0]], polys[ij[:, 1]]))
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert (want > 0).sum() > 1000 and (want == 0).sum() > 1000
