"""scene.json records where its photo and custom meshes are, relative to its folder, with their sha256."""

import json
import shutil

import numpy as np
import pytest

from pipeline.rerender import MeshNotFound, PhotoMismatch, check_meshes, find_photo
from pipeline.scene import Placement, read_scene, replace, write_scene
from tests.pipeline.test_scene import _scene



def _sha(path):
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture
def project(tmp_path):
    """``A/photos/room.jpg``, ``A/meshes/chair.obj`` and ``A/out/room/scene.json`` naming both (absolute in memory)."""
    a = tmp_path / "A"
    (a / "photos").mkdir(parents=True)
    (a / "meshes").mkdir()
    photo = a / "photos" / "room.jpg"
    photo.write_bytes(b"not really a jpeg, but bytes with a sha256")
    mesh = a / "meshes" / "chair.obj"
    mesh.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    s = _scene()
    s = replace(s, photo={**s.photo, "sha256": _sha(photo), "path": str(photo)},
                placements=(replace(s.placements[0], mesh=str(mesh)), *s.placements[1:]))
    (a / "out" / "room").mkdir(parents=True)
    path = write_scene(s, a / "out" / "room" / "scene.json")
    return tmp_path, a, path, s


def test_paths_are_written_relative_to_the_folder_with_the_sha256(project):
    _, a, path, s = project
    d = json.loads(path.read_text())
    assert d["photo"]["path"] == "../../photos/room.jpg"
    assert d["photo"]["sha256"] == _sha(a / "photos" / "room.jpg")
    assert d["placements"][0]["mesh"] == "../../meshes/chair.obj"
    assert d["placements"][0]["mesh_sha256"] == _sha(a / "meshes" / "chair.obj")
    assert "mesh_sha256" not in d["placements"][1]
    back = read_scene(path)
    assert back == s  # read back absolute, where they are
    assert back.photo["path"] == str(a / "photos" / "room.jpg")
    assert back.placements[0].mesh == str(a / "meshes" / "chair.obj")


def test_a_folder_moved_with_what_it_names_still_finds_them(project, tmp_path):
    root, a, path, _ = project
    b = root / "B" / "deeper"
    shutil.move(str(a), str(b))
    scene_path = b / "out" / "room" / "scene.json"
    s = read_scene(scene_path)
    assert find_photo(scene_path, s.photo) == b / "photos" / "room.jpg"
    assert s.placements[0].mesh == str(b / "meshes" / "chair.obj")
    check_meshes(scene_path, s.placements)
    # written again elsewhere (arlayout render --out): relative to the new folder
    (root / "C").mkdir()
    again = write_scene(s, root / "C" / "scene.json")
    d = json.loads(again.read_text())
    assert d["photo"]["path"] == "../B/deeper/photos/room.jpg"
    assert d["placements"][0]["mesh"] == "../B/deeper/meshes/chair.obj"


def test_a_replaced_photo_is_a_mismatch_that_suggests_photo(project):
    _, a, path, _ = project
    (a / "photos" / "room.jpg").write_bytes(b"another photo")
    s = read_scene(path)
    with pytest.raises(PhotoMismatch, match=r"room\.jpg: is not the photo .*scene\.json was made from .*--photo PATH"):
        find_photo(path, s.photo)
    good = a / "elsewhere.jpg"
    good.write_bytes(b"not really a jpeg, but bytes with a sha256")
    assert find_photo(path, s.photo, photo=good) == good  # --photo for a moved photo


def test_a_missing_or_changed_mesh_is_named(project):
    _, a, path, _ = project
    s = read_scene(path)
    (a / "meshes" / "chair.obj").write_text("v 0 0 0\n")
    with pytest.raises(MeshNotFound, match=r"`chair-0`'s mesh .*chair\.obj has other bytes than when the scene was made"):
        check_meshes(path, s.placements)
    (a / "meshes" / "chair.obj").unlink()
    with pytest.raises(MeshNotFound, match=r"`chair-0`'s mesh .*chair\.obj is missing; move the mesh with the output folder"):
        check_meshes(path, s.placements)
    check_meshes(path, [Placement("p", "sofa", (1, 1, 1), (0, 0, 0), 0.0)])  # no mesh: nothing to check
    assert np.isfinite(s.camera.height_m)
