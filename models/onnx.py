"""A generic ONNX floor segmenter driven by a model card, and the ``auto`` segmenter.

A model card is a YAML file beside the ``.onnx`` that says how to feed the
network and read its output::

    model: floor.onnx              # path relative to the card
    input:
      size_wh: [256, 192]          # the network's input size (the photo is resized to it)
      color_order: RGB             # or BGR
      layout: NCHW                 # or NHWC
      scale: 0.00392156862745098   # pixel value multiplier before mean/std (1/255)
      mean: [0.485, 0.456, 0.406]
      std: [0.229, 0.224, 0.225]
      name: image                  # optional: the input's name (default: the first input)
    output:
      kind: probability            # probability | logit | class_logits | class_probabilities | labels
      floor_classes: [0]           # which classes count as floor (class outputs; 0-based)
      name: floor_prob             # optional (default: the first output)
    flip_average: true             # optional (default true): average the output on the photo and its mirror image
    provenance: ...
    licence: ...
    metrics: {...}

``probability``/``logit`` outputs are one channel ``(1, 1, h, w)`` or
``(1, h, w)``; ``class_logits`` are ``(1, C, h, w)`` (softmax over C; an
ADE20K network exported by a user has floor at class 3, 0-based);
``class_probabilities`` likewise without the softmax; ``labels`` are
``(1, h, w)`` integers. With ``layout: NHWC`` outputs are read channels-last.

With ``flip_average`` (the default) the network also sees the photo
mirrored left to right, and its floor probability is the mean of the two
answers (the second mirrored back): a floor has no handedness, and the
mean is steadier than either answer. Where the network's batch size is
free both go in one run, otherwise in two.

:class:`OnnxSegmenter` (registry name ``"onnx"``) runs any such model and
applies the geometric priors (beyond the horizon is not floor, the board is
floor). :class:`AutoSegmenter` (``"auto"``) runs the model, checks that its
output is plausible, and refines it with GrabCut initialised from the
model's probabilities; it falls back to GrabCut alone (initialised from the
priors) when the model file is missing or its output is implausible, and says
which ran and why in ``Segmentation.info["auto"]``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from models.errors import ModelCardError, PriorsError
from models.segment import Priors, Segmentation, check_image

__all__ = ["DEFAULT_CARD", "ModelCard", "load_card", "OnnxSegmenter", "AutoSegmenter", "Plausibility",
           "check_plausible"]

DEFAULT_CARD = Path(__file__).resolve().parent / "floor.yaml"
"""The shipped model's card (``models/floor.yaml`` beside ``models/floor.onnx``)."""

OUTPUT_KINDS = ("probability", "logit", "class_logits", "class_probabilities", "labels")


@dataclass(frozen=True)
class ModelCard:
    """What a model card says (see the module docstring for the YAML)."""

    card_path: Path
    model_path: Path
    size_wh: tuple
    color_order: str = "RGB"
    layout: str = "NCHW"
    scale: float = 1.0 / 255.0
    mean: tuple = (0.0, 0.0, 0.0)
    std: tuple = (1.0, 1.0, 1.0)
    input_name: str | None = None
    output_kind: str = "probability"
    floor_classes: tuple = (0,)
    output_name: str | None = None
    name: str = "onnx"
    provenance: str = ""
    licence: str = ""
    metrics: dict = field(default_factory=dict)
    flip_average: bool = True


def _field(d, key, where, types, default=None, required=False):
    if key not in d:
        if required:
            raise ModelCardError(f"{where}: the card has no `{key}`; add it (see models/onnx.py for the format)")
        return default
    v = d[key]
    if not isinstance(v, types):
        raise ModelCardError(f"{where}: `{key}` must be {types}, got {v!r}")
    return v


