"""Networks installed into the user's model folder, never shipped in the repository.

A network from another project (its weights under its own licence) is
installed on the user's machine: its source file is taken from a local path
or downloaded from its upstream location, its sha256 checked, translated to
ONNX (:mod:`models.tflite_onnx`), and written with its licence and a model
card into ``<models_dir()>/<name>/``::

    model.onnx     the translated network: outputs ``scores`` (per-class logits) and ``classes`` (its class map)
    scores.onnx    the same network with ``scores`` only (about a fifth faster: no full-size resize and argmax)
    model.yaml     its card: provenance, sha256 of source and result, input, outputs, classes, measured figures
    LICENCE.md     the network's licence

The folder is ``$ARLAYOUT_MODELS`` when set, else ``$XDG_DATA_HOME/arlayout/models``
(``~/.local/share/arlayout/models`` by default). The card is also a model card
of :mod:`models.onnx` (``model``, ``input``, ``output``), so
:func:`models.onnx.load_card` reads it.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from models.errors import ChecksumMismatch, DownloadFailed, ModelSourceMissing, UnknownModel

__all__ = ["KNOWN_MODELS", "NetworkSource", "InstalledModel", "InstallResult", "models_dir", "install_model",
           "find_installed", "list_installed", "measure_agreement", "CARD_NAME", "MODEL_NAME", "SCORES_NAME",
           "LICENCE_NAME", "ADE20K_TOP31"]

CARD_NAME, MODEL_NAME, SCORES_NAME, LICENCE_NAME = "model.yaml", "model.onnx", "scores.onnx", "LICENCE.md"
DOWNLOAD_TIMEOUT_S = 30
MAX_DOWNLOAD_BYTES = 64 << 20


@dataclass(frozen=True)
class NetworkSource:
    """Where a network comes from and how to read it.

    Attributes
    ----------
    name : str
        Its name in the model folder and on the command line.
    filename : str
        The source file's name upstream.
    sha256 : str
        The source file's sha256 (hex); any other file is refused.
    repository, commit, path : str
        The upstream GitHub repository (owner/name), commit and path of the file.
    paper : str
    licence : str
        A line naming the licence.
    licence_notice : str
        Written as LICENCE.md when no licence file lies beside the source.
    classes : tuple of str
        Class names by output channel.
    input_size_wh : tuple of int
    scores_tensor : str
        The inner TFLite tensor exposed as the ``scores`` output.
    floor_classes : tuple of int
        Output channels that a layout counts as walkable floor.
    """

    name: str
    filename: str
    sha256: str
    repository: str
    commit: str
    path: str
    paper: str
    licence: str
    licence_notice: str
    classes: tuple
    input_size_wh: tuple
    scores_tensor: str
    floor_classes: tuple

    @property
    def url(self) -> str:
        """The file's raw download address at the recorded commit."""
        return f"https://raw.githubusercontent.com/{self.repository}/{self.commit}/{self.path}"


_MOSAIC_NOTICE = """\
# Licence of the ade20k-mosaic-r3 network

The network in this folder (`model.onnx`, translated from
`mobile_segmenter_r3_quant_argmax_uint8.tflite`) is MOSAIC R3 by the MLCommons
mobile working group, from the GitHub repository mlcommons/mobile_open at commit
86a873714efd6cb391c3a4751e3bb7b8f91b1449, path
vision/mosaic/models_and_checkpoints/R3/.

It is distributed under the MLCommons Association License, whose terms are the
Apache License, Version 2.0, unchanged: http://www.apache.org/licenses/LICENSE-2.0
(the full text is in the LICENSE file at the root of that repository).

arlayout did not make these weights and does not ship them: `arlayout models
install` fetched them and translated them to ONNX on this machine (weights
dequantised to float32, no other change). Unless required by applicable law or
agreed to in writing, the network is distributed on an "AS IS" BASIS, WITHOUT
WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
"""

