"""pipeline/run.py: RunOptions' checks, the output folders, and one synthetic photo through run_photo."""

import json
from pathlib import Path

import numpy as np
import pytest

from pipeline.errors import OptionError
from pipeline.run import OUTPUT_FILES, RunOptions, RunResult, default_out_dir, run_photo, variant_dir
from pipeline.scene import read_scene

LIST = """\
items:
  - class: sofa
  - class: armchair
"""


def test_run_options_defaults_and_config():
    o = RunOptions()
    assert (o.board, o.square, o.seed, o.segmenter, o.variants, o.format, o.ground) == ("9x6", None, 0, "auto", 1, "png", "indoor")
    cfg = RunOptions(camera_file="/some/where/cam.yaml", segmenter_model="../m/card.yaml").to_config()
    assert cfg["camera_file"] == "cam.yaml" and cfg["segmenter_model"] == "card.yaml"  # names only, no paths
    assert json.loads(json.dumps(cfg)) == cfg
    assert RunOptions.from_cli(seed=None, variants=3, strict=None) == RunOptions(variants=3)


@pytest.mark.parametrize("kw, match", [
    ({"variants": 0}, r"`variants` \(--variants\) must be a whole number of at least 1, got 0"),
    ({"max_pixels": -5}, r"`max_pixels` \(--max-pixels\) must be a whole number of at least 1"),
    ({"seed": 1.5}, r"`seed` \(--seed\) must be a whole number, got 1.5"),
    ({"camera_clearance_m": -0.1}, r"`camera_clearance_m` \(--camera-clearance\) must be a distance in metres, 0 or more"),
    ({"max_distance_m": 0.0}, r"`max_distance_m` \(--max-distance\) must be a distance in metres, more than 0"),
    ({"simplify_m": float("nan")}, r"`simplify_m` \(--simplify\) must be a distance in metres"),
    ({"min_floor_fraction": 1.5}, r"`min_floor_fraction` \(--min-floor-fraction\) must be a fraction from 0 up to 1"),
    ({"format": "gif"}, r"`format` \(--format\) must be one of png, jpg, got 'gif'"),
    ({"ground": "sea"}, r"`ground` \(--ground\) must be one of indoor, outdoor, auto, got 'sea'"),
    ({"segmenter": "deeplab"}, r"`segmenter` \(--segmenter\) must be one of ade20k, auto, grabcut, onnx, got 'deeplab'"),
])
def test_run_options_refuse_bad_values_by_name(kw, match):
    with pytest.raises(OptionError, match=match):
        RunOptions(**kw)


def test_output_folders():
    assert default_out_dir("photos/IMG_0412.jpg") == Path("arlayout-out") / "IMG_0412"
    assert default_out_dir(Path("/x/room.tar.png")) == Path("arlayout-out") / "room.tar"
    assert [variant_dir(k) for k in (2, 3)] == ["variant-2", "variant-3"]


@pytest.fixture(scope="module")
def synthetic_run(tmp_path_factory):
    """A synthetic room with a known camera, furnished with two variants and jpg composites."""
    from pipeline.imageio import write_image_atomic
    from models.synthroom import random_camera, random_room_spec, render_room

    base = tmp_path_factory.mktemp("run")
    lst = base / "list.yaml"
    lst.write_text(LIST)
    rng = np.random.default_rng(42)
    spec = random_room_spec(rng, board=(9, 6, 0.04), shape="rect", size_m=(4.5, 6.5))
    shot = render_room(spec, random_camera(rng, (640, 480), room=spec, board_distance_m=(2.0, 2.6)))
    photo = write_image_atomic(base / "room.png", shot.image)
    options = RunOptions(seed=3, square="40mm", variants=2, format="jpg")
    res = run_photo(photo, lst, out_dir=base / "out", options=options)
    return res, shot, base, options


def test_run_photo_returns_the_scene_it_wrote(synthetic_run):
    res, shot, base, options = synthetic_run
    assert isinstance(res, RunResult) and res.out_dir == base / "out"
    assert res.scene == read_scene(base / "out" / "scene.json")
    for name in (*OUTPUT_FILES, "composite.jpg", "composite-1.jpg", "composite-2.jpg"):
        assert (res.out_dir / name).is_file(), name
    assert res.scene.config["seed"] == 3 and res.scene.config["furniture"] == "list.yaml"
    assert {k: res.scene.config[k] for k in options.to_config()} == options.to_config()


def test_run_photo_recovers_the_camera_and_the_board(synthetic_run):
    res, shot, _, _ = synthetic_run
    cam = res.scene.camera
    assert cam.size_wh == (640, 480) and cam.intrinsics_source in ("board", "exif")
    assert cam.height_m == pytest.approx(shot.camera.height_m, rel=0.03)
    assert abs(cam.K[0, 0] / shot.camera.K[0, 0] - 1) < 0.05
    b = res.scene.board
    assert (b.cols, b.rows, b.square_m) == (9, 6, 0.04) and b.reprojection_rms_px < 1.0
    assert res.scene.report["board_scale"]["source"] == "option"  # --square given


def test_run_photo_result_holds_images_timings_and_variants(synthetic_run):
    res, shot, base, _ = synthetic_run
    assert res.composite.shape == shot.image.shape and res.composite.dtype == np.uint8
    assert np.array_equal(res.photo_rgb, shot.image)
    assert {"read", "calibrate", "render", "variant2", "write"} <= set(res.timings_s)
    assert len(res.variant_scenes) == 1 and res.variant_scenes[0].config["seed"] == 4
    v = read_scene(base / "out" / variant_dir(2) / "scene.json")
    assert v.report["variant"] == {"index": 2, "of": 2, "seed": 4}
    s = res.summary()
    assert s["out_dir"] == str(base / "out") and s["placed"] == res.scene.report["placed"]
    assert s["focal_px"] == float(res.scene.camera.K[0, 0]) and json.loads(json.dumps(s)) == s
    line = res.summary_line()
    assert line.startswith(f"room.png: placed {s['placed']} objects") and f"-> {base / 'out'}/" in line


def test_run_photo_without_a_board_writes_nothing(tmp_path):
    from calibration.errors import CheckerboardNotFound
    from pipeline.imageio import write_image_atomic

    photo = write_image_atomic(tmp_path / "blank.png", np.full((240, 320, 3), 128, np.uint8))
    (tmp_path / "list.yaml").write_text(LIST)
    with pytest.raises(CheckerboardNotFound):
        run_photo(photo, tmp_path / "list.yaml", out_dir=tmp_path / "out")
    assert not (tmp_path / "out").exists()