def load_card(card_path) -> ModelCard:
    """Read and check a model card.

    Parameters
    ----------
    card_path : str or Path
        The card's YAML file; ``model`` in it is relative to the card.

    Returns
    -------
    ModelCard

    Raises
    ------
    ModelCardError
        When the card is missing, not a mapping, lacks a field or has a wrong one.
    """
    import yaml  # PyYAML: only to read the card

    p = Path(card_path)
    if not p.is_file():
        raise ModelCardError(f"model card {p} does not exist; pass the .yaml beside the .onnx (--segmenter-model)")
    try:
        d = yaml.safe_load(p.read_text(encoding="utf-8"))
    except yaml.YAMLError as e:
        raise ModelCardError(f"model card {p} is not valid YAML: {e}") from None
    if not isinstance(d, dict):
        raise ModelCardError(f"model card {p} must be a YAML mapping with `model`, `input` and `output`")
    where = str(p)
    model = _field(d, "model", where, str, required=True)
    inp = _field(d, "input", where, dict, required=True)
    out = _field(d, "output", where, dict, required=True)
    size = _field(inp, "size_wh", where + " input", (list, tuple), required=True)
    if len(size) != 2 or not all(isinstance(v, int) and v >= 8 for v in size):
        raise ModelCardError(f"{where}: `input.size_wh` must be two integers >= 8 (width, height), got {size!r}")
    order = str(_field(inp, "color_order", where + " input", str, "RGB")).upper()
    if order not in ("RGB", "BGR"):
        raise ModelCardError(f"{where}: `input.color_order` must be RGB or BGR, got {order!r}")
    layout = str(_field(inp, "layout", where + " input", str, "NCHW")).upper()
    if layout not in ("NCHW", "NHWC"):
        raise ModelCardError(f"{where}: `input.layout` must be NCHW or NHWC, got {layout!r}")
    mean = _field(inp, "mean", where + " input", (list, tuple), [0.0, 0.0, 0.0])
    std = _field(inp, "std", where + " input", (list, tuple), [1.0, 1.0, 1.0])
    if len(mean) != 3 or len(std) != 3 or any(float(s) == 0 for s in std):
        raise ModelCardError(f"{where}: `input.mean` and `input.std` must be 3 numbers each (std non-zero)")
    kind = _field(out, "kind", where + " output", str, "probability")
    if kind not in OUTPUT_KINDS:
        raise ModelCardError(f"{where}: `output.kind` must be one of {OUTPUT_KINDS}, got {kind!r}")
    classes = _field(out, "floor_classes", where + " output", (list, tuple), [0])
    if not classes or not all(isinstance(c, int) and c >= 0 for c in classes):
        raise ModelCardError(f"{where}: `output.floor_classes` must be a non-empty list of 0-based class indices")
    return ModelCard(
        card_path=p.resolve(),
        model_path=(p.parent / model).resolve(),
        size_wh=(int(size[0]), int(size[1])),
        color_order=order,
        layout=layout,
        scale=float(_field(inp, "scale", where + " input", (int, float), 1.0 / 255.0)),
        mean=tuple(float(v) for v in mean),
        std=tuple(float(v) for v in std),
        input_name=_field(inp, "name", where + " input", str),
        output_kind=kind,
        floor_classes=tuple(int(c) for c in classes),
        output_name=_field(out, "name", where + " output", str),
        name=str(d.get("name", "onnx")),
        provenance=str(d.get("provenance", "")),
        licence=str(d.get("licence", "")),
        metrics=dict(d.get("metrics") or {}),
        flip_average=_field(d, "flip_average", where, bool, True),
    )


def _ort():
    try:
        import onnxruntime as ort
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ModelCardError("the onnx segmenter needs onnxruntime: pip install onnxruntime") from e
    return ort


def _board_and_horizon(shape_hw, priors: Priors | None):
    """(board mask (H, W) bool, floor-side distance map (H, W) float32 or None) at full resolution."""
    from models.grabcut import _fill_polys, _floor_distance_map

    board = _fill_polys(shape_hw, priors.sure_floor_px if priors is not None else ()).astype(bool)
    return board, _floor_distance_map(shape_hw, priors)