ADE20K_TOP31 = ("other", "wall", "building", "sky", "floor", "tree", "ceiling", "road", "bed", "windowpane", "grass",
                "cabinet", "sidewalk", "person", "earth", "door", "table", "mountain", "plant", "curtain", "chair",
                "car", "water", "painting", "sofa", "shelf", "house", "sea", "mirror", "rug", "field", "armchair")
"""MOSAIC's 32 outputs: 0 other, then ADE20K's 31 most frequent classes."""

KNOWN_MODELS = {
    "ade20k-mosaic-r3": NetworkSource(
        name="ade20k-mosaic-r3",
        filename="mobile_segmenter_r3_quant_argmax_uint8.tflite",
        sha256="53a2151e0868d32c91139756efac2569e4e073d831aeb3e6232eceb52e134ef3",
        repository="mlcommons/mobile_open",
        commit="86a873714efd6cb391c3a4751e3bb7b8f91b1449",
        path="vision/mosaic/models_and_checkpoints/R3/mobile_segmenter_r3_quant_argmax_uint8.tflite",
        paper="Weijun Wang, Andrew Howard, MOSAIC: Mobile Segmentation via decoding Aggregated Information and "
              "encoded Context, 2021, arXiv 2112.11623",
        licence="MLCommons Association License (the Apache License 2.0 unchanged); see LICENCE.md beside this card",
        licence_notice=_MOSAIC_NOTICE,
        classes=ADE20K_TOP31,
        input_size_wh=(512, 512),
        scores_tensor="decoder/add",
        floor_classes=(4, 29),  # floor and rug: a rug is walkable floor for a layout
    ),
}
"""The networks :func:`install_model` knows, by name."""


@dataclass(frozen=True)
class InstalledModel:
    """A network in the model folder.

    Attributes
    ----------
    name : str
    folder : Path
    model_path : Path
        ``model.onnx`` (outputs ``scores`` and ``classes``).
    scores_path : Path
        ``scores.onnx`` (``scores`` only: what a segmenter runs).
    card_path, licence_path : Path
    card : dict
        The card as read from YAML.
    """

    name: str
    folder: Path
    model_path: Path
    scores_path: Path
    card_path: Path
    licence_path: Path
    card: dict

    def line(self) -> str:
        """One line for ``arlayout models list``."""
        m = self.card.get("metrics", {}).get("agreement_with_tflite", {})
        agree = m.get("min_pixel_fraction")
        what = f", agrees with TFLite on >= {100 * agree:.1f} % of pixels" if agree is not None else ""
        return f"{self.name}: {self.model_path} ({self.model_path.stat().st_size / 1e6:.1f} MB{what})"


@dataclass(frozen=True)
class InstallResult:
    """What :func:`install_model` did: ``installed_now`` is false when the same source was already installed."""

    model: InstalledModel
    installed_now: bool
    seconds: float

    def line(self) -> str:
        if not self.installed_now:
            return f"{self.model.name} is already installed from the same file: {self.model.folder}"
        return f"installed {self.model.name} into {self.model.folder} in {self.seconds:.1f} s"


def models_dir() -> Path:
    """The user's model folder: ``$ARLAYOUT_MODELS``, else ``$XDG_DATA_HOME/arlayout/models``, else ``~/.local/share/arlayout/models``."""
    env = os.environ.get("ARLAYOUT_MODELS", "").strip()
    if env:
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_DATA_HOME", "").strip()
    base = Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".local" / "share"  # the spec ignores relative values
    return base / "arlayout" / "models"


def _spec(name: str) -> NetworkSource:
    if name not in KNOWN_MODELS:
        raise UnknownModel(f"unknown network {name!r}; the networks that can be installed are: "
                           f"{', '.join(sorted(KNOWN_MODELS))}")
    return KNOWN_MODELS[name]


def _read_source(spec: NetworkSource, source) -> tuple:
    """(file bytes, the folder it came from) of a local path: the file itself or a folder holding it."""
    p = Path(source).expanduser()
    if p.is_dir():
        p = p / spec.filename
    if not p.is_file():
        raise ModelSourceMissing(
            f"{p} does not exist; pass the network's file {spec.filename} (or the folder holding it) to --from, "
            f"or leave --from out to download it from {spec.url}")
    return p.read_bytes(), p.parent


