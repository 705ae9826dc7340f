"""Folders of photos: every image through :func:`pipeline.run.run_photo`, resumable and honest.

Each photo ``DIR/a/b.jpg`` goes to ``OUT/a/b/`` with the same outputs as a
single run. A photo is skipped when its folder holds a completion record
(``.arlayout-done.json``, written last, atomically) for the same photo bytes,
furniture list bytes and settings; anything else is redone. One photo's
failure never stops the batch: it is recorded with its named error. At the
end the batch writes ``OUT/summary.csv`` and ``OUT/index.html`` (a contact
sheet that opens from disk in a browser).
"""

from __future__ import annotations

import csv
import hashlib
import html
import io
import json
import logging
import os
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from pipeline.errors import ArlayoutError
from pipeline.filestamp import file_sha256
from pipeline.fitting import partial_summary
from pipeline.layout import unmet_constraints
from pipeline.run import OUTPUT_FILES, RunOptions

__all__ = ["IMAGE_SUFFIXES", "find_photos", "run_batch", "BatchResult", "PhotoOutcome", "DONE_NAME", "BatchError", "InputNotOnNode"]


class BatchError(ArlayoutError):
    """A batch that cannot start: no such folder, no photos in it, a bad executor or worker count, Ray missing or unreachable."""


class InputNotOnNode(BatchError):
    """A Ray node cannot see a photo or the furniture list at the path the driver gave (no shared filesystem)."""

log = logging.getLogger("arlayout")

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".webp", ".tif", ".tiff")
DONE_NAME = ".arlayout-done.json"
SUMMARY_FIELDS = ("photo", "status", "error", "message", "objects", "unplaced", "collisions", "out_of_floor",
                  "constraints_not_met", "seconds", "timings")


def find_photos(folder: str | Path, *, recursive: bool = False) -> list[Path]:
    """Images in ``folder`` (suffix case-insensitive), sorted, relative to ``folder``."""
    root = Path(folder)
    it = root.rglob("*") if recursive else root.iterdir()
    out = [p.relative_to(root) for p in it if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES and not p.name.startswith(".")]
    return sorted(out, key=lambda p: p.as_posix())


@dataclass
class PhotoOutcome:
    """One photo's result in a batch."""

    photo: str
    status: str  # "ok", "failed", "skipped"
    error: str = ""
    message: str = ""
    objects: int = 0
    unplaced: list = field(default_factory=list)
    collisions: int | None = None
    out_of_floor: int | None = None
    constraints_not_met: int | None = None
    seconds: float = 0.0
    timings: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)  # the run's warnings, reported by the batch with the photo's name

    def row(self) -> dict:
        d = {k: getattr(self, k) for k in SUMMARY_FIELDS}
        d["unplaced"] = " ".join(self.unplaced)
        d["timings"] = json.dumps(self.timings, sort_keys=True)
        return d


@dataclass
class BatchResult:
    outcomes: list[PhotoOutcome]
    out_dir: Path

    @property
    def failed(self) -> list[PhotoOutcome]:
        return [o for o in self.outcomes if o.status == "failed"]

    def summary_line(self) -> str:
        ok = sum(1 for o in self.outcomes if o.status in ("ok", "skipped"))
        skipped = sum(1 for o in self.outcomes if o.status == "skipped")
        s = f"{ok} ok"
        if skipped:
            s += f" ({skipped} already done)"
        if self.failed:
            s += f", {len(self.failed)} failed: " + ", ".join(f"{o.photo} ({o.error})" for o in self.failed)
        return s


def _job_key(photo: Path, furniture: Path, options: RunOptions) -> str:
    from pipeline import __version__

    cfg = json.dumps(options.to_config(), sort_keys=True)
    return hashlib.sha256(f"{file_sha256(photo)}|{file_sha256(furniture)}|{cfg}|{__version__}".encode()).hexdigest()


