"""Translate a quantised TFLite segmentation network into an ONNX graph, without TensorFlow.

The ``tflite`` package reads the flatbuffer; ``onnx`` writes the graph. The
translation covers the operators that MOSAIC R3
(``mobile_segmenter_r3_quant_argmax_uint8.tflite``) uses, and refuses any
other with :class:`~models.errors.ConversionError`:

``CONV_2D``, ``DEPTHWISE_CONV_2D``, ``ADD``, ``AVERAGE_POOL_2D``,
``RESIZE_BILINEAR``, ``CONCATENATION``, ``STRIDED_SLICE``, ``QUANTIZE``,
``ARG_MAX``.

How TFLite's semantics are carried over:

- Weights and biases are dequantised to float32 (``(q - zero_point) * scale``,
  per output channel where the file has one scale per channel). Activations
  run in float: the network is the float model that the quantised one
  approximates (no rounding to the uint8 grid between ops; ``QUANTIZE``, a
  requantisation, is the identity on real values).
- The input keeps TFLite's layout, NHWC, as raw values (a uint8 input's
  quantisation, ``(x - zero_point) * scale``, is the graph's first step);
  inside, every 4-D tensor is NCHW, so 4-D outputs are NCHW.
- ``SAME`` padding is TFLite's: the total padding ``max((out - 1) * stride +
  (k - 1) * dilation + 1 - in, 0)``, the smaller half before.
- Fused activations (``RELU``, ``RELU6``, ``RELU_N1_TO_1``) become a node after the op.
- ``RESIZE_BILINEAR``'s ``align_corners`` / ``half_pixel_centers`` map to
  ``Resize``'s ``align_corners`` / ``half_pixel`` / ``asymmetric``.
- The batch dimension is free (``batch``): a photo and its mirror image go in one run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from models.errors import ConversionError

__all__ = ["SUPPORTED_OPERATORS", "TfliteInfo", "read_tflite_info", "convert_tflite"]

SUPPORTED_OPERATORS = ("CONV_2D", "DEPTHWISE_CONV_2D", "ADD", "AVERAGE_POOL_2D", "RESIZE_BILINEAR", "CONCATENATION",
                       "STRIDED_SLICE", "QUANTIZE", "ARG_MAX")
"""The TFLite operators :func:`convert_tflite` translates."""

OPSET = 17
IR_VERSION = 8  # the lowest IR that carries opset 17: onnxruntime 1.18 and later load it
NHWC_TO_NCHW_AXIS = (0, 2, 3, 1)  # TFLite axis a of a 4-D tensor is axis NHWC_TO_NCHW_AXIS[a] inside the graph


def _tflite():
    try:
        import tflite
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ConversionError("converting a TFLite file needs the `tflite` package: pip install tflite") from e
    return tflite


def _enum_names(enum_class) -> dict:
    return {v: k for k, v in vars(enum_class).items() if not k.startswith("_")}


@dataclass(frozen=True)
class TfliteInfo:
    """What a TFLite file holds, as far as the translation cares.

    Attributes
    ----------
    operators : dict
        Operator name -> how many times the first subgraph uses it.
    inputs, outputs : tuple of (name, dtype name, shape tuple)
        The first subgraph's inputs and outputs.
    """

    operators: dict
    inputs: tuple
    outputs: tuple


class _Reader:
    """The first subgraph of a TFLite flatbuffer: tensors, their constants and quantisation, operators."""

    def __init__(self, data: bytes):
        tfl = _tflite()
        if len(data) < 8 or data[4:8] != b"TFL3":
            raise ConversionError("the file is not a TFLite flatbuffer (no TFL3 identifier); pass the .tflite file")
        self.tfl = tfl
        self.data = data
        self.model = tfl.Model.GetRootAsModel(data, 0)
        self.g = self.model.Subgraphs(0)
        self.op_names = _enum_names(tfl.BuiltinOperator)
        self.type_names = _enum_names(tfl.TensorType)

    def op_name(self, op) -> str:
        oc = self.model.OperatorCodes(op.OpcodeIndex())
        code = max(oc.BuiltinCode(), oc.DeprecatedBuiltinCode())  # files of schema < 3a keep it in the deprecated byte
        return self.op_names.get(code, f"builtin code {code}")

    def operators(self):
        for i in range(self.g.OperatorsLength()):
            yield self.g.Operators(i)

    def tensor(self, i: int):
        return self.g.Tensors(int(i))

    def name(self, i: int) -> str:
        return self.tensor(i).Name().decode("utf-8", "replace")

    def shape(self, i: int) -> tuple:
        t = self.tensor(i)
        return tuple(int(v) for v in t.ShapeAsNumpy()) if t.ShapeLength() else ()

    def dtype_name(self, i: int) -> str:
        return self.type_names.get(self.tensor(i).Type(), "?")

    def quant(self, i: int):
        """(scale (k,) float64, zero_point (k,) int64, axis) or None for a tensor without quantisation."""
        q = self.tensor(i).Quantization()
        if q is None or q.ScaleLength() == 0:
            return None
        return (q.ScaleAsNumpy().astype(np.float64), q.ZeroPointAsNumpy().astype(np.int64)
                if q.ZeroPointLength() else np.zeros(q.ScaleLength(), np.int64), int(q.QuantizedDimension()))

    def raw(self, i: int):
        """The constant's values in its stored dtype and shape, or None for a tensor computed at run time."""
        t = self.tensor(i)
        b = self.model.Buffers(t.Buffer())
        if b is None:
            return None
        if b.DataLength():
            raw = b.DataAsNumpy().tobytes()
        elif b.Offset() > 1:  # large models keep buffers after the flatbuffer, by offset
            raw = self.data[b.Offset(): b.Offset() + b.Size()]
        else:
            return None
        np_types = {"FLOAT32": np.float32, "INT32": np.int32, "UINT8": np.uint8, "INT8": np.int8, "INT64": np.int64,
                    "INT16": np.int16}
        dt = np_types.get(self.dtype_name(i))
        if dt is None:
            raise ConversionError(f"constant {self.name(i)!r} has type {self.dtype_name(i)}, which is not translated")
        return np.frombuffer(raw, dtype=dt).reshape(self.shape(i))

    def dequantised(self, i: int) -> np.ndarray:
        """A constant as float32: ``(q - zero_point) * scale``, per channel along the file's axis."""
        q = self.raw(i)
        if q is None:
            raise ConversionError(f"operand {self.name(i)!r} must be a constant in the file (weights, bias, sizes)")
        qp = self.quant(i)
        if qp is None or q.dtype == np.float32:
            return q.astype(np.float32)
        scale, zero, axis = qp
        bshape = [1] * q.ndim
        if scale.size > 1:
            bshape[axis] = scale.size
        return ((q.astype(np.float64) - zero.reshape(bshape)) * scale.reshape(bshape)).astype(np.float32)

    def options(self, op, cls_name: str):
        o = op.BuiltinOptions()
        if o is None:
            return None
        opts = getattr(self.tfl, cls_name)()
        opts.Init(o.Bytes, o.Pos)
        return opts

    def info(self) -> TfliteInfo:
        counts: dict = {}
        for op in self.operators():
            n = self.op_name(op)
            counts[n] = counts.get(n, 0) + 1

        def io(idx):
            return tuple((self.name(i), self.dtype_name(i), self.shape(i)) for i in idx)

        return TfliteInfo(counts, io(self.g.InputsAsNumpy()), io(self.g.OutputsAsNumpy()))


