"""The board's homography fitted to its pixels (calibration.photometric) and the focal length it gives."""

import numpy as np
import pytest

from calib_synth import look_at, project, render_board
from calibration import BoardSpec, calibrate_single_view, detect_corners
from calibration.intrinsics import focal_from_board, focal_from_board_fit
from calibration.photometric import fit_board_homography
from calibration.single_view import FIT_MAX_DISAGREEMENT_SIGMAS, _fit_disagreement

SIZE = (1600, 1200)
F_PX = 1400.0


def _shot(levels=(30, 225), center=(0.4, -1.6, 0.9), seed=3, noise=2.0):
    w, h = SIZE
    K = np.array([[F_PX, 0, (w - 1) / 2], [0, F_PX, (h - 1) / 2], [0, 0, 1.0]])
    spec = BoardSpec(9, 6, 0.03)
    tgt = np.array([0.12, 0.075, 0.0])
    T = look_at(tgt + np.array(center), tgt)
    img = render_board(9, 6, 0.03, K, T, SIZE, noise=noise, seed=seed, levels=levels)
    true = project(K, T, spec.object_points().reshape(-1, 3))
    return img, spec, true


def _rms(d):
    return float(np.sqrt(np.mean(np.sum(d * d, axis=1))))


def test_fit_lies_several_times_closer_to_the_true_corners_than_the_detected_ones():
    img, spec, true = _shot()
    det = detect_corners(img, spec)
    fit = fit_board_homography(img, det.corners_px, spec)
    assert fit is not None and fit.correlation > 0.9
    before, after = _rms(det.corners_px - true), _rms(fit.corners_px - true)
    assert after < before / 3, (before, after)
    assert fit.corner_rms_px == pytest.approx(_rms(fit.corners_px - det.corners_px))
    assert fit.homography_rms_px <= fit.corner_rms_px + 1e-9  # the corners' own least squares fit them best


def test_either_colouring_of_the_squares_is_fitted():
    # dark squares light and light squares dark: corner 0's square is white instead of black
    img, spec, true = _shot(levels=(225, 30))
    start = true + np.random.default_rng(0).normal(0, 0.1, true.shape)
    fit = fit_board_homography(img, start, spec)
    assert fit is not None and _rms(fit.corners_px - true) < 0.03


def test_a_sub_board_is_fitted_on_its_own_corners():
    img, spec, true = _shot()
    start = true + 0.15
    fit = fit_board_homography(img, start, spec, cols=(4, 9), rows=(0, 4))
    sub = true.reshape(6, 9, 2)[0:4, 4:9].reshape(-1, 2)
    assert fit.corners_px.shape == (20, 2)
    assert _rms(fit.corners_px - sub) < 0.03


def test_nothing_to_fit_returns_none():
    img, spec, true = _shot()
    flat = np.full_like(img, 128)
    assert fit_board_homography(flat, true, spec) is None
    noise = np.random.default_rng(1).integers(0, 255, img.shape, dtype=np.uint8)
    assert fit_board_homography(noise, true, spec) is None


def test_a_start_far_from_the_grid_is_refused():
    # started half a square off, the alignment snaps to the real grid, which the start's corners do not fit
    img, spec, true = _shot()
    step = (true[1] - true[0]) * 0.5
    assert fit_board_homography(img, true + step, spec) is None


def test_bad_arguments_are_named():
    img, spec, true = _shot()
    with pytest.raises(ValueError, match="`cols`.*at least 2 x 2"):
        fit_board_homography(img, true, spec, cols=(3, 4))
    with pytest.raises(ValueError, match="`cols`.*at least 2 x 2"):
        fit_board_homography(img, true, spec, rows=(0, 7))
    with pytest.raises(ValueError, match="`gray` must have shape"):
        fit_board_homography(np.dstack([img] * 3), true, spec)


def test_focal_from_the_pixels_beats_the_corners_and_states_its_uncertainty():
    # a board seen steeply from 1.6 m (squares 25 to 45 px); measured median errors 0.23 % from the corners,
    # 0.07 % from the pixels
    errs = []
    for seed in range(6):
        img, spec, true = _shot(seed=seed, noise=4.0, center=(0.8, -1.4, 0.6))
        det = detect_corners(img, spec)
        f0, _ = focal_from_board(det.corners_px, spec, SIZE)
        f1, s1, corners = focal_from_board_fit(img, det.corners_px, spec, SIZE)
        errs.append((abs(f0 / F_PX - 1), abs(f1 / F_PX - 1)))
        assert corners.shape == (54, 2)
        assert 0 < s1 < 0.01 * F_PX
    corners_err, fit_err = np.median(errs, axis=0)
    assert fit_err < corners_err / 2, errs


def test_single_view_uses_the_fit_and_reports_rms_against_the_detected_corners():
    img, spec, true = _shot()
    cal = calibrate_single_view(img, spec)
    assert cal.camera.intrinsics_source == "board"
    assert abs(cal.camera.K[0, 0] / F_PX - 1) < 0.005
    assert any("fitted to the photo's pixels" in w for w in cal.warnings)
    det = detect_corners(img, spec)
    np.testing.assert_array_equal(cal.corners_px, det.corners_px)
    assert 0.01 < cal.reprojection_rms_px < 0.3  # the detected corners' scatter, not the fitted grid's ~0


def test_a_fit_far_from_the_corners_estimate_is_distrusted():
    assert _fit_disagreement(1000.0, 10.0, 1000.0 + FIT_MAX_DISAGREEMENT_SIGMAS * 10.0 - 1) is None
    msg = _fit_disagreement(1000.0, 10.0, 1000.0 + FIT_MAX_DISAGREEMENT_SIGMAS * 10.0 + 1)
    assert "the board's pixels give f = 1031 px, the corners 1000 +- 10 px" in msg and "kept the corners'" in msg
