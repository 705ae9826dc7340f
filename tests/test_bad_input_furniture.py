"""Issue 8, furniture lists: every mistake through the real CLI, a list too big for the floor, contradictions."""

from __future__ import annotations

import csv
import io
import json

import pytest

from tests.bad_input_helpers import EXAMPLES, assert_named_failure, assert_success, output_files, room_shot, run_many, write_rgb

LISTS = {
    "unknown_class": "items:\n  - spaceship\n",
    "negative_size": "items:\n  - class: sofa\n    size: [2.0, -0.9, 0.8]\n",
    "zero_size": "items:\n  - class: sofa\n    size: [2.0, 0, 0.8]\n",
    "huge_count": "items:\n  - class: chair\n    count: 100000\n",
    "syntax": "items:\n  - class: sofa\n    size: [2.0, 0.9, 0.8]\n   - chair\n",
    "unknown_key": "items:\n  - class: sofa\n    colour: navy\n",
    "missing_ref": "items:\n  - sofa\nconstraints:\n  - {type: near, subject: sofa, target: piano}\n",
    "missing_mesh": "items:\n  - class: plant\n    mesh: meshes/fern.glb\n",
    "broken_mesh": "items:\n  - class: plant\n    mesh: meshes/broken.glb\n",
    "escaping_mesh": "items:\n  - class: plant\n    mesh: ../../outside.glb\n",
    "absolute_mesh": "items:\n  - class: plant\n    mesh: {outside}\n",
    "python_tag": "items: !!python/object/apply:os.system [\"touch {marker}\"]\n",
    "bad_mesh_axis": "items:\n  - class: plant\n    mesh: meshes/ok.obj\n    mesh_front: forward\n",
    "parallel_mesh_axes": "items:\n  - class: plant\n    mesh: meshes/ok.obj\n    mesh_front: +z\n    mesh_up: -z\n",
    "default_parallel_axis": "items:\n  - class: plant\n    mesh: meshes/ok.obj\n    mesh_up: +y\n",
    "mesh_axis_without_mesh": "items:\n  - class: plant\n    mesh_up: +y\n",
    "mesh_axis_typo": "items:\n  - class: plant\n    mesh: meshes/ok.obj\n    mesh_frnt: +x\n",
}

# name -> (error class, message regex); every message names the file and says what to change
EXPECTED = {
    "unknown_class": ("FurnitureListError", r"unknown_class.yaml, line 2, items\[0\]\.class: unknown class `spaceship`; .*give its size"),
    "negative_size": ("FurnitureListError", r"line 3, items\[0\]\.size: must be 3 positive lengths in metres .*got \[2\.0, -0\.9, 0\.8\]"),
    "zero_size": ("FurnitureListError", r"line 3, items\[0\]\.size: must be 3 positive lengths in metres .*got \[2\.0, 0, 0\.8\]"),
    "huge_count": ("FurnitureListError", r"line 3, items\[0\]\.count: 100000 is more than a list may hold \(1000 items\).*lower the count"),
    "syntax": ("FurnitureListError", r"syntax.yaml, line 4, column 4: YAML syntax error: .*check the indentation"),
    "unknown_key": ("FurnitureListError", r"line 3, items\[0\]\.colour: unknown key `colour`; did you mean `color`\?"),
    "missing_ref": ("FurnitureListError", r"line 4, constraints\[0\]\.target: `piano` names no item in this list; ids: sofa"),
    "missing_mesh": ("FurnitureListError", r"items\[0\]\.mesh: mesh file `meshes/fern.glb` does not exist \(looked for .*meshes/fern.glb\)"),
    "broken_mesh": ("MeshLoadError", r"meshes/broken.glb: cannot read the mesh .*export it again as GLB, OBJ or PLY"),
    "escaping_mesh": ("FurnitureListError", r"items\[0\]\.mesh: `\.\./\.\./outside.glb` leads outside the list's folder .*copy the mesh next to the list"),
    "absolute_mesh": ("FurnitureListError", r"items\[0\]\.mesh: `/.*outside.glb` leads outside the list's folder"),
    "python_tag": ("FurnitureListError", r"line 1, items: the YAML tag `tag:yaml.org,2002:python/object/apply:os.system` is not allowed; .*plain values only"),
    "bad_mesh_axis": ("FurnitureListError", r"bad_mesh_axis.yaml, line 4, items\[0\]\.mesh_front: must be one of \+x, -x, \+y, -y, \+z, -z \(the mesh file's axis that is the item's front\), got 'forward'"),
    "parallel_mesh_axes": ("FurnitureListError", r"line 4, items\[0\]\.mesh_front: `mesh_front: \+z` and `mesh_up: -z`: front \+z and up -z are parallel; the front must be perpendicular to the up"),
    "default_parallel_axis": ("FurnitureListError", r"line 4, items\[0\]\.mesh_up: `mesh_up: \+y`: front \+y and up \+y are parallel \(the default front of a \.obj file is \+y; give both keys\)"),
    "mesh_axis_without_mesh": ("FurnitureListError", r"line 3, items\[0\]\.mesh_up: `mesh_up` says how a `mesh` file is turned, but this entry has no `mesh`; add `mesh: FILE` or drop it"),
    "mesh_axis_typo": ("FurnitureListError", r"line 4, items\[0\]\.mesh_frnt: unknown key `mesh_frnt`; did you mean `mesh_front`\?"),
}