class OnnxSegmenter:
    """Floor segmenter running an ONNX network described by a model card.

    Parameters
    ----------
    card : str or Path
        The model card; the shipped model's by default (:data:`DEFAULT_CARD`).
    threads : int
        onnxruntime intra-op threads.
    hole_max_frac : float
        Holes in the mask smaller than this fraction of the image are filled.
    keep : {"auto", "all", "component"}
        The mask keeps all the floor, or only the connected region holding
        the board (the largest without one); ``"auto"``
        (:func:`models.grabcut.resolve_keep`): all of it with priors, the
        largest region without.
    horizon_margin_frac : float
        Probability is set to 0 beyond the horizon by this fraction of the height.
    flip_average : bool or None
        Average the network's output on the photo and on its mirror image;
        None takes the card's ``flip_average`` (true unless the card says otherwise).

    Raises
    ------
    ModelCardError
        When the card or its ``.onnx`` is missing or malformed.
    """

    name = "onnx"

    def __init__(self, card=DEFAULT_CARD, *, threads: int = 2, hole_max_frac: float = 0.002, keep: str = "auto",
                 horizon_margin_frac: float = 0.02, flip_average: bool | None = None):
        self.card = load_card(card)
        if not self.card.model_path.is_file():
            raise ModelCardError(
                f"the model file {self.card.model_path} named by {self.card.card_path} does not exist; "
                "train it (python -m models.training.train_floor) or fix `model` in the card"
            )
        ort = _ort()
        so = ort.SessionOptions()
        so.intra_op_num_threads = int(threads)
        so.inter_op_num_threads = 1
        so.log_severity_level = 3
        try:
            self._sess = ort.InferenceSession(str(self.card.model_path), sess_options=so,
                                              providers=["CPUExecutionProvider"])
        except Exception as e:  # onnxruntime raises its own types for corrupt files
            raise ModelCardError(f"onnxruntime cannot load {self.card.model_path}: {e}") from None
        self._in = self.card.input_name or self._sess.get_inputs()[0].name
        self._out = self.card.output_name or self._sess.get_outputs()[0].name
        self.flip_average = self.card.flip_average if flip_average is None else bool(flip_average)
        batch = next(i.shape for i in self._sess.get_inputs() if i.name == self._in)
        # a batch dimension that is not a fixed number takes the photo and its mirror image in one run
        self._batch_of_two = bool(batch) and not isinstance(batch[0], int)
        self.hole_max_frac = float(hole_max_frac)
        from models.grabcut import check_keep

        self.keep = check_keep(keep)
        self.horizon_margin_frac = float(horizon_margin_frac)

    def _input(self, small_rgb: np.ndarray) -> np.ndarray:
        c = self.card
        x = small_rgb[..., ::-1] if c.color_order == "BGR" else small_rgb
        x = (x.astype(np.float32) * np.float32(c.scale) - np.asarray(c.mean, np.float32)) / np.asarray(c.std, np.float32)
        x = x[None] if c.layout == "NHWC" else x.transpose(2, 0, 1)[None]
        return np.ascontiguousarray(x, dtype=np.float32)

    def _probability(self, out: np.ndarray) -> np.ndarray:
        """The network output (batch of one) as a floor probability (h, w) float32."""
        c = self.card
        y = np.asarray(out)
        if y.ndim >= 3 and y.shape[0] == 1:
            y = y[0]
        if c.output_kind == "labels":
            if y.ndim == 3 and y.shape[0] == 1:
                y = y[0]
            return np.isin(y.astype(np.int64), c.floor_classes).astype(np.float32)
        if y.ndim == 3 and c.layout == "NHWC":
            y = np.moveaxis(y, -1, 0)
        if y.ndim == 2:
            y = y[None]
        if y.ndim != 3:
            raise ModelCardError(f"{c.card_path}: the model's output has shape {np.shape(out)}; expected (1, C, h, w)")
        y = y.astype(np.float32)
        if c.output_kind == "probability":
            return np.clip(y[0], 0, 1)
        if c.output_kind == "logit":
            return (1.0 / (1.0 + np.exp(-y[0]))).astype(np.float32)
        if max(c.floor_classes) >= y.shape[0]:
            raise ModelCardError(f"{c.card_path}: `floor_classes` {list(c.floor_classes)} out of range for "
                                 f"{y.shape[0]} output classes")
        if c.output_kind == "class_logits":
            y = np.exp(y - y.max(axis=0, keepdims=True))
            y /= y.sum(axis=0, keepdims=True)
        return np.clip(y[list(c.floor_classes)].sum(axis=0), 0, 1).astype(np.float32)

    def predict_small(self, image_rgb: np.ndarray) -> np.ndarray:
        """The network's floor probability at its input size, (h, w) float32, without priors."""
        img = check_image(image_rgb)
        w, h = self.card.size_wh
        small = cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA) if img.shape[:2] != (h, w) else img
        x = self._input(small)
        if not self.flip_average:
            return self._probability(self._sess.run([self._out], {self._in: x})[0])
        x_flip = np.ascontiguousarray(x[:, :, :, ::-1] if self.card.layout == "NCHW" else x[:, :, ::-1])
        if self._batch_of_two:
            out = self._sess.run([self._out], {self._in: np.concatenate([x, x_flip])})[0]
            a, b = out[:1], out[1:2]
        else:
            a = self._sess.run([self._out], {self._in: x})[0]
            b = self._sess.run([self._out], {self._in: x_flip})[0]
        p, q = self._probability(a), self._probability(b)
        return (0.5 * (p + q[:, ::-1])).astype(np.float32)

    def segment(self, image_rgb: np.ndarray, priors: Priors | None = None) -> Segmentation:
        """Segment the floor of ``image_rgb``.

        Parameters
        ----------
        image_rgb : ndarray of shape (H, W, 3), uint8
        priors : Priors or None
            In the pixel coordinates of ``image_rgb``.

        Returns
        -------
        Segmentation
            ``probability`` (H, W) float32 (the network's output brought to
            full size bilinearly, zero beyond the horizon, one on the board),
            ``mask`` (H, W) bool (``prob > 0.5``, small holes filled; see
            ``keep``), ``info`` with ``model``,
            ``input_size_wh``, ``flip_average``, ``model_floor_fraction`` and ``seconds``.
        """
        from models.grabcut import postprocess_mask, postprocess_mask_coarse, resolve_keep

        t0 = time.perf_counter()
        img = check_image(image_rgb)
        if priors is not None and not isinstance(priors, Priors):
            raise PriorsError(f"`priors` must be a models.segment.Priors or None, got {type(priors).__name__}")
        H, W = img.shape[:2]
        p_small = self.predict_small(img)
        t1 = time.perf_counter()
        prob = cv2.resize(p_small, (W, H), interpolation=cv2.INTER_LINEAR)
        board, dist = _board_and_horizon((H, W), priors)
        if dist is not None:
            prob[dist < -self.horizon_margin_frac * H] = 0.0
        prob[board] = 1.0
        seed = board if board.any() else None
        keep = resolve_keep(self.keep, priors)
        scale = min(1.0, 1024 / max(H, W))
        rw, rh = max(8, int(round(W * scale))), max(8, int(round(H * scale)))
        if (rw, rh) == (W, H):
            mask = postprocess_mask(prob > 0.5, seed, max_hole_px=int(self.hole_max_frac * H * W), keep=keep)
        else:
            mask = postprocess_mask_coarse(prob > 0.5, seed, (rw, rh), max_hole_frac=self.hole_max_frac, keep=keep)
        t2 = time.perf_counter()
        info = {
            "model": str(self.card.model_path.name),
            "card": str(self.card.card_path),
            "input_size_wh": list(self.card.size_wh),
            "flip_average": self.flip_average,
            "size_wh": [W, H],
            "model_floor_fraction": float((p_small > 0.5).mean()),
            "floor_fraction": float(mask.mean()),
            "priors": {"board": bool(board.any()), "horizon": dist is not None},
            "seconds": {"model": t1 - t0, "postprocess": t2 - t1, "total": t2 - t0},
        }
        seg = Segmentation(probability=prob, mask=mask, segmenter=self.name, info=info)
        return seg


