"""A finished run for the editor's tests: examples/room.jpg furnished with a sofa, a coffee table with books, an armchair."""

from __future__ import annotations

import shutil
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PHOTO = ROOT / "examples" / "room.jpg"

#: The coffee table keeps within half a metre of the sofa, so it follows when the sofa moves away; books lie on it.
EDIT_LIST = """\
items:
  - class: sofa
  - class: coffee_table
  - {class: book, count: 3, on: coffee_table}
  - class: armchair
constraints:
  - {type: distance, a: sofa, b: coffee_table, min: 0.35, max: 0.5}
"""


def make_run(base: Path) -> Path:
    """``base/room.jpg``, ``base/list.yaml`` and the run's folder ``base/out/room`` (returned)."""
    from pipeline.run import RunOptions, run_photo

    base.mkdir(parents=True, exist_ok=True)
    shutil.copy(PHOTO, base / "room.jpg")
    (base / "list.yaml").write_text(EDIT_LIST)
    out = base / "out" / "room"
    res = run_photo(base / "room.jpg", base / "list.yaml", out_dir=out, options=RunOptions(seed=0))
    assert res.scene.report["placed"] == 6, res.scene.report.get("unplaced_reasons")
    assert res.scene.report["collisions"] == 0
    return out