def read_tflite_info(data: bytes) -> TfliteInfo:
    """The operators, inputs and outputs of a TFLite file's first subgraph.

    Parameters
    ----------
    data : bytes
        The ``.tflite`` file's contents.

    Raises
    ------
    ConversionError
        When ``data`` is not a TFLite flatbuffer.
    """
    return _Reader(data).info()


def _same_pads(in_hw, k_hw, stride_hw, dilation_hw) -> list:
    """ONNX ``pads`` [top, left, bottom, right] of TFLite's SAME padding (the smaller half first)."""
    begin, end = [], []
    for n, k, s, d in zip(in_hw, k_hw, stride_hw, dilation_hw):
        out = -(-n // s)
        total = max((out - 1) * s + (k - 1) * d + 1 - n, 0)
        begin.append(total // 2)
        end.append(total - total // 2)
    return begin + end


class _Builder:
    """Accumulates ONNX nodes and initialisers while the TFLite operators are walked in order."""

    def __init__(self, reader: _Reader):
        from onnx import helper, numpy_helper

        self.r = reader
        self.helper = helper
        self.numpy_helper = numpy_helper
        self.nodes: list = []
        self.inits: list = []
        self.values: dict = {}  # TFLite tensor index -> ONNX value name (float, NCHW when 4-D)
        self._n = 0

    def fresh(self, stem: str) -> str:
        self._n += 1
        return f"{stem}_{self._n}"

    def const(self, array: np.ndarray, stem: str = "c") -> str:
        name = self.fresh(stem)
        self.inits.append(self.numpy_helper.from_array(np.ascontiguousarray(array), name))
        return name

    def node(self, op_type: str, inputs, stem: str | None = None, **attrs) -> str:
        out = self.fresh(stem or op_type.lower())
        self.nodes.append(self.helper.make_node(op_type, list(inputs), [out], **attrs))
        return out

    def value(self, i: int) -> str:
        if int(i) not in self.values:
            raise ConversionError(f"tensor {self.r.name(i)!r} is used before it is computed, or is a constant where "
                                  "a run-time tensor is expected")
        return self.values[int(i)]

    def activation(self, x: str, fused: int) -> str:
        kinds = _enum_names(self.r.tfl.ActivationFunctionType)
        kind = kinds.get(fused, str(fused))
        if kind == "NONE":
            return x
        if kind == "RELU":
            return self.node("Relu", [x])
        if kind in ("RELU6", "RELU_N1_TO_1"):
            lo, hi = (0.0, 6.0) if kind == "RELU6" else (-1.0, 1.0)
            return self.node("Clip", [x, self.const(np.float32(lo)), self.const(np.float32(hi))])
        raise ConversionError(f"fused activation {kind} is not translated (only RELU, RELU6, RELU_N1_TO_1)")

    def set_output(self, op, x: str) -> None:
        """Record ``x`` as the value of the op's (first) output."""
        self.values[int(op.OutputsAsNumpy()[0])] = x


def _conv(b: _Builder, op, depthwise: bool) -> None:
    r = b.r
    i_x, i_w, i_b = (int(v) for v in op.InputsAsNumpy()[:3])
    o = r.options(op, "DepthwiseConv2DOptions" if depthwise else "Conv2DOptions")
    w = r.dequantised(i_w)  # conv: (O, kh, kw, I); depthwise: (1, kh, kw, C * multiplier)
    in_shape = r.shape(i_x)  # (1, H, W, C)
    if depthwise:  # (C * multiplier, 1, kh, kw) in C groups: output c*M + m reads input c, as in TFLite
        w_onnx, group = w.transpose(3, 0, 1, 2), in_shape[3]
    else:
        w_onnx, group = w.transpose(0, 3, 1, 2), 1
    k_hw, stride, dil = w.shape[1:3], (o.StrideH(), o.StrideW()), (o.DilationHFactor(), o.DilationWFactor())
    pads = _same_pads(in_shape[1:3], k_hw, stride, dil) if o.Padding() == r.tfl.Padding.SAME else [0, 0, 0, 0]
    inputs = [b.value(i_x), b.const(w_onnx, "w")]
    if i_b >= 0:
        inputs.append(b.const(r.dequantised(i_b), "b"))  # int32 bias: its scale is input scale x weight scale
    y = b.node("Conv", inputs, kernel_shape=list(k_hw), strides=list(stride), dilations=list(dil), pads=pads,
               group=group)
    b.set_output(op, b.activation(y, o.FusedActivationFunction()))


def _add(b: _Builder, op) -> None:
    r = b.r
    i_a, i_b = (int(v) for v in op.InputsAsNumpy()[:2])
    if r.shape(i_a) != r.shape(i_b):
        raise ConversionError(f"ADD of shapes {r.shape(i_a)} and {r.shape(i_b)}: only equal shapes are translated")
    o = r.options(op, "AddOptions")
    y = b.node("Add", [b.value(i_a), b.value(i_b)])
    b.set_output(op, b.activation(y, o.FusedActivationFunction() if o is not None else 0))


def _average_pool(b: _Builder, op) -> None:
    r = b.r
    i_x = int(op.InputsAsNumpy()[0])
    o = r.options(op, "Pool2DOptions")
    k, s = (o.FilterHeight(), o.FilterWidth()), (o.StrideH(), o.StrideW())
    pads = _same_pads(r.shape(i_x)[1:3], k, s, (1, 1)) if o.Padding() == r.tfl.Padding.SAME else [0, 0, 0, 0]
    # TFLite's average leaves the padding out of the count, as count_include_pad=0 does
    y = b.node("AveragePool", [b.value(i_x)], kernel_shape=list(k), strides=list(s), pads=pads, count_include_pad=0)
    b.set_output(op, b.activation(y, o.FusedActivationFunction()))


def _resize_bilinear(b: _Builder, op) -> None:
    r = b.r
    i_x, i_size = (int(v) for v in op.InputsAsNumpy()[:2])
    size_hw = r.raw(i_size)
    if size_hw is None or size_hw.shape != (2,):
        raise ConversionError(f"RESIZE_BILINEAR {r.name(i_size)!r}: the output size must be a constant (h, w)")
    o = r.options(op, "ResizeBilinearOptions")
    align, half = (o.AlignCorners(), o.HalfPixelCenters()) if o is not None else (False, False)
    mode = "align_corners" if align else "half_pixel" if half else "asymmetric"
    x = b.value(i_x)
    # sizes (N, C, h, w) with N and C read at run time, so that the batch stays free
    nc = b.node("Slice", [b.node("Shape", [x]), b.const(np.array([0], np.int64)), b.const(np.array([2], np.int64))])
    sizes = b.node("Concat", [nc, b.const(size_hw.astype(np.int64))], axis=0)
    y = b.node("Resize", [x, "", "", sizes], mode="linear", coordinate_transformation_mode=mode)
    b.set_output(op, y)


def _concatenation(b: _Builder, op) -> None:
    r = b.r
    ins = [int(v) for v in op.InputsAsNumpy()]
    o = r.options(op, "ConcatenationOptions")
    rank = len(r.shape(ins[0]))
    axis = o.Axis() % rank
    y = b.node("Concat", [b.value(i) for i in ins], axis=NHWC_TO_NCHW_AXIS[axis] if rank == 4 else axis)
    b.set_output(op, b.activation(y, o.FusedActivationFunction()))


def _strided_slice(b: _Builder, op) -> None:
    r = b.r
    i_x, i_begin, i_end, i_stride = (int(v) for v in op.InputsAsNumpy()[:4])
    o = r.options(op, "StridedSliceOptions")
    if o.EllipsisMask() or o.NewAxisMask() or o.ShrinkAxisMask():
        raise ConversionError(f"STRIDED_SLICE {r.name(int(op.OutputsAsNumpy()[0]))!r} uses ellipsis, new-axis or "
                              "shrink masks, which are not translated")
    begin, end, stride = (r.raw(i) for i in (i_begin, i_end, i_stride))
    if begin is None or end is None or stride is None:
        raise ConversionError("STRIDED_SLICE: begin, end and strides must be constants in the file")
    shape = r.shape(i_x)
    starts, ends, axes, steps = [], [], [], []
    for a, n in enumerate(shape):
        st = int(stride[a])
        lo = (0 if st > 0 else n - 1) if o.BeginMask() >> a & 1 else int(begin[a])
        hi = int(end[a]) + (lo if o.Offset() else 0)
        hi = (n if st > 0 else -n - 1) if o.EndMask() >> a & 1 else hi
        if (lo, hi, st) in ((0, n, 1),):
            continue  # the whole axis
        starts.append(lo)
        ends.append(hi)
        axes.append(NHWC_TO_NCHW_AXIS[a] if len(shape) == 4 else a)
        steps.append(st)
    if not axes:
        b.set_output(op, b.value(i_x))
        return
    i64 = lambda v: b.const(np.array(v, np.int64))  # noqa: E731
    b.set_output(op, b.node("Slice", [b.value(i_x), i64(starts), i64(ends), i64(axes), i64(steps)]))


def _quantize(b: _Builder, op) -> None:
    # a requantisation (uint8 to uint8 at another scale) is the identity on real values
    b.set_output(op, b.value(int(op.InputsAsNumpy()[0])))


def _arg_max(b: _Builder, op) -> None:
    r = b.r
    i_x, i_axis = (int(v) for v in op.InputsAsNumpy()[:2])
    axis_arr = r.raw(i_axis)
    if axis_arr is None or axis_arr.size != 1:
        raise ConversionError("ARG_MAX: the axis must be one constant")
    rank = len(r.shape(i_x))
    axis = int(axis_arr.reshape(-1)[0]) % rank
    y = b.node("ArgMax", [b.value(i_x)], axis=NHWC_TO_NCHW_AXIS[axis] if rank == 4 else axis, keepdims=0)
    o = r.options(op, "ArgMaxOptions")
    if o is not None and o.OutputType() == r.tfl.TensorType.INT32:
        from onnx import TensorProto

        y = b.node("Cast", [y], to=TensorProto.INT32)
    b.set_output(op, y)


_HANDLERS = {
    "CONV_2D": lambda b, op: _conv(b, op, depthwise=False),
    "DEPTHWISE_CONV_2D": lambda b, op: _conv(b, op, depthwise=True),
    "ADD": _add,
    "AVERAGE_POOL_2D": _average_pool,
    "RESIZE_BILINEAR": _resize_bilinear,
    "CONCATENATION": _concatenation,
    "STRIDED_SLICE": _strided_slice,
    "QUANTIZE": _quantize,
    "ARG_MAX": _arg_max,
}


def _input(b: _Builder, index: int, name: str):
    """The graph input (raw values, NHWC, free batch) and the nodes that bring it to real values in NCHW."""
    from onnx import TensorProto

    r = b.r
    shape = r.shape(index)
    vi = b.helper.make_tensor_value_info(name, TensorProto.FLOAT, ["batch", *shape[1:]])
    x = name
    qp = r.quant(index)
    if qp is not None and r.dtype_name(index) in ("UINT8", "INT8"):
        x = b.node("Sub", [x, b.const(np.float32(qp[1][0]))])
        x = b.node("Mul", [x, b.const(np.float32(qp[0][0]))])
    b.values[index] = b.node("Transpose", [x], perm=[0, 3, 1, 2], stem="nchw")
    return vi


def _needed(nodes: list, inits: list, outputs) -> tuple:
    """The nodes and initialisers that the named outputs depend on (in their order)."""
    want, keep = set(outputs), []
    for n in reversed(nodes):
        if want.intersection(n.output):
            keep.append(n)
            want.update(n.input)
    return keep[::-1], [t for t in inits if t.name in want]


def convert_tflite(data: bytes, *, input_name: str = "image", output_names: dict | None = None,
                   extra_outputs: dict | None = None, file_outputs: bool = True, doc: str = ""):
    """Translate a TFLite file's first subgraph into an ONNX model.

    Parameters
    ----------
    data : bytes
        The ``.tflite`` file's contents.
    input_name : str
        Name of the ONNX input (float32, NHWC with a free batch, the raw
        values the TFLite input takes: 0-255 for a uint8 image).
    output_names : dict or None
        TFLite output tensor name -> ONNX output name (default: the TFLite names).
    extra_outputs : dict or None
        ONNX output name -> name of an inner TFLite tensor to expose as well
        (real values; NCHW when 4-D), e.g. ``{"scores": "decoder/add"}``.
    file_outputs : bool
        Also output the file's own outputs; False gives only ``extra_outputs``,
        without the nodes that only the file's outputs need (a smaller, faster graph).
    doc : str
        The ONNX graph's doc string.

    Returns
    -------
    onnx.ModelProto
        Checked by ``onnx.checker``; opset 17, IR version 8.

    Raises
    ------
    ConversionError
        When the file is not TFLite, uses an operator outside
        :data:`SUPPORTED_OPERATORS` or an option not translated, or names an
        output that is not in it.
    """
    import onnx
    from onnx import TensorProto

    r = _Reader(data)
    info = r.info()
    unknown = sorted(set(info.operators) - set(_HANDLERS))
    if unknown:
        raise ConversionError(f"the TFLite file uses operators that are not translated: {', '.join(unknown)} "
                              f"(translated: {', '.join(SUPPORTED_OPERATORS)})")
    b = _Builder(r)
    graph_inputs = [_input(b, int(r.g.InputsAsNumpy()[0]), input_name)]  # an image network: one NHWC input
    for op in r.operators():
        _HANDLERS[r.op_name(op)](b, op)

    by_name = {r.name(i): i for i in range(r.g.TensorsLength())}
    wanted = [((output_names or {}).get(r.name(i), r.name(i)), int(i)) for i in r.g.OutputsAsNumpy()]
    wanted = wanted if file_outputs else []
    for out_name, tfl_name in (extra_outputs or {}).items():
        if tfl_name not in by_name:
            raise ConversionError(f"extra output {out_name!r}: the TFLite file has no tensor {tfl_name!r}")
        wanted.append((out_name, by_name[tfl_name]))
    graph_outputs = []
    for out_name, i in wanted:
        b.nodes.append(b.helper.make_node("Identity", [b.value(i)], [out_name]))
        shape = list(r.shape(i))
        if len(shape) == 4:
            shape = [shape[a] for a in (0, 3, 1, 2)]
        shape[0] = "batch"
        elem = TensorProto.INT32 if r.dtype_name(i) == "INT32" and r.quant(i) is None else TensorProto.FLOAT
        graph_outputs.append(b.helper.make_tensor_value_info(out_name, elem, shape))
    if not wanted:
        raise ConversionError("no output: give extra_outputs when file_outputs is False")
    nodes, inits = _needed(b.nodes, b.inits, [name for name, _ in wanted])
    graph = b.helper.make_graph(nodes, "tflite_onnx", graph_inputs, graph_outputs, initializer=inits, doc_string=doc)
    model = b.helper.make_model(graph, opset_imports=[b.helper.make_opsetid("", OPSET)],
                                producer_name="arlayout models.tflite_onnx")
    model.ir_version = IR_VERSION
    onnx.checker.check_model(model)
    return model
