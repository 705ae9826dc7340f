"""Batch executors give the same bytes: local with 1 and 2 workers, and Ray; the batch CLI's flags and exit codes."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pipeline.batch import DONE_NAME, BatchError, InputNotOnNode, _check_reachable, _ray_task, run_batch
from pipeline.run import RunOptions

ROOT = Path(__file__).resolve().parents[2]
CLI = [sys.executable, str(ROOT / "cli.py")]
SMALL_LIST = """\
items:
  - class: sofa
  - class: armchair
  - class: plant
"""
N_PHOTOS = 2
OPTIONS = RunOptions(seed=7, square="40mm")  # the test photos show a 40 mm board without its sheet


@pytest.fixture(scope="module")
def photos(tmp_path_factory):
    from pipeline.imageio import write_image_atomic
    from models.synthroom import random_camera, random_room_spec, render_room

    d = tmp_path_factory.mktemp("ray-photos")
    for k in range(N_PHOTOS):
        rng = np.random.default_rng(300 + k)
        spec = random_room_spec(rng, board=(9, 6, 0.04), shape="rect")
        cam = random_camera(rng, (640, 480), room=spec, board_distance_m=(1.6, 2.2))
        write_image_atomic(d / f"room{k}.png", render_room(spec, cam).image)
    lst = d.parent / "ray-small.yaml"
    lst.write_text(SMALL_LIST)
    return d, lst


def _ray():
    try:
        import ray
    except ImportError:
        pytest.fail("Ray is not installed; the test extra has it: pip install -e '.[test]'")
    return ray


def _scene_bytes(out: Path) -> dict[str, bytes]:
    """Each photo's scene.json, the photo's path (relative to the output folder, which differs per test) taken out."""
    def without_path(b: bytes) -> bytes:
        lines = b.split(b"\n")
        return b"\n".join(ln for ln in lines if not ln.strip().startswith(b'"path": "'))

    return {p.parent.name: without_path(p.read_bytes()) for p in sorted(out.glob("*/scene.json"))}


@pytest.fixture(scope="module")
def local_one(photos, tmp_path_factory):
    d, lst = photos
    out = tmp_path_factory.mktemp("local1")
    res = run_batch(d, lst, out, options=OPTIONS, workers=1)
    assert [o.status for o in res.outcomes] == ["ok"] * N_PHOTOS, res.summary_line()
    return out


def test_one_and_two_local_workers_write_identical_scenes(photos, local_one, tmp_path):
    d, lst = photos
    res = run_batch(d, lst, tmp_path / "local2", options=OPTIONS, workers=2)
    assert [o.status for o in res.outcomes] == ["ok"] * N_PHOTOS, res.summary_line()
    one, two = _scene_bytes(local_one), _scene_bytes(tmp_path / "local2")
    assert len(one) == N_PHOTOS and one == two


def test_ray_on_a_local_instance_writes_identical_scenes(photos, local_one, tmp_path):
    ray = _ray()
    d, lst = photos
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        seen = []
        res = run_batch(d, lst, tmp_path / "ray", options=OPTIONS, executor="ray", progress=lambda done, total, o: seen.append(done))
        assert ray.is_initialized(), "run_batch shut down a Ray it did not start"
    finally:
        ray.shutdown()
    assert [o.status for o in res.outcomes] == ["ok"] * N_PHOTOS, res.summary_line()
    assert seen == list(range(1, N_PHOTOS + 1))  # progress as each task ends
    assert _scene_bytes(tmp_path / "ray") == _scene_bytes(local_one)
    rec = json.loads((tmp_path / "ray" / "room0" / DONE_NAME).read_text())
    assert Path(rec["photo_path"]) == (d / "room0.png").resolve()
    # the completion records are the local executor's: a local rerun skips everything
    again = run_batch(d, lst, tmp_path / "ray", options=OPTIONS, workers=1)
    assert [o.status for o in again.outcomes] == ["skipped"] * N_PHOTOS


def test_rerender_of_a_batch_folder_finds_its_photo_and_refreshes_thumbnails(local_one, tmp_path):
    from pipeline.rerender import rerender_scene

    folder = tmp_path / "room1"
    shutil.copytree(local_one / "room1", folder)
    thumb = folder / ".thumbs" / "composite.jpg"
    before = thumb.read_bytes()
    d = json.loads((folder / "scene.json").read_text())
    d["placements"] = d["placements"][1:]  # delete one object by hand
    (folder / "scene.json").write_text(json.dumps(d))
    res = rerender_scene(folder / "scene.json")  # the photo is found through the batch's completion record
    assert res.photo_path.name == "room1.png" and res.scene.report["placed"] == len(d["placements"])
    assert thumb.read_bytes() != before


def test_ray_task_names_inputs_a_node_cannot_see(photos, tmp_path):
    _, lst = photos
    o = _ray_task(str(tmp_path / "elsewhere" / "a.jpg"), str(lst), str(tmp_path / "o"), OPTIONS, "k")
    assert o.status == "failed" and o.error == "InputNotOnNode"
    assert "mounts at the same path" in o.message
    assert issubclass(InputNotOnNode, BatchError)


def test_unreachable_ray_address_fails_fast(tmp_path):
    import socket

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # now nothing listens there
    with pytest.raises(BatchError, match="nothing answers at the Ray address"):
        _check_reachable(f"127.0.0.1:{port}", timeout_s=2)
    with pytest.raises(BatchError, match="cannot read the Ray address"):
        _check_reachable("headnode")


def test_bad_batch_arguments_are_named(photos, tmp_path, monkeypatch):
    d, lst = photos
    with pytest.raises(BatchError, match="unknown executor `spark`"):
        run_batch(d, lst, tmp_path / "o", executor="spark")
    with pytest.raises(BatchError, match="`workers` must be at least 1"):
        run_batch(d, lst, tmp_path / "o", workers=0)
    with pytest.raises(BatchError, match="not a folder"):
        run_batch(tmp_path / "missing", lst, tmp_path / "o")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BatchError, match="holds no photos"):
        run_batch(tmp_path / "empty", lst, tmp_path / "o")
    monkeypatch.setitem(sys.modules, "ray", None)  # as if Ray were not installed
    with pytest.raises(BatchError, match="needs Ray, which is not installed"):
        run_batch(d, lst, tmp_path / "o", executor="ray")
    assert not (tmp_path / "o").exists(), "a batch that did not start wrote its output folder"


def test_a_ray_that_cannot_start_writes_nothing(photos, tmp_path):
    import socket

    _ray()
    d, lst = photos
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there: the executor cannot start
    out = tmp_path / "out"
    with pytest.raises(BatchError, match="nothing answers at the Ray address"):
        run_batch(d, lst, out, options=OPTIONS, executor="ray", address=f"127.0.0.1:{port}")
    assert not out.exists(), sorted(p.relative_to(tmp_path).as_posix() for p in out.rglob("*"))
    out.mkdir()  # an output folder that exists already gets no photo folders either
    with pytest.raises(BatchError, match="nothing answers at the Ray address"):
        run_batch(d, lst, out, options=OPTIONS, executor="ray", address=f"127.0.0.1:{port}")
    assert list(out.iterdir()) == []


# --- the real CLI ----------------------------------------------------------------


def _cli(*args):
    return subprocess.run([*CLI, *map(str, args)], capture_output=True, text=True, timeout=300)


def test_cli_batch_json_quiet_and_exit_codes(photos, local_one):
    d, lst = photos
    common = ["batch", d, "--furniture", lst, "--out", local_one, "--workers", "1", "--seed", OPTIONS.seed, "--square", "40mm"]
    r = _cli(*common, "--json")  # everything is done already: all skipped, exit 0
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["summary"].startswith(f"{N_PHOTOS} ok") and [p["status"] for p in summary["photos"]] == ["skipped"] * N_PHOTOS
    assert f"{N_PHOTOS} ok" in r.stderr  # the summary line goes to stderr when stdout holds JSON
    r = _cli(*common, "-q")  # only the summary line
    assert r.returncode == 0 and r.stdout.strip() == f"{N_PHOTOS} ok ({N_PHOTOS} already done)" and r.stderr == ""
    r = _cli(*common)
    assert r.returncode == 0 and r.stdout.strip() == f"{N_PHOTOS} ok ({N_PHOTOS} already done)"


def test_cli_batch_usage_errors_exit_2_and_input_errors_exit_1(photos, tmp_path):
    d, lst = photos
    r = _cli("batch", d, "--furniture", lst)  # no --out
    assert r.returncode == 2 and "--out" in r.stderr
    r = _cli("batch", d, "--furniture", lst, "--out", tmp_path / "o", "--executor", "spark")
    assert r.returncode == 2 and "invalid choice" in r.stderr
    r = _cli("batch", tmp_path / "nope", "--furniture", lst, "--out", tmp_path / "o")
    assert r.returncode == 1 and "BatchError" in r.stderr and "not a folder" in r.stderr
    r = _cli("batch", d, "--furniture", tmp_path / "none.yaml", "--out", tmp_path / "o")
    assert r.returncode == 1 and "FurnitureListError" in r.stderr and "none.yaml" in r.stderr


def test_cli_batch_ray_with_a_dead_address_exits_1(photos, tmp_path):
    _ray()
    d, lst = photos
    r = _cli("batch", d, "--furniture", lst, "--out", tmp_path / "o", "--executor", "ray", "--address", "127.0.0.1:9")
    assert r.returncode == 1 and "nothing answers at the Ray address" in r.stderr