def _is_done(out: Path, key: str) -> bool:
    rec = out / DONE_NAME
    if not rec.is_file():
        return False
    try:
        d = json.loads(rec.read_text())
    except (OSError, json.JSONDecodeError):
        return False
    return d.get("key") == key and all((out / f).is_file() for f in OUTPUT_FILES)


@contextmanager
def _collected_warnings():
    """Hold back the warnings logged to ``arlayout`` while one photo runs; yields the list they go to.

    A worker process has no logging set up, so its warnings would reach
    stderr unfiltered (past ``-q``) and without the photo's name; the batch
    reports them instead (:func:`run_batch`).
    """
    got: list[str] = []

    def keep(record: logging.LogRecord) -> bool:
        if record.levelno == logging.WARNING:
            got.append(record.getMessage())
            return False
        return True

    level = log.level
    if log.getEffectiveLevel() > logging.WARNING:
        log.setLevel(logging.WARNING)  # collected whatever the driver shows; it filters them itself
    log.addFilter(keep)
    try:
        yield got
    finally:
        log.removeFilter(keep)
        log.setLevel(level)


def _process_one(photo: str, furniture: str, out: str, options: RunOptions, key: str) -> PhotoOutcome:
    """Run one photo (in a worker); never raises for a user error. Its warnings go into the outcome."""
    with _collected_warnings() as warned:
        o = _process_one_run(photo, furniture, out, options, key)
    o.warnings = list(warned)
    return o


def _process_one_run(photo: str, furniture: str, out: str, options: RunOptions, key: str) -> PhotoOutcome:
    from pipeline.errors import USER_ERRORS
    from pipeline.imageio import write_bytes_atomic
    from pipeline.run import run_photo

    t0 = time.perf_counter()
    name = Path(photo).name
    outp = Path(out)
    try:
        (outp / DONE_NAME).unlink(missing_ok=True)
        for stale in outp.glob(".*.tmp"):  # left by a run that was killed while writing
            stale.unlink(missing_ok=True)
        res = run_photo(photo, furniture, out_dir=outp, options=options)
    except USER_ERRORS as e:
        _remove_outputs(outp)
        return PhotoOutcome(photo=name, status="failed", error=type(e).__name__, message=str(e), seconds=round(time.perf_counter() - t0, 3))
    except Exception as e:  # a bug: record it, keep the batch going
        _remove_outputs(outp)
        return PhotoOutcome(photo=name, status="failed", error=type(e).__name__, message=f"internal error: {e}", seconds=round(time.perf_counter() - t0, 3))
    r = res.scene.report
    outcome = PhotoOutcome(
        photo=name,
        status="ok",
        objects=int(r.get("placed", 0)),
        unplaced=list(r.get("unplaced", [])),
        message=partial_summary(r),  # "partial: 2 of 11 dropped (...)", or "" when all was placed
        collisions=r.get("collisions"),
        out_of_floor=r.get("out_of_floor"),
        constraints_not_met=len(unmet_constraints(r)),
        seconds=round(time.perf_counter() - t0, 3),
        timings=res.timings_s,
    )
    write_thumbnails(Path(photo), outp, photo_rgb=res.photo_rgb, composite_rgb=res.composite)
    write_bytes_atomic(outp / DONE_NAME, json.dumps({"key": key, "outcome": outcome.row(), "photo_path": os.path.abspath(photo)}, sort_keys=True).encode())
    return outcome


def _remove_outputs(out: Path) -> None:
    """Outputs of an earlier run of this photo no longer describe it: remove them."""
    for folder in [out, *sorted(out.glob("variant-*"))]:  # --variants: each further layout's folder too
        for name in OUTPUT_FILES:
            (folder / name).unlink(missing_ok=True)
    for t in (out / ".thumbs").glob("*.jpg"):
        t.unlink(missing_ok=True)


def _worker_init() -> None:
    import cv2

    cv2.setNumThreads(1)


