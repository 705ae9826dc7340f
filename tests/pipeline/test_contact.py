"""Contact shadows: the floor darkens next to what stands on it and not far away; pieces darken what they stand on."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.contact import piece_occlusion
from pipeline.meshes import furniture_mesh, furniture_parts
from pipeline.render import RenderObject, render_objects

from tests.pipeline.test_render import SIZES, make_camera


def piece(cls, size=None, xyz=(0.0, 0.0, 0.0)):
    size = size or SIZES[cls]
    T = np.eye(4)
    T[:3, 3] = xyz
    return RenderObject(furniture_mesh(cls, size), T, parts=furniture_parts(cls, size))


def at(img, cam, pts_m):
    """Bilinear-free lookup: the pixel nearest each floor-frame point."""
    uv = np.round(cam.project(np.asarray(pts_m, float))).astype(int)
    return img[uv[:, 1], uv[:, 0]]


def test_floor_darkens_next_to_the_legs_and_not_far_away():
    cam = make_camera((480, 360), eye=(0.4, 2.6, 1.8), target=(0.0, 0.0, 0.2))
    w, d, h = SIZES["dining_table"]
    res = render_objects(cam, [piece("dining_table")], shadows=False)
    leg = [p for p in furniture_parts("dining_table", SIZES["dining_table"]) if p.name == "leg"]
    front_right = max(leg, key=lambda p: p.mesh.centroid[0] + p.mesh.centroid[1])
    (x0, y0, _), (x1, y1, _) = front_right.mesh.bounds
    beside_leg = [[x1 + 0.01, (y0 + y1) / 2, 0.0], [(x0 + x1) / 2, y1 + 0.01, 0.0]]
    far = [[w / 2 + 0.6, 0.0, 0.0], [-w / 2 - 0.6, -0.2, 0.0]]
    c_leg = at(res.contact, cam, beside_leg)
    assert np.all(c_leg < 0.92), c_leg
    assert np.all(at(res.contact, cam, far) > 0.999)
    # between the legs, under the top 0.7 m up, the floor is lighter than beside a leg
    assert at(res.contact, cam, [[0.0, d / 2 + 0.02, 0.0]])[0] > c_leg.max()
    assert np.all(res.contact <= 1.0) and res.contact.min() > 1 - 0.45 - 1e-6  # never darker than its strength


def test_a_sofa_base_shades_the_floor_in_front_softly():
    cam = make_camera((480, 360), eye=(0.4, 3.0, 1.6), target=(0.0, 0.0, 0.3))
    d = SIZES["sofa"][1]
    c = at(render_objects(cam, [piece("sofa")], shadows=False).contact, cam,
           [[0.0, d / 2 + 0.03, 0.0], [0.0, d / 2 + 0.15, 0.0], [0.0, d / 2 + 0.8, 0.0]])
    assert c[0] < c[1] < c[2] and c[2] > 0.999 and c[0] < 0.92


def test_no_contact_without_strength_and_none_from_a_stacked_piece():
    cam = make_camera((320, 240), eye=(0.4, 2.6, 1.8), target=(0.0, 0.0, 0.2))
    assert np.all(render_objects(cam, [piece("dining_table")], shadows=False, contact_strength=0.0).contact == 1.0)
    lifted = render_objects(cam, [piece("vase", xyz=(0.0, 0.0, 0.75))], shadows=False)
    assert np.all(lifted.contact == 1.0)  # standing on something, not on the floor


def test_a_vase_darkens_the_table_top_around_its_foot_only():
    cam = make_camera((480, 360), eye=(0.3, 1.6, 1.6), target=(0.0, 0.0, 0.7))
    h = SIZES["dining_table"][2]
    table = piece("dining_table")
    vase = piece("vase", xyz=(0.0, 0.0, h))
    alone = render_objects(cam, [table], shadows=False)
    both = render_objects(cam, [table, vase], shadows=False)
    r = 0.3 * SIZES["vase"][0]  # the foot's radius
    near = [[0.0, r + 0.01, h], [0.8 * r + 0.008, 0.6 * r + 0.006, h]]  # on the top, 1 cm in front of the vase's foot
    far = [[0.45, 0.3, h], [-0.5, 0.25, h]]
    lum_alone, lum_both = at(alone.color.mean(-1), cam, near), at(both.color.mean(-1), cam, near)
    assert np.all(at(both.alpha, cam, near) > 0.99)
    assert np.all(lum_both < 0.97 * lum_alone), (lum_both, lum_alone)
    assert np.allclose(at(both.color, cam, far), at(alone.color, cam, far), atol=2e-3)


def test_a_table_on_a_rug_darkens_the_rug_beside_its_legs():
    cam = make_camera((480, 360), eye=(0.4, 2.2, 1.6), target=(0.0, 0.0, 0.1))
    rug = piece("rug", (2.0, 1.4, 0.01))
    table = piece("coffee_table", (1.0, 0.55, 0.42))
    alone = render_objects(cam, [rug], shadows=False)
    both = render_objects(cam, [rug, table], shadows=False)
    leg = max((p for p in furniture_parts("coffee_table", (1.0, 0.55, 0.42)) if p.name == "leg"),
              key=lambda p: p.mesh.centroid[0] + p.mesh.centroid[1])
    (x0, y0, _), (x1, y1, _) = leg.mesh.bounds
    pt = [[(x0 + x1) / 2, y1 + 0.006, 0.01]]
    assert at(both.alpha, cam, pt)[0] > 0.99  # the rug, in front of the leg
    assert at(both.color.mean(-1), cam, pt)[0] < 0.975 * at(alone.color.mean(-1), cam, pt)[0]
    assert at(both.color.mean(-1), cam, [[-0.8, 0.6, 0.01]])[0] == pytest.approx(
        at(alone.color.mean(-1), cam, [[-0.8, 0.6, 0.01]])[0], abs=2e-3)


def test_piece_occlusion_is_one_far_from_the_footprint_and_needs_depth():
    K = np.array([[200.0, 0, 100], [0, 200, 100], [0, 0, 1]])
    T = np.eye(4)
    T[:3, :3] = [[1, 0, 0], [0, -1, 0], [0, 0, -1]]  # looking straight down from 2 m
    T[2, 3] = 2.0
    v = furniture_mesh("mug", SIZES["mug"]).vertices
    depth = np.full((200, 200), 2.0, np.float32)  # a floor (z = 0) filling the frame
    f = piece_occlusion(K, T, (0, 0), depth, [(v, np.eye(4), 0.0)], strength=0.5)
    assert f is not None and f.min() < 0.75 and f[0, 0] == 1.0 and f.max() == 1.0
    assert piece_occlusion(K, T, (0, 0), np.zeros_like(depth), [(v, np.eye(4), 0.0)]) is None  # nothing rendered


def test_a_rug_casts_no_shadow_and_takes_the_shadows_of_what_stands_on_it():
    from pipeline.render import Lighting

    cam = make_camera((480, 360), eye=(0.4, 2.4, 1.8), target=(0.0, 0.0, 0.1))
    light = Lighting(key_dir_floor=(0.6, 0.0, -1.0))  # from -x: shadows fall towards +x
    rug = piece("rug", (2.0, 1.4, 0.01))
    alone = render_objects(cam, [rug], light=light)
    assert np.all(alone.shadow == 1.0) and np.all(alone.contact == 1.0)
    table = piece("coffee_table", (1.0, 0.55, 0.42))
    both = render_objects(cam, [rug, table], light=light)
    pt = [[0.62, 0.0, 0.01]]  # on the rug, in the table top's shadow (0.42 m up, cast 0.25 m beyond its +x edge)
    assert at(both.alpha, cam, pt)[0] > 0.99 and at(both.shadow, cam, pt)[0] < 0.9
    assert at(both.color.mean(-1), cam, pt)[0] < 0.92 * at(alone.color.mean(-1), cam, pt)[0]


def test_the_band_kernel_computes_what_the_array_expressions_do():
    from pipeline.contact import _band_maps

    rng = np.random.default_rng(1)
    depth = np.where(rng.random((40, 60)) < 0.7, rng.uniform(1.0, 3.0, (40, 60)), 0).astype(np.float32)
    uu, vv = np.linspace(-0.4, 0.4, 60), np.linspace(-0.3, 0.3, 40)
    A = np.eye(4)
    A[:3, :3] = [[1, 0, 0], [0, 0, 1], [0, -1, 0]]  # camera -> object: object z = -camera y
    A[:3, 3] = (0.1, -2.0, 0.05)
    z_base, above, below, rx0, ry0, res = 0.02, 0.012, 0.02, -0.5, -0.5, 0.005
    band, mx, my, (r0, r1, c0, c1) = _band_maps(depth[5:35, 10:50], uu[10:50], vv[5:35], A, z_base, above, below,
                                                rx0, ry0, res)
    z = depth[5:35, 10:50].astype(np.float64)
    xc, yc = uu[None, 10:50] * z, vv[5:35, None] * z
    oz = A[2, 0] * xc + A[2, 1] * yc + A[2, 2] * z + A[2, 3] - z_base
    want = np.where(oz > 0, np.exp(-np.maximum(oz, 0) / above), (oz > -below).astype(np.float64))
    want[z <= 0] = 0
    np.testing.assert_allclose(band, want, rtol=1e-15, atol=0)
    on = want > 0
    assert on.any() and not on.all()
    ox = A[0, 0] * xc + A[0, 1] * yc + A[0, 2] * z + A[0, 3]
    np.testing.assert_array_equal(mx[on], ((ox - rx0) / res).astype(np.float32)[on])
    rows, cols = np.flatnonzero(on.any(1)), np.flatnonzero(on.any(0))
    assert (r0, r1, c0, c1) == (rows[0], rows[-1] + 1, cols[0], cols[-1] + 1)

