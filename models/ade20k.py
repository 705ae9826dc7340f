"""The installed ADE20K network (MOSAIC R3) as a room parser and a floor segmenter.

The network is never part of the repository: ``arlayout models install
ade20k-mosaic-r3`` converts it to ONNX (per-class scores) into the user's
model folder. :func:`find_network` finds it there; :class:`Ade20kNetwork`
runs it on a photo (padded to its square input, see :mod:`models.room`, with
its mirror image in the same batch) and returns a :class:`~models.room.RoomParse`.

:class:`Ade20kSegmenter` (registry name ``"ade20k"``; ``auto`` uses it when
the network is installed) makes the floor from the parse:

1. floor probability = P(floor) + P(rug) (``ground="outdoor"``: the ground
   classes, and floor: a paved square), flip-averaged, over the photo's frame
   at the network's resolution;
2. the geometric priors of the board: nothing beyond the horizon is floor,
   the board is (:class:`~models.segment.Priors`);
3. GrabCut at the work size initialised from that probability, refined back
   to full resolution by the guided filter (:mod:`models.grabcut`). Without
   any priors the network's answer is kept as it is and only brought to full
   resolution by the guided filter: GrabCut's colour model, with nothing sure
   to start from, moves the boundary onto colour edges that are not the floor's.

It refuses nothing itself: ``info["room"]`` carries ``no_floor`` (a message
naming what was seen) when the network sees under ``min_floor_share`` of floor
outside the board, and the pipeline refuses the photo with it.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import cv2
import numpy as np

from models.errors import ModelCardError, PriorsError, SegmenterError
from models.room import CLASSES, FLOOR_CLASSES, GROUND_CLASSES, RoomParse, describe_shares, letterbox, parse_scores
from models.segment import Priors, Segmentation, check_image

__all__ = ["NETWORK_NAME", "INSTALL_HINT", "model_dirs", "find_network", "Ade20kNetwork", "Ade20kSegmenter",
           "GROUND_MODES", "segment_from_parse", "room_verdict"]

NETWORK_NAME = "ade20k-mosaic-r3"
INSTALL_HINT = f"install the pretrained scene parser with `arlayout models install {NETWORK_NAME}`"
GROUND_MODES = ("indoor", "outdoor", "auto")
DEFAULT_FIT = "pad"
"""How a photo goes into the network's square input by default (:func:`models.room.letterbox`)."""
NAME_RAN = "ade20k"
"""What ``Segmentation.segmenter`` says when the network ran."""