def _download(spec: NetworkSource, url: str) -> bytes:
    from urllib.error import HTTPError, URLError
    from urllib.request import urlopen

    try:
        with urlopen(url, timeout=DOWNLOAD_TIMEOUT_S) as resp:  # noqa: S310 - a fixed https address, or the caller's
            data = resp.read(MAX_DOWNLOAD_BYTES + 1)
    except (URLError, OSError, ValueError) as e:
        why = f"HTTP {e.code} {e.reason}" if isinstance(e, HTTPError) else getattr(e, "reason", e)
        raise DownloadFailed(
            f"cannot download {spec.name} from {url}: {why}; check the network connection, or "
            f"fetch {spec.filename} by other means and pass it with --from FILE") from None
    if len(data) > MAX_DOWNLOAD_BYTES:
        raise DownloadFailed(f"{url} sent more than {MAX_DOWNLOAD_BYTES:,} bytes: that is not {spec.filename}")
    return data


def _check_sha256(spec: NetworkSource, data: bytes, where: str) -> str:
    digest = hashlib.sha256(data).hexdigest()
    if digest != spec.sha256:
        raise ChecksumMismatch(
            f"{where} has sha256 {digest}, not {spec.sha256}: it is not {spec.name}'s {spec.filename} "
            f"(a different version, or a damaged copy); get the file from {spec.url}")
    return digest