@dataclass(frozen=True)
class Plausibility:
    """Whether a model's floor probability agrees with the geometry, and why not."""

    ok: bool
    reason: str
    board_mean_prob: float | None
    above_horizon_frac: float | None
    floor_fraction: float


def check_plausible(p_small: np.ndarray, priors_small: Priors | None, *, min_board_prob: float = 0.5,
                    max_above_horizon: float = 0.25, max_floor_fraction: float = 0.97) -> Plausibility:
    """Check a model's probability (h, w) against the priors (in the same pixel coordinates).

    Implausible: the board is not floor to the model (mean probability on it
    below ``min_board_prob``); more than ``max_above_horizon`` of its floor
    lies beyond the horizon; or it calls nearly the whole image floor.

    >>> p = np.zeros((20, 20), np.float32); p[12:] = 1.0
    >>> check_plausible(p, Priors(horizon=[0, 1, -10])).ok
    True
    >>> check_plausible(1 - p, Priors(horizon=[0, 1, -10])).reason.startswith("more than")
    True
    """
    h, w = p_small.shape
    board, dist = _board_and_horizon((h, w), priors_small)
    fg = p_small > 0.5
    frac = float(fg.mean())
    board_prob = float(p_small[board].mean()) if board.any() else None
    above = float((fg & (dist < 0)).sum() / max(1, fg.sum())) if dist is not None else None
    if board_prob is not None and board_prob < min_board_prob:
        return Plausibility(False, f"the model gives the board floor probability {board_prob:.2f} "
                            f"(< {min_board_prob})", board_prob, above, frac)
    if above is not None and above > max_above_horizon:
        return Plausibility(False, f"more than {100 * max_above_horizon:.0f} % of the model's floor "
                            f"({100 * above:.0f} %) lies beyond the horizon", board_prob, above, frac)
    if frac > max_floor_fraction:
        return Plausibility(False, f"the model calls {100 * frac:.0f} % of the image floor", board_prob, above, frac)
    return Plausibility(True, "", board_prob, above, frac)


