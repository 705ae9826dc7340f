"""``arlayout edit`` driven in a real headless Chromium: drag the sofa a metre across the floor, wait for the preview, save."""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import urllib.request
from pathlib import Path

import cv2
import numpy as np
import pytest
import shapely.geometry

from edit_helpers import ROOT, make_run

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync"]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """``arlayout edit`` on a fresh run, as a user starts it; yields ``(url, out_dir)`` and stops it with Ctrl-C."""
    out = make_run(tmp_path_factory.mktemp("edit-browser"))
    env = dict(os.environ, PYTHONPATH=str(ROOT), PYTHONUNBUFFERED="1")
    proc = subprocess.Popen([sys.executable, str(ROOT / "cli.py"), "edit", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    line = proc.stdout.readline()
    m = re.search(r"(http://127\.0\.0\.1:\d+/\?token=[\w-]+)", line)
    if not m:
        proc.kill()
        pytest.fail(f"arlayout edit printed no URL: {line!r} {proc.stderr.read()}")
    yield m.group(1), out
    proc.send_signal(signal.SIGINT)
    try:
        rc = proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("arlayout edit did not stop on Ctrl-C within 30 s")
    assert rc == 0, proc.stderr.read()


def _state(url: str) -> dict:
    base, token = url.split("/?token=")
    req = urllib.request.Request(base + "/api/state", headers={"X-Arlayout-Token": token})
    with urllib.request.urlopen(req, timeout=30) as r:
        return json.loads(r.read())


def _camera(state):
    from pipeline.scene import Camera

    c = state["camera"]
    return Camera(np.array(c["K"]), np.array(c["dist_coeffs"]), tuple(c["size_wh"]), np.array(c["cam_from_floor"]), "page")


def _floor_point(camera, uv) -> np.ndarray:
    """Where the pixel's ray meets the floor (z = 0)."""
    xy = cv2.undistortPoints(np.array([[uv]], np.float64), camera.K, camera.dist_coeffs).reshape(2)
    d = camera.R.T @ np.array([xy[0], xy[1], 1.0])
    c = camera.center_floor_m
    return (c + (-c[2] / d[2]) * d)[:2]


def _hull(camera, p) -> shapely.geometry.Polygon:
    from pipeline.scene import Placement

    pl = Placement(p["id"], p["class"], p["size_m"], p["pos_m"], p["yaw_rad"])
    fp = np.asarray(pl.footprint_m().exterior.coords)[:-1]
    z0, z1 = p["pos_m"][2], p["pos_m"][2] + p["size_m"][2]
    uv = camera.project(np.r_[np.c_[fp, np.full(4, z0)], np.c_[fp, np.full(4, z1)]])
    return shapely.geometry.MultiPoint(uv).convex_hull