THUMB_W = 320


def _thumb(src: Path, dst: Path, rgb=None) -> None:
    """``dst``: a JPEG of ``THUMB_W`` pixels' width of the picture ``rgb``, or of the file ``src`` when None."""
    import cv2

    from pipeline.imageio import encode_image, read_photo, write_bytes_atomic

    if rgb is None:
        try:
            rgb = read_photo(src).rgb
        except Exception:
            return
    h, w = rgb.shape[:2]
    s = THUMB_W / w
    small = cv2.resize(rgb, (THUMB_W, max(1, int(round(h * s)))), interpolation=cv2.INTER_AREA)
    write_bytes_atomic(dst, encode_image(small, ".jpg", jpeg_quality=85))


def write_thumbnails(photo: Path, out: Path, *, photo_rgb=None, composite_rgb=None) -> None:
    """The contact sheet's thumbnails of one photo's run: ``out/.thumbs/{photo,composite,plan}.jpg``.

    ``photo_rgb`` and ``composite_rgb``, when given, are the pictures the run
    held in memory (the same pixels as the photo file and ``composite.png``),
    which spares decoding them again.
    """
    thumbs = out / ".thumbs"
    thumbs.mkdir(exist_ok=True)
    _thumb(photo, thumbs / "photo.jpg", photo_rgb)
    _thumb(out / "composite.png", thumbs / "composite.jpg", composite_rgb)
    _thumb(out / "plan.png", thumbs / "plan.jpg")


def run_batch(
    folder: str | Path,
    furniture: str | Path,
    out_dir: str | Path,
    *,
    options: RunOptions | None = None,
    workers: int | None = None,
    executor: str = "local",
    address: str | None = None,
    recursive: bool = False,
    progress: Callable[[int, int, PhotoOutcome], None] | None = None,
) -> BatchResult:
    """Furnish every photo in ``folder``; the Python API behind ``arlayout batch``.

    Parameters
    ----------
    folder : path
        Folder of photos (suffixes in :data:`IMAGE_SUFFIXES`, any case).
    furniture : path
        Furniture list (YAML) used for every photo.
    out_dir : path
        Photo ``folder/a/b.jpg`` goes to ``out_dir/a/b/``; ``summary.csv`` and
        ``index.html`` go to ``out_dir``.
    options : RunOptions, optional
        Settings of every run (part of the resume key).
    workers : int, optional
        Photos at a time. Local executor: processes, default one per core.
        Ray: tasks in flight, default the Ray instance's size (all submitted).
    executor : {"local", "ray"}
        A process pool here, or Ray tasks (one CPU each) on the cluster at
        ``address``, on a Ray already initialised in this process, or on a
        local Ray instance started (and shut down) for this batch. Both give
        byte-identical ``scene.json`` files. Ray reads and writes the files in
        place, so on several machines every path must be on a shared filesystem.
    address : str, optional
        Ray cluster address (``ray://host:10001`` or ``host:6379``).
    recursive : bool
        Also photos in subfolders.
    progress : callable, optional
        ``progress(done, total, outcome)`` after each photo.

    Returns
    -------
    BatchResult
        One :class:`PhotoOutcome` a photo, in the order of :func:`find_photos`.

    Raises
    ------
    BatchError
        No such folder, no photos, bad ``executor`` or ``workers``, Ray missing or unreachable.
    FurnitureListError
        The furniture list itself is bad (checked before any photo runs).
    """
    from pipeline.furniture import load_furniture_list

    options = options or RunOptions()
    root = Path(folder)
    if executor not in ("local", "ray"):
        raise BatchError(f"unknown executor `{executor}`; use `local` (a process pool on this machine) or `ray`")
    if workers is not None and workers < 1:
        raise BatchError(f"`workers` must be at least 1, got {workers}; leave it out for one worker per core")
    if not root.is_dir():
        raise BatchError(f"{root}: not a folder; give a folder of photos (or run `arlayout PHOTO` for one photo)")
    load_furniture_list(furniture)  # fail before starting when the list itself is bad
    out = Path(out_dir)
    photos = find_photos(root, recursive=recursive)
    if not photos:
        raise BatchError(f"{root}: holds no photos ({', '.join(IMAGE_SUFFIXES)}); use --recursive for subfolders")
    jobs = []
    outcomes: dict[int, PhotoOutcome] = {}
    for i, rel in enumerate(photos):
        dst = out / rel.parent / rel.stem
        key = _job_key(root / rel, Path(furniture), options)
        if _is_done(dst, key):
            prev = json.loads((dst / DONE_NAME).read_text())["outcome"]
            o = PhotoOutcome(
                photo=rel.name,
                status="skipped",
                objects=int(prev.get("objects") or 0),
                unplaced=[u for u in str(prev.get("unplaced", "")).split() if u],
                message=str(prev.get("message") or ""),
                collisions=prev.get("collisions"),
                out_of_floor=prev.get("out_of_floor"),
                constraints_not_met=prev.get("constraints_not_met"),
                seconds=0.0,
            )
            outcomes[i] = o
            continue
        jobs.append((i, str(root / rel), str(furniture), str(dst), options, key))
    if executor == "ray":
        _import_ray()  # named even when every photo is done already
    ray = _start_ray(address, workers) if executor == "ray" and jobs else None  # nothing is written when Ray cannot start
    try:
        out.mkdir(parents=True, exist_ok=True)
        for _, _, _, dst, _, _ in jobs:
            Path(dst).mkdir(parents=True, exist_ok=True)
        return _run_jobs(jobs, outcomes, photos, root, out, executor, ray, workers, progress)
    finally:
        if ray is not None and ray[1]:
            ray[0].shutdown()


