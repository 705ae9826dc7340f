"""Single-view calibration against 50 rendered rooms with random cameras (issue 3's acceptance test).

Cameras: horizontal field of view 25 to 80 degrees, height 1.0 to 1.8 m,
pitch 10 to 50 degrees down and board centre 1.5 to 5 m away, each drawn
uniformly; the camera's heading and its place in the room come from
``models.synthroom.random_camera``. The whole board with its margin must
be in view: a draw for which no printable board fits (the board is above or
below the frame) is drawn again.

Board: 9x6 inner corners (10 x 7 squares, 12 x 9 with the white margin).
The square size is the smallest of :data:`PRINTABLE_SQUARES_M` (an A4
sheet's 20 mm up to a print-shop A0 poster's 80 mm) whose board is wholly
in view with every square's shortest projected side at least
:data:`MIN_SQUARE_PX` (0.5 % of the image width): a user prints the board
they can, A4 or A3 unless the shot makes it too small to see. When no size
gives squares that big, the largest one wholly in view.

Photos are 4032x3024, a 12 MP phone's. The room (walls, door, clutter,
floor texture, lighting; pyrender) is rendered at a quarter of that and
scaled up, without the board; the board is drawn into it at full
resolution by a perspective warp at 2x supersampling with black and white
levels drawn per photo and sensor noise (``calib_synth.render_board``).
Rendering the whole room at 8 to 12 MP takes 4 to 10 s on the CPU
renderer (50 of them would be several minutes); this way one photo takes
about 1 to 2 s with its calibration. The corners, and so the calibration,
see full resolution.

Targets (issue 3): focal error median under 1 % and 95th percentile under
3 %, floor normal within 1 degree and camera height within 1 % on every
render; the height error's median and 95th percentile are also held to 1 %
and 3 %, as it follows the focal error. At most 2 of the 50 focal estimates may be refused
(``IntrinsicsUnreliable``: an honest refusal, not a wrong answer); every
board must be detected.
"""

from __future__ import annotations

import dataclasses
import math

import cv2
import numpy as np
import pytest

from calib_synth import render_board
from calibration import BoardSpec, IntrinsicsUnreliable, calibrate_single_view

N_RENDERS = 50
SIZE_WH = (4032, 3024)
ROOM_DOWNSCALE = 4
BOARD_CORNERS = (9, 6)
#: Square sizes a user prints a 9x6 board at, with the paper its 12 x 9 squares (margin included) fit on.
PRINTABLE_SQUARES_M = {0.02: "A4", 0.03: "A3", 0.04: "A2 (two A3 sheets)", 0.06: "A1 (four A3 sheets)", 0.08: "A0 poster"}
#: The board is the smallest printable one whose squares' shortest projected side is at least this (0.5 % of the width).
MIN_SQUARE_PX = 0.005 * SIZE_WH[0]
RANGES = dict(hfov_deg=(25, 80), height_m=(1.0, 1.8), pitch_down_deg=(10, 50), board_distance_m=(1.5, 5.0))


def draw_shot(seed: int):
    """A room, a camera in ``RANGES`` and the board a user prints for it (module docstring).

    Returns ``(room, camera, drawn)`` with ``drawn`` the four drawn values.
    """
    from models.synthroom import SynthError, random_camera, random_room_spec

    rng = np.random.default_rng(1000 + seed)
    while True:
        drawn = {k: float(rng.uniform(*r)) for k, r in RANGES.items()}
        room_seed, cam_seed = (int(v) for v in rng.integers(2**32, size=2))
        small_first = [(sq, MIN_SQUARE_PX) for sq in sorted(PRINTABLE_SQUARES_M)]
        large_first = [(sq, 6.0) for sq in sorted(PRINTABLE_SQUARES_M, reverse=True)]
        for sq, min_square_px in small_first + large_first:
            # rooms large enough that a camera 5 m from the board still stands inside
            room = random_room_spec(np.random.default_rng(room_seed), board=(*BOARD_CORNERS, sq), size_m=(7.0, 11.0))
            try:
                cam = random_camera(np.random.default_rng(cam_seed), SIZE_WH, room=room, max_tries=100,
                                    min_square_px=min_square_px, **{k: (v, v) for k, v in drawn.items()})
            except SynthError:  # this board is out of view, or its squares too small: try the next one
                continue
            return room, cam, drawn