def model_dirs() -> list[Path]:
    """The user's model folder: ``$ARLAYOUT_MODELS``, else ``$XDG_DATA_HOME/arlayout/models`` (``~/.local/share``)."""
    env = os.environ.get("ARLAYOUT_MODELS")
    if env:
        return [Path(env)]
    return [Path(os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share") / "arlayout" / "models"]


def find_network(name: str = NETWORK_NAME) -> Path | None:
    """The installed network's ``.onnx`` file, or None when it is not installed.

    Asks the installer (``models.installed.find_installed``) when this build
    has it; otherwise looks for ``NAME/model.onnx`` in :func:`model_dirs`,
    where the installer writes it.
    """
    try:
        from models.installed import find_installed
    except ImportError:
        find_installed = None
    if find_installed is not None:
        m = find_installed(name)
        return None if m is None else Path(m.model_path)
    for d in model_dirs():
        path = d / name / "model.onnx"
        if path.is_file():
            return path
    return None


class Ade20kNetwork:
    """The ONNX scene parser: photo in, :class:`~models.room.RoomParse` out.

    Parameters
    ----------
    model_path : str or Path
        The converted network (``.onnx``); its input is one square RGB image
        (uint8 or float32 0..255, NHWC or NCHW, as the graph says), its output
        per-class scores over the square (NHWC or NCHW, any resolution).
    threads : int
        onnxruntime's intra-op threads.
    flip_average : bool
        Also run the mirror image (in the same batch when the graph's batch is
        free) and average the two parses.
    score_kind : {"logits", "probabilities"}
        What the output holds; logits get a softmax over the 32 classes.
    fit : {"pad", "squash"}
        How the photo goes into the square input (:func:`models.room.letterbox`).
    """

    def __init__(self, model_path, *, threads: int = 2, flip_average: bool = True, score_kind: str = "logits",
                 fit: str = "pad"):
        import onnxruntime as ort

        self.model_path = Path(model_path)
        if not self.model_path.is_file():
            raise ModelCardError(f"the network {self.model_path} does not exist; {INSTALL_HINT}")
        so = ort.SessionOptions()
        so.intra_op_num_threads = int(threads)
        so.inter_op_num_threads = 1
        so.log_severity_level = 3
        try:
            self._sess = ort.InferenceSession(str(self.model_path), sess_options=so, providers=["CPUExecutionProvider"])
        except Exception as e:  # onnxruntime raises its own types for corrupt files
            raise ModelCardError(f"onnxruntime cannot load {self.model_path}: {e}; reinstall it ({INSTALL_HINT})") from None
        inp = self._sess.get_inputs()[0]
        outs = self._sess.get_outputs()
        out = next((o for o in outs if o.name == "scores"), outs[0])  # the per-class scores, not the class map
        self._in, self._out = inp.name, out.name
        shape = list(inp.shape)
        if len(shape) != 4:
            raise ModelCardError(f"{self.model_path}: input {inp.name} has shape {shape}; expected a 4-d image batch")
        self._nchw = shape[1] == 3
        side = shape[2] if self._nchw else shape[1]
        self.side_px = int(side) if isinstance(side, int) else 512
        self._float = "float" in inp.type
        self._batch_free = not isinstance(shape[0], int)
        oshape = list(out.shape)
        self._out_layout = "NCHW" if len(oshape) == 4 and oshape[1] == 32 else "NHWC"
        self.flip_average = bool(flip_average)
        self.score_kind = score_kind
        self.fit = fit

    def _feed(self, square: np.ndarray) -> np.ndarray:
        x = square[None]
        if self._nchw:
            x = x.transpose(0, 3, 1, 2)
        return np.ascontiguousarray(x, dtype=np.float32 if self._float else np.uint8)

    def parse(self, image_rgb: np.ndarray) -> RoomParse:
        """The room parse of ``image_rgb`` (H, W, 3) uint8 (padded to the square input, see :mod:`models.room`)."""
        img = check_image(image_rgb)
        square, box = letterbox(img, self.side_px, fit=self.fit)
        xs = [self._feed(square)]
        if self.flip_average:
            xs.append(self._feed(np.ascontiguousarray(square[:, ::-1])))
        if self._batch_free and len(xs) == 2:
            y = self._sess.run([self._out], {self._in: np.concatenate(xs)})[0]
        else:
            y = np.concatenate([self._sess.run([self._out], {self._in: x})[0] for x in xs])
        if self._out_layout == "NHWC" and y.ndim == 4 and y.shape[-1] != 32:
            raise ModelCardError(f"{self.model_path}: output shape {y.shape}; expected 32 class scores")
        return parse_scores(y, box, kind=self.score_kind, layout=self._out_layout, model=NETWORK_NAME)


def _fill(shape_hw, polys) -> np.ndarray:
    out = np.zeros(shape_hw, np.uint8)
    for p in polys:
        cv2.fillPoly(out, [np.round(np.asarray(p) * 16).astype(np.int32).reshape(-1, 1, 2)], 1, shift=4)
    return out.astype(bool)


class Ade20kSegmenter:
    """Floor from the installed ADE20K network, the board's priors and GrabCut (see the module docstring).

    Parameters
    ----------
    model_path : str or Path or None
        The network; None: :func:`find_network` (raises :class:`ModelCardError`
        with the install command when it is not installed).
    ground : {"indoor", "outdoor", "auto"}
        What the container is: floor and rug (the default: a photo without
        floor is refused), outdoor ground, or outdoor when the photo shows
        ground and sky but no floor.
    min_floor_share : float
        Below this share of the photo (outside the board) the network saw no
        floor: ``info["room"]["no_floor"]`` says so, and the mask is empty.
    grabcut : dict
        Settings for :class:`~models.grabcut.GrabCutSegmenter`.
    threads : int
    flip_average : bool
    fit : {"pad", "squash"}
        How the photo goes into the network's square input.
    """

    name = "ade20k"

    def __init__(self, model_path=None, *, ground: str = "indoor", min_floor_share: float = 0.01,
                 grabcut: dict | None = None, threads: int = 2, flip_average: bool = True, fit: str = DEFAULT_FIT):
        from models.grabcut import GrabCutSegmenter

        if ground not in GROUND_MODES:
            raise SegmenterError(f"`ground` must be one of {', '.join(GROUND_MODES)}, got {ground!r}")
        path = model_path if model_path is not None else find_network()
        if path is None:
            raise ModelCardError(f"the {NETWORK_NAME} network is not installed (looked in "
                                 f"{', '.join(map(str, model_dirs()))}); {INSTALL_HINT}")
        self.network = Ade20kNetwork(path, threads=threads, flip_average=flip_average, fit=fit)
        self.ground = ground
        self.min_floor_share = float(min_floor_share)
        self.grabcut = GrabCutSegmenter(**(grabcut or {}))

    def parse(self, image_rgb: np.ndarray) -> RoomParse:
        """The network's room parse of ``image_rgb``."""
        return self.network.parse(image_rgb)

    def segment(self, image_rgb: np.ndarray, priors: Priors | None = None, *,
                parse: RoomParse | None = None) -> Segmentation:
        """Segment the floor (or outdoor ground) of ``image_rgb``; ``parse``: one already made of this photo.

        See :func:`segment_from_parse`; ``info["seconds"]["model"]`` adds the forward pass.
        """
        t0 = time.perf_counter()
        img = check_image(image_rgb)
        rp = parse if parse is not None else self.network.parse(img)
        t1 = time.perf_counter()
        seg = segment_from_parse(img, rp, priors, ground=self.ground, min_floor_share=self.min_floor_share,
                                 grabcut=self.grabcut)
        info = dict(seg.info)
        info["network"] = str(self.network.model_path)
        info["room"] = {**info["room"], "input": f"{'padded' if self.network.fit == 'pad' else 'squashed'} to "
                        f"{self.network.side_px}x{self.network.side_px}",
                        "flip_average": self.network.flip_average}
        info["seconds"] = {"model": t1 - t0, **{k: v for k, v in info["seconds"].items() if k != "total"},
                           "total": time.perf_counter() - t0}
        return Segmentation(probability=seg.probability, mask=seg.mask, segmenter=seg.segmenter, info=info, room=rp)


def room_verdict(rp: RoomParse, priors: Priors | None, shape_hw, *, ground: str = "indoor",
                 min_floor_share: float = 0.01):
    """What the parse says about the container, before any refinement (cheap: the network's resolution).

    Returns
    -------
    room : dict
        ``model``, ``ground`` (indoor/outdoor), ``shares``, ``floor_share`` (outside the board),
        ``no_floor`` (a message or None), ``under_board`` (the class around the board, or None).
    p_small : ndarray (h, w) float32
        The container's probability.
    priors_small : Priors or None
        ``priors`` at the parse's resolution.
    board_small : ndarray (h, w) bool
    """
    if ground not in GROUND_MODES:
        raise SegmenterError(f"`ground` must be one of {', '.join(GROUND_MODES)}, got {ground!r}")
    H, W = shape_hw
    outdoor = ground == "outdoor" or (ground == "auto" and rp.is_outdoor())
    # outdoors a paved terrace or square the network calls floor is walkable ground as well
    classes = GROUND_CLASSES + FLOOR_CLASSES if outdoor else FLOOR_CLASSES
    p_small = rp.probability(classes)
    h, w = p_small.shape
    ps = priors.scaled(w / W, h / H) if priors is not None else None
    board_small = _fill((h, w), ps.sure_floor_px if ps is not None else ())
    seen = np.isin(rp.labels, list(classes)) & ~board_small
    share = float(seen.sum() / max(1, (~board_small).sum()))
    shares = rp.shares()
    no_floor = None
    if share < min_floor_share:
        no_floor = f"no {'ground' if outdoor else 'floor'}: the photo shows {describe_shares(shares)}"
    under = None
    if board_small.any():  # what the parse says the board lies on: the ring just around it
        r = max(1, int(round(0.02 * max(h, w))))
        ring = cv2.dilate(board_small.view(np.uint8), np.ones((2 * r + 1, 2 * r + 1), np.uint8)).view(bool) & ~board_small
        if ring.any():
            under = CLASSES[int(np.bincount(rp.labels[ring], minlength=len(CLASSES)).argmax())]
    room = {"model": rp.model, "ground": "outdoor" if outdoor else "indoor",
            "shares": {k: round(v, 4) for k, v in shares.items()}, "floor_share": round(share, 4), "no_floor": no_floor,
            "under_board": under}
    return room, p_small, ps, board_small


def segment_from_parse(image_rgb: np.ndarray, rp: RoomParse, priors: Priors | None = None, *, ground: str = "indoor",
                       min_floor_share: float = 0.01, grabcut=None) -> Segmentation:
    """The floor (or outdoor ground) of a photo from its room parse, the priors and GrabCut.

    Parameters
    ----------
    image_rgb : ndarray of shape (H, W, 3), uint8
    rp : RoomParse
        The photo's parse (:meth:`Ade20kNetwork.parse`, or a reference class
        map through :func:`models.room.parse_from_labels`).
    priors : Priors or None
        In the pixel coordinates of ``image_rgb``.
    ground : {"indoor", "outdoor", "auto"}
    min_floor_share : float
    grabcut : GrabCutSegmenter or None
        The refinement (default settings when None).

    Returns
    -------
    Segmentation
        ``segmenter`` is ``"ade20k+grabcut"`` (with priors) or ``"ade20k"``
        (without, or no floor seen); ``room`` the parse; ``info["room"]``
        ``ground`` (indoor/outdoor), ``shares`` (per class, of the photo),
        ``floor_share``, ``no_floor`` (a message, or None) and
        ``under_board`` (the class around the board, or None without one).
    """
    from models.grabcut import GrabCutSegmenter, postprocess_mask_coarse, refine_full_resolution, resolve_keep

    t0 = time.perf_counter()
    img = check_image(image_rgb)
    if priors is not None and not isinstance(priors, Priors):
        raise PriorsError(f"`priors` must be a models.segment.Priors or None, got {type(priors).__name__}")
    if ground not in GROUND_MODES:
        raise SegmenterError(f"`ground` must be one of {', '.join(GROUND_MODES)}, got {ground!r}")
    gc = grabcut if grabcut is not None else GrabCutSegmenter()
    H, W = img.shape[:2]
    room, p_small, ps, board_small = room_verdict(rp, priors, (H, W), ground=ground, min_floor_share=min_floor_share)
    no_floor = room["no_floor"]
    has_priors = ps is not None and (bool(ps.sure_floor_px) or ps.horizon is not None)
    if no_floor is not None:
        prob, mask, ran = np.zeros((H, W), np.float32), np.zeros((H, W), bool), NAME_RAN
    elif has_priors:
        seg = gc.segment(img, priors, init_probability=p_small)
        prob, mask, ran = seg.probability, seg.mask, NAME_RAN + "+grabcut"
    else:
        # no priors: the network's answer, brought to full resolution by the guided filter only
        prob, (rw, rh), _ = refine_full_resolution(img, p_small, None, gc.config)
        mask = postprocess_mask_coarse(prob > 0.5, None, (rw, rh), max_hole_frac=gc.config.hole_max_frac,
                                       keep=resolve_keep(gc.config.keep, None))
        ran = NAME_RAN
    t1 = time.perf_counter()
    info = {"model": rp.model, "size_wh": [W, H], "room": room,
            "model_floor_fraction": round(float((p_small > 0.5).mean()), 4), "floor_fraction": float(mask.mean()),
            "priors": {"board": bool(board_small.any()), "horizon": ps is not None and ps.horizon is not None},
            "seconds": {"grabcut": t1 - t0, "total": t1 - t0}}
    return Segmentation(probability=prob, mask=mask, segmenter=ran, info=info, room=rp)
