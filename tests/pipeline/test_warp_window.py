"""The lens warp's output window (``pipeline.render.lens._warp_window``) against a scan of every pixel."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.render.lens import _distortion_maps, _warp_window
from pipeline.scene import Camera


def _brute(map_x, map_y, x0c, y0c, cw, ch):
    hit = (map_x > x0c - 2) & (map_x < x0c + cw + 1) & (map_y > y0c - 2) & (map_y < y0c + ch + 1)
    rows, cols = np.flatnonzero(hit.any(1)), np.flatnonzero(hit.any(0))
    if not len(rows):
        return None
    return slice(int(rows[0]), int(rows[-1]) + 1), slice(int(cols[0]), int(cols[-1]) + 1)


def _identity(w, h):
    u, v = np.meshgrid(np.arange(w, dtype=np.float32), np.arange(h, dtype=np.float32))
    return u, v


@pytest.mark.parametrize("dist", [(-0.35, 0.12, 0.0, 0.0, 0.0), (0.25, -0.05, 0.001, -0.002, 0.0)])
def test_window_of_a_real_lens_map_equals_the_scan_of_every_pixel(dist):
    w, h = 640, 480
    K = np.array([[520.0, 0, 321.0], [0, 520.0, 238.0], [0, 0, 1]])
    T = np.eye(4)
    T[2, 3] = 2.0
    map_x, map_y, (left, top, cw_all, ch_all) = _distortion_maps(Camera(K, np.array(dist), (w, h), T, "test"))
    rng = np.random.default_rng(0)
    for _ in range(40):
        cw, ch = int(rng.integers(4, cw_all // 2)), int(rng.integers(4, ch_all // 2))
        x0c, y0c = int(rng.integers(0, cw_all - cw)), int(rng.integers(0, ch_all - ch))
        assert _warp_window((map_x, map_y), x0c, y0c, cw, ch, (w, h)) == _brute(map_x, map_y, x0c, y0c, cw, ch)


def test_a_crop_read_only_between_the_coarse_samples_falls_back_to_the_whole_frame():
    # one output pixel off the every-8th-pixel grid reads the crop: the coarse look sees nothing there,
    # and the whole-frame scan finds it
    w, h = 200, 160
    map_x, map_y = _identity(w, h)
    map_x += 1000.0  # nothing reads the canvas near the crop ...
    map_x[83, 37], map_y[83, 37] = 510.0, 20.0  # ... but this pixel
    assert _warp_window((map_x, map_y), 500, 10, 20, 20, (w, h)) == (slice(83, 84), slice(37, 38))
    map_x[83, 37] = 1000.0
    assert _warp_window((map_x, map_y), 500, 10, 20, 20, (w, h)) is None


def test_a_window_reaching_the_band_edge_is_widened_to_the_whole_frame():
    # a fold: the crop is read near the top left (found by the coarse look) and along a thin line far below
    # it that the coarse look misses but that joins the band: the window must hold both
    w, h = 240, 200
    map_x, map_y = _identity(w, h)
    map_x[:, :] += 500.0
    map_x[0:20, 0:20], map_y[0:20, 0:20] = _identity(20, 20)
    map_x[20:150, 13], map_y[20:150, 13] = 5.0, 5.0  # column 13: off the coarse grid (0, 8, 16, ...)
    got = _warp_window((map_x, map_y), 0, 0, 16, 16, (w, h))
    assert got == _brute(map_x, map_y, 0, 0, 16, 16) == (slice(0, 150), slice(0, 17))
