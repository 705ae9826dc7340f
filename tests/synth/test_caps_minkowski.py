"""Minkowski sums and differences against brute-force sampling (property-based)."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from synth.caps.minkowski import (
    convex_pieces,
    convex_xy,
    forbidden_translations,
    minkowski_difference,
    minkowski_sum_convex,
    minkowski_sums_convex,
    safe_translations,
)

SEEDS = st.integers(0, 2**32 - 1)
N_SAMPLES = 400
BOUNDARY_TOL = 1e-7


def random_convex(rng, scale=1.0, n=None):
    """Convex polygon (k, 2): hull of random points, or a rotated rectangle / 16-gon."""
    kind = rng.integers(3)
    if kind == 0:
        pts = rng.uniform(-scale, scale, (int(n or rng.integers(3, 9)), 2))
        hull = shapely.convex_hull(shapely.multipoints(pts))
        if hull.geom_type != "Polygon" or hull.area < 0.05 * scale**2:
            return random_convex(rng, scale, n)
        return convex_xy(hull)
    w, d = rng.uniform(0.2, 1.0, 2) * scale
    if kind == 1:
        local = np.array([[-w, -d], [w, -d], [w, d], [-w, d]]) / 2
    else:
        a = np.arange(16) * np.pi / 8
        local = np.stack([w / 2 * np.cos(a), d / 2 * np.sin(a)], axis=1)
    th = rng.uniform(-np.pi, np.pi)
    rot = np.array([[np.cos(th), np.sin(th)], [-np.sin(th), np.cos(th)]])
    return local @ rot + rng.uniform(-0.2, 0.2, 2) * scale


def random_simple_container(rng):
    """A simple, usually non-convex polygon: star-shaped ring of random radii, sometimes with a hole."""
    k = int(rng.integers(5, 12))
    ang = np.sort(rng.uniform(0, 2 * np.pi, k))
    ang = np.unique(np.round(ang, 3))
    r = rng.uniform(1.5, 4.0, len(ang))
    ring = np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)
    poly = shapely.Polygon(ring)
    if not poly.is_valid or poly.area < 1.0:
        return random_simple_container(rng)
    if rng.random() < 0.3:
        hole = shapely.Point(rng.uniform(-0.3, 0.3, 2)).buffer(rng.uniform(0.2, 0.6), quad_segs=3)
        if poly.contains(hole):
            poly = poly.difference(hole)
    return poly


def brute_inside(container, b_xy, t):
    """For each translation t (n, 2): is the translated footprint inside the container?"""
    polys = shapely.polygons(b_xy[None, :, :] + t[:, None, :])
    return shapely.covers(container, polys)


def brute_hits(forbidden, b_xy, t):
    polys = shapely.polygons(b_xy[None, :, :] + t[:, None, :])
    return shapely.intersects(forbidden, polys)


def away_from_boundary(region, t):
    return shapely.distance(region.boundary, shapely.points(t)) > BOUNDARY_TOL if not region.is_empty else np.ones(len(t), bool)


@settings(max_examples=40, deadline=None)
@given(SEEDS)
def test_convex_sum_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    a = random_convex(rng)
    b = random_convex(rng, 0.5)
    s = shapely.Polygon(minkowski_sum_convex(a, b))
    assert s.is_valid
    # t is in A ⊕ B iff A meets (B reflected through the origin) translated by t
    t = rng.uniform(-2.5, 2.5, (N_SAMPLES, 2))
    truth = brute_hits(shapely.Polygon(a), -b, t)
    got = shapely.contains_xy(s, t[:, 0], t[:, 1])
    keep = away_from_boundary(s, t)
    assert keep.sum() > N_SAMPLES * 0.9
    np.testing.assert_array_equal(got[keep], truth[keep])
    # the sum of convex sets is the hull of the pairwise vertex sums
    hull = shapely.convex_hull(shapely.multipoints((a[:, None] + b[None]).reshape(-1, 2)))
    assert s.symmetric_difference(hull).area < 1e-9


@settings(max_examples=40, deadline=None)
@given(SEEDS)
def test_batched_sums_match_single(seed):
    rng = np.random.default_rng(seed)
    b = random_convex(rng, 0.5)
    polys = [random_convex(rng) for _ in range(5)] + [rng.uniform(-1, 1, (2, 2))]  # a segment too
    batch = minkowski_sums_convex(polys, b)
    for p, got in zip(polys, batch):
        hull = shapely.convex_hull(shapely.multipoints((p[:, None] + b[None]).reshape(-1, 2)))
        assert got.symmetric_difference(hull).area < 1e-9


@settings(max_examples=40, deadline=None)
@given(SEEDS)
def test_difference_matches_brute_force_on_simple_containers(seed):
    rng = np.random.default_rng(seed)
    container = random_simple_container(rng)
    b = random_convex(rng, 0.6)
    region = minkowski_difference(container, b)
    x0, y0, x1, y1 = container.bounds
    t = rng.uniform([x0, y0], [x1, y1], (N_SAMPLES, 2))
    # add samples inside the region so that "inside" is tested as much as "outside"
    if not region.is_empty:
        rx0, ry0, rx1, ry1 = region.bounds
        t = np.concatenate([t, rng.uniform([rx0, ry0], [rx1, ry1], (N_SAMPLES, 2))])
    truth = brute_inside(container, b, t)
    got = shapely.contains_xy(region, t[:, 0], t[:, 1]) if not region.is_empty else np.zeros(len(t), bool)
    keep = away_from_boundary(region, t)
    np.testing.assert_array_equal(got[keep], truth[keep])


#: Draws on which GEOS's floating-point overlay of the edge sums went wrong (10 of seeds 0-4999 and the
#: one this test first failed on): a permitted region dropped (1000001: all 0.6 m^2) or one kept where
#: nothing fits (2209: 0.26 m^2). The general path now snaps to OVERLAY_GRID_M.
FLOATING_OVERLAY_FAILED = (22, 872, 983, 2209, 2250, 2853, 3859, 4774, 4814, 4846, 1000001)


@pytest.mark.parametrize("seed", FLOATING_OVERLAY_FAILED)
def test_general_method_where_the_floating_overlay_failed(seed):
    test_convex_container_fast_path_matches_general_method.hypothesis.inner_test(seed)


@settings(max_examples=40, deadline=None)
@given(SEEDS)
def test_convex_container_fast_path_matches_general_method(seed):
    rng = np.random.default_rng(seed)
    a = shapely.Polygon(random_convex(rng, 2.0))
    b = random_convex(rng, 0.5)
    fast = minkowski_difference(a, b)
    # the same container with a tiny notch is no longer convex and takes the general path
    general = minkowski_difference(a.union(shapely.box(10, 10, 11, 11)), b).intersection(shapely.box(-5, -5, 5, 5))
    # the general path snaps to a 1 nm grid (OVERLAY_GRID_M): areas differ by about perimeter x 1 nm
    assert fast.symmetric_difference(general).area < 1e-7
    t = rng.uniform(-3, 3, (N_SAMPLES, 2))
    truth = brute_inside(a, b, t)
    got = shapely.contains_xy(fast, t[:, 0], t[:, 1]) if not fast.is_empty else np.zeros(len(t), bool)
    keep = away_from_boundary(fast, t)
    np.testing.assert_array_equal(got[keep], truth[keep])


@settings(max_examples=30, deadline=None)
@given(SEEDS)
def test_safe_translations_are_permitted_minus_forbidden(seed):
    rng = np.random.default_rng(seed)
    container = random_simple_container(rng)
    b = random_convex(rng, 0.4)
    forb = [random_convex(rng, 0.5) + rng.uniform(-2, 2, 2) for _ in range(int(rng.integers(1, 5)))]
    safe = safe_translations(container, forb, b)
    x0, y0, x1, y1 = container.bounds
    t = rng.uniform([x0, y0], [x1, y1], (N_SAMPLES, 2))
    truth = brute_inside(container, b, t) & ~brute_hits(shapely.union_all([shapely.Polygon(f) for f in forb]), b, t)
    got = shapely.contains_xy(safe, t[:, 0], t[:, 1]) if not safe.is_empty else np.zeros(len(t), bool)
    keep = away_from_boundary(safe, t)
    np.testing.assert_array_equal(got[keep], truth[keep])
    tf = forbidden_translations(forb, b)
    hit = shapely.contains_xy(tf, t[:, 0], t[:, 1])
    keep = away_from_boundary(tf, t)
    np.testing.assert_array_equal(hit[keep], brute_hits(shapely.union_all([shapely.Polygon(f) for f in forb]), b, t)[keep])


def test_l_shaped_container_excludes_the_inner_corner():
    # a diamond whose four corners all lie in the L, but whose inside holds the L's reflex corner
    container = shapely.Polygon([(0, 0), (3, 0), (3, 1.2), (1.2, 1.2), (1.2, 3), (0, 3)])
    diamond = np.array([[0.5, 0.0], [0.0, 0.5], [-0.5, 0.0], [0.0, -0.5]])
    t = np.array([1.0, 1.0])
    assert shapely.contains_xy(container, *(diamond + t).T).all()
    region = minkowski_difference(container, diamond)
    assert not region.contains(shapely.Point(t))
    assert not brute_inside(container, diamond, t[None])[0]
    # while in either arm it does fit
    assert region.contains(shapely.Point(2.0, 0.6)) and region.contains(shapely.Point(0.6, 2.0))


def test_convex_pieces_cover_a_non_convex_polygon():
    poly = shapely.Polygon([(0, 0), (3, 0), (3, 1), (1, 1), (1, 3), (0, 3)])
    pieces = convex_pieces(poly)
    assert len(pieces) > 1
    union = shapely.union_all([shapely.Polygon(p) for p in pieces])
    assert union.symmetric_difference(poly).area < 1e-9
    for p in pieces:
        q = shapely.Polygon(p)
        assert abs(q.convex_hull.area - q.area) < 1e-12


def test_convex_xy_rejects_degenerate_input():
    with pytest.raises(ValueError, match="must span an area"):
        convex_xy([[0, 0], [1, 1], [2, 2]])


def test_convex_difference_is_a_valid_polygon_when_a_cut_passes_through_a_vertex():
    # a nightstand's top and a cup's footprint (test_caps_placement's seed 35476): clipping left one
    # vertex twice, 5e-17 m apart, and GEOS read the ring as self-intersecting
    top = shapely.Polygon([(-0.1908814702192651, 0.7451605627829024), (-0.4745928106197274, -0.6053607718609354),
                           (0.1908814702192651, -0.7451605627829024), (0.4745928106197274, 0.6053607718609354)])
    cup = np.array([[0.09209598466218497, 0.09614223634336053], [-0.05585474747406493, 0.12085217078980601],
                    [-0.09209598466218497, -0.09614223634336053], [0.05585474747406493, -0.12085217078980601]])
    fast = minkowski_difference(top, cup)
    assert fast.is_valid and fast.area > 0
    general = minkowski_difference(shapely.MultiPolygon([top]), cup)  # the overlay path
    assert fast.symmetric_difference(general).area < 1e-8  # the overlay snaps to a 1e-9 m grid


def test_convex_differences_of_rotated_boxes_are_valid():
    # boxes turned by nearly the same angle cut through vertices often: 33 of 20,000 such draws
    # came out invalid before near-duplicate vertices were dropped
    rng = np.random.default_rng(0)
    for _ in range(5000):
        th = rng.uniform(-np.pi, np.pi)
        W, D = rng.uniform(0.3, 2, 2)
        w, d = rng.uniform(0.05, 0.4, 2)
        c = shapely.affinity.rotate(shapely.box(-W / 2, -D / 2, W / 2, D / 2), th, origin=(0, 0), use_radians=True)
        f = shapely.affinity.rotate(shapely.box(-w / 2, -d / 2, w / 2, d / 2), th + rng.uniform(-1, 1), origin=(0, 0),
                                    use_radians=True)
        r = minkowski_difference(c, np.asarray(f.exterior.coords)[:-1])
        assert r.is_valid
