"""Single-view focal length on real photos: ``python bench/single_view.py [-v]`` prints a table.

Each photo is calibrated alone from its board (:func:`calibration.calibrate_single_view`,
no camera file, no EXIF), with the radial-distortion fit (``radial="auto"``) and
without it (``radial="never"``), and its focal length compared with the truth of
its set:

- ``phone-20``: the 20 landscape views (1600 x 1200) of Learning OpenCV 3's
  ``calibration/``, 12x12 board; truth: their multi-view calibration together
  (:func:`calibration.calibrate_views`, ``fx = fy``), computed once per run;
- ``opencv-left``: OpenCV's ``left01-14`` (640 x 480, 9x6, a lens with strong
  barrel distortion); truth: OpenCV's reference fx 535.916 px;
- ``birdseye``: IMG_0214 and IMG_0217 (portrait 1200 x 1600, a 12x12 board
  on a floor); truth: the book's ``intrinsics.xml`` rotated to portrait (fx 1752.3 px).

Per set and mode: photos, refused (``IntrinsicsUnreliable``), how many
adopted k1, median and worst |error|, how many within 1 %, how many are
``silent`` (off by more than 1 % and by more than twice their own stated
uncertainty ``focal_std_px``), and how many are ``unflagged``: off by more
than 1 % while the run's warning does not call the estimate vague (stated
uncertainty above :data:`calibration.single_view.VAGUE_FOCAL_REL_STD`).
The target is 0 unflagged. ``-v`` adds one line per photo.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import cv2  # noqa: E402

from calibration import BoardSpec, IntrinsicsUnreliable, calibrate_single_view  # noqa: E402
from calibration.intrinsics import adapt_intrinsics, load_camera_file  # noqa: E402
from calibration.multiview import calibrate_views  # noqa: E402
from calibration.single_view import VAGUE_FOCAL_REL_STD  # noqa: E402

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
OPENCV_LEFT_FX = 535.916
MODES = ("auto", "never")


def photo_sets() -> list[tuple[str, BoardSpec, float, list[Path]]]:
    """``(name, board, truth_fx_px, photos)`` for each set whose data is present."""
    out = []
    cal = DATA / "learning-opencv3" / "calibration"
    if cal.is_dir():
        paths = [p for p in sorted(cal.glob("IMG_*.jpg")) if cv2.imread(str(p), cv2.IMREAD_GRAYSCALE).shape == (1200, 1600)]
        spec = BoardSpec(12, 12, 0.02)
        truth = calibrate_views([str(p) for p in paths], spec, fix_aspect_ratio=True)
        out.append(("phone-20", spec, float(truth.K[0, 0]), paths))
    left = DATA / "opencv-calib"
    if left.is_dir():
        out.append(("opencv-left", BoardSpec(9, 6, 0.025), OPENCV_LEFT_FX, sorted(left.glob("left[0-9]*.jpg"))))
    bird = DATA / "learning-opencv3" / "birdseye"
    if bird.is_dir():
        fx = float(adapt_intrinsics(load_camera_file(bird / "intrinsics.xml"), (1200, 1600))[0].K[0, 0])
        out.append(("birdseye", BoardSpec(12, 12, 0.02), fx, [bird / "IMG_0214.jpg", bird / "IMG_0217.jpg"]))
    return out


def measure(path: Path, spec: BoardSpec, truth_px: float, radial: str) -> dict:
    """One photo, one mode: focal error (relative), its stated uncertainty, whether k1 was adopted."""
    gray = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    try:
        cal = calibrate_single_view(gray, spec, name=path.name, radial=radial)
    except IntrinsicsUnreliable as e:
        return {"name": path.name, "refused": str(e)}
    f = float(cal.camera.K[0, 0])
    return {"name": path.name, "refused": None, "err": f / truth_px - 1, "std": cal.camera.focal_std_px / truth_px,
            "k1": bool(cal.camera.dist_coeffs[0] != 0)}


def summary(rows: list[dict]) -> dict:
    ok = [r for r in rows if r["refused"] is None]
    errs = [abs(r["err"]) for r in ok]
    return {
        "n": len(rows),
        "refused": len(rows) - len(ok),
        "k1": sum(r["k1"] for r in ok),
        "median": statistics.median(errs) if errs else float("nan"),
        "worst": max(errs) if errs else float("nan"),
        "within1": sum(e <= 0.01 for e in errs),
        "silent": sum(abs(r["err"]) > 0.01 and abs(r["err"]) > 2 * r["std"] for r in ok),
        # std is relative to the truth, the warning's to the estimate: (1 + err) converts
        "unflagged": sum(abs(r["err"]) > 0.01 and r["std"] <= VAGUE_FOCAL_REL_STD * (1 + r["err"]) for r in ok),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-v", "--verbose", action="store_true", help="one line per photo")
    a = ap.parse_args(argv)
    sets = photo_sets()
    if not sets:
        print(f"no data under {DATA}: nothing to measure")
        return 1
    t0 = time.perf_counter()
    table = []
    for name, spec, truth, paths in sets:
        per = {m: [measure(p, spec, truth, m) for p in paths] for m in MODES}
        if a.verbose:
            print(f"{name} (truth fx {truth:.1f} px)")
            for i, p in enumerate(paths):
                cells = []
                for m in MODES:
                    r = per[m][i]
                    cells.append(f"{m}: refused" if r["refused"] else
                                 f"{m}: {100 * r['err']:+6.2f} % +- {100 * r['std']:4.2f}{' k1' if r['k1'] else '   '}")
                print(f"  {p.name:14s} " + "   ".join(cells))
        table += [(name, truth, m, summary(per[m])) for m in MODES]
    print(f"{'set':12s} {'truth px':>9s} {'k1 fit':>7s} {'photos':>6s} {'refused':>7s} {'k1 used':>7s} "
          f"{'median':>7s} {'worst':>7s} {'<=1 %':>5s} {'silent':>6s} {'unflagged':>9s}")
    for name, truth, m, s in table:
        print(f"{name:12s} {truth:9.1f} {m:>7s} {s['n']:6d} {s['refused']:7d} {s['k1']:7d} "
              f"{100 * s['median']:6.2f}% {100 * s['worst']:6.2f}% {s['within1']:5d} {s['silent']:6d} {s['unflagged']:9d}")
    print(f"({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