class AutoSegmenter:
    """The model refined by GrabCut, or GrabCut alone when the model is missing or implausible.

    Parameters
    ----------
    card : str or Path
        Model card of the network (the shipped one by default).
    min_model_floor_fraction : float
        When the model finds less floor than this (and there is no board),
        its (empty) answer is kept: GrabCut would invent floor.
    grabcut : dict
        Settings for :class:`~models.grabcut.GrabCutSegmenter`.

    network : "installed", path or None
        The pretrained scene parser (:mod:`models.ade20k`): ``"installed"``
        finds it in the user's model folder; None leaves it out. When it is
        there (and no ``card`` is named) it segments the photo; the built-in
        model takes over only where the parser is wrong about the photo (it
        has the board lying on something other than floor, or its floor
        contradicts the geometry: our own renders). Without it,
        ``info["auto"]["network"]`` says how to install it.
    ground : {"indoor", "outdoor", "auto"}
        For the scene parser (:class:`models.ade20k.Ade20kSegmenter`).

    The result's ``segmenter`` is ``"ade20k+grabcut"``, ``"ade20k"`` (the
    parser; no priors, or no floor seen: ``info["room"]["no_floor"]``),
    ``"onnx+grabcut"``, ``"onnx"`` (no floor found, or nearly all floor with
    no priors to contradict it) or ``"grabcut"``; ``info["auto"]`` holds
    ``ran`` and ``reason``, ``info["model"]`` the model file that ran.
    """

    name = "auto"

    def __init__(self, card=None, *, min_model_floor_fraction: float = 0.01, grabcut: dict | None = None,
                 threads: int = 2, network="installed", ground: str = "indoor"):
        from models.grabcut import GrabCutSegmenter

        self.card_path = Path(card if card is not None else DEFAULT_CARD)
        self.grabcut = GrabCutSegmenter(**(grabcut or {}))
        self.min_model_floor_fraction = float(min_model_floor_fraction)
        self.model = None
        self.model_error = None
        self.network = None
        self.network_note = None
        self.threads = threads
        if card is None and network is not None:
            # the pretrained scene parser when installed (a card named by the user runs that card's model instead)
            from models.ade20k import INSTALL_HINT, Ade20kSegmenter, find_network

            path = find_network() if network == "installed" else network
            if path is not None:
                self.network = Ade20kSegmenter(path, ground=ground, grabcut=grabcut, threads=threads)
            else:
                self.network_note = f"the pretrained network is not installed: {INSTALL_HINT}"
        if self.network is None:
            try:
                self.model = OnnxSegmenter(self.card_path, threads=threads)
            except ModelCardError as e:
                self.model_error = str(e)

    def segment(self, image_rgb: np.ndarray, priors: Priors | None = None) -> Segmentation:
        """Segment the floor of ``image_rgb`` (H, W, 3) uint8; see the class docstring."""
        t0 = time.perf_counter()
        img = check_image(image_rgb)
        if self.network is not None:
            from models.room import CLASSES, FLOOR_CLASSES, GROUND_CLASSES, NOT_UNDER_A_BOARD

            from models.ade20k import room_verdict

            rp = self.network.parse(img)
            room, p_small, ps, _ = room_verdict(rp, priors, img.shape[:2], ground=self.network.ground,
                                                min_floor_share=self.network.min_floor_share)
            impossible = room.get("under_board") in {CLASSES[i] for i in NOT_UNDER_A_BOARD}
            pl = check_plausible(p_small, ps) if not room["no_floor"] and ps is not None else None
            walkable = {CLASSES[i] for i in (FLOOR_CLASSES if room["ground"] == "indoor" else GROUND_CLASSES + FLOOR_CLASSES)}
            on_floor = room.get("under_board") is None or room["under_board"] in walkable
            # decided on the parse alone, before any refinement: the refinement runs once, for the model that serves
            if (room["no_floor"] and not impossible) or (not room["no_floor"] and on_floor and (pl is None or pl.ok)):
                seg = self.network.segment(img, priors, parse=rp)
                why = room["no_floor"] or ("the pretrained scene parser, " + ("GrabCut initialised from it"
                                           if seg.segmenter.endswith("+grabcut") else "no priors: its answer refined"))
                return self._tag(seg, seg.segmenter, why, t0)
            # the parser has the board on a wall or the sky, or its floor contradicts the geometry: it is wrong
            # about this photo (one of our renders, say), and the built-in model takes over
            if self.model is None and self.model_error is None:
                try:
                    self.model = OnnxSegmenter(self.card_path, threads=self.threads)
                except ModelCardError as e:
                    self.model_error = str(e)
            res = self._builtin(img, priors, t0)
            info = dict(res.info)
            doubt = (f"sees the board lying on {room['under_board']} ({room['no_floor']})" if room["no_floor"]
                     else f"sees the board lying on {room['under_board']}" if not on_floor
                     else f"is implausible here ({pl.reason.replace('the model', 'it')})")
            info["auto"] = {**info["auto"], "reason": f"the scene parser {doubt}; the built-in model: "
                            + info["auto"]["reason"], "scene_parser": {k: room[k] for k in ("shares", "under_board")}}
            return Segmentation(probability=res.probability, mask=res.mask, segmenter=res.segmenter, info=info)
        return self._builtin(img, priors, t0)

    def _builtin(self, img: np.ndarray, priors: Priors | None, t0: float) -> Segmentation:
        """The shipped model refined by GrabCut, or GrabCut alone (see the class docstring)."""
        if self.model is None:
            seg = self.grabcut.segment(img, priors)
            return self._tag(seg, "grabcut", f"model unavailable: {self.model_error}", t0)
        H, W = img.shape[:2]
        p_small = self.model.predict_small(img)
        h, w = p_small.shape
        ps = priors.scaled(w / W, h / H) if priors is not None else None
        pl = check_plausible(p_small, ps)
        extra = {"model_floor_fraction": pl.floor_fraction, "board_mean_prob": pl.board_mean_prob,
                 "above_horizon_frac": pl.above_horizon_frac, "model_seconds": time.perf_counter() - t0}
        if not pl.ok and (ps is None or (not ps.sure_floor_px and ps.horizon is None)):
            # only the "nearly all floor" rule can fail without priors, and nothing contradicts such an answer
            # there (a view down at the floor): GrabCut alone, with nothing sure to start from, did much worse on
            # such views (12 of 150 validation renders, seeds 1,500,000 on: IoU 0.40 against the model's 0.99)
            seg = self.model.segment(img, priors)
            return self._tag(seg, "onnx", f"the model calls {100 * pl.floor_fraction:.0f} % of the image floor and "
                             "there are no priors to contradict it: the model alone", t0, extra)
        if not pl.ok:
            seg = self.grabcut.segment(img, priors)
            return self._tag(seg, "grabcut", f"model output implausible: {pl.reason}", t0, extra)
        if pl.floor_fraction < self.min_model_floor_fraction and not (ps is not None and ps.sure_floor_px):
            seg = self.model.segment(img, priors)
            return self._tag(seg, "onnx", f"the model finds {100 * pl.floor_fraction:.1f} % floor; "
                             "GrabCut was not run (it would invent floor)", t0, extra)
        seg = self.grabcut.segment(img, priors, init_probability=p_small)
        return self._tag(seg, "onnx+grabcut", "model output plausible; GrabCut initialised from it", t0, extra)

    def _tag(self, seg: Segmentation, ran: str, reason: str, t0: float, extra: dict | None = None) -> Segmentation:
        info = dict(seg.info)
        info["auto"] = {"ran": ran, "reason": reason, **(extra or {})}
        if self.network_note:
            info["auto"]["network"] = self.network_note
        info.setdefault("seconds", {})
        info["seconds"] = {**info["seconds"], "auto_total": time.perf_counter() - t0}
        info.setdefault("model", self.model.card.model_path.name if self.model is not None else None)
        return Segmentation(probability=seg.probability, mask=seg.mask, segmenter=ran, info=info, room=seg.room)

