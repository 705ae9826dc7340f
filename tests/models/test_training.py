"""The training command, tiny: a few renders, a few steps, an ONNX file onnxruntime runs, a card the runner reads."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from models.training.augment import augment


def test_smoke_training_exports_a_model_the_runner_loads(tmp_path):
    from models.onnx import OnnxSegmenter
    from models.training.train_floor import main

    out = tmp_path / "floor.onnx"
    rc = main(["--smoke", "--n-train", "4", "--n-heldout", "2", "--batch", "2", "--size", "64x64",
               "--threads", "1", "--p-negative", "0.5", "--out", str(out)])
    assert rc == 0 and out.is_file()
    card = yaml.safe_load(out.with_suffix(".yaml").read_text())
    assert card["input"]["size_wh"] == [64, 64]
    assert card["training"]["steps"] == 3 and card["training"]["data"]["train_renders"] == 4
    assert card["training"]["onnx_max_abs_diff_vs_torch"] < 1e-4
    assert card["training"]["p_negative"] == 0.5 and card["training"]["negatives"]["n"] >= 120
    seg = OnnxSegmenter(out.with_suffix(".yaml"), threads=1)
    res = seg.segment(np.full((50, 70, 3), 120, np.uint8))
    assert res.probability.shape == (50, 70) and res.probability.dtype == np.float32
    assert 0.0 <= float(res.probability.min()) <= float(res.probability.max()) <= 1.0


def test_training_rejects_sizes_that_are_not_multiples_of_32(tmp_path, capsys):
    from models.training.train_floor import main

    assert main(["--smoke", "--size", "100x64", "--out", str(tmp_path / "x.onnx")]) == 2
    assert "multiples of 32" in capsys.readouterr().err


def test_train_needs_steps_or_minutes():
    from models.training.train_floor import train

    with pytest.raises(ValueError, match="exactly one of `steps` and `minutes`"):
        train(np.zeros((2, 32, 32, 3), np.uint8), np.zeros((2, 32, 32), bool))


def test_augment_degrades_but_keeps_shapes_and_mask_alignment():
    rng = np.random.default_rng(0)
    img = np.zeros((48, 64, 3), np.uint8)
    img[:, :32] = 200
    mask = np.zeros((48, 64), bool)
    mask[:, :32] = True
    flipped = 0
    for _ in range(20):
        a, m = augment(img, mask, rng)
        assert a.shape == img.shape and m.shape == mask.shape
        flipped += bool(m[:, -1].all())
        # the bright half stays with the mask (blur smears only the boundary)
        assert a[m][:, 0].astype(float).mean() > a[~m][:, 0].astype(float).mean() + 30
    assert 0 < flipped < 20


def test_heldout_and_training_seeds_never_meet():
    from models.training.data import HELDOUT_SEED_BASE, TRAIN_SEED_BASE

    assert HELDOUT_SEED_BASE - TRAIN_SEED_BASE > 1_000_000


def test_negative_pool_holds_no_floor_from_the_renders():
    """Wall crops are cut above each render's highest floor row, so no floor pixel of a render reaches the pool."""
    from models.training.train_floor import negative_pool

    rng = np.random.default_rng(3)
    h, w = 48, 64
    imgs = np.zeros((3, h, w, 3), np.uint8)
    masks = np.zeros((3, h, w), bool)
    for i, top in enumerate((20, 30, 40)):
        imgs[i, :top] = (10, 200, 30)   # wall: green
        imgs[i, top:] = (250, 0, 250)   # floor: magenta
        masks[i, top:] = True
    pool = negative_pool(imgs, masks, rng, n_photo=0, n_wall=30)
    assert len(pool) == 30 and pool.shape[1:] == (h, w, 3)
    assert int(pool[..., 0].max()) < 100 and int(pool[..., 2].max()) < 100   # not a trace of the magenta floor
    photos = negative_pool(imgs, masks, rng, n_photo=5, n_wall=0)
    assert photos.shape == (5, h, w, 3) and photos.std() > 10


