"""Train the shipped floor model on synthetic renders and export it to ONNX with its model card.

One reproducible command (torch on CPU, everything seeded)::

    python -m models.training.train_floor --n-train 2400 --minutes 20 --out models/floor.onnx

renders (or loads from ``--cache``) the training set from
:mod:`models.training.data`, trains :class:`FloorNet` (a compact U-Net of
depthwise-separable convolutions with a global-context branch) with
on-the-fly camera degradations (:mod:`models.training.augment`), exports it
with ``torch.onnx.export``, checks that onnxruntime gives the same output as
torch, measures IoU on the held-out renders and writes the model card
(``floor.yaml`` beside the ``.onnx``). ``--smoke`` is the tiny CI version.

torch is imported only here: nothing outside ``models/training`` needs it.
"""

from __future__ import annotations

import argparse
import datetime
import json
import sys
import time
from pathlib import Path

import numpy as np

__all__ = ["build_model", "train", "export_onnx", "main"]

MEAN_RGB = (0.485, 0.456, 0.406)
STD_RGB = (0.229, 0.224, 0.225)


def _torch():
    try:
        import torch
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise SystemExit("training needs torch: pip install -e '.[train]' (torch 2.13.0, CPU build)") from e
    return torch


def build_model(width: int = 1):
    """The floor network: (N, 3, H, W) normalised RGB in, (N, 1, H, W) floor logits out (H, W multiples of 32)."""
    torch = _torch()
    nn = torch.nn

    def cbr(cin, cout, k=3, s=1, groups=1, dil=1):
        return nn.Sequential(nn.Conv2d(cin, cout, k, s, padding=dil * (k // 2), dilation=dil, groups=groups,
                                       bias=False), nn.BatchNorm2d(cout), nn.ReLU(inplace=True))

    def ds(cin, cout, s=1, dil=1):  # depthwise-separable block
        return nn.Sequential(cbr(cin, cin, 3, s, groups=cin, dil=dil), cbr(cin, cout, 1))

    c = [16 * width, 24 * width, 40 * width, 80 * width, 160 * width]

    class FloorNet(nn.Module):
        def __init__(self):
            super().__init__()
            self.stem = cbr(3, c[0], 3, 2)                                     # 1/2
            self.e1 = nn.Sequential(ds(c[0], c[1], 2), ds(c[1], c[1]))         # 1/4
            self.e2 = nn.Sequential(ds(c[1], c[2], 2), ds(c[2], c[2]))         # 1/8
            self.e3 = nn.Sequential(ds(c[2], c[3], 2), ds(c[3], c[3]), ds(c[3], c[3], dil=2))  # 1/16
            self.e4 = nn.Sequential(ds(c[3], c[4], 2), ds(c[4], c[4]), ds(c[4], c[4], dil=2))  # 1/32
            self.ctx = cbr(c[4], c[4], 1)
            self.d3 = ds(c[4] * 2 + c[3], c[3])
            self.d2 = ds(c[3] + c[2], c[2])
            self.d1 = ds(c[2] + c[1], c[1])
            self.d0 = ds(c[1] + c[0], c[0])
            self.head = nn.Conv2d(c[0], 1, 1)

        def forward(self, x):
            up = nn.functional.interpolate
            s0 = self.stem(x)
            s1 = self.e1(s0)
            s2 = self.e2(s1)
            s3 = self.e3(s2)
            s4 = self.e4(s3)
            g = self.ctx(s4.mean(dim=(2, 3), keepdim=True)).expand_as(s4)
            y = torch.cat([s4, g], 1)
            y = self.d3(torch.cat([up(y, scale_factor=2.0, mode="bilinear", align_corners=False), s3], 1))
            y = self.d2(torch.cat([up(y, scale_factor=2.0, mode="bilinear", align_corners=False), s2], 1))
            y = self.d1(torch.cat([up(y, scale_factor=2.0, mode="bilinear", align_corners=False), s1], 1))
            y = self.d0(torch.cat([up(y, scale_factor=2.0, mode="bilinear", align_corners=False), s0], 1))
            y = up(self.head(y), scale_factor=2.0, mode="bilinear", align_corners=False)
            return y

    return FloorNet()


def _to_input(images_u8: np.ndarray) -> np.ndarray:
    """(N, H, W, 3) uint8 RGB to (N, 3, H, W) float32 normalised like the card says."""
    x = images_u8.astype(np.float32) / 255.0
    x = (x - np.asarray(MEAN_RGB, np.float32)) / np.asarray(STD_RGB, np.float32)
    return np.ascontiguousarray(x.transpose(0, 3, 1, 2))


def iou(pred: np.ndarray, truth: np.ndarray) -> float:
    """Intersection over union of two boolean masks (1.0 when both are empty)."""
    union = np.logical_or(pred, truth).sum()
    return 1.0 if union == 0 else float(np.logical_and(pred, truth).sum() / union)


WARMUP_STEPS = 20
EXTRA_SHARD = 600
"""Renders per cache file of an ``--extra-data`` recipe."""


def _lr_at(step, frac, lr_max):
    """Linear warm-up over the first WARMUP_STEPS steps, then cosine decay to 2 % of ``lr_max`` at ``frac`` = 1."""
    if step < WARMUP_STEPS:
        return lr_max * (0.1 + 0.9 * step / WARMUP_STEPS)
    f = min(1.0, max(0.0, frac))
    return lr_max * (0.02 + 0.98 * 0.5 * (1 + np.cos(np.pi * f)))


NEGATIVE_PHOTOS = ("astronaut", "camera", "chelsea", "coffee", "rocket", "horse", "hubble_deep_field", "clock",
                   "coins", "immunohistochemistry", "moon", "page", "text", "colorwheel")


def negative_pool(images, masks, rng, *, n_photo=120, n_wall=280) -> np.ndarray:
    """Pictures with no floor in them, the size of ``images``: crops of walls and photographs.

    Wall crops come from the training renders themselves (the part above the
    floor's highest row, when that part is at least a third of the frame; a
    render with no floor at all is used whole): walls, windows, doors and
    baseboards seen without the floor under them. Photo crops are random
    windows of scikit-image's bundled photographs (people, animals, outdoor
    ground and sky, text, microscopy), none of which shows a floor.

    Parameters
    ----------
    images : ndarray of shape (N, H, W, 3), uint8
    masks : ndarray of shape (N, H, W), bool
    rng : numpy Generator
    n_photo, n_wall : int
        How many crops of each kind.

    Returns
    -------
    ndarray of shape (M, H, W, 3), uint8
        ``M <= n_photo + n_wall`` (renders without a tall enough wall part are skipped).

    Examples
    --------
    >>> imgs = np.zeros((2, 64, 96, 3), np.uint8); m = np.zeros((2, 64, 96), bool); m[0, 40:] = True
    >>> negative_pool(imgs, m, np.random.default_rng(0), n_photo=3, n_wall=4).shape
    (7, 64, 96, 3)
    """
    import cv2
    import skimage.data

    n, h, w = masks.shape
    out = []
    for _ in range(n_wall):
        i = int(rng.integers(n))
        rows = np.flatnonzero(masks[i].any(axis=1))
        top = h if rows.size == 0 else int(rows[0]) - 2
        if top < h // 3:
            continue
        cw = min(w, int(round(top * w / h * rng.uniform(0.8, 1.0))))
        c0 = int(rng.integers(0, w - cw + 1))
        out.append(cv2.resize(np.ascontiguousarray(images[i, :top, c0:c0 + cw]), (w, h), interpolation=cv2.INTER_AREA))
    for _ in range(n_photo):
        src = np.asarray(getattr(skimage.data, str(rng.choice(NEGATIVE_PHOTOS)))())
        if src.ndim == 2:
            src = np.repeat(src[..., None], 3, axis=2)
        src = src[..., :3].astype(np.uint8)
        sh, sw = src.shape[:2]
        scale = rng.uniform(0.45, 1.0)
        ch = int(min(sh, sw * h / w) * scale)
        cw = int(ch * w / h)
        r0, c0 = int(rng.integers(0, sh - ch + 1)), int(rng.integers(0, sw - cw + 1))
        out.append(cv2.resize(np.ascontiguousarray(src[r0:r0 + ch, c0:c0 + cw]), (w, h), interpolation=cv2.INTER_AREA))
    return np.stack(out) if out else np.zeros((0, h, w, 3), np.uint8)


def init_from_onnx(model, onnx_path, images, *, batch=16) -> float:
    """Load the weights of an exported :func:`build_model` network back into ``model``; returns the max |diff|.

    The exporter folds each batch norm into the convolution before it, so
    the file holds one weight and one bias per convolution. Each convolution
    gets its folded weight back; its batch norm is rebuilt so that it adds
    the folded bias and nothing else, in eval mode exactly and in training
    mode nearly: its running mean and variance (and its scale and shift) are
    the statistics of that convolution's outputs over ``images``, so the
    batch statistics it normalises by in training start where they were.
    Needs the ``onnx`` package (``pip install -e '.[train]'``).
    """
    import onnx
    import onnxruntime as ort
    from onnx import numpy_helper

    torch = _torch()
    nn = torch.nn
    proto = onnx.load(str(onnx_path))
    init = {t.name: numpy_helper.to_array(t) for t in proto.graph.initializer}
    nodes = [n for n in proto.graph.node if n.op_type == "Conv"]
    convs = [m for m in model.modules() if isinstance(m, nn.Conv2d)]
    bn_of = {}
    for m in model.modules():
        if isinstance(m, nn.Sequential) and len(m) >= 2 and isinstance(m[0], nn.Conv2d) \
                and isinstance(m[1], nn.BatchNorm2d):
            bn_of[id(m[0])] = m[1]
    if len(nodes) != len(convs):
        raise ValueError(f"{onnx_path} has {len(nodes)} convolutions, the network {len(convs)}: not its export")
    folded = {}  # id(conv) -> (its batch norm, the folded bias)
    with torch.no_grad():
        for node, conv in zip(nodes, convs):
            w = init[node.input[1]]
            if tuple(w.shape) != tuple(conv.weight.shape):
                raise ValueError(f"{onnx_path}: a convolution of shape {w.shape} where the network has "
                                 f"{tuple(conv.weight.shape)}: not its export")
            b = init[node.input[2]] if len(node.input) > 2 else np.zeros(w.shape[0], np.float32)
            conv.weight.copy_(torch.from_numpy(np.array(w)))
            if conv.bias is not None:
                conv.bias.copy_(torch.from_numpy(np.array(b)))
                continue
            bn = bn_of[id(conv)]
            bn.running_mean.zero_()
            bn.running_var.fill_(1.0 - bn.eps)
            bn.weight.fill_(1.0)
            bn.bias.copy_(torch.from_numpy(np.array(b)))
            folded[id(conv)] = (bn, b)
        # the statistics of every convolution's output (before its bias), in eval mode (exact so far)
        stats = {k: [0.0, 0.0, 0] for k in folded}

        def hook(mod, _inp, out):
            s = stats[id(mod)]
            s[0] = s[0] + out.double().sum(dim=(0, 2, 3))
            s[1] = s[1] + (out.double() ** 2).sum(dim=(0, 2, 3))
            s[2] += out.shape[0] * out.shape[2] * out.shape[3]

        handles = [c.register_forward_hook(hook) for c in convs if id(c) in folded]
        model.eval()
        for i in range(0, len(images), batch):
            model(torch.from_numpy(_to_input(images[i:i + batch])))
        for h in handles:
            h.remove()
        for k, (bn, b) in folded.items():
            s0, s1, cnt = stats[k]
            mu = (s0 / cnt).float()
            var = (s1 / cnt).float() - mu * mu
            var = torch.clamp(var, min=1e-6)
            bn.running_mean.copy_(mu)
            bn.running_var.copy_(var)
            bn.weight.copy_(torch.sqrt(var + bn.eps))
            bn.bias.copy_(mu + torch.from_numpy(np.array(b)))
        x = _to_input(images[:4])
        ref = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"]).run(None, {"image": x})[0]
        got = torch.sigmoid(model(torch.from_numpy(x))).numpy()
    return float(np.abs(got - ref).max())


def train(images, masks, *, steps=None, minutes=None, batch=16, lr=4e-3, seed=0, threads=2, log=print,
          p_half=0.5, checkpoint=None, stop_file=None, init=None, p_negative=0.0, init_onnx=None,
          outdoor=None, p_outdoor=0.0):
    """Train a :func:`build_model` network; returns the model (eval mode) and a dict of training facts.

    The length is ``steps`` (the schedule runs on the step count: exactly
    reproducible), or ``minutes`` of wall time (the schedule runs on the
    elapsed share of it, so it adapts to a shared machine; the step count is
    recorded, and ``steps=`` that count gives the same kind of run). A fraction
    ``p_half`` of the batches is shown at half resolution (4x cheaper on a
    CPU, and a scale augmentation). Every 25 steps the weights are saved to
    ``checkpoint`` (a ``.pt`` path) when given; when ``stop_file`` appears
    the time budget ends there (the learning rate anneals from then on over
    a tenth of the steps done). ``init`` (a ``.pt`` path) starts from saved
    weights instead of random ones (a continued run); ``init_onnx`` does the
    same from a shipped model's ``.onnx`` (:func:`init_from_onnx`). A fraction
    ``p_negative`` of the samples is replaced by a picture with no floor
    (:func:`negative_pool`) and an all-background mask; a further fraction
    ``p_outdoor`` by one of the pictures ``outdoor`` ((M, H, W, 3) uint8,
    :func:`models.training.outdoor.outdoor_set`: ground and sky, no floor).
    """
    torch = _torch()
    if p_outdoor > 0 and (outdoor is None or len(outdoor) == 0):
        raise ValueError("`p_outdoor` > 0 needs the `outdoor` pictures")
    if not 0 <= p_negative + p_outdoor < 1:
        raise ValueError(f"`p_negative` + `p_outdoor` must lie in [0, 1), got {p_negative} + {p_outdoor}")
    torch.manual_seed(seed)
    torch.set_num_threads(threads)
    rng = np.random.default_rng(seed)
    model = build_model()
    if init is not None:
        model.load_state_dict(torch.load(str(init)))
        log(f"starting from the weights in {init}")
    if init_onnx is not None:
        d = init_from_onnx(model, init_onnx, images[rng.permutation(len(images))[:256]])
        log(f"starting from the weights in {init_onnx} (max |probability diff| after loading {d:.2e})")
    negatives = negative_pool(images, masks, rng) if p_negative > 0 else None
    n = len(images)
    steps_per_epoch = max(1, n // batch)
    if (steps is None) == (minutes is None):
        raise ValueError("give exactly one of `steps` and `minutes`")
    total = int(steps) if steps is not None else 10**9
    budget_s = None if minutes is None else 60.0 * float(minutes)
    opt = torch.optim.AdamW(model.parameters(), lr=lr, weight_decay=1e-4)
    t0 = time.perf_counter()
    step, losses = 0, []
    model.train()
    while step < total:
        order = rng.permutation(n)
        for k in range(steps_per_epoch):
            if step >= total:
                break
            idx = order[k * batch:(k + 1) * batch]
            half = rng.random() < p_half
            xb, yb = _sample_batch(idx, images, masks, negatives, outdoor, p_negative, p_outdoor, half, rng)
            loss = _loss(torch, model, xb, yb)
            if budget_s is not None:
                if stop_file is not None and Path(stop_file).exists() and total == 10**9:
                    total = step + max(10, step // 10)
                    stop_at, frac_at = step, (time.perf_counter() - t0) / budget_s
                    log(f"{stop_file} found: annealing over steps {step}..{total}")
                if total != 10**9:
                    frac = frac_at + (1 - frac_at) * (step - stop_at) / max(1, total - stop_at)
                    if step >= total:
                        break
                else:
                    frac = (time.perf_counter() - t0) / budget_s
                if frac >= 1.0:
                    total = step
                    break
            else:
                frac = (step - WARMUP_STEPS) / max(1, total - WARMUP_STEPS)
            for g in opt.param_groups:
                g["lr"] = _lr_at(step, frac, lr)
            opt.zero_grad()
            loss.backward()
            opt.step()
            losses.append(float(loss.detach()))
            step += 1
            if checkpoint is not None and step % 25 == 0:
                torch.save(model.state_dict(), str(checkpoint))
            if step % 25 == 0 or step == total:
                log(f"step {step} loss {np.mean(losses[-50:]):.4f} {time.perf_counter() - t0:.0f} s")
    model.eval()
    return model, _facts(step, batch, steps_per_epoch, lr, t0, losses, threads, seed, p_half, init, init_onnx,
                         negatives, p_negative, outdoor, p_outdoor)


def _sample_batch(idx, images, masks, negatives, outdoor, p_negative, p_outdoor, half, rng):
    """One batch of augmented pictures and masks: renders, or wall-crop negatives and outdoor scenes by chance."""
    import cv2

    from models.training.augment import augment

    xb, yb = [], []
    for i in idx:
        # one draw picks wall-crop negative, outdoor scene or render; without outdoor scenes the draws are
        # those of the runs before them (a negative's draw only when there are negatives)
        r = rng.random() if p_outdoor > 0 else None
        if negatives is not None and len(negatives) and (rng.random() if r is None else r) < p_negative:
            a, m = augment(negatives[rng.integers(len(negatives))], np.zeros(masks.shape[1:], bool), rng)
        elif r is not None and r < p_negative + p_outdoor:
            a, m = augment(outdoor[rng.integers(len(outdoor))], np.zeros(masks.shape[1:], bool), rng)
        else:
            a, m = augment(images[i], masks[i], rng)
        if half:
            hw = (a.shape[1] // 2, a.shape[0] // 2)
            a = cv2.resize(a, hw, interpolation=cv2.INTER_AREA)
            m = cv2.resize(m.astype(np.float32), hw, interpolation=cv2.INTER_AREA) > 0.5
        xb.append(a)
        yb.append(m)
    return xb, yb


def _loss(torch, model, xb, yb):
    """Binary cross-entropy plus half the soft Dice loss of one batch."""
    x = torch.from_numpy(_to_input(np.stack(xb)))
    y = torch.from_numpy(np.stack(yb).astype(np.float32)[:, None])
    logits = model(x)
    bce = torch.nn.functional.binary_cross_entropy_with_logits(logits, y)
    p = torch.sigmoid(logits)
    inter = (p * y).sum(dim=(1, 2, 3))
    dice = 1 - (2 * inter + 1) / (p.sum(dim=(1, 2, 3)) + y.sum(dim=(1, 2, 3)) + 1)
    return bce + 0.5 * dice.mean()


def _facts(step, batch, steps_per_epoch, lr, t0, losses, threads, seed, p_half, init, init_onnx, negatives,
           p_negative, outdoor, p_outdoor) -> dict:
    """What a training run did, for the model card."""
    facts = {"steps": step, "batch": batch, "epochs": round(step / steps_per_epoch, 2), "lr_max": lr,
             "seconds": round(time.perf_counter() - t0, 1), "final_loss": round(float(np.mean(losses[-50:])), 4),
             "threads": threads, "seed": seed, "p_half_resolution": p_half}
    if init is not None:
        facts["init"] = str(init)
    if init_onnx is not None:
        facts["init_onnx"] = str(init_onnx)
    if negatives is not None:
        facts["p_negative"] = p_negative
        facts["negatives"] = {"n": int(len(negatives)), "photos": list(NEGATIVE_PHOTOS),
                              "kinds": "wall crops of the training renders + scikit-image photographs"}
    if p_outdoor > 0:
        facts["p_outdoor"] = p_outdoor
        facts["outdoor"] = {"n": int(len(outdoor)), "kinds": "models.training.outdoor scenes (sky, ground, "
                                                                "buildings, trees; no floor)"}
    return facts


def export_onnx(model, path, size_wh=(256, 192), opset=17) -> float:
    """Export ``model`` to ``path`` and return the largest |torch - onnxruntime| probability difference."""
    torch = _torch()
    import onnxruntime as ort

    w, h = size_wh
    x = torch.from_numpy(np.random.default_rng(0).normal(0, 1, (1, 3, h, w)).astype(np.float32))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)

    class WithSigmoid(torch.nn.Module):
        def __init__(self, m):
            super().__init__()
            self.m = m

        def forward(self, x):
            return torch.sigmoid(self.m(x))

    wrapped = WithSigmoid(model).eval()
    try:
        import onnx  # noqa: F401
    except ImportError:
        # Without the `onnx` package the TorchScript exporter fails only in the step that would splice
        # onnx-script custom functions into the proto; this model has none, so that step is the identity.
        from torch.onnx._internal.torchscript_exporter import onnx_proto_utils, utils as ts_utils

        def _no_custom_functions(model_bytes, custom_opsets):
            return model_bytes

        onnx_proto_utils._add_onnxscript_fn = _no_custom_functions
        ts_utils.onnx_proto_utils._add_onnxscript_fn = _no_custom_functions
    tmp = path.with_name(path.name + ".tmp")
    with torch.no_grad():
        torch.onnx.export(wrapped, (x,), str(tmp), input_names=["image"], output_names=["floor_prob"],
                          opset_version=opset, dynamo=False,
                          dynamic_axes={"image": {0: "batch"}, "floor_prob": {0: "batch"}})
        ref = wrapped(x).numpy()
    sess = ort.InferenceSession(str(tmp), providers=["CPUExecutionProvider"])
    got = sess.run(None, {"image": x.numpy()})[0]
    tmp.replace(path)
    return float(np.abs(got - ref).max())


def evaluate_onnx(onnx_path, images, masks) -> list:
    """IoU of the exported model (probability > 0.5) on each (image, mask) pair, at the model's input size."""
    import onnxruntime as ort

    sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    out = []
    for i in range(0, len(images), 16):
        p = sess.run(None, {"image": _to_input(images[i:i + 16])})[0][:, 0]
        out.extend(iou(pp > 0.5, m) for pp, m in zip(p, masks[i:i + 16]))
    return out


def write_card(card_path, onnx_path, size_wh, facts, metrics):
    """The model card (YAML) read by :class:`models.onnx.OnnxSegmenter`."""
    import yaml

    card = {
        "name": "arlayout-floor-synth",
        "model": Path(onnx_path).name,
        "task": "floor probability (binary)",
        "input": {"size_wh": list(size_wh), "color_order": "RGB", "layout": "NCHW", "scale": 1 / 255.0,
                  "mean": list(MEAN_RGB), "std": list(STD_RGB), "name": "image"},
        "output": {"kind": "probability", "floor_classes": [0], "name": "floor_prob"},
        "provenance": ("trained by arlayout (python -m models.training.train_floor) from scratch on its own "
                       "synthetic renders (models.synthroom, domain randomised); no external data or weights"),
        "licence": "same as arlayout",
        "training": facts,
        "metrics": metrics,
        "limitations": ("trained on synthetic renders only (flat-shaded rooms, no real photos); real photos with "
                        "strong texture, reflections or furniture resembling floor may be segmented poorly; "
                        "GrabCut refinement (segmenter auto) corrects part of that"),
        "created_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
    }
    Path(card_path).write_text(yaml.safe_dump(card, sort_keys=False), encoding="utf-8")
    return card


def _parser() -> argparse.ArgumentParser:
    """The command line of :func:`main`."""
    ap = argparse.ArgumentParser(prog="python -m models.training.train_floor", description=__doc__.splitlines()[0])
    ap.add_argument("--n-train", type=int, default=2400, help="training renders")
    ap.add_argument("--n-heldout", type=int, default=100, help="held-out renders for the card's IoU")
    ap.add_argument("--steps", type=int, default=None, help="training steps (batches)")
    ap.add_argument("--minutes", type=float, default=None, help="train for this wall time instead of --steps")
    ap.add_argument("--batch", type=int, default=8)
    ap.add_argument("--p-half", type=float, default=0.7, help="share of batches shown at half resolution")
    ap.add_argument("--lr", type=float, default=4e-3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--size", default="256x192", help="network input WxH (multiples of 32)")
    ap.add_argument("--cache", default="/tmp/arlayout_floor", help="folder for the rendered data caches")
    ap.add_argument("--shard", type=int, default=1200, help="renders per cache file")
    ap.add_argument("--out", default="models/floor.onnx", help="output .onnx (the card goes beside it, .yaml)")
    ap.add_argument("--smoke", action="store_true", help="tiny CI run: few renders, few steps")
    ap.add_argument("--init", default=None, metavar="CKPT.pt", help="start from these weights (continue a run)")
    ap.add_argument("--p-negative", type=float, default=0.0,
                    help="share of samples replaced by a picture with no floor (wall crops, photographs)")
    ap.add_argument("--init-onnx", default=None, metavar="MODEL.onnx",
                    help="start from the weights of an exported model (for example the shipped models/floor.onnx)")
    ap.add_argument("--extra-data", action="append", default=[], metavar="RECIPE:N",
                    help="also train on N renders of this data recipe (models.training.data.RECIPES), from its "
                         "own seeds; repeatable")
    ap.add_argument("--outdoor", type=int, default=0, metavar="N",
                    help="draw N synthetic outdoor scenes (models.training.outdoor, no floor) for --p-outdoor")
    ap.add_argument("--p-outdoor", type=float, default=0.0,
                    help="share of samples replaced by one of the --outdoor scenes")
    ap.add_argument("--export-checkpoint", default=None, metavar="CKPT.pt",
                    help="only export (and measure) the weights saved in CKPT.pt, no training")
    return ap


def main(argv=None) -> int:
    """``python -m models.training.train_floor``: render data, train, export, measure, write the card."""
    from models.training import data

    a = _parser().parse_args(argv)
    w, h = (int(v) for v in a.size.split("x"))
    if w % 32 or h % 32:
        print(f"error: --size must be multiples of 32, got {a.size}", file=sys.stderr)
        return 2
    extra_n = {}
    for spec in a.extra_data:  # checked before any rendering
        recipe, _, count = spec.partition(":")
        if recipe not in data.RECIPES or not count.isdigit():
            print(f"error: --extra-data must be RECIPE:N with RECIPE in {sorted(data.RECIPES)}, got {spec!r}",
                  file=sys.stderr)
            return 2
        extra_n[recipe] = int(count)
    if (a.p_outdoor > 0) != (a.outdoor > 0):
        print("error: --outdoor N and --p-outdoor P go together (both or neither)", file=sys.stderr)
        return 2
    if a.smoke or a.export_checkpoint:
        extra_n = {}
    log = lambda m: print(m, file=sys.stderr, flush=True)  # noqa: E731
    cache = Path(a.cache)
    t0 = time.perf_counter()
    if a.smoke:
        imgs, msks = data.render_set(data.TRAIN_SEED_BASE + np.arange(a.n_train), (w, h))
        h_imgs, h_msks = data.render_set(data.HELDOUT_SEED_BASE + np.arange(a.n_heldout), (w, h), degrade=True)
    else:
        parts = []
        for start in range(0, 0 if a.export_checkpoint else a.n_train, a.shard):
            n = min(a.shard, a.n_train - start)
            seeds = data.TRAIN_SEED_BASE + start + np.arange(n)
            parts.append(data.load_or_render(cache / f"train_{start // a.shard}.npz", seeds, (w, h), progress=log))
        for recipe, count in extra_n.items():
            for start in range(0, count, EXTRA_SHARD):
                seeds = data.RECIPE_SEED_BASE[recipe] + start + np.arange(min(EXTRA_SHARD, count - start))
                parts.append(data.load_or_render(cache / f"train_{recipe}_{start // EXTRA_SHARD}.npz", seeds, (w, h),
                                                 progress=log, recipe=recipe))
        imgs = np.concatenate([p[0] for p in parts]) if parts else np.zeros((0, h, w, 3), np.uint8)
        msks = np.concatenate([p[1] for p in parts]) if parts else np.zeros((0, h, w), bool)
        h_imgs, h_msks = data.load_or_render(cache / "heldout.npz", data.HELDOUT_SEED_BASE + np.arange(a.n_heldout),
                                             (w, h), degrade=True, progress=log)
    outdoor = None
    if a.outdoor > 0 and not a.export_checkpoint:
        from models.training.outdoor import load_or_draw_outdoor

        outdoor = load_or_draw_outdoor(None if a.smoke else cache / f"outdoor_{a.outdoor}.npz", a.outdoor, (w, h),
                                       progress=log)
    t_data = time.perf_counter() - t0
    steps = 3 if a.smoke else a.steps
    if steps is None and a.minutes is None:
        steps = 600
    if a.export_checkpoint:
        torch = _torch()
        model = build_model()
        model.load_state_dict(torch.load(a.export_checkpoint))
        model.eval()
        facts = {"checkpoint": str(a.export_checkpoint)}
    else:
        model, facts = train(imgs, msks, steps=steps, minutes=None if steps is not None else a.minutes,
                             batch=a.batch, lr=a.lr, seed=a.seed, threads=a.threads, log=log, p_half=a.p_half,
                             checkpoint=None if a.smoke else cache / "floor_checkpoint.pt",
                             stop_file=None if a.smoke else cache / "STOP", init=a.init,
                             p_negative=a.p_negative, init_onnx=a.init_onnx, outdoor=outdoor,
                             p_outdoor=a.p_outdoor)
    if outdoor is not None:
        from models.training.outdoor import OUTDOOR_SEED

        facts.setdefault("outdoor", {})["seed"] = OUTDOOR_SEED
    out = Path(a.out)
    diff = export_onnx(model, out, (w, h))
    ious = evaluate_onnx(out, h_imgs, h_msks)
    n_params = sum(int(p.numel()) for p in model.parameters())
    facts.update({"data": {"train_renders": int(len(imgs)), "heldout_renders": int(len(h_imgs)),
                           **({"extra_renders": {r: {"n": n, "first_seed": data.RECIPE_SEED_BASE[r],
                                                     "recipe": data.RECIPES[r]} for r, n in extra_n.items()}}
                              if extra_n else {}),
                           "train_seeds": f"{data.TRAIN_SEED_BASE}..{data.TRAIN_SEED_BASE + a.n_train - 1}",
                           "heldout_seeds": f"{data.HELDOUT_SEED_BASE}..{data.HELDOUT_SEED_BASE + len(h_imgs) - 1}",
                           "render_size_wh": [w, h], "floor_fraction": round(float(msks.mean()), 4),
                           "data_seconds": round(t_data, 1)},
                  "parameters": n_params, "onnx_bytes": out.stat().st_size,
                  "onnx_max_abs_diff_vs_torch": diff, "command": "python -m models.training.train_floor "
                  + " ".join(argv if argv is not None else sys.argv[1:])})
    metrics = {"synthetic_heldout_iou_mean_model_only": round(float(np.mean(ious)), 4),
               "synthetic_heldout_iou_median_model_only": round(float(np.median(ious)), 4),
               "synthetic_heldout_n": len(ious)}
    card = write_card(out.with_suffix(".yaml"), out, (w, h), facts, metrics)
    print(json.dumps({"onnx": str(out), "parameters": n_params, "bytes": card["training"]["onnx_bytes"],
                      "max_abs_diff": diff, **metrics}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