TOO_MANY = "items:\n  - sofa\n  - class: bed\n    count: 8\n"
CONTRADICTORY = (
    "items:\n  - sofa\n  - tv_stand\nconstraints:\n"
    "  - {type: distance, a: sofa, b: tv_stand, min: 3.0, max: 3.5}\n"
    "  - {type: near, subject: sofa, target: tv_stand, max: 0.3}\n"
)


@pytest.fixture(scope="module")
def photo(tmp_path_factory):
    return write_rgb(tmp_path_factory.mktemp("photo") / "room.png", room_shot().image)


@pytest.fixture(scope="module")
def list_runs(photo, tmp_path_factory):
    d = tmp_path_factory.mktemp("lists")
    lists = d / "a" / "b"
    (lists / "meshes").mkdir(parents=True)
    (lists / "meshes" / "broken.glb").write_bytes(b"glTF but not really\n" * 4)
    (lists / "meshes" / "ok.obj").write_text((EXAMPLES / "meshes" / "lounge_chair.obj").read_text())
    outside = d / "outside.glb"
    outside.write_bytes((lists / "meshes" / "broken.glb").read_bytes())
    marker = d / "pwned"
    for k, text in LISTS.items():
        (lists / f"{k}.yaml").write_text(text.replace("{outside}", str(outside)).replace("{marker}", str(marker)))
    args = [[photo, "--furniture", lists / f"{k}.yaml", "--out", d / "out" / k] for k in LISTS]
    res = {k: (r, d / "out" / k) for k, r in zip(LISTS, run_many(args))}
    return res, marker


@pytest.mark.parametrize("case", sorted(LISTS))
def test_bad_furniture_list_is_refused_by_name_with_no_outputs(list_runs, case):
    res, marker = list_runs
    cls, match = EXPECTED[case]
    assert_named_failure(res[case][0], cls, match, res[case][1])
    if case == "python_tag":
        assert not marker.exists(), "a !!python tag ran code"


@pytest.fixture(scope="module")
def floor_runs(photo, tmp_path_factory):
    """A list too big for the floor (alone, --strict, in a batch) and a list of contradictory constraints."""
    d = tmp_path_factory.mktemp("floor")
    (d / "too-many.yaml").write_text(TOO_MANY)
    (d / "contradictory.yaml").write_text(CONTRADICTORY)
    (d / "photos").mkdir()
    (d / "photos" / "room.png").write_bytes(photo.read_bytes())
    big = d / "too-many.yaml"
    sq = ["--square", "40mm"]  # room_shot's board: 40 mm squares with a margin of one, which is no standard sheet
    cases = {
        "fits_what_fits": [photo, "--furniture", big, "--out", d / "single", *sq],
        "strict": [photo, "--furniture", big, "--out", d / "strict", "--strict", *sq],
        "batch": ["batch", d / "photos", "--furniture", big, "--out", d / "batch", "--workers", "1", *sq],
        "contradictory": [photo, "--furniture", d / "contradictory.yaml", "--out", d / "contra", *sq],
    }
    outs = {"fits_what_fits": d / "single", "strict": d / "strict", "batch": d / "batch", "contradictory": d / "contra"}
    return {k: (r, outs[k]) for k, r in zip(cases, run_many(list(cases.values())))}


def test_floor_too_small_places_what_fits_and_names_the_rest(floor_runs):
    res, out = floor_runs["fits_what_fits"]
    assert_success(res, out)
    report = json.loads((out / "scene.json").read_text())["report"]
    unplaced = report["unplaced"]
    assert unplaced and report["placed"] + len(unplaced) == 9
    assert set(unplaced) <= {"sofa", *(f"bed-{i}" for i in range(1, 9))}
    assert all(report["unplaced_reasons"].get(u) for u in unplaced)
    assert f"{len(unplaced)} did not fit: {', '.join(unplaced)}" in res.stdout  # the summary line names them
    assert report["collisions"] == 0 and report["out_of_floor"] == 0
    # the batch names them too, in summary.csv
    res, out = floor_runs["batch"]
    assert res.rc == 0, res.stderr[-3000:]
    row = next(csv.DictReader(io.StringIO((out / "summary.csv").read_text())))
    assert row["status"] == "ok" and row["unplaced"].split() == unplaced


def test_strict_turns_items_that_do_not_fit_into_a_failure(floor_runs):
    res, out = floor_runs["strict"]
    assert_named_failure(res, "FurnitureDidNotFit",
                         r"room.png: \d of 9 items did not fit on the \d+\.\d m2 of floor: .*bed-\d.*shorten the list, or drop --strict", out)


def test_contradictory_constraints_are_reported_unsatisfied_not_raised(floor_runs):
    res, out = floor_runs["contradictory"]
    assert_success(res, out)
    report = json.loads((out / "scene.json").read_text())["report"]
    assert report["placed"] == 2
    assert report["unsatisfied"].get("distance", 0) >= 1
    assert report["residuals"]["distance"]["violated"] >= 1