def measure_agreement(model_path, reference_dir, *, threads: int = 2) -> dict:
    """Pixel agreement of the translated network's ``classes`` with the TFLite interpreter's class maps.

    Parameters
    ----------
    model_path : str or Path
        The ONNX model (input ``image``, output ``classes``).
    reference_dir : str or Path
        Pairs ``NAME.input512.png`` (RGB input) and ``NAME.classes.png``
        (uint8 class map of the TFLite interpreter).
    threads : int
        onnxruntime intra-op threads.

    Returns
    -------
    dict
        ``pixel_fraction`` (name -> agreeing fraction), ``min_pixel_fraction``,
        ``forward_ms_median`` (one image, after a warm-up run), ``n``; empty
        when the folder holds no pair.
    """
    import cv2
    import onnxruntime as ort

    pairs = sorted(Path(reference_dir).glob("*.input512.png"))
    pairs = [(p, p.with_name(p.name.replace(".input512.png", ".classes.png"))) for p in pairs]
    pairs = [(a, b) for a, b in pairs if b.is_file()]
    if not pairs:
        return {}
    so = ort.SessionOptions()
    so.intra_op_num_threads = int(threads)
    so.log_severity_level = 3
    sess = ort.InferenceSession(str(model_path), sess_options=so, providers=["CPUExecutionProvider"])
    fractions, ms = {}, []
    for k, (inp, ref) in enumerate(pairs):
        x = cv2.cvtColor(cv2.imread(str(inp), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB).astype(np.float32)[None]
        if k == 0:
            sess.run(["classes"], {"image": x})  # warm-up: the first run allocates
        t0 = time.perf_counter()
        classes = sess.run(["classes"], {"image": x})[0][0]
        ms.append(1000 * (time.perf_counter() - t0))
        truth = cv2.imread(str(ref), cv2.IMREAD_UNCHANGED)
        fractions[inp.name.replace(".input512.png", "")] = round(float(np.mean(classes == truth)), 5)
    return {"pixel_fraction": fractions, "min_pixel_fraction": min(fractions.values()),
            "forward_ms_median": round(float(np.median(ms)), 1), "n": len(fractions), "threads": int(threads)}


def _card(spec: NetworkSource, source_sha: str, source_bytes: int, model_bytes: bytes, scores_bytes: bytes,
          origin: str, convert_s: float, metrics: dict) -> dict:
    from models.tflite_onnx import OPSET

    w, h = spec.input_size_wh
    n = len(spec.classes)
    return {
        "name": spec.name,
        "model": MODEL_NAME,
        "scores_model": SCORES_NAME,
        "task": f"scene parsing, {n} classes (ADE20K's 31 most frequent and 0 = other)",
        "input": {"size_wh": [w, h], "color_order": "RGB", "layout": "NHWC", "scale": 1.0, "mean": [0.0, 0.0, 0.0],
                  "std": [1.0, 1.0, 1.0], "name": "image",
                  "note": f"float32 (batch, {h}, {w}, 3), RGB, raw 0-255 pixel values (no mean or scale: the graph "
                          "applies the TFLite input quantisation (x - 128) / 127.5 itself); the batch is free"},
        "output": {"kind": "class_logits", "floor_classes": list(spec.floor_classes), "name": "scores",
                   "layout": "NCHW", "shape": ["batch", n, h // 4, w // 4],
                   "note": "scores: the decoder's per-class logits before the argmax (TFLite tensor "
                           f"{spec.scores_tensor}), real values in float (not uint8 codes), >= 0 (ReLU); "
                           "softmax over the class axis gives class probabilities; scores_model has this "
                           "output alone (faster: no full-size resize and argmax)",
                   "classes": {"name": "classes", "dtype": "int32", "shape": ["batch", h, w],
                               "note": "the class map as the TFLite model gives it: the scores resized "
                                       "bilinearly to the input size, then the argmax"}},
        "flip_average": True,
        "classes": list(spec.classes),
        "provenance": {"repository": spec.repository, "commit": spec.commit, "path": spec.path, "url": spec.url,
                       "paper": spec.paper, "source_file": spec.filename, "source_sha256": source_sha,
                       "source_bytes": source_bytes, "installed_from": origin,
                       "converted_by": f"arlayout models.tflite_onnx (opset {OPSET}; weights dequantised to "
                                       "float32, activations in float)",
                       "result_sha256": hashlib.sha256(model_bytes).hexdigest(), "result_bytes": len(model_bytes),
                       "scores_model_sha256": hashlib.sha256(scores_bytes).hexdigest(),
                       "scores_model_bytes": len(scores_bytes)},
        "licence": spec.licence,
        "metrics": {"conversion_seconds": round(convert_s, 2), **(
            {"agreement_with_tflite": metrics} if metrics else
            {"agreement_with_tflite": "not measured at install (no reference/ folder beside the source file)"})},
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }


def _load_installed(folder: Path) -> InstalledModel | None:
    import yaml

    card_path, model_path, scores_path = folder / CARD_NAME, folder / MODEL_NAME, folder / SCORES_NAME
    if not (card_path.is_file() and model_path.is_file() and scores_path.is_file()):
        return None
    try:
        card = yaml.safe_load(card_path.read_text(encoding="utf-8"))
    except (yaml.YAMLError, OSError, UnicodeDecodeError):
        return None
    if not isinstance(card, dict):
        return None
    return InstalledModel(str(card.get("name", folder.name)), folder, model_path, scores_path, card_path,
                          folder / LICENCE_NAME, card)


def find_installed(name: str, folder=None) -> InstalledModel | None:
    """The installed network ``name``, or None when it is not (completely) installed.

    Parameters
    ----------
    name : str
        A name of :data:`KNOWN_MODELS`.
    folder : str or Path or None
        The model folder (default :func:`models_dir`).

    Raises
    ------
    UnknownModel
        When ``name`` is not a known network.
    """
    _spec(name)
    return _load_installed(Path(folder) / name if folder is not None else models_dir() / name)


def list_installed(folder=None) -> list:
    """Every installed network in the model folder (:func:`models_dir` by default), by name."""
    root = Path(folder) if folder is not None else models_dir()
    if not root.is_dir():
        return []
    found = (_load_installed(p) for p in sorted(root.iterdir()) if p.is_dir() and not p.name.startswith("."))
    return [m for m in found if m is not None]


def _write_folder(root: Path, name: str, files: dict) -> Path:
    """Write ``files`` (name -> bytes) as ``root/name/``, replacing any earlier one only once all are written."""
    root.mkdir(parents=True, exist_ok=True)
    final = root / name
    tmp = Path(tempfile.mkdtemp(prefix=f".{name}.tmp-", dir=root))
    try:
        os.chmod(tmp, 0o755)  # mkdtemp makes it private; the installed folder is read like any data folder
        for fname, data in files.items():
            (tmp / fname).write_bytes(data)
        old = None
        if final.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{name}.old-", dir=root))
            os.replace(final, old / name)
        os.replace(tmp, final)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
    return final


def install_model(name: str, source=None, *, folder=None, url: str | None = None, force: bool = False) -> InstallResult:
    """Install a known network: fetch its file, check its sha256, translate it to ONNX, write it with licence and card.

    Parameters
    ----------
    name : str
        A name of :data:`KNOWN_MODELS`, e.g. ``"ade20k-mosaic-r3"``.
    source : str or Path or None
        The source file, or a folder holding it (its ``LICENCE.md`` and
        ``reference/`` beside it are used when present); None downloads it.
    folder : str or Path or None
        The model folder (default :func:`models_dir`).
    url : str or None
        Download from this address instead of the upstream one (a mirror).
    force : bool
        Translate and write again even when the same source is installed.

    Returns
    -------
    InstallResult

    Raises
    ------
    UnknownModel, ModelSourceMissing, DownloadFailed, ChecksumMismatch
        Nothing is written then.
    ConversionError
        When the file cannot be translated.
    """
    from models.tflite_onnx import convert_tflite

    t0 = time.perf_counter()
    spec = _spec(name)
    root = Path(folder) if folder is not None else models_dir()
    data = src_dir = None
    if source is not None:
        data, src_dir = _read_source(spec, source)
        _check_sha256(spec, data, str(Path(source)))
    existing = _load_installed(root / name)
    if (existing is not None and not force
            and existing.card.get("provenance", {}).get("source_sha256") == spec.sha256):
        return InstallResult(existing, False, time.perf_counter() - t0)
    if data is None:
        where = url or spec.url
        data = _download(spec, where)
        _check_sha256(spec, data, where)
        origin = where
    else:
        origin = str((src_dir / spec.filename) if Path(source).is_dir() else Path(source).resolve())
    t1 = time.perf_counter()
    doc = f"{spec.name}: {spec.repository}@{spec.commit}:{spec.path}, translated by arlayout"
    model_bytes, scores_bytes = (
        convert_tflite(data, output_names={"SemanticPredictions": "classes"}, extra_outputs={"scores": spec.scores_tensor},
                       file_outputs=keep, doc=doc).SerializeToString() for keep in (True, False))
    convert_s = time.perf_counter() - t1
    metrics = {}
    if src_dir is not None and (src_dir / "reference").is_dir():
        with tempfile.TemporaryDirectory() as scratch:
            probe = Path(scratch) / MODEL_NAME
            probe.write_bytes(model_bytes)
            metrics = measure_agreement(probe, src_dir / "reference")
    licence_file = src_dir / LICENCE_NAME if src_dir is not None else None
    licence = (licence_file.read_bytes() if licence_file is not None and licence_file.is_file()
               else spec.licence_notice.encode("utf-8"))
    import yaml

    card = _card(spec, spec.sha256, len(data), model_bytes, scores_bytes, origin, convert_s, metrics)
    card_text = (f"# {spec.name}: installed by `arlayout models install`; not part of arlayout (see LICENCE.md)\n"
                 + yaml.safe_dump(card, sort_keys=False, allow_unicode=True))
    final = _write_folder(root, name, {MODEL_NAME: model_bytes, SCORES_NAME: scores_bytes, LICENCE_NAME: licence,
                                       CARD_NAME: card_text.encode("utf-8")})
    installed = InstalledModel(name, final, final / MODEL_NAME, final / SCORES_NAME, final / CARD_NAME,
                               final / LICENCE_NAME, card)
    return InstallResult(installed, True, time.perf_counter() - t0)
