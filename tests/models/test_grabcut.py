"""GrabCut floor segmentation with geometric priors, on hand-made and real images."""

from pathlib import Path

import cv2
import numpy as np
import pytest

from models.errors import ImageFormatError, PriorsError, UnknownSegmenter
from models.grabcut import (
    GrabCutConfig,
    GrabCutSegmenter,
    guided_filter,
    initial_labels,
    postprocess_mask,
    resolve_keep,
    postprocess_mask_coarse,
    refine_full_resolution,
)
from models.segment import Priors, Segmentation, Segmenter, available_segmenters, get_segmenter, register_segmenter

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data"


def _fill(shape_hw, poly):
    out = np.zeros(shape_hw, np.uint8)
    cv2.fillPoly(out, [np.round(np.asarray(poly) * 16).astype(np.int32)], 1, shift=4)
    return out.astype(bool)


def synthetic_room(W=640, H=480, seed=0):
    """A textured wooden floor trapezoid under a blue-grey wall, a dark box standing on the floor, a board.

    Returns the image, the true floor mask (box excluded), the board polygon with margin, and the horizon row.
    """
    rng = np.random.default_rng(seed)
    img = np.empty((H, W, 3), np.float32)
    img[:] = (170, 180, 200)
    img += rng.normal(0, 6, img.shape)
    uu = np.arange(W)[None, :]
    vv = np.arange(H)[:, None]
    floor_top = 0.45 * H
    floor = _fill((H, W), [[0.18 * W, floor_top], [0.82 * W, floor_top], [W + 60, H + 1], [-60, H + 1]])
    stripes = 15 * np.sin(uu / 9.0) + rng.normal(0, 10, (H, W))
    shade = 0.8 + 0.2 * (vv / H)  # light falls off toward the back
    wood = np.stack([140 + stripes, 95 + 0.7 * stripes, 60 + 0.5 * stripes], -1) * shade[..., None]
    img[floor] = wood[floor]
    box = _fill((H, W), [[0.64 * W, 0.50 * H], [0.76 * W, 0.50 * H], [0.76 * W, 0.62 * H], [0.64 * W, 0.62 * H]])
    box |= _fill((H, W), [[0.64 * W, 0.38 * H], [0.76 * W, 0.38 * H], [0.76 * W, 0.50 * H], [0.64 * W, 0.50 * H]])
    img[box] = (60, 70, 60) + rng.normal(0, 5, (int(box.sum()), 3))
    board = np.array([[0.36 * W, 0.68 * H], [0.58 * W, 0.68 * H], [0.62 * W, 0.82 * H], [0.32 * W, 0.82 * H]])
    bm = _fill((H, W), board)
    img[bm] = 245
    inner = _fill((H, W), board.mean(0) + 0.8 * (board - board.mean(0)))
    checker = ((uu // 12) + (vv // 8)) % 2 == 0
    img[inner & checker] = 20
    truth = (floor | bm) & ~box
    return np.clip(img, 0, 255).astype(np.uint8), truth, board, 0.30 * H


def iou(a, b):
    return (a & b).sum() / (a | b).sum()


@pytest.fixture(scope="module")
def room():
    return synthetic_room()


@pytest.fixture(scope="module")
def segmenter():
    return get_segmenter("grabcut")


def test_registry_gives_grabcut(segmenter):
    assert "grabcut" in available_segmenters()
    assert isinstance(segmenter, Segmenter)
    assert segmenter.name == "grabcut"


def test_unknown_segmenter_names_the_choices():
    with pytest.raises(UnknownSegmenter, match=r"unknown segmenter 'deeplab'; choose one of .*grabcut"):
        get_segmenter("deeplab")


def test_registry_accepts_new_segmenters(monkeypatch):
    import models.segment

    # the registry is global: the test's segmenter leaves with the test (RunOptions' choices come from it)
    monkeypatch.setattr(models.segment, "_REGISTRY", dict(models.segment._REGISTRY))

    class Everything:
        name = "everything"

        def segment(self, image_rgb, priors=None):
            h, w = image_rgb.shape[:2]
            return Segmentation(np.ones((h, w), np.float32), np.ones((h, w), bool), self.name)

    register_segmenter("test-everything", Everything, replace=True)
    seg = get_segmenter("test-everything")
    assert seg.segment(np.zeros((10, 12, 3), np.uint8)).mask.all()
    with pytest.raises(ValueError, match="already registered"):
        register_segmenter("grabcut", Everything)


def test_grabcut_with_board_and_horizon(room, segmenter):
    img, truth, board, horizon_v = room
    res = segmenter.segment(img, Priors(sure_floor_px=[board], horizon=[0.0, 1.0, -horizon_v]))
    assert res.probability.shape == res.mask.shape == img.shape[:2]
    assert res.probability.dtype == np.float32 and res.mask.dtype == bool
    assert 0.0 <= res.probability.min() and res.probability.max() <= 1.0
    assert iou(res.mask, truth) > 0.9
    assert res.mask[_fill(img.shape[:2], board)].all()  # the board is sure floor
    assert not res.mask[: int(horizon_v) - 10].any()  # nothing above the horizon
    assert res.info["grabcut_ran"] and res.info["work_size_wh"] == [400, 300]


def test_horizon_sign_convention_does_not_matter(room, segmenter):
    img, truth, board, horizon_v = room
    # the pipeline's convention: floor where a*u + b*v + c < 0
    res = segmenter.segment(img, Priors(sure_floor_px=[board], horizon=[0.0, -1.0, horizon_v], floor_side_sign=-1))
    assert iou(res.mask, truth) > 0.9
    assert not res.mask[: int(horizon_v) - 10].any()


def test_grabcut_with_board_only(room, segmenter):
    img, truth, board, _ = room
    res = segmenter.segment(img, Priors(sure_floor_px=[board]))
    assert iou(res.mask, truth) > 0.9


def test_grabcut_without_priors_finds_the_bottom_floor(room, segmenter):
    img, truth, _, _ = room
    res = segmenter.segment(img)
    assert res.info["priors"] == {"board": False, "horizon": False}
    assert iou(res.mask, truth) > 0.8
    assert res.mask[-5:, img.shape[1] // 2].all()


def test_initial_labels_follow_the_priors(room):
    img, _, board, horizon_v = room
    labels = initial_labels(img, Priors(sure_floor_px=[board], horizon=[0.0, 1.0, -horizon_v]))
    cfg = GrabCutConfig()
    assert (labels[: int(horizon_v - cfg.horizon_margin_frac * img.shape[0]) - 1] == cv2.GC_BGD).all()
    assert (labels[_fill(img.shape[:2], board)] == cv2.GC_FGD).all()
    assert (labels[int(horizon_v) + 1 :] != cv2.GC_BGD).all()
    # the floor near the board (same wood) starts as probable floor, the dark box not
    assert labels[400, 100] == cv2.GC_PR_FGD
    assert labels[int(0.44 * img.shape[0]), int(0.70 * img.shape[1])] == cv2.GC_PR_BGD


def test_guided_filter_matches_opencv():
    rng = np.random.default_rng(3)
    guide = rng.random((60, 80, 3)).astype(np.float32)
    src = (rng.random((60, 80)) > 0.5).astype(np.float32)
    ours = guided_filter(guide, src, 3, 1e-2)
    ref = cv2.ximgproc.guidedFilter(guide, src, 3, 1e-2)
    assert np.abs(ours - ref)[6:-6, 6:-6].max() < 1e-4


def test_guided_filter_on_a_label_map_with_flat_parts_matches_opencv():
    # a label map is flat over most windows (deep floor, deep background), where the 3x3 solve is skipped
    rng = np.random.default_rng(5)
    guide = rng.random((90, 120, 3)).astype(np.float32)
    src = np.zeros((90, 120), np.float32)
    src[50:] = 1.0
    src[60:70, 20:35] = 0.0
    src[10:14, 90:100] = 0.4
    ours = guided_filter(guide, src, 3, 1e-2)
    ref = cv2.ximgproc.guidedFilter(guide, src, 3, 1e-2)
    assert np.abs(ours - ref)[6:-6, 6:-6].max() < 1e-4
    # flat far from any edge: exactly the source there
    assert np.all(ours[20:40, 10:80] == 0.0) and np.all(np.abs(ours[75:85, 60:110] - 1.0) < 1e-6)


def test_guided_filter_on_a_grey_guide_is_the_grey_filter():
    # three equal channels: the colour filter must equal the grey one with eps / 3 (OpenCV's colour
    # filter loses precision on this singular covariance, ours does not)
    rng = np.random.default_rng(4)
    grey = rng.random((60, 80)).astype(np.float32)
    src = (rng.random((60, 80)) > 0.5).astype(np.float32)
    ours = guided_filter(np.repeat(grey[..., None], 3, axis=-1), src, 3, 3e-3)
    ref = cv2.ximgproc.guidedFilter(grey, src, 3, 1e-3)
    assert np.abs(ours - ref)[6:-6, 6:-6].max() < 1e-3


def test_band_refinement_equals_the_full_evaluation(room):
    img, truth, board, horizon_v = room
    big = cv2.resize(img, (1600, 1200), interpolation=cv2.INTER_LINEAR)
    pri = Priors(sure_floor_px=[board], horizon=[0.0, 1.0, -horizon_v]).scaled(2.5, 2.5)
    fg = cv2.resize(truth.astype(np.uint8), (400, 300), interpolation=cv2.INTER_NEAREST).astype(bool)
    cfg = GrabCutConfig(refine_max_side=800)
    fast, size_wh, radius = refine_full_resolution(big, fg, pri, cfg, band_only=True)
    full, _, _ = refine_full_resolution(big, fg, pri, cfg, band_only=False)
    assert size_wh == (800, 600) and radius == 3
    assert fast.shape == (1200, 1600) and fast.dtype == np.float32
    assert ((fast > 0.5) != (full > 0.5)).mean() < 1e-4
    assert np.abs(fast - full).max() < 0.1
    assert not (fast[: int(2.5 * horizon_v) - 30] > 0).any()


def test_postprocess_keeps_the_board_component_and_fills_small_holes():
    m = np.zeros((60, 60), bool)
    m[5:25, 5:25] = True  # big, no board
    m[30:55, 30:55] = True  # holds the board
    m[40:42, 40:42] = False  # small hole
    m[33:43, 45:53] = False  # big hole
    seed = np.zeros_like(m)
    seed[50:53, 32:35] = True
    out = postprocess_mask(m, seed, max_hole_px=10)
    assert not out[10, 10]
    assert out[41, 41]
    assert not out[38, 48]
    out2 = postprocess_mask(m, None)
    assert not out2[10, 10] and out2.sum() == 25 * 25 - 4 - 80  # the largest component, holes left alone
    # "all" keeps the floor away from the board too
    out3 = postprocess_mask(m, seed, max_hole_px=10, keep="all")
    assert out3[10, 10] and out3[41, 41] and not out3[38, 48] and (out3 | m).sum() == out3.sum()
    assert postprocess_mask(m, None, keep="all")[10, 10]
    with pytest.raises(ValueError, match="keep"):
        postprocess_mask(m, seed, keep="auto")  # segmenters resolve "auto" first


def test_auto_keeps_all_the_floor_only_with_priors():
    horizon = Priors(horizon=(0.0, 1.0, -40.0))
    board = Priors(sure_floor_px=[np.array([[10.0, 50.0], [20.0, 50.0], [20.0, 55.0]])])
    assert resolve_keep("auto", None) == "component" and resolve_keep("auto", Priors()) == "component"
    assert resolve_keep("auto", horizon) == "all" and resolve_keep("auto", board) == "all"
    assert resolve_keep("component", board) == "component" and resolve_keep("all", None) == "all"
    with pytest.raises(ValueError, match="keep"):
        resolve_keep("largest", None)


def test_coarse_postprocessing_matches_the_exact_one():
    rng = np.random.default_rng(5)
    H, W = 900, 1200
    m = np.zeros((H, W), np.uint8)
    cv2.fillPoly(m, [np.array([[100, 850], [300, 300], [900, 280], [1150, 880]], np.int32)], 1)
    cv2.circle(m, (600, 500), 40, 0, -1)  # a hole to keep (5000 px)
    cv2.circle(m, (400, 700), 12, 0, -1)  # a hole to fill (450 px)
    cv2.circle(m, (1000, 150), 60, 1, -1)  # a separate blob to drop
    m = m.astype(bool)
    noise = rng.random((H, W)) < 0.002
    m ^= noise & (cv2.dilate(m.astype(np.uint8), np.ones((9, 9), np.uint8)) > cv2.erode(m.astype(np.uint8), np.ones((9, 9), np.uint8)))
    seed = np.zeros_like(m)
    seed[600:650, 500:560] = True
    exact = postprocess_mask(m, seed, max_hole_px=int(0.002 * H * W))
    coarse = postprocess_mask_coarse(m, seed, (400, 300), max_hole_frac=0.002)
    assert coarse[700, 400] and exact[700, 400]
    assert not coarse[500, 600] and not coarse[150, 1000]
    assert (coarse != exact).mean() < 1e-3
    exact_all = postprocess_mask(m, seed, max_hole_px=int(0.002 * H * W), keep="all")
    coarse_all = postprocess_mask_coarse(m, seed, (400, 300), max_hole_frac=0.002, keep="all")
    assert coarse_all[150, 1000] and exact_all[150, 1000] and coarse_all[700, 400]
    assert (coarse_all != exact_all).mean() < 1e-3


def test_large_image_runs_on_a_small_copy(room, segmenter):
    img, truth, board, horizon_v = room
    big = cv2.resize(img, (1280, 960), interpolation=cv2.INTER_LINEAR)
    big_truth = cv2.resize(truth.astype(np.uint8), (1280, 960), interpolation=cv2.INTER_NEAREST).astype(bool)
    pri = Priors(sure_floor_px=[board], horizon=[0.0, 1.0, -horizon_v]).scaled(2.0, 2.0)
    res = segmenter.segment(big, pri)
    assert res.info["work_size_wh"] == [400, 300]
    assert res.mask.shape == (960, 1280)
    assert iou(res.mask, big_truth) > 0.9


def test_priors_scale_with_the_image():
    p = Priors(sure_floor_px=[[[10, 10], [20, 10], [20, 20]]], horizon=[0.3, 1.0, -50.0])
    s = p.scaled(0.5, 0.25)
    uv = np.array([[100.0, 200.0]])
    uv_s = (uv + 0.5) * [0.5, 0.25] - 0.5
    # the sign of the side is kept, and a point on the horizon stays on it
    assert np.sign(p.floor_distance_px(uv)) == np.sign(s.floor_distance_px(uv_s))
    on = np.array([[0.0, 50.0]])
    assert abs(s.floor_distance_px((on + 0.5) * [0.5, 0.25] - 0.5)[0]) < 1e-9
    np.testing.assert_allclose(s.sure_floor_px[0][1], [9.75, 2.125])


def test_priors_errors():
    with pytest.raises(PriorsError, match=r"sure_floor_px\[0\]` must be a polygon of shape \(k, 2\)"):
        Priors(sure_floor_px=[[[0, 0], [1, 1]]])
    with pytest.raises(PriorsError, match="must be finite"):
        Priors(sure_floor_px=[[[0, 0], [1, np.nan], [2, 0]]])
    with pytest.raises(PriorsError, match="a == b == 0"):
        Priors(horizon=[0.0, 0.0, 1.0])
    with pytest.raises(PriorsError, match=r"`horizon` must be a finite line"):
        Priors(horizon=[1.0, 2.0])
    with pytest.raises(PriorsError, match="`floor_side_sign` must be 1 or -1"):
        Priors(horizon=[0.0, 1.0, 0.0], floor_side_sign=0)
    with pytest.raises(PriorsError, match="must be a models.segment.Priors"):
        GrabCutSegmenter().segment(np.zeros((20, 20, 3), np.uint8), priors={"horizon": [0, 1, 0]})


def test_image_errors(segmenter):
    with pytest.raises(ImageFormatError, match=r"must have shape \(H, W, 3\), got \(20, 20\)"):
        segmenter.segment(np.zeros((20, 20), np.uint8))
    with pytest.raises(ImageFormatError, match="must have dtype uint8, got float32"):
        segmenter.segment(np.zeros((20, 20, 3), np.float32))
    with pytest.raises(ImageFormatError, match="at least 8x8"):
        segmenter.segment(np.zeros((4, 20, 3), np.uint8))


def test_config_errors():
    with pytest.raises(ValueError, match="unknown GrabCut preset 'best'"):
        GrabCutSegmenter("best")
    with pytest.raises(ValueError, match=r"unknown GrabCut setting\(s\) \['iters'\]; the settings are"):
        get_segmenter("grabcut", iters=3)
    with pytest.raises(ValueError, match="`iterations` must be in 1..20"):
        GrabCutSegmenter(iterations=0)
    with pytest.raises(ValueError, match="`work_max_side` must be >= 32"):
        GrabCutConfig(work_max_side=8)
    with pytest.raises(ValueError, match="`refine_max_side` .* must be >= `work_max_side`"):
        GrabCutConfig(work_max_side=500, refine_max_side=400)


def test_uniform_image_skips_grabcut_and_says_so(segmenter):
    img = np.full((100, 120, 3), 128, np.uint8)
    res = segmenter.segment(img, Priors(horizon=[0.0, 1.0, 200.0]))  # the whole image lies below the horizon
    assert not res.info["grabcut_ran"]
    assert "GrabCut needs both" in res.info["grabcut_skipped"]
    assert res.mask.all()


def test_hypersim_bathroom_without_priors(segmenter):
    folder = DATA / "hypersim-bathroom"
    if not (folder / "frame.0000.color.jpg").is_file():
        pytest.skip(f"real test data not found in {folder}")
    img = cv2.cvtColor(cv2.imread(str(folder / "frame.0000.color.jpg")), cv2.COLOR_BGR2RGB)
    lab = cv2.cvtColor(cv2.imread(str(folder / "frame.0000.semantic.png")), cv2.COLOR_BGR2RGB)
    truth = np.all(lab == (152, 223, 138), axis=-1)
    res = segmenter.segment(img)
    assert res.mask.shape == truth.shape
    # no board, no horizon, floor tiles the colour of the walls: a low bar that still catches a broken segmenter
    assert iou(res.mask, truth) > 0.1
    assert (res.mask & truth).sum() / truth.sum() > 0.5
