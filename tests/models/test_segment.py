"""models/segment.py: Priors, Segmentation, check_image and the segmenter registry."""

import numpy as np
import pytest

import models.segment
from models.errors import ImageFormatError, PriorsError, UnknownSegmenter
from models.segment import (
    Priors,
    Segmentation,
    Segmenter,
    available_segmenters,
    check_image,
    get_segmenter,
    register_segmenter,
)

SQUARE = [(10, 10), (30, 10), (30, 30), (10, 30)]


def test_priors_store_read_only_polygons_and_a_normalised_horizon():
    p = Priors(sure_floor_px=[SQUARE], horizon=[0.0, -3.0, 60.0], floor_side_sign=-1)
    (poly,) = p.sure_floor_px
    assert poly.dtype == np.float64 and poly.shape == (4, 2) and not poly.flags.writeable
    assert p.horizon.tolist() == [0.0, -1.0, 20.0] and not p.horizon.flags.writeable
    # the line v = 20, floor below it (v > 20) with this sign
    assert p.floor_distance_px(np.array([[0.0, 50.0], [7.0, 5.0]])).tolist() == [30.0, -15.0]
    assert np.isinf(Priors().floor_distance_px(np.zeros((3, 2)))).all()


@pytest.mark.parametrize("kw, match", [
    ({"sure_floor_px": [[(0, 0), (1, 1)]]}, r"`sure_floor_px\[0\]` must be a polygon of shape \(k, 2\) with k >= 3"),
    ({"sure_floor_px": [SQUARE, [(0, 0), (1, np.nan), (2, 0)]]}, r"`sure_floor_px\[1\]` must be finite"),
    ({"horizon": [1.0, 2.0]}, r"`horizon` must be a finite line \(a, b, c\)"),
    ({"horizon": [0.0, 0.0, 1.0]}, r"`horizon` has a == b == 0"),
    ({"floor_side_sign": 0}, r"`floor_side_sign` must be 1 or -1, got 0"),
])
def test_bad_priors_are_named(kw, match):
    with pytest.raises(PriorsError, match=match):
        Priors(**kw)


def test_scaled_priors_keep_points_on_their_side_and_distance():
    rng = np.random.default_rng(0)
    p = Priors(sure_floor_px=[SQUARE], horizon=[0.1, 1.0, -80.0])
    sx, sy = 0.5, 0.25
    q = p.scaled(sx, sy)
    uv = rng.uniform(0, 200, (50, 2))
    uv2 = (uv + 0.5) * [sx, sy] - 0.5  # the same points in the resized image
    assert np.array_equal(np.sign(p.floor_distance_px(uv)), np.sign(q.floor_distance_px(uv2)))
    on = np.array([[0.0, 80.0], [100.0, 70.0]])  # on the horizon: a*u + b*v + c == 0
    assert q.floor_distance_px((on + 0.5) * [sx, sy] - 0.5) == pytest.approx([0, 0], abs=1e-9)
    assert q.sure_floor_px[0].tolist() == ((np.array(SQUARE) + 0.5) * [sx, sy] - 0.5).tolist()
    assert Priors().scaled(2, 2).horizon is None


def test_segmentation_is_read_only_and_checks_its_shapes():
    prob = np.zeros((4, 6), np.float64)
    prob[2:, :] = 0.9
    s = Segmentation(prob, prob > 0.5, "test", {"n": 1})
    assert s.probability.dtype == np.float32 and s.mask.dtype == bool
    assert s.floor_fraction == 0.5 and s.room is None
    with pytest.raises(ValueError):
        s.mask[0, 0] = True
    with pytest.raises(ValueError, match=r"`probability` \(4, 6\) and `mask` \(4, 5\) must be the same \(H, W\) shape"):
        Segmentation(prob, np.zeros((4, 5), bool), "test")


def test_check_image_names_what_is_wrong():
    img = np.zeros((8, 10, 3), np.uint8)[:, ::-1]  # not contiguous
    out = check_image(img)
    assert out.flags.c_contiguous and out.shape == (8, 10, 3)
    with pytest.raises(ImageFormatError, match=r"must have shape \(H, W, 3\), got \(8, 10\); convert grey"):
        check_image(np.zeros((8, 10), np.uint8))
    with pytest.raises(ImageFormatError, match="must have dtype uint8, got float32; scale float images"):
        check_image(np.zeros((8, 10, 3), np.float32))
    with pytest.raises(ImageFormatError, match="must be at least 8x8 pixels, got 10x4"):
        check_image(np.zeros((4, 10, 3), np.uint8))


def test_registry_builds_segmenters_by_name(monkeypatch):
    monkeypatch.setattr(models.segment, "_REGISTRY", dict(models.segment._REGISTRY))
    assert {"grabcut", "onnx", "auto", "ade20k"} <= set(available_segmenters())
    assert available_segmenters() == tuple(sorted(available_segmenters()))
    gc = get_segmenter("grabcut")
    assert isinstance(gc, Segmenter) and gc.name == "grabcut"

    class Flat:
        name = "flat"

        def __init__(self, level=0.7):
            self.level = level

        def segment(self, image_rgb, priors=None):
            img = check_image(image_rgb)
            prob = np.full(img.shape[:2], self.level, np.float32)
            return Segmentation(prob, prob > 0.5, self.name)

    register_segmenter("flat", Flat)
    assert "flat" in available_segmenters()
    seg = get_segmenter("flat", level=0.2).segment(np.zeros((8, 8, 3), np.uint8))
    assert seg.segmenter == "flat" and seg.floor_fraction == 0.0
    with pytest.raises(ValueError, match="segmenter 'flat' is already registered; pass replace=True"):
        register_segmenter("flat", Flat)
    register_segmenter("flat", "models.grabcut:GrabCutSegmenter", replace=True)  # imported on first use
    assert get_segmenter("flat").name == "grabcut"
    with pytest.raises(UnknownSegmenter, match=r"unknown segmenter 'deeplab'; choose one of ade20k, auto, flat, grabcut"):
        get_segmenter("deeplab")
