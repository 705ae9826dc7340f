"""Issue 8, boards, cameras and floors: each case through the real CLI (and the floor check as a unit)."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from tests.bad_input_helpers import (
    DATA, LIVING, assert_named_failure, assert_success, board_corners_px, output_files, room_shot, run_many, write_rgb,
)

NO_FLOOR = DATA / "no-floor"
CAMERA_YAML = """%YAML:1.0
---
image_width: {w}
image_height: {h}
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ {f}, 0., {cx}, 0., {f}, {cy}, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
"""


def _camera_file(path, shot, scale_wh):
    K = shot.camera.K
    sx, sy = scale_wh
    w, h = shot.camera.size_wh
    path.write_text(CAMERA_YAML.format(w=int(w * sx), h=int(h * sy), f=K[0, 0] * sx, cx=K[0, 2] * sx, cy=K[1, 2] * sy))
    return path


def _fronto_parallel_photo():
    """The camera 1 m above the board, looking down 84 degrees: the board faces it within 6 degrees."""
    from models.synthroom import random_camera, random_room_spec, render_room

    rng = np.random.default_rng(21)
    spec = random_room_spec(rng, board=(9, 6, 0.04), shape="rect", size_m=(4.5, 6.5))
    cam = random_camera(rng, (640, 480), room=None, board=(9, 6, 0.04), hfov_deg=(70, 70), pitch_down_deg=(84, 84),
                        height_m=(1.0, 1.0), board_distance_m=(1.03, 1.03), min_square_px=0)
    return render_room(spec, cam).image


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Every board and camera case, run in parallel; name -> (Cli, out folder)."""
    d = tmp_path_factory.mktemp("boards")
    shot = room_shot()
    rgb = shot.image
    uv = board_corners_px(shot)
    room = write_rgb(d / "room.png", rgb)
    # two boards: the board with its white margin copied 250 px to the left, on the same floor
    x0, y0 = np.floor(uv.min(0)).astype(int) - 22
    x1, y1 = np.ceil(uv.max(0)).astype(int) + 22
    two = rgb.copy()
    two[y0:y1, x0 - 250:x1 - 250] = rgb[y0:y1, x0:x1]
    write_rgb(d / "two.png", two)
    write_rgb(d / "tiny.png", cv2.resize(rgb, (160, 120), interpolation=cv2.INTER_AREA))
    write_rgb(d / "cutoff.png", np.ascontiguousarray(rgb[:, : int(uv[:, 0].max()) - 4]))  # last corner column out
    write_rgb(d / "fronto.png", _fronto_parallel_photo())
    write_rgb(d / "square.png", room_shot(board=(7, 7, 0.04)).image)
    cams = {
        "scaled": _camera_file(d / "camera-1280x960.yaml", shot, (2, 2)),
        "aspect": _camera_file(d / "camera-1280x1280.yaml", shot, (2, 8 / 3)),
    }
    (d / "broken.yaml").write_text("camera_matrix: [1, 2\n  ::: nope\n")
    cases = {
        "two": [d / "two.png"], "tiny": [d / "tiny.png"], "cutoff": [d / "cutoff.png"], "fronto": [d / "fronto.png"],
        "wrong_board": [room, "--board", "8x6"], "aspect": [room, "--camera", cams["aspect"]],
        "broken_camera": [room, "--camera", d / "broken.yaml"], "missing_camera": [room, "--camera", d / "nope.yaml"],
        "square": [d / "square.png", "--board", "7x7", "--square", "40mm"], "scaled": [room, "--camera", cams["scaled"]],
    }
    for p in sorted(NO_FLOOR.glob("*/*.jpg")) + sorted(NO_FLOOR.glob("nyuv2/image.png")):
        cases[f"noboard-{p.parent.name}-{p.stem}"] = [p]
    args = [[*a, "--furniture", LIVING, "--out", d / "out" / k] for k, a in cases.items()]
    # the same bad photos beside a good one, as a batch
    folder = d / "folder"
    folder.mkdir()
    for name in ("room.png", "tiny.png", "cutoff.png", "fronto.png"):
        (folder / name).write_bytes((d / name).read_bytes())
    cases["batch"] = ["batch", folder]
    args.append(["batch", folder, "--furniture", LIVING, "--out", d / "out" / "batch", "--workers", "1"])
    return {k: (r, d / "out" / k) for k, r in zip(cases, run_many(args))}


