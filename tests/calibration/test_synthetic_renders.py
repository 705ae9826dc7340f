"""Single-view calibration against 50 rendered rooms with random cameras (issue 3's acceptance test).

Cameras: horizontal field of view 25 to 80 degrees, height 1.0 to 1.8 m,
pitch 10 to 50 degrees down, board centre 1.5 to 5 m away, the whole board
with its margin in view (``pipeline.synthroom.random_camera`` redraws poses
that miss it, or whose squares come out under 6 px). The board is 9x6 at
0.08 m, what a user would print for a room photographed from up to 5 m (a
0.04 m board at 5 m is a few pixels a square). Rendered at 1024x768 without
extra supersampling (the renderer's 4x MSAA only) to keep the test short
(about 30 s of CPU: half rendering, half calibration).

Targets: focal error median under 1 % and 95th percentile under 3 %, floor
normal within 1 degree on every render. The camera height scales with the
focal estimate, so its error follows the focal error's distribution: the
1 % target is held by the median, and its 95th percentile by 3 %. Every
board must be detected; at most 2 of the 50 focal estimates may be refused
(``IntrinsicsUnreliable``: an honest refusal, not a wrong answer).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from calibration import BoardSpec, IntrinsicsUnreliable, calibrate_single_view

N_RENDERS = 50
SIZE_WH = (1024, 768)
BOARD = (9, 6, 0.08)
RANGES = dict(hfov_deg=(25, 80), height_m=(1.0, 1.8), pitch_down_deg=(10, 50), board_distance_m=(1.5, 5.0))


def calibrate_renders(n=N_RENDERS):
    """Render ``n`` rooms and calibrate each from its board; one dict of errors per render."""
    from pipeline.synthroom import random_camera, random_room_spec, render_room

    spec = BoardSpec(*BOARD)
    centre = np.array([(BOARD[0] - 1) * BOARD[2] / 2, (BOARD[1] - 1) * BOARD[2] / 2, 0.0])
    rows = []
    for seed in range(n):
        rng = np.random.default_rng(1000 + seed)
        # rooms large enough that a camera 5 m from the board still stands inside
        room = random_room_spec(rng, board=BOARD, size_m=(7.0, 11.0))
        cam = random_camera(rng, SIZE_WH, room=room, **RANGES)
        photo = render_room(room, cam, ssaa=1)
        f_true = cam.K[0, 0]
        hfov_deg = math.degrees(2 * math.atan(SIZE_WH[0] / 2 / f_true))
        distance_m = float(np.linalg.norm(cam.center_floor_m - centre))
        try:
            cal = calibrate_single_view(photo.image, spec, name=f"render{seed}")
        except IntrinsicsUnreliable:  # an honest refusal (board too small or too flat for a focal length)
            rows.append(dict(seed=seed, hfov_deg=hfov_deg, distance_m=distance_m, source="refused"))
            continue
        n_true, n_est = cam.cam_from_floor[:3, 2], cal.cam_from_floor[:3, 2]
        R, t = cal.cam_from_floor[:3, :3], cal.cam_from_floor[:3, 3]
        h_true = cam.center_floor_m[2]
        rows.append(
            dict(
                seed=seed,
                hfov_deg=hfov_deg,
                distance_m=distance_m,
                focal_err=(cal.K[0, 0] - f_true) / f_true,
                focal_z=abs(cal.K[0, 0] - f_true) / cal.focal_std_px,
                normal_err_deg=math.degrees(math.acos(float(np.clip(n_true @ n_est, -1, 1)))),
                height_err=((-R.T @ t)[2] - h_true) / h_true,
                source=cal.intrinsics_source,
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
    return (
        f"focal error median {100 * np.median(fe):.2f} %, p95 {100 * np.percentile(fe, 95):.2f} %, max {100 * fe.max():.2f} %; "
        f"height error median {100 * np.median(he):.2f} %, p95 {100 * np.percentile(he, 95):.2f} %; "
        f"normal error max {max(r['normal_err_deg'] for r in rows):.2f} deg"
    )


def test_nearly_every_render_is_calibrated_from_the_board(all_renders, results):
    # every board is detected (a detection failure raises); at most 2 of 50 focal estimates may be refused
    assert len(all_renders) == N_RENDERS
    assert len(results) >= N_RENDERS - 2, [r["seed"] for r in all_renders if r["source"] == "refused"]
    assert all(r["source"] == "board" for r in results)


def test_renders_span_the_camera_ranges(all_renders):
    # guards against random_camera quietly drawing only easy cameras
    hfov = [r["hfov_deg"] for r in all_renders]
    dist = [r["distance_m"] for r in all_renders]
    assert min(hfov) < 40 and max(hfov) > 70, (min(hfov), max(hfov))
    assert min(dist) < 2.5 and max(dist) > 4.5, (min(dist), max(dist))


def test_focal_error_median_under_1_and_p95_under_3_percent(results):
    fe = np.abs([r["focal_err"] for r in results])
    assert np.median(fe) < 0.01, _summary(results)
    assert np.percentile(fe, 95) < 0.03, _summary(results)


def test_floor_normal_within_1_degree_on_every_render(results):
    assert max(r["normal_err_deg"] for r in results) < 1.0, _summary(results)


def test_camera_height_error(results):
    # the height scales with the focal estimate, so its tail follows the focal tail;
    # the median holds to 1 %
    he = np.abs([r["height_err"] for r in results])
    assert np.median(he) < 0.01, _summary(results)
    assert np.percentile(he, 95) < 0.03, _summary(results)


def test_focal_uncertainty_covers_the_error(results):
    z = np.array([r["focal_z"] for r in results])
    # the stated one-sigma focal_std_px is honest: errors beyond two of it are rare
    assert np.mean(z < 2.0) >= 0.9, sorted(z)[-5:]
