"""Shared helpers of the bad-input and fault tests (issue 8): run the real CLI, make test photos.

Every case feeds ``cli.py`` in a subprocess and checks three things: a named
error on stderr (``error: <ClassName>: ...``) that says what is wrong and how
to fix it, a non-zero exit code, and no output files left in ``--out``.
"""

from __future__ import annotations

import functools
import os
import re
import subprocess
import sys
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
EXAMPLES = ROOT / "examples"
CLI = [sys.executable, str(ROOT / "cli.py")]
LIVING = EXAMPLES / "living-room.yaml"


@dataclass
class Cli:
    """One finished CLI run."""

    args: list
    rc: int
    stdout: str
    stderr: str


def cli_env(extra_pythonpath: Path | None = None, **env) -> dict:
    e = dict(os.environ)
    e.pop("PYTHONPATH", None)
    if extra_pythonpath is not None:
        e["PYTHONPATH"] = str(extra_pythonpath)
    e.update(env)
    return e


def start_cli(args, *, env=None, cwd=None, **kw) -> subprocess.Popen:
    return subprocess.Popen([*CLI, *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, cwd=cwd or ROOT, **kw)


def run_many(arg_lists, *, env=None, parallel: int = 4, timeout_s: float = 600) -> list[Cli]:
    """Run several CLI commands, ``parallel`` at a time (each costs seconds of imports); results in order."""
    results: list[Cli | None] = [None] * len(arg_lists)
    pending = list(enumerate(arg_lists))
    running: list[tuple[int, subprocess.Popen]] = []
    while pending or running:
        while pending and len(running) < parallel:
            i, a = pending.pop(0)
            running.append((i, start_cli(a, env=env)))
        i, p = running.pop(0)
        out, err = p.communicate(timeout=timeout_s)
        results[i] = Cli([str(x) for x in arg_lists[i]], p.returncode, out, err)
    return results


def run_cli(args, *, env=None, timeout_s: float = 600) -> Cli:
    return run_many([args], env=env, timeout_s=timeout_s)[0]


def output_files(out: Path) -> list[str]:
    """Every file left under ``out`` (hidden temporaries included)."""
    out = Path(out)
    if not out.exists():
        return []
    return sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())


def assert_named_failure(res: Cli, cls: str | tuple[str, ...], match: str, out: Path | None = None) -> None:
    """Exit code 1, ``error: <cls>: <message matching match>`` on stderr, no traceback, no outputs in ``out``."""
    assert res.rc == 1, f"exit {res.rc} for {res.args}\n{res.stderr[-3000:]}"
    assert "Traceback" not in res.stderr, res.stderr[-3000:]
    m = re.search(r"^error: (\w+): (.*)$", res.stderr, re.M)
    assert m is not None, res.stderr[-3000:]
    assert m.group(1) in ((cls,) if isinstance(cls, str) else tuple(cls)), res.stderr[-3000:]
    assert re.search(match, m.group(2)), f"{match!r} not in {m.group(2)!r}"
    if out is not None:
        assert output_files(out) == [], f"outputs left behind in {out}: {output_files(out)}"
    assert res.stdout.strip() == ""


def assert_success(res: Cli, out: Path) -> None:
    from pipeline.run import OUTPUT_FILES

    assert res.rc == 0, f"exit {res.rc} for {res.args}\n{res.stderr[-3000:]}"
    assert "Traceback" not in res.stderr
    for name in OUTPUT_FILES:
        assert (Path(out) / name).is_file(), name
    assert not [f for f in output_files(out) if f.endswith(".tmp")]


@functools.lru_cache(maxsize=None)
def room_shot(size_wh=(640, 480), board=(9, 6, 0.04), seed: int = 21, pitch_down_deg: float = 25.0,
              board_distance_m: float = 2.4):
    """A synthetic photo of a 4.5 x 6.5 m room with a board on the floor (``SynthPhoto``), cached."""
    from models.synthroom import random_camera, random_room_spec, render_room

    rng = np.random.default_rng(seed)
    spec = random_room_spec(rng, board=board, shape="rect", size_m=(4.5, 6.5))
    cam = random_camera(rng, size_wh, room=spec, hfov_deg=(70, 70), pitch_down_deg=(pitch_down_deg, pitch_down_deg),
                        height_m=(1.6, 1.6), board_distance_m=(board_distance_m, board_distance_m))
    return render_room(spec, cam)


def board_corners_px(shot) -> np.ndarray:
    """(N, 2) float pixel positions of the board's inner corners in ``shot``."""
    from pipeline.scene import board_object_points

    cols, rows, sq = shot.board_spec
    return shot.camera.project(board_object_points(cols, rows, sq))


def write_rgb(path: Path, rgb: np.ndarray) -> Path:
    from pipeline.imageio import write_image_atomic

    return write_image_atomic(path, rgb)


def write_png_bomb(path: Path, width: int, height: int) -> Path:
    """A real grey PNG of ``width`` x ``height`` black pixels, compressed row by row (a few hundred KB)."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return len(data).to_bytes(4, "big") + kind + data + zlib.crc32(kind + data).to_bytes(4, "big")

    ihdr = width.to_bytes(4, "big") + height.to_bytes(4, "big") + bytes([8, 0, 0, 0, 0])
    comp = zlib.compressobj(9)
    row = bytes(width + 1)  # filter byte 0, then zeros
    parts = [comp.compress(row) for _ in range(height)]
    parts.append(comp.flush())
    with open(path, "wb") as fh:
        fh.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", b"".join(parts)) + chunk(b"IEND", b""))
    return Path(path)


NET_GUARD = '''
import socket, os
_log = os.environ["ARLAYOUT_NET_LOG"]
def _refuse(what):
    with open(_log, "a") as fh:
        fh.write(what + "\\n")
    raise OSError("network access refused by the test")
_connect = socket.socket.connect
def _guarded_connect(self, address):
    if self.family in (socket.AF_INET, socket.AF_INET6):
        _refuse(f"connect {address!r}")
    return _connect(self, address)
socket.socket.connect = _guarded_connect
socket.socket.connect_ex = lambda self, address: _guarded_connect(self, address)
_gai = socket.getaddrinfo
def _guarded_gai(host, *a, **k):
    if host not in (None, "localhost", "127.0.0.1", "::1"):
        _refuse(f"getaddrinfo {host!r}")
    return _gai(host, *a, **k)
socket.getaddrinfo = _guarded_gai
'''
"""A ``sitecustomize`` that logs and refuses every internet connection and name lookup of the process."""

NO_EGL = '''
import ctypes
_init = ctypes.CDLL.__init__
def _no_egl(self, name, *a, **k):
    if name and "EGL" in str(name):
        raise OSError(f"{name}: cannot open shared object file: No such file or directory")
    return _init(self, name, *a, **k)
ctypes.CDLL.__init__ = _no_egl
'''
"""A ``sitecustomize`` that makes libEGL look uninstalled."""


def sitecustomize_dir(tmp: Path, code: str) -> Path:
    tmp.mkdir(parents=True, exist_ok=True)
    (tmp / "sitecustomize.py").write_text(code)
    return tmp
