"""The editor's web app in-process (Starlette's TestClient): what it serves, and each refusal, the scene unchanged."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from edit_helpers import make_run

pytest.importorskip("starlette", reason="the edit extra (starlette) is not installed")
pytest.importorskip("httpx", reason="the test extra's httpx is not installed")

from starlette.testclient import TestClient  # noqa: E402

from pipeline.edit.app import MAX_BODY_BYTES, TOKEN_HEADER, create_app  # noqa: E402
from pipeline.edit.session import EditSession  # noqa: E402

TOKEN = "t0ken-for-the-tests-0123456789abcdef"
HOST = "127.0.0.1:8765"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    return make_run(tmp_path_factory.mktemp("edit-app"))


@pytest.fixture(scope="module")
def client(run_dir):
    session = EditSession(run_dir)  # photo and list found by name two folders up
    app = create_app(session, token=TOKEN, allowed_hosts=[HOST, "localhost:8765"])
    with TestClient(app, base_url=f"http://{HOST}") as c:
        c.session = session
        yield c


def _h(**extra):
    return {TOKEN_HEADER: TOKEN, **extra}


def _unchanged(client, run_dir, before):
    """The session is at the version it was, and scene.json has its bytes."""
    version, scene_bytes = before
    assert client.session.version == version
    assert (run_dir / "scene.json").read_bytes() == scene_bytes


def _before(client, run_dir):
    return client.session.version, (run_dir / "scene.json").read_bytes()


def test_the_page_its_files_and_the_state(client):
    r = client.get(f"/?token={TOKEN}")
    assert r.status_code == 200 and "editor.js" in r.text
    assert "arlayout_token" in r.headers["set-cookie"] and "samesite=strict" in r.headers["set-cookie"].lower()
    assert "default-src 'self'" in r.headers["content-security-policy"]
    js = client.get("/static/editor.js")  # the cookie set by the page carries the token
    assert js.status_code == 200 and "unproject" in js.text
    st = client.get("/api/state", headers=_h()).json()
    assert {p["id"] for p in st["pieces"]} == {"sofa", "coffee_table", "armchair", "book-1", "book-2", "book-3"}
    assert st["constraints_checked"] and st["furniture"] == "list.yaml" and st["constraints"][0]["label"].startswith("list.yaml, line 7")
    assert st["camera"]["size_wh"][0] == 960
    img = client.get("/api/preview.jpg", headers=_h())
    assert img.status_code == 200 and img.content[:2] == b"\xff\xd8"
    f = client.get("/files/plan.png", headers=_h())
    assert f.status_code == 200 and f.content[:4] == b"\x89PNG"


def test_requests_without_the_token_are_refused(client, run_dir):
    before = _before(client, run_dir)
    fresh = TestClient(client.app, base_url=f"http://{HOST}")  # no cookie
    assert fresh.get("/api/state").status_code == 403
    assert fresh.get("/api/state", headers={TOKEN_HEADER: "wrong"}).status_code == 403
    assert fresh.get("/?token=wrong").status_code == 403
    r = fresh.post("/api/drop", json={"id": "sofa", "xy_m": [0, 0], "yaw_rad": 0})
    assert r.status_code == 403 and "token" in r.json()["error"]
    # a POST needs the header or the query: the cookie alone does not do
    client.get(f"/?token={TOKEN}")
    assert client.post("/api/undo", json={}).status_code == 403
    _unchanged(client, run_dir, before)


def test_a_foreign_host_or_origin_is_refused(client, run_dir):
    before = _before(client, run_dir)
    r = client.get("/api/state", headers=_h(host="evil.example"))
    assert r.status_code == 400 and "Host" in r.json()["error"]
    r = client.post("/api/drop", headers=_h(origin="http://evil.example"), json={"id": "sofa", "xy_m": [0, 0], "yaw_rad": 0})
    assert r.status_code == 403 and "evil.example" in r.json()["error"]
    assert client.get("/api/state", headers=_h(origin="http://localhost:8765")).status_code == 200
    assert client.get("/api/state", headers=_h(**{"sec-fetch-site": "cross-site"})).status_code == 403
    _unchanged(client, run_dir, before)


@pytest.mark.parametrize("name", ["../room/scene.json", "..%2F..%2Flist.yaml", "%2Fetc%2Fpasswd", ".arlayout-done.json",
                                  "nothing.png", "sub/../../x"])
def test_no_path_leaves_the_run_folder(client, run_dir, name):
    before = _before(client, run_dir)
    r = client.get(f"/files/{name}", headers=_h())
    assert r.status_code == 404, r.text
    assert client.get(f"/static/{name}", headers=_h()).status_code == 404
    _unchanged(client, run_dir, before)


def test_session_file_path_refuses_names_outside_the_folder(client):
    from pipeline.edit import EditRefused

    for name in ("../list.yaml", "/etc/passwd", "a/../../b", ".hidden", "x\\..\\y", ""):
        with pytest.raises(EditRefused, match="is not a file of room/"):
            client.session.file_path(name)


@pytest.mark.parametrize("path, body, status, message", [
    ("/api/drop", b"{not json", 400, "not JSON"),
    ("/api/drop", b"[1, 2]", 400, "must be a JSON object"),
    ("/api/drop", json.dumps({"id": "sofa", "xy_m": [0, 0]}).encode(), 400, "missing field"),
    ("/api/drop", json.dumps({"id": "sofa", "xy_m": [0, 0], "yaw_rad": 0, "z": 1}).encode(), 400, "unknown field"),
    ("/api/drop", json.dumps({"id": "sofa", "xy_m": [0, "a"], "yaw_rad": 0}).encode(), 400, "xy_m"),
    ("/api/drop", b'{"id": "sofa", "xy_m": [NaN, 0], "yaw_rad": 0}', 400, "xy_m"),
    ("/api/drop", json.dumps({"id": "sofa", "xy_m": [1e6, 0], "yaw_rad": 0}).encode(), 400, "within 1000 m"),
    ("/api/drop", json.dumps({"id": "sofa", "xy_m": [0, 0], "yaw_rad": True}).encode(), 400, "yaw_rad"),
    ("/api/drop", json.dumps({"id": 3, "xy_m": [0, 0], "yaw_rad": 0}).encode(), 400, "`id`"),
    ("/api/drop", json.dumps({"id": "piano", "xy_m": [0, 0], "yaw_rad": 0}).encode(), 409, "not in the scene"),
    ("/api/delete", json.dumps({"id": "piano"}).encode(), 409, "not in the scene"),
    ("/api/add", json.dumps({"class": "spaceship"}).encode(), 409, "not a class of the catalogue"),
    ("/api/add", json.dumps({"class": "book"}).encode(), 409, "small object"),
    ("/api/add", json.dumps({"class": ["sofa"]}).encode(), 400, "`class`"),
    ("/api/undo", json.dumps({"steps": 2}).encode(), 400, "unknown field"),
    ("/api/drop", b"\xff\xfe", 400, "not JSON"),
])
def test_malformed_bodies_are_refused_with_the_reason(client, run_dir, path, body, status, message):
    before = _before(client, run_dir)
    r = client.post(path, headers=_h(**{"content-type": "application/json"}), content=body)
    assert r.status_code == status, r.text
    assert message in r.json()["error"]
    _unchanged(client, run_dir, before)


def test_oversized_bodies_are_refused(client, run_dir):
    before = _before(client, run_dir)
    big = json.dumps({"id": "sofa", "xy_m": [0, 0], "yaw_rad": 0, "pad": "x" * MAX_BODY_BYTES}).encode()
    r = client.post("/api/drop", headers=_h(), content=big)
    assert r.status_code == 413 and "at most" in r.json()["error"]

    def chunks():  # no Content-Length: the limit holds while reading
        for _ in range(4):
            yield b" " * (MAX_BODY_BYTES // 2)
        yield b"{}"

    r = client.post("/api/undo", headers=_h(), content=chunks())
    assert r.status_code == 400 and "more than" in r.json()["error"]
    r = client.post("/api/undo", headers=_h(**{"content-length": "abc"}), content=b"{}")
    assert r.status_code == 400
    _unchanged(client, run_dir, before)


def test_drop_turn_undo_redo_add_delete_then_save(client, run_dir):
    s = client.session
    sofa = next(p for p in s.placements if p.id == "sofa")
    # turned a little where it stands, or (against a wall, where a corner would cross it) a little way off first
    for off in [(0.0, 0.0)] + [(0.3 * math.cos(a), 0.3 * math.sin(a)) for a in np.linspace(0, 2 * math.pi, 8, endpoint=False)]:
        xy = (sofa.pos_m[:2] + np.array(off)).tolist()
        r = client.post("/api/drop", headers=_h(), json={"id": "sofa", "xy_m": xy, "yaw_rad": sofa.yaw_rad + 0.1})
        if r.status_code == 200:
            break
        assert r.status_code == 409 and "cannot go there" in r.json()["error"], r.text
        assert next(p for p in s.placements if p.id == "sofa") == sofa  # a refused drop changes nothing
    assert r.status_code == 200, r.text
    st = r.json()
    assert "sofa" in st["moved"] and st["can_undo"] and not st["saved"]
    new = next(p for p in st["pieces"] if p["id"] == "sofa")
    assert new["yaw_rad"] == pytest.approx(sofa.yaw_rad + 0.1) and new["pos_m"][:2] == pytest.approx(xy)
    assert client.post("/api/undo", headers=_h(), json={}).json()["can_redo"]
    assert next(p for p in s.placements if p.id == "sofa") == sofa
    assert client.post("/api/redo", headers=_h(), json={}).json()["done"]
    r = client.post("/api/add", headers=_h(), json={"class": "Side table"})
    assert r.status_code == 200 and r.json()["added"] == "side_table"
    assert r.json()["problems"] == [] or all("overlap" not in q for q in r.json()["problems"])
    r = client.post("/api/delete", headers=_h(), json={"id": "coffee_table"})
    assert r.json()["removed"] == ["book-1", "book-2", "book-3", "coffee_table"]
    assert r.json()["unmet"] == [] and r.json()["constraints"] == []  # its constraint went with it
    old_composite = (run_dir / "composite.png").read_bytes()
    r = client.post("/api/save", headers=_h(), json={})
    assert r.status_code == 200, r.text
    assert r.json()["saved"] and "composite.png" in r.json()["save"]["written"]
    from pipeline.scene import read_scene

    saved = read_scene(run_dir / "scene.json")
    assert {p.id for p in saved.placements} == {"sofa", "armchair", "side_table"}
    assert saved.report["edited"] is True and saved.report["collisions"] == 0
    assert (run_dir / "composite.png").read_bytes() != old_composite
    assert not list(run_dir.glob("*.prev"))
    # the preview follows the session
    assert np.frombuffer(client.get("/api/preview.jpg", headers=_h()).content, np.uint8).size > 1000


def test_allowed_hosts_and_binding():
    from pipeline.edit.server import EditorUnavailable, allowed_hosts, bind

    assert allowed_hosts("0.0.0.0", 9) == ["0.0.0.0:9"]
    assert allowed_hosts("::1", 9) == ["127.0.0.1:9", "localhost:9", "[::1]:9"]
    sock = bind("127.0.0.1", 0)
    try:
        with pytest.raises(EditorUnavailable, match="cannot listen on 127.0.0.1"):
            bind("127.0.0.1", sock.getsockname()[1])
    finally:
        sock.close()
