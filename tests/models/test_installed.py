"""models.installed and `arlayout models`: install, list, find; bad sha256, missing file, unknown name, no download.

Installs go into a temporary ARLAYOUT_MODELS. Downloads are served by a local HTTP server on 127.0.0.1
(the real download code, a real socket), and an unreachable address is a closed local port.
"""

import hashlib
import http.server
import shutil
import socket
import threading
from pathlib import Path

import pytest

import cli
from models.errors import ChecksumMismatch, DownloadFailed, ModelSourceMissing, UnknownModel
from models.installed import (ADE20K_TOP31, KNOWN_MODELS, find_installed, install_model, list_installed,
                              models_dir)

ROOT = Path(__file__).resolve().parents[2]
NET = ROOT.parent / "shared" / "models" / "ade20k-mosaic-r3"
NAME = "ade20k-mosaic-r3"
SPEC = KNOWN_MODELS[NAME]
TFLITE = NET / SPEC.filename

needs_net = pytest.mark.skipif(not TFLITE.is_file(), reason=f"the MOSAIC R3 TFLite file is not in {NET}")


@pytest.fixture(scope="module")
def installed_root(tmp_path_factory):
    """One install from ../shared for the module (it translates the network: seconds)."""
    if not TFLITE.is_file():
        pytest.skip(f"the MOSAIC R3 TFLite file is not in {NET}")
    root = tmp_path_factory.mktemp("models")
    res = install_model(NAME, TFLITE, folder=root)
    assert res.installed_now
    return root


@pytest.fixture
def env_models(tmp_path, monkeypatch):
    root = tmp_path / "models"
    monkeypatch.setenv("ARLAYOUT_MODELS", str(root))
    return root


def test_models_dir_follows_arlayout_models_then_xdg_then_home(monkeypatch, tmp_path):
    monkeypatch.setenv("ARLAYOUT_MODELS", str(tmp_path / "a"))
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    assert models_dir() == tmp_path / "a"
    monkeypatch.delenv("ARLAYOUT_MODELS")
    assert models_dir() == tmp_path / "xdg" / "arlayout" / "models"
    monkeypatch.setenv("XDG_DATA_HOME", "relative/ignored")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert models_dir() == tmp_path / "home" / ".local" / "share" / "arlayout" / "models"


@needs_net
def test_install_writes_model_card_and_licence(installed_root):
    from models.onnx import load_card

    m = find_installed(NAME, folder=installed_root)
    assert m is not None and m.folder == installed_root / NAME
    assert sorted(p.name for p in m.folder.iterdir()) == ["LICENCE.md", "model.onnx", "model.yaml", "scores.onnx"]
    assert m.licence_path.read_bytes() == (NET / "LICENCE.md").read_bytes()
    prov = m.card["provenance"]
    assert prov["source_sha256"] == SPEC.sha256 == hashlib.sha256(TFLITE.read_bytes()).hexdigest()
    assert prov["result_sha256"] == hashlib.sha256(m.model_path.read_bytes()).hexdigest()
    assert prov["scores_model_sha256"] == hashlib.sha256(m.scores_path.read_bytes()).hexdigest()
    assert (prov["repository"], prov["commit"]) == ("mlcommons/mobile_open", "86a873714efd6cb391c3a4751e3bb7b8f91b1449")
    assert m.card["classes"] == list(ADE20K_TOP31) and len(ADE20K_TOP31) == 32
    assert (ADE20K_TOP31[1], ADE20K_TOP31[4], ADE20K_TOP31[29], ADE20K_TOP31[31]) == ("wall", "floor", "rug", "armchair")
    agree = m.card["metrics"]["agreement_with_tflite"]
    assert agree["n"] == 3 and agree["min_pixel_fraction"] >= 0.98
    card = load_card(m.card_path)  # the card is also a models.onnx model card
    assert card.model_path == m.model_path and card.output_name == "scores" and card.floor_classes == (4, 29)
    assert card.size_wh == (512, 512) and card.layout == "NHWC" and card.scale == 1.0


@needs_net
def test_installed_network_runs_in_onnxruntime(installed_root):
    import numpy as np
    import onnxruntime as ort

    m = find_installed(NAME, folder=installed_root)
    sess = ort.InferenceSession(str(m.model_path), providers=["CPUExecutionProvider"])
    x = np.random.default_rng(0).uniform(0, 255, (1, 512, 512, 3)).astype(np.float32)
    classes, scores = sess.run(["classes", "scores"], {"image": x})
    assert classes.shape == (1, 512, 512) and scores.shape == (1, 32, 128, 128)
    fast = ort.InferenceSession(str(m.scores_path), providers=["CPUExecutionProvider"])
    assert [o.name for o in fast.get_outputs()] == ["scores"]
    assert np.array_equal(fast.run(None, {"image": x})[0], scores)


@needs_net
def test_list_and_the_second_install_is_skipped(installed_root):
    assert [m.name for m in list_installed(installed_root)] == [NAME]
    before = (installed_root / NAME / "model.yaml").read_bytes()
    res = install_model(NAME, NET, folder=installed_root)  # a folder holding the file works too
    assert not res.installed_now and "already installed" in res.line()
    assert (installed_root / NAME / "model.yaml").read_bytes() == before


def test_list_of_an_empty_or_missing_folder(tmp_path):
    assert list_installed(tmp_path / "none") == []
    (tmp_path / "half" / NAME).mkdir(parents=True)  # a folder without a card is not an installed network
    assert list_installed(tmp_path / "half") == [] and find_installed(NAME, folder=tmp_path / "half") is None


