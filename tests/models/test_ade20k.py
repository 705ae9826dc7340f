"""The room parse (models/room.py) and the ADE20K floor segmenter (models/ade20k.py).

The parse is tested on the reference class maps of the original TFLite
model (``../shared/models/ade20k-mosaic-r3/reference/``); the network itself
where it is installed (``ARLAYOUT_MODELS`` or the user's model folder:
``arlayout models install ade20k-mosaic-r3``).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from models.ade20k import Ade20kNetwork, Ade20kSegmenter, find_network, segment_from_parse
from models.errors import ModelCardError, SegmenterError
from models.room import (CLASSES, FLOOR_CLASSES, GROUND_CLASSES, letterbox, parse_from_labels, parse_scores)
from models.segment import Priors

ROOT = Path(__file__).resolve().parents[2]
SHARED = ROOT.parent / "shared"
DATA = SHARED / "data"
REF = SHARED / "models" / "ade20k-mosaic-r3" / "reference"
NETWORK = find_network()
needs_network = pytest.mark.skipif(NETWORK is None, reason="the ade20k-mosaic-r3 network is not installed "
                                   "(arlayout models install ade20k-mosaic-r3, or set ARLAYOUT_MODELS)")
needs_ref = pytest.mark.skipif(not REF.is_dir(), reason="../shared/models/ade20k-mosaic-r3/reference absent")
NO_FLOOR = sorted((DATA / "no-floor").rglob("*.jpg")) + sorted((DATA / "no-floor").rglob("image.png"))


def rgb_of(path):
    return cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)


def iou(a, b):
    u = np.logical_or(a, b).sum()
    return 1.0 if u == 0 else float(np.logical_and(a, b).sum() / u)


def ref_labels(name):
    return cv2.imread(str(REF / f"{name}.classes.png"), cv2.IMREAD_UNCHANGED)


# --- the class table and the square input ------------------------------------------------------


def test_class_table_matches_the_readme():
    text = (SHARED / "models" / "ade20k-mosaic-r3" / "README.md").read_text() if SHARED.is_dir() else ""
    assert len(CLASSES) == 32 and CLASSES[4] == "floor" and CLASSES[29] == "rug" and CLASSES[0] == "other"
    assert FLOOR_CLASSES == (4, 29)
    assert [CLASSES[i] for i in GROUND_CLASSES] == ["road", "grass", "sidewalk", "earth", "field"]
    for i, name in enumerate(CLASSES[1:], start=1):
        if text:
            assert f"{i} {name}" in text


@pytest.mark.parametrize("H, W, xywh", [(1600, 1200, (64, 0, 384, 512)), (480, 640, (0, 128, 512, 384)),
                                         (512, 512, (0, 0, 512, 512))])
def test_letterbox_pads_without_squashing(H, W, xywh):
    img = np.random.default_rng(0).integers(0, 255, (H, W, 3), dtype=np.uint8)
    sq, box = letterbox(img)
    assert sq.shape == (512, 512, 3) and box.content_xywh == xywh and box.photo_size_wh == (W, H)
    x, y, w, h = xywh
    assert abs(w / h - W / H) < 0.01
    assert (sq[:y] == 128).all() and (sq[:, :x] == 128).all()  # grey padding above and to the sides
    maps = np.arange(128 * 128, dtype=np.float32).reshape(1, 128, 128)
    assert box.crop(maps).shape == (1, h // 4, w // 4)
    sq2, box2 = letterbox(img, fit="squash")
    assert box2.content_xywh == (0, 0, 512, 512) and sq2.shape == (512, 512, 3)


def test_parse_scores_softmax_flip_average_and_layouts():
    _, box = letterbox(np.zeros((48, 64, 3), np.uint8), 64)  # content (0, 16, 64, 48)
    s = np.zeros((2, 32, 16, 16), np.float32)
    s[0, 4, 8:, :8] = 10.0  # the photo: floor on the left half of the bottom
    s[1, 4, 8:, 8:] = 10.0  # its mirror image: floor on the right half, which is the photo's left half again
    rp = parse_scores(s, box)
    assert rp.shape_hw == (12, 16)
    assert np.allclose(rp.probabilities.sum(axis=0), 1.0, atol=1e-5)
    fp = rp.floor_probability()
    assert fp[-1, 0] > 0.99 and fp[-1, -1] == pytest.approx(2 / 32)  # floor + rug of a uniform softmax
    rp_nhwc = parse_scores(np.moveaxis(s, 1, -1), box, layout="NHWC")
    assert np.allclose(rp_nhwc.probabilities, rp.probabilities)
    p = np.full((1, 32, 16, 16), 1 / 32, np.float32)
    assert np.allclose(parse_scores(p, box, kind="probabilities").probabilities, 1 / 32)
    one = parse_scores(s[:1], box)
    assert one.floor_probability()[-1, 0] > 0.99


def test_parse_errors():
    _, box = letterbox(np.zeros((48, 64, 3), np.uint8), 64)
    with pytest.raises(SegmenterError, match="scores must be"):
        parse_scores(np.zeros((1, 31, 16, 16)), box)
    with pytest.raises(SegmenterError, match="scores must be"):
        parse_scores(np.zeros((3, 32, 16, 16)), box)
    with pytest.raises(SegmenterError, match="`kind` must be logits or probabilities"):
        parse_scores(np.zeros((1, 32, 16, 16)), box, kind="labels")
    with pytest.raises(SegmenterError, match="`layout` must be NCHW or NHWC"):
        parse_scores(np.zeros((1, 32, 16, 16)), box, layout="CHW")
    with pytest.raises(SegmenterError, match="`fit` must be one of pad, squash"):
        letterbox(np.zeros((48, 64, 3), np.uint8), fit="tile")
    with pytest.raises(SegmenterError, match="class indices 0..31"):
        parse_from_labels(np.full((4, 4), 40))
    with pytest.raises(SegmenterError, match=r"needs \(32, h, w\) class probabilities"):
        parse_scores(np.zeros((1, 32, 16, 16)), box).__class__(np.zeros((3, 4, 4)), (4, 4))


# --- the parse on the original model's reference class maps -------------------------------------


@needs_ref
def test_reference_parse_of_the_bathroom_sees_walls_window_and_floor():
    rp = parse_from_labels(ref_labels("hypersim-bathroom"), (1024, 768))
    sh = rp.shares()
    assert list(sh)[:3] == ["wall", "windowpane", "floor"]
    assert 0.08 < sh["floor"] < 0.11 and not rp.is_outdoor()


@needs_ref
def test_reference_parse_without_floor_names_what_it_sees_and_finds_ground_outdoors():
    img = rgb_of(DATA / "no-floor" / "ade20k" / "ADE_val_00000001.jpg")
    rp = parse_from_labels(ref_labels("ade20k-val-1"), img.shape[1::-1])
    assert rp.is_outdoor()
    seg = segment_from_parse(img, rp)
    assert seg.info["room"]["no_floor"] == "no floor: the photo shows sky 39 %, building 38 %, grass 15 %"
    assert not seg.mask.any() and seg.segmenter == "ade20k"
    out = segment_from_parse(img, rp, ground="auto")
    assert out.info["room"]["ground"] == "outdoor" and out.info["room"]["no_floor"] is None
    assert 0.10 < out.floor_fraction < 0.25
    with pytest.raises(SegmenterError, match="`ground` must be one of indoor, outdoor, auto"):
        segment_from_parse(img, rp, ground="garden")


@needs_ref
def test_reference_parse_with_a_board_runs_grabcut_and_keeps_the_board():
    img = rgb_of(DATA / "hypersim-bathroom" / "frame.0000.color.jpg")
    lab = cv2.resize(ref_labels("hypersim-bathroom"), (512, 384), interpolation=cv2.INTER_NEAREST)
    rp = parse_from_labels(lab, (1024, 768))
    board = np.array([[420.0, 700], [560, 700], [560, 740], [420, 740]])
    seg = segment_from_parse(img, rp, Priors(sure_floor_px=[board]))
    assert seg.segmenter == "ade20k+grabcut" and seg.info["priors"]["board"]
    assert seg.mask[705:735, 425:555].all()
    truth = np.all(rgb_of(DATA / "hypersim-bathroom" / "frame.0000.semantic.png") == (152, 223, 138), axis=-1)
    assert iou(seg.mask, truth) > 0.85


# --- the installed network ---------------------------------------------------------------------------


def test_missing_network_says_how_to_install_it(tmp_path, monkeypatch):
    monkeypatch.setenv("ARLAYOUT_MODELS", str(tmp_path))
    assert find_network() is None
    with pytest.raises(ModelCardError, match="arlayout models install ade20k-mosaic-r3"):
        Ade20kSegmenter()
    with pytest.raises(ModelCardError, match="does not exist; install"):
        Ade20kNetwork(tmp_path / "none.onnx")
    (tmp_path / "bad.onnx").write_bytes(b"not a model")
    with pytest.raises(ModelCardError, match="onnxruntime cannot load"):
        Ade20kNetwork(tmp_path / "bad.onnx")
    from models.onnx import AutoSegmenter

    res = AutoSegmenter().segment(np.zeros((48, 64, 3), np.uint8))
    assert "arlayout models install ade20k-mosaic-r3" in res.info["auto"]["network"]


@pytest.fixture(scope="module")
def ade():
    return Ade20kSegmenter(NETWORK)


@needs_network
@needs_ref
def test_network_squashed_agrees_with_the_tflite_reference(ade):
    net = Ade20kNetwork(NETWORK, flip_average=False, fit="squash")
    sq = rgb_of(REF / "hypersim-bathroom.input512.png")
    lab = cv2.resize(net.parse(sq).labels, (512, 512), interpolation=cv2.INTER_NEAREST)
    assert (lab == ref_labels("hypersim-bathroom")).mean() > 0.97


@needs_network
@pytest.mark.skipif(not (DATA / "hypersim-bathroom").is_dir(), reason="shared data absent")
def test_network_finds_the_bathroom_floor(ade):
    img = rgb_of(DATA / "hypersim-bathroom" / "frame.0000.color.jpg")
    truth = np.all(rgb_of(DATA / "hypersim-bathroom" / "frame.0000.semantic.png") == (152, 223, 138), axis=-1)
    res = ade.segment(img)
    assert res.segmenter == "ade20k" and res.room is not None and res.room.shape_hw == (96, 128)
    assert res.info["room"]["input"] == "padded to 512x512" and res.info["room"]["flip_average"]
    assert iou(res.mask, truth) > 0.88  # padded 0.904, squashed 0.933: see bench/segment.py


@needs_network
@pytest.mark.skipif(not NO_FLOOR, reason="shared data absent")
@pytest.mark.parametrize("path", NO_FLOOR, ids=lambda p: p.name)
def test_no_floor_photos_are_refused_naming_what_they_show(ade, path):
    from pipeline.errors import NoFloorFound
    from pipeline.floor import segment_floor

    img = rgb_of(path)
    res = ade.segment(img)
    assert res.floor_fraction < 0.01 and res.info["room"]["no_floor"].startswith("no floor: the photo shows ")
    with pytest.raises(NoFloorFound, match=r"no floor: the photo shows [a-z]+ \d+ %"):
        segment_floor(img, segmenter="ade20k")


def _cli(*args, env=None):
    import os

    e = dict(os.environ, **(env or {}))
    return subprocess.run([sys.executable, "-c", "import sys, cli; sys.exit(cli.main(sys.argv[1:]))", *args],
                          cwd=ROOT, capture_output=True, text=True, timeout=300, env=e)


@needs_network
@pytest.mark.skipif(not NO_FLOOR, reason="shared data absent")
def test_cli_segment_says_no_floor(tmp_path):
    out = tmp_path / "mask.png"
    r = _cli("segment", str(NO_FLOOR[-1]), "--out", str(out), env={"ARLAYOUT_MODELS": str(NETWORK.parents[1])})
    assert r.returncode == 1 and "NoFloorFound: no floor: the photo shows" in r.stderr, r.stderr
    assert not out.exists()
    r = _cli("segment", str(DATA / "hypersim-bathroom" / "frame.0000.color.jpg"), "--out", str(out),
             env={"ARLAYOUT_MODELS": str(NETWORK.parents[1])})
    assert r.returncode == 0 and "% floor by ade20k (the pretrained scene parser" in r.stdout, r.stderr


def test_cli_segment_without_the_network_says_how_to_install_it(tmp_path):
    out = tmp_path / "mask.png"
    photo = DATA / "hypersim-bathroom" / "frame.0000.color.jpg"
    if not photo.is_file():
        pytest.skip("shared data absent")
    r = _cli("segment", str(photo), "--out", str(out), env={"ARLAYOUT_MODELS": str(tmp_path / "none")})
    assert r.returncode == 0 and "% floor by onnx" in r.stdout
    assert "arlayout models install ade20k-mosaic-r3" in r.stdout


@needs_network
def test_auto_uses_the_network_when_installed():
    from models.onnx import AutoSegmenter

    seg = AutoSegmenter()
    assert seg.network is not None and seg.model is None
    img = rgb_of(DATA / "learning-opencv3" / "birdseye" / "IMG_0214.jpg") if DATA.is_dir() else \
        np.zeros((64, 64, 3), np.uint8)
    res = seg.segment(img)
    assert res.segmenter.startswith("ade20k") and res.info["model"] == "ade20k-mosaic-r3"
    assert "network" not in res.info["auto"]


def _board_on_the_desk(path):
    """The NYUv2 office frame (no floor) with the 9x6 board pasted onto its desk in perspective."""
    board = cv2.imread(str(DATA / "learning-opencv3" / "checkerboard9x6.png"))
    img = cv2.imread(str(DATA / "no-floor" / "nyuv2" / "image.png"))
    h, w = board.shape[:2]
    H, W = img.shape[:2]
    quad = np.float32([[230, 330], [420, 330], [470, 440], [180, 440]])
    M = cv2.getPerspectiveTransform(np.float32([[0, 0], [w, 0], [w, h], [0, h]]), quad)
    warp = cv2.warpPerspective(board, M, (W, H))
    inside = cv2.warpPerspective(np.full((h, w), 255, np.uint8), M, (W, H)) > 128
    img[inside] = warp[inside]
    cv2.imwrite(str(path), img)
    return path


@needs_network
@pytest.mark.skipif(not (DATA / "no-floor" / "nyuv2").is_dir(), reason="shared data absent")
def test_main_command_refuses_a_board_on_a_desk_and_a_photo_without_board_or_floor(tmp_path):
    env = {"ARLAYOUT_MODELS": str(NETWORK.parents[1])}
    photo = _board_on_the_desk(tmp_path / "desk.png")
    r = _cli(str(photo), "--furniture", "examples/living-room.yaml", "--out", str(tmp_path / "out"), env=env)
    assert r.returncode == 1 and "NoFloorFound: no floor: the photo shows wall" in r.stderr, r.stderr
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())
    # no board at all: the board's error says so first, and that there is no floor either
    r = _cli(str(DATA / "no-floor" / "ade20k" / "ADE_val_00000002.jpg"), "--furniture", "examples/living-room.yaml",
             "--out", str(tmp_path / "out2"), env=env)
    assert r.returncode == 1 and "error: CheckerboardNotFound: found 0 of 9x6" in r.stderr, r.stderr
    assert "; the scene parser sees no floor either: the photo shows sky 48 %" in r.stderr, r.stderr
    # without the network, the same photo fails on the board alone, as before
    r = _cli(str(DATA / "no-floor" / "ade20k" / "ADE_val_00000002.jpg"), "--furniture", "examples/living-room.yaml",
             "--out", str(tmp_path / "out3"), env={"ARLAYOUT_MODELS": str(tmp_path / "none")})
    assert r.returncode == 1 and "CheckerboardNotFound" in r.stderr and "scene parser" not in r.stderr, r.stderr


@needs_network
def test_auto_hands_our_own_render_to_the_built_in_model_when_the_parser_is_wrong_about_it():
    """The shipped example is one of our renders: the parser sees building and sky where the board lies."""
    from pipeline.run import RunOptions, calibrate_stage, segment_stage

    rgb = rgb_of(ROOT / "examples" / "room.jpg")
    opts = RunOptions()
    camera, board, _ = calibrate_stage(rgb, opts)
    mask, name, info = segment_stage(rgb, camera, board, opts, return_info=True)
    assert name == "onnx+grabcut" and info["model"] == "floor.onnx"
    assert info["reason"].startswith("the scene parser ") and "the built-in model" in info["reason"]
    assert "_parse" not in info and 0.4 < mask.mean() < 0.6


@needs_network
@pytest.mark.skipif(not NO_FLOOR, reason="shared data absent")
def test_outdoor_ground_is_the_container_with_ground_outdoor_and_auto_picks_it():
    from pipeline.errors import NoFloorFound
    from pipeline.floor import segment_floor

    img = rgb_of(DATA / "no-floor" / "ade20k" / "ADE_val_00000001.jpg")  # a house front with its lawn
    out = segment_floor(img, segmenter="auto", ground="outdoor")
    assert out.info["room"]["ground"] == "outdoor" and 0.08 < out.floor_fraction < 0.3
    auto = segment_floor(img, segmenter="auto", ground="auto")
    assert auto.info["room"]["ground"] == "outdoor" and auto.floor_fraction == pytest.approx(out.floor_fraction, abs=0.02)
    with pytest.raises(NoFloorFound, match="pass --ground outdoor"):
        segment_floor(img, segmenter="auto")  # indoors (the default) it has no floor
    room = rgb_of(DATA / "hypersim-bathroom" / "frame.0000.color.jpg")
    assert segment_floor(room, segmenter="auto", ground="auto").info["room"]["ground"] == "indoor"
    office = rgb_of(DATA / "no-floor" / "nyuv2" / "image.png")
    with pytest.raises(NoFloorFound, match="no ground: the photo shows wall"):
        segment_floor(office, segmenter="auto", ground="outdoor")
