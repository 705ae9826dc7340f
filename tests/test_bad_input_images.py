"""Issue 8, images: every bad or unusual photo through the real CLI, alone and inside a batch."""

from __future__ import annotations

import csv
import io
import os
import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from tests.bad_input_helpers import (
    CLI, LIVING, ROOT, Cli, start_cli, assert_named_failure, assert_success, output_files, room_shot, run_many, write_png_bomb, write_rgb,
)

# name -> (error class, message regex)
BAD = {
    "notes.jpg": ("ImageReadError", r"not a readable image .*is it a photo\?"),
    "cut.jpg": ("ImageReadError", r"truncated file\); copy the photo again"),
    "empty.png": ("ImageReadError", r"the file is empty; copy the photo again"),
    "dot.png": ("ImageReadError", r"1x1 pixels is too small .*use the full-size photo"),
    "bomb.png": ("ImageReadError", r"400.0 megapixels \(400000000 pixels\) is over the limit of 100000000 pixels; .*raise the limit with --max-pixels 400000000"),
}


@pytest.fixture(scope="module")
def images(tmp_path_factory):
    """The good variants of one synthetic room photo and every bad file of BAD, in one folder."""
    d = tmp_path_factory.mktemp("photos")
    rgb = room_shot().image
    bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    cv2.imwrite(str(d / "deep.png"), bgr.astype(np.uint16) * 257)  # 16-bit
    cv2.imwrite(str(d / "alpha.png"), np.dstack([bgr, np.full(bgr.shape[:2], 255, np.uint8)]))  # RGBA
    cv2.imwrite(str(d / "grey.jpg"), cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY), [cv2.IMWRITE_JPEG_QUALITY, 95])
    (d / "notes.jpg").write_text("shopping list: milk, eggs\n")
    ok, jpg = cv2.imencode(".jpg", bgr)
    (d / "cut.jpg").write_bytes(jpg.tobytes()[: len(jpg) // 2])
    (d / "empty.png").write_bytes(b"")
    cv2.imwrite(str(d / "dot.png"), bgr[:1, :1])
    write_png_bomb(d / "bomb.png", 20000, 20000)
    return d


def test_the_three_odd_formats_decode_to_8bit_rgb(images):
    from pipeline.imageio import read_photo

    ref = read_photo(images / "alpha.png").rgb
    for name in ("deep.png", "alpha.png", "grey.jpg"):
        rgb = read_photo(images / name).rgb
        assert rgb.dtype == np.uint8 and rgb.shape == ref.shape, name
        assert np.abs(rgb.astype(int) - ref.astype(int)).mean() < 12, name


def test_bomb_is_small_on_disk_but_says_400_megapixels(images):
    from PIL import Image

    from pipeline.imageio import _header_pixels

    assert (images / "bomb.png").stat().st_size < 1_000_000
    assert _header_pixels((images / "bomb.png").read_bytes()) == 20000 * 20000
    with pytest.raises(Image.DecompressionBombError):  # Pillow's own guard is left as it was
        Image.open(images / "bomb.png")


@pytest.fixture(scope="module")
def single_runs(images, tmp_path_factory):
    """Each bad file alone through ``arlayout PHOTO``, plus a missing path, a folder and an over-limit --max-pixels."""
    outs = tmp_path_factory.mktemp("single")
    cases = {name: [images / name] for name in BAD}
    cases["missing"] = [images / "no-such-photo.jpg"]
    cases["folder"] = [images]
    cases["limit"] = [images / "alpha.png", "--max-pixels", "300000"]
    if Path("/proc/self/mem").exists():
        cases["procmem"] = ["/proc/self/mem"]
    args = [[*a, "--furniture", LIVING, "--out", outs / k] for k, a in cases.items()]
    return {k: (r, outs / k) for k, r in zip(cases, run_many(args))}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_photo_is_refused_by_name_with_no_outputs(single_runs, name):
    res, out = single_runs[name]
    cls, match = BAD[name]
    assert_named_failure(res, cls, match, out)


def test_missing_path_folder_and_pixel_limit_are_refused(single_runs, images):
    res, out = single_runs["missing"]
    assert_named_failure(res, "ImageReadError", r"no-such-photo.jpg: no such file; check the path", out)
    res, out = single_runs["folder"]
    assert_named_failure(res, "ImageReadError", r"is a folder, not a photo; to process a folder use `arlayout batch", out)
    res, out = single_runs["limit"]
    assert_named_failure(res, "ImageReadError", r"0.3 megapixels \(307200 pixels\) is over the limit of 300000 pixels; .*--max-pixels 307200", out)


def test_unreadable_file_is_refused(images):
    """A photo without read permission.

    Root reads any file through its DAC capabilities, so as root the CLI runs with CAP_DAC_OVERRIDE and
    CAP_DAC_READ_SEARCH dropped from its bounding set (it stays root, reaches the interpreter, and the
    file's permission bits hold for it as for any user).
    """
    import tempfile

    d = Path(tempfile.mkdtemp(prefix="arlayout-locked-"))
    try:
        p = d / "locked.png"
        shutil.copy(images / "alpha.png", p)
        p.chmod(0)
        kw = {}
        if os.geteuid() == 0:
            if not _can_drop_dac_capabilities():
                pytest.skip("running as root without CAP_SETPCAP: cannot give up the capability to read any file")
            kw["preexec_fn"] = _drop_dac_capabilities
        elif os.access(p, os.R_OK):
            pytest.skip("this user reads files whatever their permissions")
        r = subprocess.run([*CLI, str(p), "--furniture", str(LIVING), "--out", str(d / "out")], capture_output=True,
                           text=True, cwd=ROOT, timeout=300, **kw)
        res = Cli([str(p)], r.returncode, r.stdout, r.stderr)
        assert_named_failure(res, "ImageReadError", r"locked.png: cannot be read \(Permission denied\); check its permissions", d / "out")
    finally:
        shutil.rmtree(d, ignore_errors=True)


_PR_CAPBSET_DROP = 24
_CAP_DAC_OVERRIDE, _CAP_DAC_READ_SEARCH = 1, 2


def _drop_dac_capabilities() -> None:
    """In the child before exec: drop root's read-anything capabilities from the bounding set (Linux prctl)."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    for cap in (_CAP_DAC_OVERRIDE, _CAP_DAC_READ_SEARCH):
        if libc.prctl(_PR_CAPBSET_DROP, cap, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), "prctl(PR_CAPBSET_DROP) failed")


def _can_drop_dac_capabilities() -> bool:
    try:
        return subprocess.run([sys.executable, "-c", "pass"], preexec_fn=_drop_dac_capabilities,
                              capture_output=True, timeout=60).returncode == 0
    except (OSError, subprocess.SubprocessError):
        return False


@pytest.mark.skipif(not Path("/proc/self/mem").exists(), reason="needs Linux's /proc/self/mem (exists, read gives EIO)")
def test_path_that_fails_to_read_is_refused(single_runs):
    res, out = single_runs["procmem"]
    assert_named_failure(res, "ImageReadError", r"/proc/self/mem: cannot be read \(Input/output error\); .*copy the photo to a local folder", out)


def _cli_peak_rss_kb(photo: Path, out: Path):
    code = (
        "import resource, runpy, sys\n"
        f"sys.argv = ['cli.py', {str(photo)!r}, '--furniture', {str(LIVING)!r}, '--out', {str(out)!r}]\n"
        f"sys.path.insert(0, {str(ROOT)!r})\n"
        "try:\n"
        f"    runpy.run_path({str(ROOT / 'cli.py')!r}, run_name='__main__')\n"
        "finally:\n"
        "    print('maxrss_kb', resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300)
    return p, int(p.stderr.rsplit("maxrss_kb", 1)[1].split()[0])


def test_bomb_is_refused_before_decoding(images, tmp_path):
    """The refusal costs no decode: 20000 x 20000 RGB would need 1.2 GB more than refusing a text file does.

    The baseline is the same CLI refusing a file that is not an image, in the same conditions (a first run
    on a fresh clone also pays for compiling the numba kernels, which the baseline absorbs).
    """
    (tmp_path / "text.jpg").write_text("not a photo\n")
    base, base_kb = _cli_peak_rss_kb(tmp_path / "text.jpg", tmp_path / "b")
    assert base.returncode == 1 and "ImageReadError" in base.stderr
    p, rss_kb = _cli_peak_rss_kb(images / "bomb.png", tmp_path / "o")
    assert p.returncode == 1
    assert "error: ImageReadError: " in p.stderr and "--max-pixels" in p.stderr
    assert rss_kb < base_kb + 300_000, (rss_kb, base_kb)
    assert output_files(tmp_path / "o") == []


@pytest.fixture(scope="module")
def batch_and_exif(images, tmp_path_factory):
    """The whole folder (three good photos, five bad) as one batch, --max-pixels raised for the good ones' sake;
    meanwhile a JPEG whose pixels are stored turned 90 degrees, with EXIF orientation 6 to show them upright."""
    from PIL import Image

    out = tmp_path_factory.mktemp("batch")
    batch = start_cli(["batch", images, "--furniture", LIVING, "--out", out, "--workers", "2", "--max-pixels", "400000", "--square", "40mm", "-q"])
    d = tmp_path_factory.mktemp("exif")
    stored = np.ascontiguousarray(np.rot90(room_shot().image, k=1))  # counter-clockwise: a viewer turns it back clockwise (6)
    exif = Image.Exif()
    exif[0x0112] = 6
    Image.fromarray(stored).save(d / "phone.jpg", quality=95, exif=exif)
    exif_res = run_many([[d / "phone.jpg", "--furniture", LIVING, "--out", d / "out"]])[0]
    so, se = batch.communicate(timeout=900)
    return Cli(["batch"], batch.returncode, so, se), out, (exif_res, d / "out", d / "phone.jpg")


@pytest.fixture(scope="module")
def batch_run(batch_and_exif):
    return batch_and_exif[:2]


@pytest.fixture(scope="module")
def exif6_run(batch_and_exif):
    return batch_and_exif[2]


def test_batch_goes_on_past_bad_photos_and_names_them(batch_run):
    p, out = batch_run
    assert p.rc == 1, p.stderr[-3000:]
    assert "Traceback" not in p.stderr
    rows = {r["photo"]: r for r in csv.DictReader(io.StringIO((out / "summary.csv").read_text()))}
    assert set(rows) == {"alpha.png", "deep.png", "grey.jpg", *BAD}
    for name, (cls, match) in BAD.items():
        if name == "bomb.png":
            match = r"400.0 megapixels .* over the limit of 400000 pixels; .*--max-pixels 400000000"
        assert rows[name]["status"] == "failed" and rows[name]["error"] == cls, rows[name]
        assert __import__("re").search(match, rows[name]["message"]), rows[name]["message"]
        stem_out = out / name.rsplit(".", 1)[0]
        assert [f for f in output_files(stem_out) if not f.startswith(".thumbs")] == [], name


@pytest.mark.parametrize("name", ["deep.png", "alpha.png", "grey.jpg"])
def test_16bit_rgba_and_grey_photos_work_in_the_batch(batch_run, name):
    p, out = batch_run
    rows = {r["photo"]: r for r in csv.DictReader(io.StringIO((out / "summary.csv").read_text()))}
    assert rows[name]["status"] == "ok", rows[name]
    assert int(rows[name]["objects"]) >= 6
    comp = cv2.imread(str(out / name.rsplit(".", 1)[0] / "composite.png"))
    assert comp.shape == (480, 640, 3)


def test_exif_orientation_6_photo_is_furnished_upright(exif6_run):
    from PIL import Image, ImageOps

    res, out, path = exif6_run
    assert_success(res, out)
    with Image.open(path) as im:
        assert im.size == (480, 640)  # as stored
        shown = np.asarray(ImageOps.exif_transpose(im).convert("RGB"))
    comp = cv2.cvtColor(cv2.imread(str(out / "composite.png")), cv2.COLOR_BGR2RGB)
    assert comp.shape == shown.shape == (480, 640, 3)
    # the floor mask lines up with the rendered ground truth of the upright room
    mask = cv2.imread(str(out / "mask.png"), cv2.IMREAD_GRAYSCALE) > 127
    gt = room_shot().floor_mask
    assert (mask & gt).sum() / (mask | gt).sum() > 0.85
    # where no furniture was drawn the composite is the upright photo (not a turned one)
    same = np.abs(comp.astype(int) - shown.astype(int)).max(axis=2) < 40
    assert same.mean() > 0.5