def test_unknown_name_is_refused(tmp_path):
    with pytest.raises(UnknownModel, match="unknown network 'ade20k-nope'.*ade20k-mosaic-r3"):
        install_model("ade20k-nope", folder=tmp_path)
    with pytest.raises(UnknownModel, match="unknown network"):
        find_installed("ade20k-nope", folder=tmp_path)
    assert not tmp_path.joinpath("ade20k-nope").exists()


def test_missing_file_is_refused(tmp_path):
    with pytest.raises(ModelSourceMissing, match="does not exist; pass the network's file"):
        install_model(NAME, tmp_path / "nothing.tflite", folder=tmp_path / "models")
    with pytest.raises(ModelSourceMissing, match=SPEC.filename):  # a folder without the file
        install_model(NAME, tmp_path, folder=tmp_path / "models")
    assert not (tmp_path / "models").exists()


@needs_net
def test_bad_sha256_is_refused_and_nothing_written(tmp_path, installed_root):
    bad = tmp_path / SPEC.filename
    data = bytearray(TFLITE.read_bytes())
    data[1000] ^= 0xFF
    bad.write_bytes(bytes(data))
    with pytest.raises(ChecksumMismatch, match=f"sha256 [0-9a-f]{{64}}, not {SPEC.sha256}"):
        install_model(NAME, bad, folder=tmp_path / "models")
    assert not (tmp_path / "models").exists()
    # an installed network stays as it was when a bad file is offered
    before = (installed_root / NAME / "model.onnx").read_bytes()
    with pytest.raises(ChecksumMismatch):
        install_model(NAME, bad, folder=installed_root, force=True)
    assert (installed_root / NAME / "model.onnx").read_bytes() == before


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_unreachable_download_is_a_named_error(tmp_path):
    url = f"http://127.0.0.1:{_closed_port()}/{SPEC.filename}"
    with pytest.raises(DownloadFailed, match="cannot download ade20k-mosaic-r3 from .*--from FILE"):
        install_model(NAME, folder=tmp_path / "models", url=url)
    assert not (tmp_path / "models").exists()


@pytest.fixture
def http_folder(tmp_path):
    """A local HTTP server on 127.0.0.1 serving tmp_path/www; yields (folder, base URL)."""
    www = tmp_path / "www"
    www.mkdir()

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def __init__(self, *a, **k):
            super().__init__(*a, directory=str(www), **k)

        def log_message(self, *a):
            pass

    srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Quiet)
    t = threading.Thread(target=srv.serve_forever, daemon=True)
    t.start()
    yield www, f"http://127.0.0.1:{srv.server_address[1]}"
    srv.shutdown()
    srv.server_close()


def test_downloaded_file_with_a_wrong_sha256_is_refused(tmp_path, http_folder):
    www, base = http_folder
    (www / SPEC.filename).write_bytes(b"TFL3 but not the network")
    with pytest.raises(ChecksumMismatch, match="is not ade20k-mosaic-r3's"):
        install_model(NAME, folder=tmp_path / "models", url=f"{base}/{SPEC.filename}")
    with pytest.raises(DownloadFailed, match="HTTP 404"):
        install_model(NAME, folder=tmp_path / "models", url=f"{base}/missing.tflite")
    assert not (tmp_path / "models").exists()


def test_a_download_larger_than_any_network_is_refused(tmp_path, http_folder, monkeypatch):
    import models.installed as inst

    www, base = http_folder
    (www / "big.bin").write_bytes(bytes(4096))
    monkeypatch.setattr(inst, "MAX_DOWNLOAD_BYTES", 1024)
    with pytest.raises(DownloadFailed, match="sent more than"):
        install_model(NAME, folder=tmp_path / "models", url=f"{base}/big.bin")


@needs_net
def test_install_by_download(tmp_path, http_folder):
    www, base = http_folder
    shutil.copy(TFLITE, www / SPEC.filename)
    url = f"{base}/{SPEC.filename}"
    res = install_model(NAME, folder=tmp_path / "models", url=url)
    assert res.installed_now
    card = res.model.card
    assert card["provenance"]["installed_from"] == url
    # no reference images beside a download: the card says the agreement was not measured
    assert "not measured" in card["metrics"]["agreement_with_tflite"]
    assert "Apache License" in res.model.licence_path.read_text()


# --- the command line ------------------------------------------------------------------------------------------------


def test_cli_unknown_name_missing_file_and_empty_list(env_models, tmp_path, capsys):
    assert cli.main(["models", "install", "ade20k-nope"]) == 1
    assert "UnknownModel" in capsys.readouterr().err
    assert cli.main(["models", "install", NAME, "--from", str(tmp_path / "no.tflite")]) == 1
    err = capsys.readouterr().err
    assert "ModelSourceMissing" in err and "--from" in err
    assert cli.main(["models", "list"]) == 0
    out = capsys.readouterr().out
    assert f"no network installed in {env_models}" in out and f"arlayout models install {NAME}" in out


@needs_net
def test_cli_bad_sha256(env_models, tmp_path, capsys):
    bad = tmp_path / "bad.tflite"
    bad.write_bytes(TFLITE.read_bytes()[:-1])
    assert cli.main(["models", "install", NAME, "--from", str(bad)]) == 1
    err = capsys.readouterr().err
    assert "ChecksumMismatch" in err and SPEC.url in err
    assert not env_models.exists()


@needs_net
def test_cli_install_and_list(env_models, capsys):
    assert cli.main(["models", "install", NAME, "--from", str(TFLITE)]) == 0
    assert f"installed {NAME} into {env_models / NAME}" in capsys.readouterr().out
    assert cli.main(["models", "list"]) == 0
    out = capsys.readouterr().out
    assert f"{NAME}: {env_models / NAME / 'model.onnx'}" in out and "agrees with TFLite" in out
    assert cli.main(["models", "install", NAME, "--from", str(TFLITE)]) == 0
    assert "already installed" in capsys.readouterr().out
