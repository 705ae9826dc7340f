"""The whole pipeline on photos with known ground truth, and through the real CLI."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pipeline.run import OUTPUT_FILES, RunOptions, run_photo

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
EXAMPLES = ROOT / "examples"


@pytest.fixture(scope="module")
def synthetic_photo(tmp_path_factory):
    from pipeline.imageio import write_image_atomic
    from models.synthroom import random_camera, random_room_spec, render_room

    # a wide view across a 4.5 x 6.5 m room, as a stager would take it
    rng = np.random.default_rng(21)
    spec = random_room_spec(rng, board=(9, 6, 0.04), shape="rect", size_m=(4.5, 6.5))
    cam = random_camera(rng, (1280, 960), room=spec, hfov_deg=(70, 70), pitch_down_deg=(25, 25), height_m=(1.6, 1.6), board_distance_m=(2.4, 2.4))
    shot = render_room(spec, cam)
    d = tmp_path_factory.mktemp("synthetic")
    path = write_image_atomic(d / "room.png", shot.image)
    return path, shot


@pytest.fixture(scope="module")
def synthetic_run(synthetic_photo, tmp_path_factory):
    path, shot = synthetic_photo
    out = tmp_path_factory.mktemp("out")
    res = run_photo(path, EXAMPLES / "living-room.yaml", out_dir=out, options=RunOptions(board="9x6", square="0.04", seed=1))
    return res, shot, out


def test_recovers_the_camera(synthetic_run):
    res, shot, _ = synthetic_run
    cam, gt = res.scene.camera, shot.camera
    assert cam.intrinsics_source == "board"
    assert abs(cam.K[0, 0] / gt.K[0, 0] - 1) < 0.02
    n, n_gt = cam.R[:, 2], gt.R[:, 2]  # floor normal in camera coordinates
    angle = math.degrees(math.acos(np.clip(n @ n_gt, -1, 1)))
    assert angle < 1.0
    assert abs(cam.height_m / gt.height_m - 1) < 0.02


def test_floor_mask_matches_ground_truth(synthetic_run):
    import cv2

    res, shot, out = synthetic_run
    mask = cv2.imread(str(out / "mask.png"), cv2.IMREAD_GRAYSCALE) > 127
    gt = shot.floor_mask
    iou = (mask & gt).sum() / (mask | gt).sum()
    assert iou >= 0.9


def test_layout_is_clean(synthetic_run):
    res, _, out = synthetic_run
    report = json.loads((out / "scene.json").read_text())["report"]
    assert report["collisions"] == 0
    assert report["out_of_floor"] == 0
    assert report["placed"] >= 6


def test_outputs_are_complete(synthetic_run, synthetic_photo):
    import cv2

    res, shot, out = synthetic_run
    for name in OUTPUT_FILES:
        assert (out / name).is_file(), name
    comp = cv2.imread(str(out / "composite.png"))
    assert comp.shape[:2] == shot.image.shape[:2]
    # furniture changed the picture
    photo = cv2.imread(str(synthetic_photo[0]))
    assert (np.abs(comp.astype(int) - photo.astype(int)).max(axis=2) > 30).mean() > 0.01
    d = json.loads((out / "scene.json").read_text())
    for key in ("K", "dist_coeffs", "size_wh", "cam_from_floor", "intrinsics_source"):
        assert key in d["camera"]
    assert "timings" not in json.dumps(d["report"])


def test_same_seed_gives_identical_scene_json(synthetic_photo, synthetic_run, tmp_path):
    path, _ = synthetic_photo
    _, _, out = synthetic_run
    run_photo(path, EXAMPLES / "living-room.yaml", out_dir=tmp_path, options=RunOptions(board="9x6", square="0.04", seed=1))
    assert (tmp_path / "scene.json").read_bytes() == (out / "scene.json").read_bytes()


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, str(ROOT / "cli.py"), *map(str, args)], capture_output=True, text=True, cwd=cwd)


@pytest.mark.skipif(not (DATA / "learning-opencv3").is_dir(), reason="../shared/data is absent")
def test_real_photo_through_the_cli(tmp_path):
    photo = DATA / "learning-opencv3" / "birdseye" / "IMG_0214.jpg"
    r = _cli(photo, "--furniture", EXAMPLES / "living-room.yaml", "--board", "12x12", "--square", "0.02", "--out", tmp_path / "o", "--json")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["collisions"] == 0 and summary["out_of_floor"] == 0
    for name in OUTPUT_FILES:
        assert (tmp_path / "o" / name).is_file(), name


def test_cli_reports_a_missing_photo(tmp_path):
    r = _cli(tmp_path / "nope.jpg", "--furniture", EXAMPLES / "living-room.yaml", "--out", tmp_path / "o")
    assert r.returncode == 1
    assert "ImageReadError" in r.stderr and "no such file" in r.stderr
    assert not (tmp_path / "o").exists()


def test_cli_bad_usage_exits_2(tmp_path):
    r = _cli("photo.jpg")
    assert r.returncode == 2
    assert "--furniture" in r.stderr


def test_cli_no_board_is_a_named_error(tmp_path):
    import cv2

    img = np.full((480, 640, 3), 128, np.uint8)
    cv2.imwrite(str(tmp_path / "grey.png"), img)
    r = _cli(tmp_path / "grey.png", "--furniture", EXAMPLES / "living-room.yaml", "--out", tmp_path / "o")
    assert r.returncode == 1
    assert "CheckerboardNotFound" in r.stderr
    assert not (tmp_path / "o").exists()


def test_version_is_instant():
    r = _cli("--version")
    assert r.returncode == 0 and r.stdout.startswith("arlayout ")


@pytest.fixture(scope="module")
def shipped_run():
    """The README's first command, in process: examples/room.jpg with living-room.yaml, default options."""
    return run_photo(EXAMPLES / "room.jpg", EXAMPLES / "living-room.yaml", options=RunOptions(), write=False)


