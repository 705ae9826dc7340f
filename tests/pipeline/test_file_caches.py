"""Per-process caches of parsed files: reused while the file is unchanged, re-read when it changes."""

import os

from pipeline.filestamp import file_stamp
from pipeline.semantics_io import load_semantics


def test_file_stamp_changes_with_the_file(tmp_path):
    f = tmp_path / "a.yaml"
    f.write_text("x: 1\n")
    s1 = file_stamp(f)
    assert s1 == file_stamp(f) and s1[0] == os.path.realpath(f)
    f.write_text("x: 22\n")  # another size
    assert file_stamp(f) != s1
    assert file_stamp(tmp_path / "missing.yaml")[1] is None


def test_semantics_file_is_reread_when_changed_and_callers_get_their_own_copy(tmp_path):
    f = tmp_path / "extra.yaml"
    f.write_text("classes:\n  lamp_a:\n    is_a: small_object\n    size_m: [0.2, 0.2, 0.4]\n")
    first = load_semantics(f)
    assert "lamp_a" in first["classes"]
    first["classes"].clear()  # a caller's change must not reach the cache
    assert "lamp_a" in load_semantics(f)["classes"]
    f.write_text("classes:\n  lamp_bb:\n    is_a: small_object\n    size_m: [0.2, 0.2, 0.5]\n")
    again = load_semantics(f)
    assert "lamp_bb" in again["classes"] and "lamp_a" not in again["classes"]