def test_batch_goes_on_past_bad_boards_and_names_them(runs):
    import csv
    import io

    res, out = runs["batch"]
    assert res.rc == 1 and "Traceback" not in res.stderr, res.stderr[-3000:]
    assert "1 ok, 3 failed:" in res.stdout
    rows = {r["photo"]: r for r in csv.DictReader(io.StringIO((out / "summary.csv").read_text()))}
    assert rows["room.png"]["status"] == "ok"
    for name, cls in (("tiny.png", "CheckerboardNotFound"), ("cutoff.png", "BoardCutOff"), ("fronto.png", "IntrinsicsUnreliable")):
        assert rows[name]["status"] == "failed" and rows[name]["error"] == cls, rows[name]
        assert rows[name]["message"]
        assert [f for f in output_files(out / name[:-4]) if not f.startswith(".thumbs")] == [], name


def test_photo_without_a_board_is_refused(runs):
    found = [k for k in runs if k.startswith("noboard-")]
    if not found:
        pytest.skip(f"{NO_FLOOR} is absent (the real no-floor photos)")
    assert len(found) == 4
    for k in found:
        res, out = runs[k]
        # ADE_val_00000003 holds a 3x3 checker-like patch at the edge: BoardCutOff (a CheckerboardNotFound) says so
        assert_named_failure(res, ("CheckerboardNotFound", "BoardCutOff"),
                             r"found \d+ of 9x6 inner corners in .*(is the whole board in view|re-frame so the whole board)", out)


def test_two_boards_are_refused(runs):
    res, out = runs["two"]
    assert_named_failure(res, "MultipleBoards", r"found two 9x6 boards in two.png, centred near .*leave one board in view", out)


def test_board_too_small_and_board_cut_off_are_refused(runs):
    res, out = runs["tiny"]
    assert_named_failure(res, "CheckerboardNotFound", r"found 0 of 9x6 inner corners in tiny.png.*is the whole board in view", out)
    res, out = runs["cutoff"]
    assert_named_failure(res, "BoardCutOff", r"found \d+ of 9x6 inner corners in cutoff.png \(a \d+x\d+ part of the board\) "
                         r"running off the image edge: re-frame so the whole board", out)


def test_wrong_board_size_suggests_the_right_one(runs):
    res, out = runs["wrong_board"]
    assert_named_failure(res, "WrongBoardSize", r"no 8x6 board in room.png, but a 9x6 board was found: pass --board 9x6", out)


def test_fronto_parallel_board_without_camera_file_is_refused(runs):
    res, out = runs["fronto"]
    assert_named_failure(res, "IntrinsicsUnreliable",
                         r"tilted only \d+\.\d degrees from facing the camera .*calibrate the camera with `arlayout calibrate` and pass --camera", out)


def test_bad_camera_files_are_refused(runs):
    res, out = runs["aspect"]
    assert_named_failure(res, "CameraFileError", r"is for 1280x1280 images but the photo is 640x480 \(another aspect ratio\)", out)
    res, out = runs["broken_camera"]
    assert_named_failure(res, "CameraFileError", r"broken.yaml is not OpenCV FileStorage YAML or XML .*must hold camera_matrix", out)
    res, out = runs["missing_camera"]
    assert_named_failure(res, "CameraFileError", r"nope.yaml does not exist", out)


def test_camera_file_of_another_resolution_with_the_same_aspect_is_scaled(runs):
    res, out = runs["scaled"]
    assert_success(res, out)
    assert "scaled K by 0.5 from 1280x960 to 640x480" in res.stderr
    scene = json.loads((out / "scene.json").read_text())
    assert scene["camera"]["intrinsics_source"] == "camera_file"
    K = np.asarray(scene["camera"]["K"], dtype=float).reshape(3, 3)
    assert abs(K[0, 0] / room_shot().camera.K[0, 0] - 1) < 1e-6


def test_square_board_is_warned_about_and_handled(runs):
    res, out = runs["square"]
    assert_success(res, out)
    assert "inner-corner counts are equal" in res.stderr and "e.g. 9x6" in res.stderr
    scene = json.loads((out / "scene.json").read_text())
    assert any("inner-corner counts are equal" in w for w in scene["report"]["warnings"])
    assert scene["report"]["placed"] >= 6


# --- no floor ------------------------------------------------------------------------


def test_floor_stage_refuses_a_mask_with_almost_no_floor():
    """The check behind NoFloorFound, on the stage itself (the CLI cases above stop at the missing board)."""
    from pipeline.errors import NoFloorFound
    from pipeline.run import RunOptions, floor_stage
    from pipeline.scene import Board

    shot = room_shot()
    mask = np.zeros(shot.floor_mask.shape, bool)
    mask[400:410, 300:320] = True  # 0.07 % of the image
    board = Board(9, 6, 0.04, board_corners_px(shot), 0.1, "synthetic")
    with pytest.raises(NoFloorFound, match=r"only 0\.1 % of the photo looks like floor; take the photo so that the floor"):
        floor_stage(mask, shot.camera, board, "grabcut", RunOptions())
    floor = floor_stage(shot.floor_mask, shot.camera, board, "grabcut", RunOptions())
    assert floor.polygon.area > 4.0