def test_recipes_are_known_and_their_seeds_never_meet():
    from models.training.data import HELDOUT_SEED_BASE, RECIPE_SEED_BASE, RECIPES, render_sample

    assert set(RECIPES) == set(RECIPE_SEED_BASE) and RECIPES["v1"] == {}
    bases = sorted(RECIPE_SEED_BASE.values()) + [HELDOUT_SEED_BASE]
    assert all(b - a >= 100_000 for a, b in zip(bases, bases[1:]))
    with pytest.raises(ValueError, match="unknown data recipe 'v9'"):
        render_sample(0, (64, 64), recipe="v9")


def test_caches_remember_their_recipe(tmp_path):
    from models.training.data import load_or_render

    seeds = np.array([1_100_000, 1_100_001])
    a = load_or_render(tmp_path / "c.npz", seeds, (64, 64), recipe="v2")
    with np.load(tmp_path / "c.npz") as z:
        assert str(z["recipe"]) == "v2"
    b = load_or_render(tmp_path / "c.npz", seeds, (64, 64), recipe="v1")  # another recipe: rendered anew
    with np.load(tmp_path / "c.npz") as z:
        assert str(z["recipe"]) == "v1"
    assert a[0].shape == b[0].shape == (2, 64, 64, 3)


def test_weights_come_back_from_an_exported_model(tmp_path):
    import torch
    from models.training.train_floor import build_model, export_onnx, init_from_onnx

    torch.manual_seed(0)
    src = build_model()
    with torch.no_grad():  # batch norms with statistics of their own, as after training
        for m in src.modules():
            if isinstance(m, torch.nn.BatchNorm2d):
                m.running_mean.uniform_(-0.5, 0.5)
                m.running_var.uniform_(0.5, 2.0)
                m.weight.uniform_(0.5, 1.5)
                m.bias.uniform_(-0.2, 0.2)
    src.eval()
    path = tmp_path / "m.onnx"
    export_onnx(src, path, (64, 64))
    images = np.random.default_rng(0).integers(0, 256, (8, 64, 64, 3), dtype=np.uint8)
    dst = build_model()
    assert init_from_onnx(dst, path, images) < 1e-4
    dst.eval()
    from models.training.train_floor import _to_input

    x = torch.from_numpy(_to_input(images))
    with torch.no_grad():
        np.testing.assert_allclose(torch.sigmoid(dst(x)).numpy(), torch.sigmoid(src(x)).numpy(), atol=1e-4)
        dst.train()  # batch statistics of these images are the running ones: training starts where eval is
        np.testing.assert_allclose(torch.sigmoid(dst(x)).numpy(), torch.sigmoid(src(x)).numpy(), atol=1e-3)
    with pytest.raises(ValueError, match="not its export"):
        init_from_onnx(build_model(width=2), path, images)


def test_a_bad_extra_data_spec_is_refused_before_any_rendering(tmp_path, capsys):
    from models.training.train_floor import main

    for bad in ("v9:100", "v2:many", "v2"):
        assert main(["--extra-data", bad, "--cache", str(tmp_path), "--out", str(tmp_path / "x.onnx")]) == 2
        assert "--extra-data must be RECIPE:N" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []  # nothing rendered or written


def test_a_board_hidden_behind_a_wall_gives_no_sure_floor():
    """Held-out renders 12 and 19 put their board behind a wall: no detector could see it, so it is no prior."""
    from models.grabcut import _fill_polys
    from models.training.data import HELDOUT_SEED_BASE, render_sample_photo, truth_priors

    for i, hidden in ((12, True), (19, True), (3, False)):
        photo = render_sample_photo(HELDOUT_SEED_BASE + i, (160, 120))
        assert photo.spec.board_visible
        pr = truth_priors(photo)
        assert pr.horizon is not None
        if hidden:
            assert pr.sure_floor_px == ()
        else:
            board = _fill_polys(photo.floor_mask.shape, pr.sure_floor_px).astype(bool)
            assert board.any() and photo.floor_mask[board].mean() > 0.99