def _run_jobs(jobs, outcomes, photos, root, out, executor, ray, workers, progress) -> BatchResult:
    """Run the jobs of :func:`run_batch` (their folders made), then write ``summary.csv`` and ``index.html``."""
    total = len(photos)
    done = len(outcomes)
    if progress:
        for i in sorted(outcomes):
            progress(done, total, outcomes[i])

    def finished(i: int, o: PhotoOutcome) -> None:
        nonlocal done
        outcomes[i] = o
        done += 1
        for msg in o.warnings:
            log.warning("%s: %s", photos[i].as_posix(), msg)
        if progress:
            progress(done, total, o)

    if executor == "ray":
        if jobs:
            _run_ray(ray[0], jobs, workers, finished)
    elif executor == "local":
        workers = workers or os.cpu_count() or 1
        if workers == 1 or len(jobs) <= 1:
            _worker_init()
            for i, *args in jobs:
                finished(i, _process_one(*args))
        else:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor, as_completed

            ctx = mp.get_context("spawn")
            with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=ctx, initializer=_worker_init) as pool:
                futs = {pool.submit(_process_one, *args): (i, args[0]) for i, *args in jobs}
                for f in as_completed(futs):
                    i, photo = futs[f]
                    try:
                        o = f.result()
                    except Exception as e:  # the worker process died (killed, out of memory): that photo failed, a rerun redoes it
                        o = PhotoOutcome(photo=Path(photo).name, status="failed", error=type(e).__name__,
                                         message=f"worker process died: {e or 'no message'}; a rerun redoes this photo")
                    finished(i, o)
    else:  # checked above
        raise AssertionError(executor)
    ordered = [outcomes[i] for i in range(total)]
    rels = [p.as_posix() for p in photos]
    _write_summary(out, ordered, rels)
    _write_index(out, ordered, rels, root)
    return BatchResult(outcomes=ordered, out_dir=out)


def _import_ray():
    try:
        import ray
    except ImportError as e:
        raise BatchError("the ray executor needs Ray, which is not installed: pip install 'arlayout[ray]' (or 'ray>=2.30')") from e
    return ray


