"""The README's commands, run as written, in a scratch copy of the files they name (issue 30).

A new user runs the first command, then ``arlayout render`` on the scene it
wrote, and prints the board. Here ``.venv/bin/arlayout`` is ``python -m cli``
with this checkout on ``PYTHONPATH``; everything else is the README's text.
"""

import json
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _readme_commands() -> dict:
    """The README's arlayout commands from its code blocks: ``main``, ``render`` and ``board``, as argument lists."""
    text = (ROOT / "README.md").read_text()
    found = {}
    for block in re.findall(r"```\n(.*?)```", text, flags=re.S):
        for line in block.splitlines():
            line = line.split("&&")[-1].strip()  # `bash .ci/setup.sh && .venv/bin/arlayout ...`: the run itself
            if not line.startswith(".venv/bin/arlayout "):
                continue
            args = shlex.split(line)[1:]
            kind = args[0] if args[0] in ("render", "board") else "main"
            found.setdefault(kind, args)
    return found


def _arlayout(args, cwd):
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run([sys.executable, "-m", "cli", *map(str, args)], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=1800)


def test_the_readme_shows_the_three_commands():
    cmds = _readme_commands()
    assert cmds["main"][:3] == ["examples/room.jpg", "--furniture", "examples/living-room.yaml"]
    assert cmds["render"] == ["render", "arlayout-out/room/scene.json"]
    assert cmds["board"][0] == "board"


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    """A scratch folder with what the README's commands name (examples/), where its first command has run."""
    d = tmp_path_factory.mktemp("readme") / "clone"
    shutil.copytree(ROOT / "examples", d / "examples")
    r = _arlayout(_readme_commands()["main"], d)
    assert r.returncode == 0, r.stderr
    return d, r


def test_the_first_command_furnishes_the_example_and_says_where_the_scale_came_from(scratch):
    d, r = scratch
    scene = json.loads((d / "arlayout-out" / "room" / "scene.json").read_text())
    assert scene["photo"]["path"] == "../../examples/room.jpg"
    assert scene["board"]["square_m"] == 0.02 and scene["report"]["board_scale"]["source"] == "sheet"
    assert scene["report"]["board_scale"]["sheet"]["paper"] == "a4"
    assert "20.0 mm from the sheet around the board, A4 landscape" in r.stderr
    assert 1.55 < scene["camera"]["height_m"] < 1.65  # examples/make_room.py: 1.6 m


def test_the_render_command_finds_the_photo_as_written(scratch):
    d, _ = scratch
    r = _arlayout(_readme_commands()["render"], d)
    assert r.returncode == 0, r.stderr
    assert "re-rendered" in r.stdout + r.stderr


def test_the_output_folder_moved_with_its_photo_still_renders(scratch, tmp_path):
    d, _ = scratch
    moved = tmp_path / "elsewhere" / "copy"
    shutil.copytree(d / "examples", moved / "examples")
    shutil.copytree(d / "arlayout-out", moved / "arlayout-out")
    r = _arlayout(["render", moved / "arlayout-out" / "room" / "scene.json"], tmp_path)  # from another folder
    assert r.returncode == 0, r.stderr
    (moved / "examples" / "room.jpg").write_bytes(b"\xff\xd8 not the photo")
    r = _arlayout(["render", moved / "arlayout-out" / "room" / "scene.json"], tmp_path)
    assert r.returncode == 1 and "PhotoMismatch" in r.stderr and "--photo" in r.stderr


def test_the_board_command_as_written(scratch):
    d, _ = scratch
    args = _readme_commands()["board"]
    r = _arlayout(args, d)
    assert r.returncode == 0, r.stderr
    out = args[args.index("--out") + 1]
    assert (d / out).is_file() and (d / out).with_suffix(".png").is_file()
    assert "9x6 inner corners, 20 mm squares" in r.stdout
