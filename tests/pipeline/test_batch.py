"""Batch folders: outcomes, summary, contact sheet, resuming, and a SIGKILL midway."""

import csv
import html
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pipeline.batch import DONE_NAME, find_photos, run_batch
from pipeline.run import OUTPUT_FILES, RunOptions

ROOT = Path(__file__).resolve().parents[2]
SMALL_LIST = """\
items:
  - class: sofa
  - class: armchair
  - class: plant
"""


def _make_photos(folder: Path, n: int, size=(640, 480)):
    from pipeline.imageio import write_image_atomic
    from models.synthroom import random_camera, random_room_spec, render_room

    folder.mkdir(parents=True, exist_ok=True)
    for k in range(n):
        rng = np.random.default_rng(100 + k)
        spec = random_room_spec(rng, board=(9, 6, 0.04), shape="rect")
        cam = random_camera(rng, size, room=spec, board_distance_m=(1.6, 2.2))
        write_image_atomic(folder / f"room{k:02d}.png", render_room(spec, cam).image)


@pytest.fixture(scope="module")
def photo_folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("photos")
    _make_photos(d, 4)
    (d / "notes.jpg").write_text("this is not a photo\n")
    import cv2

    cv2.imwrite(str(d / "noboard.PNG"), np.full((480, 640, 3), 140, np.uint8))
    (d / "readme.txt").write_text("not an image suffix: ignored\n")
    lst = d.parent / "small.yaml"
    lst.write_text(SMALL_LIST)
    return d, lst


def test_find_photos_is_case_insensitive_and_sorted(photo_folder):
    d, _ = photo_folder
    names = [p.name for p in find_photos(d)]
    assert names == sorted(names)
    assert "noboard.PNG" in names and "notes.jpg" in names and "readme.txt" not in names


@pytest.fixture(scope="module")
def batch_run(photo_folder, tmp_path_factory):
    d, lst = photo_folder
    out = tmp_path_factory.mktemp("batch-out")
    seen = []
    res = run_batch(d, lst, out, options=RunOptions(seed=2, square="40mm"), workers=1, progress=lambda done, total, o: seen.append((done, total, o.status)))
    return res, out, seen


def test_failures_are_named_and_the_batch_goes_on(batch_run):
    res, out, seen = batch_run
    status = {o.photo: (o.status, o.error) for o in res.outcomes}
    assert status["notes.jpg"] == ("failed", "ImageReadError")
    assert status["noboard.PNG"][0] == "failed" and status["noboard.PNG"][1] == "CheckerboardNotFound"
    assert sum(1 for o in res.outcomes if o.status == "ok") == 4
    line = res.summary_line()
    assert line.startswith("4 ok, 2 failed:") and "notes.jpg (ImageReadError)" in line
    assert [s[0] for s in seen] == list(range(1, 7)) and all(s[1] == 6 for s in seen)


def test_outputs_summary_and_index(batch_run):
    res, out, _ = batch_run
    for k in range(4):
        for name in OUTPUT_FILES:
            assert (out / f"room{k:02d}" / name).is_file()
    assert not any((out / "notes").glob("*.png"))  # nothing misleading for a failed photo
    rows = list(csv.DictReader((out / "summary.csv").open()))
    assert len(rows) == 6
    by = {r["photo"]: r for r in rows}
    assert by["notes.jpg"]["status"] == "failed" and by["notes.jpg"]["error"] == "ImageReadError"
    assert by["room00.png"]["status"] == "ok" and int(by["room00.png"]["collisions"]) == 0
    assert json.loads(by["room00.png"]["timings"])["render"] > 0
    scene = json.loads((out / "room00" / "scene.json").read_text())
    unmet = sum(1 for e in scene["report"]["constraints"] if e["met"] is False)
    assert int(by["room00.png"]["constraints_not_met"]) == unmet  # the run's own count, one column
    assert by["notes.jpg"]["constraints_not_met"] == ""
    page = (out / "index.html").read_text()
    assert page.count("<tr class=") == 6
    assert 'class="failed"' in page and "room03/.thumbs/composite.jpg" in page