def _check_reachable(address: str, timeout_s: float = 5.0) -> None:
    """Fail fast on a Ray address nothing listens on (``ray.init`` retries for minutes before giving up)."""
    import socket

    if address in ("auto", "local"):
        return
    hostport = address.split("://", 1)[-1].rstrip("/")
    host, sep, port = hostport.rpartition(":")
    if not sep or not port.isdigit():
        raise BatchError(f"cannot read the Ray address `{address}`; give HOST:PORT (the head's GCS, e.g. 10.0.0.5:6379) or ray://HOST:10001")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout_s).close()
    except OSError as e:
        raise BatchError(
            f"nothing answers at the Ray address `{address}` ({e.strerror or e}); start the cluster with `ray start --head` "
            "and pass the address it prints to --address, or leave --address out for a local Ray instance"
        ) from None


def _ray_task(photo: str, furniture: str, out: str, options: RunOptions, key: str) -> PhotoOutcome:
    """:func:`_process_one` on a Ray worker: one thread for OpenCV, and inputs that the node must see."""
    import socket

    _worker_init()
    for what, path in (("photo", photo), ("furniture list", furniture)):
        if not os.path.exists(path):
            err = InputNotOnNode(
                f"{path}: the {what} is not visible on Ray node {socket.gethostname()}; the ray executor reads and writes "
                "files in place, so DIR, the furniture list and OUT must be on a filesystem every node mounts at the same path"
            )
            return PhotoOutcome(photo=Path(photo).name, status="failed", error=type(err).__name__, message=str(err))
    return _process_one(photo, furniture, out, options, key)


def _start_ray(address: str | None, workers: int | None):
    """``(ray, started)``: Ray connected to the cluster at ``address``, already initialised in this process, or a
    local instance with ``workers`` CPUs started here (``started``: the caller shuts it down).

    Raises
    ------
    BatchError
        Ray is not installed, the address is unreadable or unreachable, or Ray does not start.
    """
    ray = _import_ray()
    started = False
    if not ray.is_initialized():
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # no phoning home from CI
        kw = dict(log_to_driver=False, logging_level=logging.WARNING)
        try:
            if address:
                _check_reachable(address)
                ray.init(address=address, **kw)
            else:
                ray.init(num_cpus=workers or os.cpu_count() or 1, include_dashboard=False, **kw)
        except (ConnectionError, RuntimeError, ValueError, TimeoutError) as e:
            where = f"the Ray cluster at {address}" if address else "a local Ray instance"
            hint = "check --address (`ray status` on the head node prints it)" if address else "see `ray start --head` for a cluster"
            raise BatchError(f"cannot start or reach {where}: {e}; {hint}") from e
        started = True
    return ray, started


def _run_ray(ray, jobs: list, workers: int | None, finished: Callable[[int, PhotoOutcome], None]) -> None:
    """Run ``jobs`` as Ray tasks, at most ``workers`` at a time (all at once when None), reporting each as it ends.

    A task that dies (worker crash, node lost) is recorded as that photo's
    failure; the batch goes on.
    """
    task = ray.remote(num_cpus=1, max_retries=0)(_ray_task)
    cap = workers if workers else len(jobs)
    queue = list(jobs)
    running: dict = {}

    def submit() -> None:
        while queue and len(running) < cap:
            i, photo, furniture, out, options, key = queue.pop(0)
            # absolute paths: a Ray worker's current folder is not the driver's
            args = (os.path.abspath(photo), os.path.abspath(furniture), os.path.abspath(out), options, key)
            running[task.remote(*args)] = (i, photo)

    submit()
    while running:
        ready, _ = ray.wait(list(running), num_returns=1)
        for ref in ready:
            i, photo = running.pop(ref)
            try:
                o = ray.get(ref)
            except Exception as e:  # the task died, not the photo's pipeline (that never raises)
                o = PhotoOutcome(photo=Path(photo).name, status="failed", error=type(e).__name__, message=f"Ray task failed: {e}")
            finished(i, o)
        submit()


