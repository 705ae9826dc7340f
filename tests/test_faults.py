"""Issue 8, faults: Ctrl-C and SIGKILL mid-run, a full disk, missing EGL; each through the real CLI.

(SIGKILL during a batch is tests/pipeline/test_batch.py::test_sigkill_midway_then_rerun_recovers.)
"""

from __future__ import annotations

import csv
import io
import json
import os
import signal
import subprocess
import threading
import time
import uuid

import cv2
import pytest

from tests.bad_input_helpers import (
    LIVING, NO_EGL, assert_named_failure, assert_success, cli_env, output_files, room_shot, run_many, sitecustomize_dir,
    start_cli, write_rgb,
)


@pytest.fixture(scope="module")
def photo(tmp_path_factory):
    return write_rgb(tmp_path_factory.mktemp("photo") / "room.png", room_shot().image)


def _run_until(args, pattern: str, sig: int, *, timeout_s: float = 300):
    """Start the CLI in its own process group, send ``sig`` to the group once stderr shows ``pattern``.

    Returns (returncode, stderr, whether the signal was sent before the run ended).
    """
    p = start_cli(args, start_new_session=True)
    lines: list[str] = []
    hit = threading.Event()

    def reader():
        for line in p.stderr:
            lines.append(line)
            if pattern in line:
                hit.set()

    t = threading.Thread(target=reader, daemon=True)
    t.start()
    sent = False
    deadline = time.monotonic() + timeout_s
    while p.poll() is None and time.monotonic() < deadline:
        if hit.wait(0.02):
            os.killpg(p.pid, sig)
            sent = True
            break
    p.wait(timeout=timeout_s)
    t.join(timeout=10)
    p.stdout.close()
    return p.returncode, "".join(lines), sent


def _complete_or_absent(out) -> None:
    """Every output under its final name is whole (decodes or parses); timings.json only with the full set."""
    from pipeline.run import OUTPUT_FILES

    for f in output_files(out):
        path = out / f
        if f.endswith(".png"):
            assert cv2.imread(str(path)) is not None, f"half-written {f}"
        elif f.endswith(".json"):
            json.loads(path.read_text())
    if (out / "timings.json").exists():
        assert all((out / n).is_file() for n in OUTPUT_FILES)


@pytest.mark.parametrize("stage", ["render", "write"])
def test_ctrl_c_mid_run_exits_130_in_one_line_and_leaves_nothing(photo, tmp_path, stage):
    out = tmp_path / "out"
    rc, err, sent = _run_until([photo, "--furniture", LIVING, "--out", out, "-v"], f"arlayout: stage {stage}", signal.SIGINT)
    assert sent, err[-2000:]
    if rc == 0 and stage == "write":
        pytest.skip("the run finished writing before the signal arrived")  # the window is a few hundred ms
    assert rc == 130, err[-3000:]
    assert "Traceback" not in err
    last = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert last == ["error: interrupted (Ctrl-C); outputs are written only when complete, so nothing half-written "
                    "was left: run the same command again to finish"], err[-2000:]
    assert output_files(out) == []


def test_sigkill_mid_write_leaves_only_whole_files_and_a_rerun_recovers(photo, tmp_path):
    out = tmp_path / "out"
    rc, err, sent = _run_until([photo, "--furniture", LIVING, "--out", out, "-v"], "arlayout: stage write", signal.SIGKILL)
    assert sent and rc in (-signal.SIGKILL, 0), (rc, err[-2000:])
    _complete_or_absent(out)
    res = run_many([[photo, "--furniture", LIVING, "--out", out]])[0]
    assert_success(res, out)  # also: no temporary left behind by the killed run


def test_ctrl_c_during_a_batch_then_rerun_finishes(photo, tmp_path):
    photos = tmp_path / "photos"
    photos.mkdir()
    for name in ("a.png", "b.png", "c.png"):
        (photos / name).write_bytes(photo.read_bytes())
    out = tmp_path / "out"
    args = ["batch", photos, "--furniture", LIVING, "--out", out, "--workers", "1"]
    rc, err, sent = _run_until(args, "a.png: ok", signal.SIGINT)
    assert sent, err[-2000:]
    assert rc == 130, err[-3000:]
    assert "Traceback" not in err, err[-3000:]
    assert err.strip().splitlines()[-1].startswith("error: interrupted (Ctrl-C)")
    _complete_or_absent(out / "b")
    assert (out / "a" / "composite.png").is_file()
    res = run_many([args])[0]
    assert res.rc == 0, res.stderr[-3000:]
    rows = {r["photo"]: r for r in csv.DictReader(io.StringIO((out / "summary.csv").read_text()))}
    assert rows["a.png"]["status"] == "skipped" and rows["b.png"]["status"] == "ok" and rows["c.png"]["status"] == "ok"


@pytest.fixture()
def small_disk(tmp_path):
    """A 500 KB tmpfs: the composite and the plan fit, the overlay does not."""
    d = tmp_path / f"disk-{uuid.uuid4().hex[:8]}"
    d.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=500k", "tmpfs", str(d)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here ({r.stderr.strip() or r.returncode}); needs root in a sandbox that allows it")
    yield d
    subprocess.run(["umount", str(d)], capture_output=True)


def test_disk_full_while_writing_is_a_clear_error_and_leaves_nothing(photo, small_disk):
    out = small_disk / "out"
    res = run_many([[photo, "--furniture", LIVING, "--out", out]])[0]
    assert_named_failure(res, "ArlayoutError", r"writing the outputs failed \(No space left on device\); free some space or choose another --out", out)
    assert os.statvfs(small_disk).f_bfree * os.statvfs(small_disk).f_frsize > 400_000  # nothing left filling it


def test_missing_egl_names_the_install_command(photo, tmp_path):
    env = cli_env(sitecustomize_dir(tmp_path / "site", NO_EGL), PYOPENGL_PLATFORM="egl")
    out = tmp_path / "out"
    res = run_many([[photo, "--furniture", LIVING, "--out", out]], env=env)[0]
    assert_named_failure(res, "RenderError", r"(EGL|egl).*install Mesa's EGL with `apt-get install -y libegl1 libegl-mesa0", out)