def test_index_links_only_composites_that_exist_and_a_failed_row_says_why(batch_run):
    import re

    res, out, _ = batch_run
    page = (out / "index.html").read_text()
    links = re.findall(r'<a href="([^"]+)"', page)
    assert len(links) == 4, links  # the four photos that were furnished
    for href in links:
        assert (out / href).is_file(), f"index.html links to {href}, which does not exist"
    rows = {m.group(1): m.group(0) for m in re.finditer(r'<tr class="failed"><th>([^<]+)<.*?</tr>', page)}
    assert set(rows) == {"notes.jpg", "noboard.PNG"}
    assert "ImageReadError" in rows["notes.jpg"] and "CheckerboardNotFound" in rows["noboard.PNG"]
    msg = next(o.message for o in res.outcomes if o.photo == "notes.jpg")
    assert html.escape(msg) in rows["notes.jpg"]


def test_quiet_batch_prints_only_the_summary_and_warnings_name_their_photo(photo_folder, tmp_path):
    d, lst = photo_folder  # without --camera every run warns that its focal length was estimated
    sub = tmp_path / "two"
    sub.mkdir()
    shutil.copy(d / "room00.png", sub)
    shutil.copy(d / "notes.jpg", sub)
    base = [sys.executable, str(ROOT / "cli.py"), "batch", str(sub), "--furniture", str(lst), "--workers", "2", "--square", "40mm"]
    r = subprocess.run([*base, "--out", str(tmp_path / "loud")], capture_output=True, text=True, timeout=600)
    assert r.returncode == 1, r.stderr
    warned = [ln for ln in r.stderr.splitlines() if ln.startswith("WARNING")]
    assert warned and all(ln.startswith("WARNING arlayout: room00.png: ") for ln in warned), r.stderr
    assert "1/2" in r.stderr and "2/2" in r.stderr  # progress lines (stderr is not a terminal here)
    r = subprocess.run([*base, "--out", str(tmp_path / "quiet"), "-q"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 1
    assert r.stdout.strip() == "1 ok, 1 failed: notes.jpg (ImageReadError)" and r.stderr == "", r.stderr


def test_batch_warnings_carry_the_photo_name_in_the_python_api(photo_folder, tmp_path, caplog):
    d, lst = photo_folder
    sub = tmp_path / "one"
    sub.mkdir()
    shutil.copy(d / "room01.png", sub)
    with caplog.at_level("WARNING", logger="arlayout"):
        res = run_batch(sub, lst, tmp_path / "o", workers=1)
    assert res.outcomes[0].status == "ok" and res.outcomes[0].warnings
    msgs = [r.getMessage() for r in caplog.records if r.levelname == "WARNING"]
    assert msgs == [f"room01.png: {m}" for m in res.outcomes[0].warnings]


def test_thumbnails_from_the_run_in_memory_equal_those_from_its_files(batch_run, tmp_path):
    from pipeline.batch import write_thumbnails
    from pipeline.imageio import read_photo

    res, out, _ = batch_run
    folder = out / "room01"
    photo = Path(json.loads((folder / DONE_NAME).read_text())["photo_path"])
    work = tmp_path / "room01"
    work.mkdir()
    for name in ("composite.png", "plan.png"):
        shutil.copy(folder / name, work / name)
    write_thumbnails(photo, work)  # decoded again from the files
    for kind in ("photo", "composite", "plan"):
        assert (work / ".thumbs" / f"{kind}.jpg").read_bytes() == (folder / ".thumbs" / f"{kind}.jpg").read_bytes(), kind
    write_thumbnails(photo, work, photo_rgb=read_photo(photo).rgb, composite_rgb=read_photo(folder / "composite.png").rgb)
    for kind in ("photo", "composite"):
        assert (work / ".thumbs" / f"{kind}.jpg").read_bytes() == (folder / ".thumbs" / f"{kind}.jpg").read_bytes(), kind


def test_one_onnx_session_serves_every_photo_of_a_worker_until_the_model_changes(tmp_path):
    import pipeline.floor as floor_mod
    from models.onnx import DEFAULT_CARD, load_card
    from pipeline.floor import segment_floor

    card = tmp_path / "floor.yaml"
    shutil.copy(DEFAULT_CARD, card)
    shutil.copy(load_card(DEFAULT_CARD).model_path, tmp_path / load_card(DEFAULT_CARD).model_path.name)
    rgb = np.random.default_rng(0).integers(0, 255, (96, 128, 3), dtype=np.uint8)
    segment_floor(rgb, segmenter="onnx", model_card=card)
    (first,) = floor_mod._SEGMENTERS.values()
    segment_floor(rgb, segmenter="onnx", model_card=card)
    assert list(floor_mod._SEGMENTERS.values()) == [first]  # the same segmenter, session and all
    model = load_card(card).model_path
    st = model.stat()
    os.utime(model, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000_000))  # a retrained model
    segment_floor(rgb, segmenter="onnx", model_card=card)
    (second,) = floor_mod._SEGMENTERS.values()
    assert second is not first and second.card.model_path == model


def test_rerun_skips_what_is_done(batch_run, photo_folder):
    res, out, _ = batch_run
    d, lst = photo_folder
    before = {p: p.stat().st_mtime_ns for p in out.rglob("scene.json")}
    res2 = run_batch(d, lst, out, options=RunOptions(seed=2, square="40mm"), workers=1)
    assert [o.status for o in res2.outcomes if o.photo.startswith("room")] == ["skipped"] * 4
    assert sum(1 for o in res2.outcomes if o.status == "failed") == 2  # failures are retried, and fail again
    assert before == {p: p.stat().st_mtime_ns for p in out.rglob("scene.json")}
    # other settings redo everything
    res3 = run_batch(d, lst, out, options=RunOptions(seed=3, square="40mm"), workers=1)
    assert [o.status for o in res3.outcomes if o.photo.startswith("room")] == ["ok"] * 4


def test_cli_exit_code_and_summary_line(photo_folder, tmp_path):
    d, lst = photo_folder
    sub = tmp_path / "two"
    sub.mkdir()
    shutil.copy(d / "room00.png", sub)
    shutil.copy(d / "notes.jpg", sub)
    r = subprocess.run([sys.executable, str(ROOT / "cli.py"), "batch", str(sub), "--furniture", str(lst), "--out", str(tmp_path / "o"), "--workers", "1", "--square", "40mm"], capture_output=True, text=True)
    assert r.returncode == 1, r.stderr
    assert "1 ok, 1 failed: notes.jpg (ImageReadError)" in r.stdout


def test_sigkill_midway_then_rerun_recovers(photo_folder, tmp_path):
    d, lst = photo_folder
    out = tmp_path / "killed"
    cmd = [sys.executable, str(ROOT / "cli.py"), "batch", str(d), "--furniture", str(lst), "--out", str(out), "--workers", "1", "--square", "40mm", "-q"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and not list(out.glob(f"*/{DONE_NAME}")):
        if proc.poll() is not None:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done_first = sorted(p.parent.name for p in out.glob(f"*/{DONE_NAME}"))
    assert done_first, "the batch was killed before finishing one photo"
    stamps = {n: (out / n / "scene.json").stat().st_mtime_ns for n in done_first}
    r = subprocess.run(cmd[:-1], capture_output=True, text=True)
    assert r.returncode == 1  # the two bad files
    assert "4 ok" in r.stdout
    for n in done_first:
        assert (out / n / "scene.json").stat().st_mtime_ns == stamps[n], f"{n} was redone"
    for k in range(4):
        folder = out / f"room{k:02d}"
        assert (folder / DONE_NAME).is_file()
        assert not list(folder.glob(".*.tmp")), "a temporary file was left behind"
        for name in OUTPUT_FILES:
            assert (folder / name).stat().st_size > 0
        json.loads((folder / "scene.json").read_text())


def _chromium():
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    pytest.fail("Debian's chromium is not installed; `bash .ci/setup.sh --test` installs it")


def test_index_html_shows_every_thumbnail_in_chromium(batch_run, tmp_path):
    res, out, _ = batch_run
    chrome = _chromium()
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", f"--user-data-dir={tmp_path / 'profile'}",
             "--allow-file-access-from-files", "--virtual-time-budget=5000"]
    url = (out / "index.html").resolve().as_uri()
    dom = subprocess.run([chrome, *flags, "--dump-dom", url], capture_output=True, text=True, timeout=120)
    n_imgs = (out / "index.html").read_text().count("<img ")
    assert n_imgs >= 4 * 3 + 1  # every ok photo has three thumbnails; the no-board photo has its input
    assert f"{n_imgs} of {n_imgs} pictures loaded" in dom.stdout, dom.stdout[-2000:]
    shot = tmp_path / "index.png"
    subprocess.run([chrome, *flags, f"--screenshot={shot}", "--window-size=1400,2400", url], capture_output=True, timeout=120)
    import cv2

    img = cv2.imread(str(shot))
    assert img is not None and img.shape[:2] == (2400, 1400)
    assert img.std() > 20  # thumbnails, not a blank page
