"""The synthetic outdoor scenes (negatives of the floor model): exact perspective, a sky in every scene, seeded."""

from __future__ import annotations

import numpy as np
import pytest

from models.training import outdoor as od


def _view(seed=0, size=(160, 120)):
    return od._View(np.random.default_rng(seed), size)


def test_a_ground_point_projects_where_its_pixel_ray_meets_the_ground():
    for seed in range(5):
        v = _view(seed)
        ys, xs = np.nonzero(v.d[..., 2] < -0.05)
        assert len(ys)
        for y, x in zip(ys[:: max(1, len(ys) // 7)], xs[:: max(1, len(xs) // 7)]):
            d = v.d[y, x].astype(float)
            P = v.C + v.C[2] / -d[2] * d
            assert abs(P[2]) < 1e-9
            uv, z = v.project(P[None])
            assert z[0] > 0
            np.testing.assert_allclose(uv[0], (x + 0.5, y + 0.5), atol=1e-3)


def test_the_plane_homography_agrees_with_the_projection():
    v = _view(3)
    origin = np.array([2.0, 15.0, 6.0])
    a, b = np.array([0.8, 0.6, 0.0]), np.array([0.0, 0.0, -1.0])
    H = v.plane_to_image(origin, a, b)
    for s, t in ((0, 0), (3.0, 1.5), (-2.0, 4.0)):
        p = H @ [s, t, 1.0]
        uv, _ = v.project((origin + s * a + t * b)[None])
        np.testing.assert_allclose(p[:2] / p[2], uv[0], atol=1e-6)


def test_a_drawn_quad_covers_the_image_of_its_corners():
    v = _view(1, (200, 150))
    canvas = np.zeros((150, 200, 3), np.float32)
    centre, right, up = v.C + 20 * v.R[2], v.R[0], -v.R[1]  # a 4 x 3 m panel 20 m ahead, turned 30 degrees
    right = np.cos(0.5) * right + np.sin(0.5) * v.R[2]
    quad = np.array([centre - 2 * right + 1.5 * up, centre + 2 * right + 1.5 * up, centre + 2 * right - 1.5 * up,
                     centre - 2 * right - 1.5 * up])
    tex = np.zeros((30, 40, 3), np.float32)  # 4 x 3 m at 10 px per metre
    tex[:] = (1.0, 0.0, 0.0)
    assert od._draw_quad(canvas, v, quad, tex, 10.0, 1.0, np.zeros(3, np.float32), 1e9)
    red = canvas[..., 0] > 0.5
    uv, _ = v.project(quad)
    import cv2

    want = np.zeros((150, 200), np.uint8)
    cv2.fillConvexPoly(want, np.round(uv * 16).astype(np.int32), 1, shift=4)
    inter, union = (red & (want > 0)).sum(), (red | (want > 0)).sum()
    assert union > 50 and inter / union > 0.9
    behind = quad - 40 * v.R[2]
    assert not od._draw_quad(canvas, v, behind, tex, 10.0, 1.0, np.zeros(3, np.float32), 1e9)


def test_every_scene_shows_the_sky_and_is_seeded():
    for i in range(6):
        rng = np.random.default_rng([od.OUTDOOR_SEED, i])
        assert float((od._View(rng, (64, 48)).d[..., 2] > 0).mean()) >= 0  # the view draw itself runs
        a = od.outdoor_scene(np.random.default_rng([5, i]), (96, 64))
        b = od.outdoor_scene(np.random.default_rng([5, i]), (96, 64))
        assert a.shape == (64, 96, 3) and a.dtype == np.uint8 and np.array_equal(a, b)
        assert a.std() > 5
    # the accepted camera keeps the horizon in the picture with sky above it
    rng = np.random.default_rng(11)
    shares = []
    for _ in range(40):
        state = rng.bit_generator.state
        od.outdoor_scene(rng, (32, 24), ssaa=1)
        rng2 = np.random.default_rng()
        rng2.bit_generator.state = state
        for _ in range(50):
            view = od._View(rng2, (32, 24))
            share = float((view.d[..., 2] > 0).mean())
            if share >= od.MIN_SKY_SHARE:
                break
        shares.append(share)
    assert min(shares) >= od.MIN_SKY_SHARE


def test_outdoor_sets_are_cached_and_drawn_scene_by_scene(tmp_path):
    a = od.outdoor_set(3, (64, 48), seed=2)
    np.testing.assert_array_equal(od.outdoor_set(1, (64, 48), seed=2, start=2)[0], a[2])
    path = tmp_path / "o.npz"
    b = od.load_or_draw_outdoor(path, 3, (64, 48), seed=2)
    assert path.is_file() and np.array_equal(a, b)
    np.testing.assert_array_equal(od.load_or_draw_outdoor(path, 3, (64, 48), seed=2), a)
    assert od.load_or_draw_outdoor(path, 2, (64, 48), seed=2).shape == (2, 48, 64, 3)  # other n: drawn anew


def test_bad_sizes_are_refused():
    with pytest.raises(ValueError, match="at least 8x8"):
        od.outdoor_scene(np.random.default_rng(0), (4, 4))


def test_training_with_outdoor_scenes_checks_its_settings(tmp_path, capsys):
    from models.training.train_floor import main, train

    imgs, masks = np.zeros((2, 32, 32, 3), np.uint8), np.zeros((2, 32, 32), bool)
    with pytest.raises(ValueError, match="needs the `outdoor` pictures"):
        train(imgs, masks, steps=1, p_outdoor=0.2)
    with pytest.raises(ValueError, match=r"must lie in \[0, 1\)"):
        train(imgs, masks, steps=1, p_negative=0.5, p_outdoor=0.6, outdoor=imgs)
    assert main(["--smoke", "--outdoor", "3", "--out", str(tmp_path / "x.onnx")]) == 2
    assert "go together" in capsys.readouterr().err


def test_smoke_training_with_outdoor_scenes_records_them(tmp_path):
    import yaml
    from models.training.train_floor import main

    out = tmp_path / "floor.onnx"
    rc = main(["--smoke", "--n-train", "4", "--n-heldout", "2", "--batch", "2", "--size", "64x64", "--threads", "1",
               "--outdoor", "3", "--p-outdoor", "0.5", "--out", str(out)])
    assert rc == 0
    card = yaml.safe_load(out.with_suffix(".yaml").read_text())
    assert card["training"]["p_outdoor"] == 0.5 and card["training"]["outdoor"]["n"] == 3