def _plan_drag(state) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A pixel on the sofa that picks it, and the pixel 1 m away across the floor, away from the coffee table.

    Returns the start and end pixels and the floor displacement (metres) between them.
    """
    from pipeline.scene import Placement

    cam = _camera(state)
    w, h = cam.size_wh
    by_id = {p["id"]: p for p in state["pieces"]}
    sofa, table = by_id["sofa"], by_id["coffee_table"]
    floor = shapely.geometry.Polygon(state["floor"]["exterior"]).buffer(-0.05)
    sofa_hull = _hull(cam, sofa)
    others = [_hull(cam, p) for p in state["pieces"] if p["id"] != "sofa"]  # any of these could take the pick
    starts = [cam.project(np.array([[*sofa["pos_m"][:2], z]]))[0] for z in (0.0, 0.4, 0.8)]
    starts += [np.asarray(sofa_hull.centroid.coords[0])]
    u0, v0, u1, v1 = sofa_hull.bounds  # then a grid over the sofa's picture, for a sofa partly hidden
    starts += [np.array([u, v]) for v in np.linspace(v0, v1, 9)[1:-1] for u in np.linspace(u0, u1, 9)[1:-1]]
    start = next((uv for uv in starts if sofa_hull.buffer(-2).contains(shapely.geometry.Point(uv))
                  and not any(g.buffer(2).contains(shapely.geometry.Point(uv)) for g in others)), None)
    assert start is not None, "no pixel picks the sofa alone"
    f0 = _floor_point(cam, start)
    away = np.subtract(sofa["pos_m"][:2], table["pos_m"][:2])
    away /= np.linalg.norm(away)
    best = None
    for a in np.linspace(0, 2 * math.pi, 32, endpoint=False):
        d = np.array([math.cos(a), math.sin(a)])
        moved = Placement("s", "sofa", sofa["size_m"], (*(np.add(sofa["pos_m"][:2], d)), 0.0), sofa["yaw_rad"])
        end = cam.project(np.array([[*(f0 + d), 0.0]]))[0]
        if not (floor.contains(moved.footprint_m()) and 5 < end[0] < w - 5 and 5 < end[1] < h - 5):
            continue
        if best is None or d @ away > best[0] @ away:
            best = (d, end)
    assert best is not None, "the sofa has nowhere to go 1 m away on this floor"
    d, end = best
    return start, end, _floor_point(cam, end) - f0


def test_drag_the_sofa_a_metre_then_save(server, tmp_path):
    pytest.importorskip("playwright.sync_api", reason="the test extra's playwright is not installed")
    from playwright.sync_api import sync_playwright

    from pipeline.rerender import check_placements
    from pipeline.scene import read_scene

    if not Path(CHROMIUM).is_file():
        pytest.fail("Debian's chromium is not installed; `bash .ci/setup.sh --test` installs it")
    url, out = server
    before = read_scene(out / "scene.json")
    composite_before = cv2.imread(str(out / "composite.png"))
    state = _state(url)
    start, end, shift_m = _plan_drag(state)

    with sync_playwright() as pw:
        # a fresh profile (Playwright's own way of passing --user-data-dir)
        browser = pw.chromium.launch_persistent_context(str(tmp_path / "profile"), executable_path=CHROMIUM,
                                                        headless=True, args=CHROMIUM_FLAGS,
                                                        viewport={"width": 1600, "height": 900})
        try:
            page = browser.new_page()
            errors = []
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(url)
            page.wait_for_selector('body[data-preview-version="0"]', timeout=60_000)
            box = page.locator("#photo-overlay").bounding_box()
            sx = box["width"] / state["camera"]["size_wh"][0]
            sy = box["height"] / state["camera"]["size_wh"][1]
            page.mouse.move(box["x"] + start[0] * sx, box["y"] + start[1] * sy)
            page.mouse.down()
            assert page.inner_text("#selected").startswith("sofa "), page.inner_text("#selected")
            page.mouse.move(box["x"] + end[0] * sx, box["y"] + end[1] * sy, steps=12)
            page.mouse.up()
            page.wait_for_function("() => document.body.dataset.previewVersion === '1' "
                                   "|| document.getElementById('status').className === 'error'", timeout=60_000)
            assert page.get_attribute("#status", "class") != "error", page.inner_text("#status")
            page.screenshot(path=str(tmp_path / "edit-page.png"))
            page.click("#save")
            page.wait_for_function("() => document.getElementById('status').textContent.startsWith('saved')",
                                   timeout=120_000)
            assert not errors, errors
        finally:
            browser.close()
    assert (tmp_path / "edit-page.png").stat().st_size > 10_000
    print(f"screenshot: {tmp_path / 'edit-page.png'}")

    after = read_scene(out / "scene.json")
    old = {p.id: p for p in before.placements}
    new = {p.id: p for p in after.placements}
    moved = np.subtract(new["sofa"].pos_m[:2], old["sofa"].pos_m[:2])
    assert abs(np.linalg.norm(moved) - 1.0) < 0.1, f"the sofa moved {moved} m"
    assert np.linalg.norm(moved - shift_m) < 0.05
    check, problems = check_placements(list(after.placements), after.floor)
    assert check["collisions"] == 0 and after.report["collisions"] == 0, problems
    # the coffee table followed the sofa (it keeps within 0.5 m of it), and its books came along
    t0, t1 = old["coffee_table"], new["coffee_table"]
    assert np.linalg.norm(t1.pos_m[:2] - t0.pos_m[:2]) > 0.1, "the coffee table did not follow the sofa"
    books = [i for i, p in old.items() if p.support == "coffee_table"]
    assert len(books) == 3
    for b in books:
        rel0 = np.linalg.inv(t0.floor_from_object()) @ old[b].floor_from_object()
        rel1 = np.linalg.inv(t1.floor_from_object()) @ new[b].floor_from_object()
        assert np.allclose(rel0, rel1, atol=1e-6), f"{b} did not move with the coffee table"
    composite_after = cv2.imread(str(out / "composite.png"))
    assert composite_after.shape == composite_before.shape
    assert np.abs(composite_after.astype(int) - composite_before.astype(int)).sum(axis=2).astype(bool).mean() > 0.01
    assert not list(out.glob("*.prev")), "the previous outputs were left behind"