def render_shot(room, cam, seed: int) -> np.ndarray:
    """Grey photo (h, w) uint8: the room at 1/ROOM_DOWNSCALE scaled up, the board drawn in at full resolution."""
    from pipeline.scene import Camera
    from models.synthroom import render_room

    q = ROOM_DOWNSCALE
    S = np.array([[1 / q, 0, 0.5 / q - 0.5], [0, 1 / q, 0.5 / q - 0.5], [0, 0, 1.0]])  # pixel centres
    small = Camera(S @ cam.K, np.zeros(5), (SIZE_WH[0] // q, SIZE_WH[1] // q), cam.cam_from_floor, "synthetic")
    photo = render_room(dataclasses.replace(room, board_visible=False), small, ssaa=1)
    bg = cv2.resize(cv2.cvtColor(photo.image, cv2.COLOR_RGB2GRAY), SIZE_WH, interpolation=cv2.INTER_LINEAR)
    rng = np.random.default_rng(seed)
    levels = (int(rng.integers(15, 70)), int(rng.integers(170, 245)))
    cols, rows, sq = room.board
    return render_board(cols, rows, sq, cam.K, cam.cam_from_floor, SIZE_WH, supersample=2, noise=2.0, seed=seed,
                        margin=levels[1], background=bg, levels=levels, fast=True)


def calibrate_renders(seeds=range(N_RENDERS)):
    """Render a room per seed and calibrate each from its board; one dict of errors per render."""
    rows = []
    for seed in seeds:
        room, cam, drawn = draw_shot(seed)
        cols, brows, sq = room.board
        centre = np.array([(cols - 1) * sq / 2, (brows - 1) * sq / 2, 0.0])
        image = render_shot(room, cam, seed)
        f_true = cam.K[0, 0]
        row = dict(
            seed=seed,
            square_m=sq,
            hfov_deg=math.degrees(2 * math.atan(SIZE_WH[0] / 2 / f_true)),
            distance_m=float(np.linalg.norm(cam.center_floor_m - centre)),
            height_m=float(cam.center_floor_m[2]),
            pitch_down_deg=drawn["pitch_down_deg"],
        )
        try:
            # the detector's time budget guards users against minutes-long searches; an accuracy test
            # must not depend on how loaded the machine is, so it gets a budget no search here reaches
            cal = calibrate_single_view(image, BoardSpec(cols, brows, sq), name=f"render{seed}",
                                        detect_time_budget_s=60.0)
        except IntrinsicsUnreliable:  # an honest refusal (board too small or too flat for a focal length)
            rows.append(dict(row, source="refused"))
            continue
        n_true, n_est = cam.cam_from_floor[:3, 2], cal.camera.cam_from_floor[:3, 2]
        R, t = cal.camera.cam_from_floor[:3, :3], cal.camera.cam_from_floor[:3, 3]
        h_true = cam.center_floor_m[2]
        rows.append(
            dict(
                row,
                focal_err=(cal.camera.K[0, 0] - f_true) / f_true,
                focal_z=abs(cal.camera.K[0, 0] - f_true) / cal.camera.focal_std_px,
                normal_err_deg=math.degrees(math.acos(float(np.clip(n_true @ n_est, -1, 1)))),
                height_err=((-R.T @ t)[2] - h_true) / h_true,
                source=cal.camera.intrinsics_source,
            )
        )
    return rows


@pytest.fixture(scope="module")
def all_renders():
    return calibrate_renders()


@pytest.fixture(scope="module")
def results(all_renders):
    """The renders that were calibrated (every board is detected; see the first test)."""
    return [r for r in all_renders if r["source"] != "refused"]


def _summary(rows):
    fe = np.abs([r["focal_err"] for r in rows])
    he = np.abs([r["height_err"] for r in rows])
    worst = max(rows, key=lambda r: abs(r["height_err"]))
    return (
        f"focal error median {100 * np.median(fe):.2f} %, p95 {100 * np.percentile(fe, 95):.2f} %, max {100 * fe.max():.2f} %; "
        f"height error median {100 * np.median(he):.2f} %, p95 {100 * np.percentile(he, 95):.2f} %, max {100 * he.max():.2f} % "
        f"(render {worst['seed']}: {worst['square_m'] * 1000:.0f} mm squares, hfov {worst['hfov_deg']:.0f} deg, "
        f"{worst['distance_m']:.1f} m); normal error max {max(r['normal_err_deg'] for r in rows):.2f} deg"
    )


def test_nearly_every_render_is_calibrated_from_the_board(all_renders, results):
    # every board is detected (a detection failure raises); at most 2 of 50 focal estimates may be refused
    assert len(all_renders) == N_RENDERS
    assert len(results) >= N_RENDERS - 2, [r["seed"] for r in all_renders if r["source"] == "refused"]
    assert all(r["source"] == "board" for r in results)


def test_renders_span_the_camera_ranges(all_renders):
    # guards against the draw quietly keeping only easy cameras or one board
    def span(key):
        v = [r[key] for r in all_renders]
        return min(v), max(v)

    assert span("hfov_deg")[0] < 30 and span("hfov_deg")[1] > 75, span("hfov_deg")
    assert span("distance_m")[0] < 2.0 and span("distance_m")[1] > 4.5, span("distance_m")
    assert span("height_m")[0] < 1.15 and span("height_m")[1] > 1.65, span("height_m")
    assert span("pitch_down_deg")[0] < 15 and span("pitch_down_deg")[1] > 45, span("pitch_down_deg")
    assert len({r["square_m"] for r in all_renders}) >= 3, sorted({r["square_m"] for r in all_renders})


def test_focal_error_median_under_1_and_p95_under_3_percent(results):
    fe = np.abs([r["focal_err"] for r in results])
    assert np.median(fe) < 0.01, _summary(results)
    assert np.percentile(fe, 95) < 0.03, _summary(results)


def test_floor_normal_within_1_degree_on_every_render(results):
    assert max(r["normal_err_deg"] for r in results) < 1.0, _summary(results)


def test_camera_height_error_follows_the_focal_error(results):
    # the height scales with the focal estimate: its median holds 1 % and its tail follows the focal tail
    he = np.abs([r["height_err"] for r in results])
    assert np.median(he) < 0.01, _summary(results)
    assert np.percentile(he, 95) < 0.03, _summary(results)


def test_camera_height_within_1_percent_on_every_render(results):
    # measured: median 0.07 %, p95 0.23 %, max 0.51 % (the board's homography fitted to its pixels); it was
    # max 4.2 % from the detected corners alone
    he = np.abs([r["height_err"] for r in results])
    assert he.max() < 0.01, _summary(results)


def test_focal_uncertainty_covers_the_error(results):
    z = np.array([r["focal_z"] for r in results])
    # the stated one-sigma focal_std_px is honest: errors beyond two of it are rare
    assert np.mean(z < 2.0) >= 0.9, sorted(z)[-5:]


def test_edge_on_far_board_at_8_megapixels_is_found_at_its_size(monkeypatch):
    # render 34's shot (an A1 board 4.7 m away, seen at 13 degrees down with a 79-degree lens) taken at 3264x2448:
    # its squares are flat diamonds whose diagonal neighbours lie 8 px apart; a sub-pixel window of 0.4 of the
    # square (7 px) held them, the corners ran together and the board was refused as WrongBoardSize
    import sys

    mod = sys.modules[__name__]
    monkeypatch.setattr(mod, "SIZE_WH", (3264, 2448))
    monkeypatch.setattr(mod, "MIN_SQUARE_PX", 0.005 * 3264)
    (row,) = calibrate_renders([34])
    assert row["source"] == "board" and row["square_m"] == 0.06
    assert abs(row["focal_err"]) < 0.03 and row["normal_err_deg"] < 1.0