def test_the_shipped_example_places_its_whole_list(shipped_run):
    """Every piece on the floor, for the default seed and for seeds where 4 restarts of the floor solver
    (synth's default) left one out."""
    import dataclasses

    from pipeline.furniture import load_furniture_list
    from pipeline.run import layout_stage

    res = shipped_run
    furniture = load_furniture_list(EXAMPLES / "living-room.yaml")
    assert res.scene.report["unplaced"] == [] and res.scene.report["collisions"] == 0
    assert len(res.scene.placements) == len(furniture.items)
    for seed in (3, 5, 7):
        placements, report = layout_stage(furniture, res.scene.floor, res.scene.camera,
                                          dataclasses.replace(RunOptions(), seed=seed))
        assert report["unplaced"] == [], (seed, report["unplaced_reasons"])
        assert len(placements) == len(furniture.items) and report["collisions"] == 0


_DINING: dict = {}


def _dining_layout(shipped_run, seed=0):
    """dining-room.yaml laid out on the shipped photo's floor with ``seed`` (each seed solved once)."""
    import dataclasses

    from pipeline.furniture import load_furniture_list
    from pipeline.run import layout_stage

    if seed not in _DINING:
        furniture = load_furniture_list(EXAMPLES / "dining-room.yaml")
        placements, report = layout_stage(furniture, shipped_run.scene.floor, shipped_run.scene.camera,
                                          dataclasses.replace(RunOptions(), seed=seed))
        _DINING[seed] = ({p.id: p for p in placements}, report)
    return _DINING[seed]


def test_the_dining_example_lays_its_rug_along_the_walls(shipped_run):
    """dining-room.yaml's 2.4 x 1.7 m rug fits the shipped photo's floor only turned along its walls (about
    45 degrees from the board's axes, the floor frame's)."""
    by_id, report = _dining_layout(shipped_run)
    assert "rug" in by_id, report["unplaced_reasons"]
    assert report["unplaced"] == [] and report["collisions"] == 0
    assert shipped_run.scene.floor.polygon.buffer(1e-6).contains(by_id["rug"].footprint_m())


@pytest.mark.parametrize("seed", [0, 2, 4])
def test_the_dining_example_seats_its_chairs_at_the_table(shipped_run, seed):
    """The six chairs end at the table (the list asks for 0.15 m): a dining chair's clearance is behind it,
    and the table keeps none of its own (its chairs stand where it would be; with 0.9 m in front of the table
    seeds 2 and 4 left a chair out)."""
    by_id, report = _dining_layout(shipped_run, seed)
    assert report["unplaced"] == [] and report["collisions"] == 0, report["unplaced_reasons"]
    table = by_id["table"].footprint_m()
    gaps = sorted(table.distance(by_id[f"chair-{k}"].footprint_m()) for k in range(1, 7))
    assert gaps[4] < 0.3, gaps  # five of six within 0.3 m


def test_the_shipped_example_says_which_constraints_it_does_not_meet(shipped_run):
    """The summary line counts the list's unmet constraints and a warning names each where it was written."""
    report = shipped_run.scene.report
    entries = report["constraints"]
    assert len(entries) == 8 and all(e["label"].startswith("living-room.yaml, line ") for e in entries)
    unmet = [e for e in entries if e["met"] is False]
    line = shipped_run.summary_line()
    warned = [w for w in shipped_run.warnings if "constraints of the list not met" in w]
    if unmet:
        assert f", {len(unmet)} constraint{'s' if len(unmet) > 1 else ''} not met" in line
        assert len(warned) == 1 and all(e["label"] in warned[0] for e in unmet)
        assert warned[0] in report["warnings"]
    else:
        assert "not met" not in line and warned == []