def _write_summary(out: Path, outcomes: list[PhotoOutcome], rels: list[str]) -> None:
    from pipeline.imageio import write_bytes_atomic

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=SUMMARY_FIELDS, lineterminator="\n")
    w.writeheader()
    for o, rel in zip(outcomes, rels):
        row = o.row()
        row["photo"] = rel
        w.writerow(row)
    write_bytes_atomic(out / "summary.csv", buf.getvalue().encode())


def _composite_name(folder: Path) -> str | None:
    """The composite a photo's folder holds (``composite.png``, else ``composite.jpg``), or None."""
    for name in ("composite.png", "composite.jpg"):
        if (folder / name).is_file():
            return name
    return None


def _write_index(out: Path, outcomes: list[PhotoOutcome], rels: list[str], root: Path) -> None:
    from pipeline.imageio import write_bytes_atomic

    rows = []
    for o, rel in zip(outcomes, rels):
        sub = Path(rel).parent / Path(rel).stem
        cells = []
        for kind in ("photo", "composite", "plan"):
            t = out / sub / ".thumbs" / f"{kind}.jpg"
            if o.status == "failed" and kind == "photo":
                # a failed photo has no thumbnails of its own: make one of the input when it can be read
                t.parent.mkdir(parents=True, exist_ok=True)
                _thumb(root / rel, t)
            if t.is_file():
                src = html.escape(t.relative_to(out).as_posix())
                cells.append(f'<td><img src="{src}" alt="{kind} of {html.escape(rel)}" width="{THUMB_W}"></td>')
            else:
                cells.append('<td class="none">no picture</td>')
        status = "ok" if o.status in ("ok", "skipped") else "failed"
        unmet = f", {o.constraints_not_met} constraints not met" if o.constraints_not_met else ""
        partial = f", {o.message}" if o.message.startswith("partial:") else ""
        detail = (html.escape(f"{o.objects} objects, {o.collisions} collisions, {o.out_of_floor} off the floor{unmet}{partial}")
                  if status == "ok" else html.escape(f"{o.error}: {o.message}"))
        composite = _composite_name(out / sub)
        # a failed photo has no composite: its row names the failure and why, with nothing to follow
        name = (f'<a href="{html.escape((sub / composite).as_posix())}">{html.escape(rel)}</a>'
                if status == "ok" and composite else html.escape(rel))
        rows.append(
            f'<tr class="{status}"><th>{name}<br><span>{status}</span><br><small>{detail}</small></th>{"".join(cells)}</tr>'
        )
    n_ok = sum(1 for o in outcomes if o.status != "failed")
    page = f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>arlayout batch: {n_ok} of {len(outcomes)} ok</title>
<style>
body {{ font-family: sans-serif; margin: 1em; }}
table {{ border-collapse: collapse; }}
td, th {{ border: 1px solid #ccc; padding: 4px; vertical-align: top; text-align: left; }}
th {{ width: 16em; }}
tr.failed th span {{ color: #b00; font-weight: bold; }}
tr.ok th span {{ color: #070; }}
td.none {{ color: #999; width: {THUMB_W}px; }}
</style></head><body>
<h1>arlayout batch</h1>
<p>{n_ok} ok, {len(outcomes) - n_ok} failed. <span id="loaded"></span></p>
<table><tr><th>photo</th><th>input</th><th>composite</th><th>plan</th></tr>
{chr(10).join(rows)}
</table>
<script>
window.addEventListener("load", function () {{
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; i++) if (imgs[i].complete && imgs[i].naturalWidth > 0) ok++;
  document.getElementById("loaded").textContent = ok + " of " + imgs.length + " pictures loaded";
}});
</script>
</body></html>
"""
    write_bytes_atomic(out / "index.html", page.encode())
