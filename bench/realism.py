"""Does the rendered layer look like the photo? The board rendered through the whole path, against itself.

    python bench/realism.py [--json FILE] [--sheet DIR] [--synthetic 20] [--furniture LIST.yaml]

For each photo (examples/room.jpg, IMG_0214 and IMG_0217 of
../shared/data/learning-opencv3/birdseye with their intrinsics.xml, and
``--synthetic`` rooms of models.synthroom.random_photo_spec, whose camera
look and lamp the generator knows) the board itself is rendered as a flat
piece (its printed pattern: paper and the measured toner, at the recovered
pose) under the estimated light, composited through the estimated response,
blur, noise and JPEG quality, and compared with the board's own pixels:

- ``de_white``, ``de_black``: CIEDE2000 between the mean colours of the white
  (black) squares' middles in the photo and in the composite (target <= 3);
- ``ssim``: SSIM (grey, skimage) over the board's area (target >= 0.9);
- ``edge_ratio``: 10-90 % rise of the edges, composite over photo (within 25 %);
- ``noise_ratio``: noise on the paper, composite over photo (within 25 %);
- synthetic rooms also: ``light_err_deg`` (direction the estimated main light
  travels at the board against the generator's lamp, target <= 15) and
  ``illum_de`` (CIEDE2000 between the estimated and the true paper colour in
  the camera, target <= 3).

The floor mask of a real photo is taken as everything below the horizon (no
segmenter: the board's render does not need one; the light estimate reads it).
``--sheet DIR`` also furnishes each real photo (and two synthetic rooms) with
``--furniture`` and writes ``<name>_before_after.jpg``: the composite as the
previous renderer made it (sRGB colours, default light, no camera look) beside
the one made now.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
BIRDSEYE = ROOT.parent / "shared" / "data" / "learning-opencv3" / "birdseye"


def _lab(rgb_u8):
    from skimage.color import rgb2lab

    return rgb2lab(np.asarray(rgb_u8, np.float64).reshape(1, -1, 3) / 255.0).reshape(-1, 3)


def _de(a_rgb, b_rgb) -> float:
    from skimage.color import deltaE_ciede2000

    return float(deltaE_ciede2000(_lab(a_rgb), _lab(b_rgb))[0])


def _illum_de(est_lin, true_lin) -> float:
    """CIEDE2000 between two linear light colours shown at the same luminance (0.6) as sRGB."""
    out = []
    for c in (est_lin, true_lin):
        c = np.asarray(c, np.float64)
        c = c * 0.6 / float(c @ [0.2126, 0.7152, 0.0722])
        s = np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.clip(c, 0, None) ** (1 / 2.4) - 0.055)
        out.append(np.clip(s, 0, 1) * 255)
    return _de(out[0], out[1])


def board_piece(board, look, photo, camera):
    """The printed board as a flat piece in linear albedo: paper, and toner as dark as the photo shows it,
    coloured as the photo shows it (an even-by-even board can lie either way round)."""
    import trimesh

    from calibration.board_photometry import PAPER_ALBEDO
    from pipeline.render import RenderObject, board_mesh

    m = board_mesh(board.cols, board.rows, board.square_m)
    ph = look.photometry
    # per channel: prints (and the light on them) are not perfectly neutral
    ratio = (ph.black_rgb / ph.white_rgb) ** look.response.gamma if ph is not None else np.full(3, 0.05)
    s = board.square_m
    # each face's cell: squares from -1 to cols (x) and rows (y) in square units, the margin beyond
    ctr = m.triangles_center[:, :2] / s
    ij = np.floor(ctr).astype(int)
    inside = (ij[:, 0] >= -1) & (ij[:, 0] <= board.cols - 1) & (ij[:, 1] >= -1) & (ij[:, 1] <= board.rows - 1)
    g = camera.project(board.object_points_m()).reshape(board.rows, board.cols, 2)

    def level(p):
        u, v = np.round(p).astype(int)
        return float(photo[v - 1:v + 2, u - 1:u + 2].mean())

    # square (0, 0) (between corners 0, 1, cols, cols + 1) against its neighbour (0, 1)
    even_black = level((g[0, 0] + g[1, 1]) / 2) < level((g[0, 1] + g[1, 2]) / 2)
    black = inside & (((ij[:, 0] + ij[:, 1]) % 2 == 0) == even_black)
    fc = np.array(m.visual.face_colors)
    fc[:, :3] = np.where(black[:, None], np.round(255 * PAPER_ALBEDO * ratio), round(255 * PAPER_ALBEDO))
    piece = trimesh.Trimesh(m.vertices, m.faces, face_colors=fc, process=False)
    piece.metadata["albedo"] = "linear"
    return RenderObject(piece, np.eye(4))


def below_horizon(camera) -> np.ndarray:
    from pipeline.render import floor_xy_from_pixels

    _, hits = floor_xy_from_pixels(camera)
    return hits


def measure(photo, comp, camera, board) -> dict:
    from skimage.metrics import structural_similarity

    from calibration.board_photometry import board_squares, edge_profile, paper_noise_std, rise_px

    g = camera.project(board.object_points_m()).reshape(board.rows, board.cols, 2)
    (x0, y0), (x1, y1) = np.floor(g.reshape(-1, 2).min(0)).astype(int) - 12, np.ceil(g.reshape(-1, 2).max(0)).astype(int) + 12
    x0, y0 = max(x0, 0), max(y0, 0)
    a, b = photo[y0:y1, x0:x1], comp[y0:y1, x0:x1]
    gc = g - [x0, y0]
    sq = board_squares(a.shape[:2], gc)
    med = np.array([np.median(a[r, c].mean(-1)) for _, _, r, c in sq])
    white = med > 0.5 * (med.min() + med.max())
    mean = lambda img, wt: np.mean(np.concatenate([img[r, c] for (_, _, r, c), k in zip(sq, white) if k == wt]), 0)
    de_w = _de(mean(a, True), mean(b, True))
    de_b = _de(mean(a, False), mean(b, False))
    # SSIM over the board's squares (the hull of the inner corners)
    import cv2

    hull = np.zeros(a.shape[:2], np.uint8)
    cv2.fillConvexPoly(hull, np.round(cv2.convexHull(gc.reshape(-1, 1, 2).astype(np.float32))).astype(np.int32), 1)
    _, smap = structural_similarity(a.mean(-1), b.mean(-1), data_range=255.0, gaussian_weights=True, sigma=1.5,
                                    use_sample_covariance=False, full=True)
    ssim = float(smap[hull.astype(bool)].mean())
    rises = [rise_px(*edge_profile(img.astype(np.float64).mean(-1), gc)) for img in (a, b)]
    sq6 = board_squares(a.shape[:2], gc, inner=0.6)
    noises = [paper_noise_std(img, sq6, white) for img in (a, b)]
    return {"de_white": round(de_w, 3), "de_black": round(de_b, 3), "ssim": round(ssim, 4),
            "edge_ratio": round(rises[1] / rises[0], 4), "noise_ratio": round(noises[1] / max(noises[0], 1e-6), 4),
            "rise_photo_px": round(rises[0], 3), "noise_photo": round(noises[0], 3)}


def render_board(photo, camera, board, mask, jpeg_quality):
    """The board through the whole path: look, light, linear render, composite. Returns (composite, look, light)."""
    from pipeline.composite import composite_look
    from pipeline.light import estimate_photo_light
    from pipeline.look import estimate_look
    from pipeline.render import render_objects

    look = estimate_look(photo, camera, board, jpeg_quality=jpeg_quality)
    plight = estimate_photo_light(photo, mask, camera, look, board=board)
    w, h = camera.size_wh
    rr = render_objects(camera, [board_piece(board, look, photo, camera)], light=plight.lighting, shadows=False,
                        contact_strength=0.0, ssaa=2 if w * h <= 1_300_000 else 1)
    comp = composite_look(photo, rr, np.zeros(photo.shape[:2], bool), look)
    return comp, look, plight


def real_photos():
    out = [("room.jpg", ROOT / "examples" / "room.jpg", "9x6", "0.04", None)]
    for n in ("IMG_0214.jpg", "IMG_0217.jpg"):
        if (BIRDSEYE / n).is_file():
            out.append((n, BIRDSEYE / n, "12x12", "0.02", str(BIRDSEYE / "intrinsics.xml")))
        else:
            print(f"skipped {n}: ../shared/data/learning-opencv3/birdseye is absent", file=sys.stderr)
    return out


def furnish_before_after(photo_rgb, camera, board, mask, furniture, jpeg_quality, seed=0):
    """(before, after): the old path (sRGB colours as linear, estimate_lighting, composite) and render_stage."""
    from pipeline.composite import composite
    from pipeline.floor import fit_floor_polygon  # noqa: F401  (floor_stage imports it)
    from pipeline.furniture import load_furniture_list
    from pipeline.light import estimate_lighting
    from pipeline.meshes import furniture_mesh
    from pipeline.render import RenderObject, render_objects
    from pipeline.run import RunOptions, floor_stage, layout_stage, render_stage

    opts = RunOptions(seed=seed)
    floor = floor_stage(mask, camera, board, "synthetic", opts)
    placements, _ = layout_stage(load_furniture_list(furniture), floor, camera, opts)
    after, _ = render_stage(photo_rgb, camera, placements, mask, board=board, jpeg_quality=jpeg_quality)
    w, h = camera.size_wh
    objs = [RenderObject(furniture_mesh(p.cls, p.size_m, p.color_rgb), p.floor_from_object()) for p in placements
            if not p.mesh]
    rr = render_objects(camera, objs, light=estimate_lighting(photo_rgb, mask, camera), ssaa=2 if w * h <= 1_300_000 else 1)
    before = composite(photo_rgb, rr, mask, camera=camera)
    return before, after


def write_pair(path: Path, before, after, max_side=900):
    import cv2

    pair = np.concatenate([before, np.full((before.shape[0], 8, 3), 255, np.uint8), after], 1)
    s = max_side * 2 / max(pair.shape[:2])
    if s < 1:
        pair = cv2.resize(pair, (round(pair.shape[1] * s), round(pair.shape[0] * s)), interpolation=cv2.INTER_AREA)
    cv2.imwrite(str(path), pair[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, 85])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", default=None)
    ap.add_argument("--sheet", default=None, metavar="DIR")
    ap.add_argument("--synthetic", type=int, default=20)
    ap.add_argument("--size", default="1280x960", help="size of the synthetic rooms")
    ap.add_argument("--furniture", default=str(ROOT / "examples" / "living-room.yaml"))
    args = ap.parse_args()

    from pipeline.imageio import read_photo
    from pipeline.look import read_jpeg_quality
    from pipeline.run import RunOptions, calibrate_stage, segment_stage
    from pipeline.scene import Board
    from models.synthroom import light_truth, random_camera, random_photo_spec, render_room

    sheet = Path(args.sheet) if args.sheet else None
    if sheet:
        sheet.mkdir(parents=True, exist_ok=True)
    rows = []
    t0 = time.perf_counter()
    for name, path, bspec, square, cam_file in real_photos():
        ph = read_photo(path)
        opts = RunOptions(board=bspec, square=square, camera_file=cam_file)
        camera, board, _ = calibrate_stage(ph.rgb, opts, name=name, exif=ph.exif)
        q = read_jpeg_quality(path)
        comp, look, plight = render_board(ph.rgb, camera, board, below_horizon(camera), q)
        row = {"photo": name, **measure(ph.rgb, comp, camera, board), "gamma": look.response.gamma,
               "jpeg_quality": q, "light_source": plight.source}
        rows.append(row)
        if sheet:
            mask = segment_stage(ph.rgb, camera, board, opts)[0]
            before, after = furnish_before_after(ph.rgb, camera, board, mask, args.furniture, q)
            write_pair(sheet / f"{Path(name).stem}_before_after.jpg", before, after)
            write_pair(sheet / f"{Path(name).stem}_board.jpg", ph.rgb, comp)
    w, h = (int(v) for v in args.size.lower().split("x"))
    for seed in range(args.synthetic):
        rng = np.random.default_rng(1000 + seed)
        spec = random_photo_spec(rng)
        cam = random_camera(rng, (w, h), room=spec, board_distance_m=(1.3, 2.3), min_square_px=12)
        syn = render_room(spec, cam)
        cols, brows, sq = spec.board
        obj = np.array([[i * sq, j * sq, 0.0] for j in range(brows) for i in range(cols)])
        board = Board(cols, brows, sq, cam.project(obj), 0.0, "synthetic")
        q = spec.look.jpeg_quality
        comp, look, plight = render_board(syn.image, cam, board, syn.floor_mask, q)
        truth = light_truth(spec)
        d = np.asarray(plight.lighting.key_dir_floor, float)
        err = float(np.degrees(np.arccos(np.clip(d / np.linalg.norm(d) @ truth["direction_floor"], -1, 1))))
        row = {"photo": f"synthetic-{seed:02d}", **measure(syn.image, comp, cam, board),
               "light_err_deg": round(err, 2), "light_source": plight.source,
               "illum_de": round(_illum_de(look.response.illuminant_rgb(), truth["illuminant_rgb"]), 3),
               "gamma": look.response.gamma, "gamma_true": round(spec.look.gamma, 3), "jpeg_quality": q}
        rows.append(row)
        if sheet and seed < 2:
            mask = syn.floor_mask
            before, after = furnish_before_after(syn.image, cam, board, mask, args.furniture, q)
            write_pair(sheet / f"synthetic-{seed:02d}_before_after.jpg", before, after)
    dt = time.perf_counter() - t0

    cols_ = ["photo", "de_white", "de_black", "ssim", "edge_ratio", "noise_ratio", "light_err_deg", "illum_de",
             "light_source"]
    print(f"realism of the rendered board against the photo's ({len(rows)} photos, {dt:.0f} s)")
    print("  ".join(f"{c:>13}" for c in cols_))
    for r in rows:
        print("  ".join(f"{r.get(c, ''):>13}" if not isinstance(r.get(c), float) else f"{r[c]:13.3f}" for c in cols_))

    def ok(r):
        good = r["de_white"] <= 3 and r["de_black"] <= 3 and r["ssim"] >= 0.9 and abs(r["edge_ratio"] - 1) <= 0.25 \
            and abs(r["noise_ratio"] - 1) <= 0.25
        if "light_err_deg" in r:
            good = good and r["light_err_deg"] <= 15 and r["illum_de"] <= 3
        return good

    n_ok = sum(ok(r) for r in rows)
    keys = ("de_white", "de_black", "ssim", "edge_ratio", "noise_ratio", "light_err_deg", "illum_de")
    med = {k: float(np.median([r[k] for r in rows if k in r])) for k in keys}
    print("median  " + "  ".join(f"{k} {v:.3f}" for k, v in med.items()))
    print(f"{n_ok} of {len(rows)} photos meet every target (dE <= 3, SSIM >= 0.9, ratios within 25 %, "
          "light <= 15 deg, illuminant dE <= 3)")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
