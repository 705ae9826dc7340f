"""Board detection benchmark: ``python bench/detect.py`` prints a table of timings.

Cases, all 12 MP (4032 x 3024, the size of a phone photo):

- ``birdseye``: Learning OpenCV 3's IMG_0214 (a 12x12 board on a lab floor,
  1200 x 1600) upscaled 2.52 x to 3024 x 4032;
- ``left01``: OpenCV's left01.jpg (9x6, 640 x 480) upscaled 6.3 x;
- ``synthetic``: a 9x6 board drawn with cv2 in perspective on a noisy floor.

Target: under 0.5 s per photo for :func:`calibration.detect_corners`
(downscaled search, sub-pixel refinement at full resolution, both detectors).
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from calibration import BoardSpec, detect_corners  # noqa: E402

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
TARGET_S = 0.5


def synthetic_photo(size_wh=(4032, 3024), seed=0) -> np.ndarray:
    """A 9x6 board (10 x 7 squares of 200 px, white margin) warped onto a noisy grey floor."""
    s = 200
    tex = np.full(((7 + 2) * s, (10 + 2) * s), 255, np.uint8)
    for j in range(7):
        for i in range(10):
            if (i + j) % 2 == 0:
                tex[(j + 1) * s:(j + 2) * s, (i + 1) * s:(i + 2) * s] = 0
    h, w = tex.shape
    W, H = size_wh
    src = np.float32([[0, 0], [w, 0], [w, h], [0, h]])
    dst = np.float32([[0.30 * W, 0.42 * H], [0.72 * W, 0.40 * H], [0.86 * W, 0.80 * H], [0.14 * W, 0.84 * H]])
    M = cv2.getPerspectiveTransform(src, dst)
    rng = np.random.default_rng(seed)
    floor = np.clip(rng.normal(110, 12, (H, W)), 0, 255).astype(np.uint8)
    floor = cv2.GaussianBlur(floor, (0, 0), 2.0)
    mask = cv2.warpPerspective(np.full_like(tex, 255), M, (W, H), flags=cv2.INTER_LINEAR)
    board = cv2.warpPerspective(tex, M, (W, H), flags=cv2.INTER_LINEAR)
    a = mask.astype(np.float32) / 255
    img = a * board + (1 - a) * floor
    img += rng.normal(0, 3, img.shape)
    return np.clip(img + 0.5, 0, 255).astype(np.uint8)


def cases():
    out = []
    p = DATA / "learning-opencv3" / "birdseye" / "IMG_0214.jpg"
    if p.exists():
        g = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)
        out.append(("birdseye IMG_0214 x2.52", cv2.resize(g, (3024, 4032), interpolation=cv2.INTER_CUBIC), BoardSpec(12, 12, 0.03)))
    p = DATA / "opencv-calib" / "left01.jpg"
    if p.exists():
        g = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)
        out.append(("opencv left01 x6.3", cv2.resize(g, (4032, 3024), interpolation=cv2.INTER_CUBIC), BoardSpec(9, 6, 0.025)))
    out.append(("synthetic 9x6", synthetic_photo(), BoardSpec(9, 6, 0.03)))
    return out


def main(repeats: int = 5) -> int:
    rows = []
    runs = [(name, img, spec, {}) for name, img, spec in cases()]
    # the classic detector alone, to show the share of findChessboardCornersSB
    runs += [(name + " classic", img, spec, {"detectors": ("classic",)}) for name, img, spec in cases()[-1:]]
    for name, img, spec, kw in runs:
        detect_corners(img, spec, **kw)  # warm-up
        times, cpu = [], []
        for _ in range(repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            det = detect_corners(img, spec, **kw)
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        rows.append((name, f"{img.shape[1]}x{img.shape[0]}", det.detector, det.search_scale, det.homography_residual_px,
                     statistics.median(times), min(times), statistics.median(cpu)))
    print(f"{'case':34s} {'size':>10s} {'won':>8s} {'scale':>6s} {'H res px':>9s} {'median s':>9s} {'min s':>7s} {'cpu s':>6s}"
          f"  target {TARGET_S} s wall (cpu s: all threads; wall above cpu means other processes took the cores)")
    for name, size, won, s, res, med, mn, c in rows:
        flag = "" if med < TARGET_S else "  OVER"
        print(f"{name:34s} {size:>10s} {won:>8s} {s:6.3f} {res:9.3f} {med:9.3f} {mn:7.3f} {c:6.3f}{flag}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
