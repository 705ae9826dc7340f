"""models.tflite_onnx: MOSAIC R3 translated from TFLite to ONNX agrees with the TFLite interpreter.

The reference class maps in ../shared/models/ade20k-mosaic-r3/reference/ were made by LiteRT on the
original file; the translation is run by onnxruntime. Error cases patch single fields of the real
flatbuffer (an operator code, an activation, a buffer index) so that each refusal meets a real file.
"""

from pathlib import Path

import cv2
import numpy as np
import pytest

from models.errors import ConversionError
from models.tflite_onnx import SUPPORTED_OPERATORS, convert_tflite, read_tflite_info

ROOT = Path(__file__).resolve().parents[2]
NET = ROOT.parent / "shared" / "models" / "ade20k-mosaic-r3"
TFLITE = NET / "mobile_segmenter_r3_quant_argmax_uint8.tflite"
REFERENCES = ("hypersim-bathroom", "IMG_0214", "ade20k-val-1")

needs_net = pytest.mark.skipif(not TFLITE.is_file(), reason=f"the MOSAIC R3 TFLite file is not in {NET}")


@pytest.fixture(scope="module")
def tflite_bytes():
    if not TFLITE.is_file():
        pytest.skip(f"the MOSAIC R3 TFLite file is not in {NET}")
    return TFLITE.read_bytes()


def _convert(data):
    return convert_tflite(data, output_names={"SemanticPredictions": "classes"},
                          extra_outputs={"scores": "decoder/add"})


@pytest.fixture(scope="module")
def session(tflite_bytes):
    """The translated network in onnxruntime (translated once for the module)."""
    import onnxruntime as ort

    so = ort.SessionOptions()
    so.intra_op_num_threads = 2
    so.log_severity_level = 3
    return ort.InferenceSession(_convert(tflite_bytes).SerializeToString(), sess_options=so,
                                providers=["CPUExecutionProvider"])


def _reference(name):
    rgb = cv2.cvtColor(cv2.imread(str(NET / "reference" / f"{name}.input512.png"), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    return rgb.astype(np.float32)[None], cv2.imread(str(NET / "reference" / f"{name}.classes.png"), cv2.IMREAD_UNCHANGED)


@needs_net
def test_the_file_uses_exactly_the_translated_operators(tflite_bytes):
    info = read_tflite_info(tflite_bytes)
    assert set(info.operators) == set(SUPPORTED_OPERATORS)
    assert info.operators["CONV_2D"] == 44 and info.operators["DEPTHWISE_CONV_2D"] == 23
    assert info.inputs == (("PreprocessedImageTensor", "UINT8", (1, 512, 512, 3)),)
    assert info.outputs == (("SemanticPredictions", "INT32", (1, 512, 512)),)


@needs_net
def test_graph_inputs_and_outputs(session):
    (inp,) = session.get_inputs()
    assert (inp.name, inp.shape, inp.type) == ("image", ["batch", 512, 512, 3], "tensor(float)")
    outs = {o.name: (o.shape, o.type) for o in session.get_outputs()}
    assert outs == {"classes": (["batch", 512, 512], "tensor(int32)"),
                    "scores": (["batch", 32, 128, 128], "tensor(float)")}


@needs_net
@pytest.mark.parametrize("name", REFERENCES)
def test_class_map_agrees_with_the_tflite_interpreter(session, name):
    x, truth = _reference(name)
    classes = session.run(["classes"], {"image": x})[0]
    assert classes.shape == (1, 512, 512) and classes.dtype == np.int32
    agree = float(np.mean(classes[0] == truth))
    assert agree >= 0.98, f"{name}: {100 * agree:.2f} % of pixels agree with TFLite"


@needs_net
def test_scores_argmax_is_the_class_map_and_the_batch_is_free(session):
    x, _ = _reference("hypersim-bathroom")
    pair = np.concatenate([x, np.ascontiguousarray(x[:, :, ::-1])])
    classes, scores = session.run(["classes", "scores"], {"image": pair})
    assert scores.shape == (2, 32, 128, 128) and classes.shape == (2, 512, 512)
    assert scores.min() >= 0.0  # both branches of decoder/add end in a ReLU
    # the resize is TFLite's asymmetric one: output pixel 4i lies on score pixel i
    assert np.array_equal(scores.argmax(axis=1), classes[:, ::4, ::4])
    single = session.run(["classes"], {"image": x})[0]
    assert np.array_equal(single[0], classes[0])


@needs_net
def test_scores_only_graph_leaves_out_the_full_size_resize_and_argmax(tflite_bytes):
    full = _convert(tflite_bytes)
    fast = convert_tflite(tflite_bytes, extra_outputs={"scores": "decoder/add"}, file_outputs=False)
    assert [o.name for o in fast.graph.output] == ["scores"]
    ops = [n.op_type for n in fast.graph.node]
    assert "ArgMax" not in ops and ops.count("Resize") == [n.op_type for n in full.graph.node].count("Resize") - 1
    assert {t.name for t in fast.graph.initializer} < {t.name for t in full.graph.initializer}
    with pytest.raises(ConversionError, match="no output"):
        convert_tflite(tflite_bytes, file_outputs=False)


@needs_net
def test_conversion_is_deterministic(tflite_bytes):
    assert _convert(tflite_bytes).SerializeToString() == _convert(tflite_bytes).SerializeToString()


# --- refusals, each on the real file with one field patched ---------------------------------------------------------


def _field_pos(table, vt_offset: int) -> int:
    """Byte position of a flatbuffer table's field (vtable offset 4 + 2 * field index); it must be stored."""
    o = table._tab.Offset(vt_offset)
    assert o, "the field is not stored in the file"
    return table._tab.Pos + o


def _first_op(data: bytes, name: str):
    import tflite

    model = tflite.Model.GetRootAsModel(data, 0)
    codes = {v: k for k, v in vars(tflite.BuiltinOperator).items() if not k.startswith("_")}
    g = model.Subgraphs(0)
    for i in range(g.OperatorsLength()):
        op = g.Operators(i)
        oc = model.OperatorCodes(op.OpcodeIndex())
        if codes[max(oc.BuiltinCode(), oc.DeprecatedBuiltinCode())] == name:
            return model, g, op, oc
    raise AssertionError(f"no {name} in the file")


def _patch(data: bytes, pos: int, value: int, fmt: str) -> bytes:
    import struct

    buf = bytearray(data)
    struct.pack_into(fmt, buf, pos, value)
    return bytes(buf)


def test_refuses_a_file_that_is_not_tflite():
    with pytest.raises(ConversionError, match="not a TFLite flatbuffer"):
        convert_tflite(b"\x89PNG\r\n\x1a\n" + bytes(64))


@needs_net
def test_refuses_an_operator_it_does_not_translate(tflite_bytes):
    _, _, _, oc = _first_op(tflite_bytes, "ARG_MAX")
    data = _patch(tflite_bytes, _field_pos(oc, 4), 18, "<b")  # deprecated_builtin_code: ARG_MAX -> MUL
    data = _patch(data, _field_pos(oc, 10), 18, "<i")  # builtin_code
    assert "MUL" in read_tflite_info(data).operators
    with pytest.raises(ConversionError, match="operators that are not translated: MUL"):
        _convert(data)


@needs_net
def test_refuses_a_fused_activation_it_does_not_translate(tflite_bytes):
    import tflite

    _, _, op, _ = _first_op(tflite_bytes, "CONV_2D")
    o = op.BuiltinOptions()
    opts = tflite.Conv2DOptions()
    opts.Init(o.Bytes, o.Pos)
    assert opts.FusedActivationFunction() == 1  # RELU, stored
    data = _patch(tflite_bytes, _field_pos(opts, 10), 4, "<b")  # TANH
    with pytest.raises(ConversionError, match="fused activation TANH is not translated"):
        _convert(data)


def _tensor_buffer_emptied(data: bytes, op_name: str, input_k: int) -> bytes:
    """The file with the op's k-th input pointing at buffer 0 (the empty one): a constant made run-time."""
    _, g, op, _ = _first_op(data, op_name)
    t = g.Tensors(int(op.InputsAsNumpy()[input_k]))
    return _patch(data, _field_pos(t, 8), 0, "<I")


@needs_net
@pytest.mark.parametrize("op_name, k, match", [
    ("CONV_2D", 1, "must be a constant in the file"),
    ("RESIZE_BILINEAR", 1, "the output size must be a constant"),
    ("STRIDED_SLICE", 1, "begin, end and strides must be constants"),
    ("ARG_MAX", 1, "the axis must be one constant"),
])
def test_refuses_run_time_values_where_constants_are_needed(tflite_bytes, op_name, k, match):
    with pytest.raises(ConversionError, match=match):
        _convert(_tensor_buffer_emptied(tflite_bytes, op_name, k))


@needs_net
def test_refuses_a_constant_of_an_untranslated_type(tflite_bytes):
    _, g, op, _ = _first_op(tflite_bytes, "CONV_2D")
    t = g.Tensors(int(op.InputsAsNumpy()[1]))
    data = _patch(tflite_bytes, _field_pos(t, 6), 1, "<b")  # weights' type UINT8 -> FLOAT16
    with pytest.raises(ConversionError, match="has type FLOAT16, which is not translated"):
        _convert(data)


@needs_net
def test_refuses_an_operand_used_before_it_is_computed(tflite_bytes):
    _, g, op, _ = _first_op(tflite_bytes, "CONV_2D")
    last = int(g.OutputsAsNumpy()[0])
    pos = op._tab.Vector(op._tab.Offset(6))  # the first op's inputs vector: its first element
    with pytest.raises(ConversionError, match="used before it is computed"):
        _convert(_patch(tflite_bytes, pos, last, "<i"))


@needs_net
def test_refuses_an_add_of_different_shapes(tflite_bytes):
    _, g, op, _ = _first_op(tflite_bytes, "ADD")
    t = g.Tensors(int(op.InputsAsNumpy()[0]))
    pos = t._tab.Vector(t._tab.Offset(4)) + 4 * 3  # its shape's channel count
    with pytest.raises(ConversionError, match="only equal shapes are translated"):
        _convert(_patch(tflite_bytes, pos, 31, "<i"))


@needs_net
def test_refuses_an_extra_output_that_is_not_in_the_file(tflite_bytes):
    with pytest.raises(ConversionError, match="has no tensor 'decoder/nothing'"):
        convert_tflite(tflite_bytes, extra_outputs={"scores": "decoder/nothing"})


# --- a one-operator file written here with the flatbuffers builder: STRIDED_SLICE against numpy ----------------------


def _strided_slice_file(shape, begin, end, strides, begin_mask=0, end_mask=0, shrink_mask=0) -> bytes:
    """A TFLite file (schema 3) of one STRIDED_SLICE of a float32 NHWC input; slot numbers as in schema.fbs."""
    import flatbuffers
    import tflite

    b = flatbuffers.Builder(1024)

    def ivec(vals):
        b.StartVector(4, len(vals), 4)
        for v in reversed(vals):
            b.PrependInt32(int(v))
        return b.EndVector()

    def table(slots):  # slots: (slot, kind, value) with kind "i32" | "u8" | "off"
        b.StartObject(1 + max(s for s, _, _ in slots))
        for s, kind, v in slots:
            {"i32": lambda: b.PrependInt32Slot(s, v, 0), "u8": lambda: b.PrependUint8Slot(s, v, 0),
             "off": lambda: b.PrependUOffsetTRelativeSlot(s, v, 0)}[kind]()
        return b.EndObject()

    def vec_of(offsets):
        b.StartVector(4, len(offsets), 4)
        for o in reversed(offsets):
            b.PrependUOffsetTRelative(o)
        return b.EndVector()

    consts = [np.asarray(v, np.int32) for v in (begin, end, strides)]
    buffers = [table([(0, "off", b.CreateByteVector(bytes(0)))])]  # buffer 0: the empty one
    buffers += [table([(0, "off", b.CreateByteVector(c.tobytes()))]) for c in consts]
    tensors = [table([(0, "off", ivec(shape)), (1, "u8", tflite.TensorType.FLOAT32), (3, "off", b.CreateString("x"))])]
    tensors += [table([(0, "off", ivec([len(shape)])), (1, "u8", tflite.TensorType.INT32), (2, "i32", k + 1),
                       (3, "off", b.CreateString(f"c{k}"))]) for k in range(3)]
    # the output (its shape is not read by the converter)
    tensors.append(table([(0, "off", ivec(shape)), (1, "u8", tflite.TensorType.FLOAT32), (3, "off", b.CreateString("y"))]))
    opts = table([(0, "i32", begin_mask), (1, "i32", end_mask), (4, "i32", shrink_mask)])
    op = table([(1, "off", ivec([0, 1, 2, 3])), (2, "off", ivec([4])),
                (3, "u8", tflite.BuiltinOptions.StridedSliceOptions), (4, "off", opts)])
    code = table([(0, "u8", tflite.BuiltinOperator.STRIDED_SLICE), (3, "i32", tflite.BuiltinOperator.STRIDED_SLICE)])
    sub = table([(0, "off", vec_of(tensors)), (1, "off", ivec([0])), (2, "off", ivec([4])), (3, "off", vec_of([op]))])
    model = table([(0, "i32", 3), (1, "off", vec_of([code])), (2, "off", vec_of([sub])), (4, "off", vec_of(buffers))])
    b.Finish(model, file_identifier=b"TFL3")
    return bytes(b.Output())


@pytest.mark.parametrize("begin, end, strides, begin_mask, end_mask", [
    ([0, 1, 0, 2], [1, 3, 6, 8], [1, 1, 1, 1], 0, 0),
    ([0, 0, 1, 0], [0, 0, 0, 5], [1, 1, 2, 1], 0b0011, 0b0110),  # masked axes run from the start / to the end
    ([0, 3, 0, 7], [1, 0, 6, 0], [1, -1, 1, -2], 0b0001, 0b1010),  # backwards
])
def test_strided_slice_matches_numpy(begin, end, strides, begin_mask, end_mask):
    import onnxruntime as ort

    shape = (1, 4, 6, 8)
    data = _strided_slice_file(shape, begin, end, strides, begin_mask, end_mask)
    assert read_tflite_info(data).operators == {"STRIDED_SLICE": 1}
    sess = ort.InferenceSession(convert_tflite(data).SerializeToString(), providers=["CPUExecutionProvider"])
    x = np.arange(np.prod(shape), dtype=np.float32).reshape(shape)
    got = sess.run(None, {"image": x})[0]
    want = x[tuple(slice(None if begin_mask >> a & 1 else begin[a], None if end_mask >> a & 1 else end[a], strides[a])
                   for a in range(4))]
    assert np.array_equal(got, want.transpose(0, 3, 1, 2))  # 4-D outputs come out NCHW


def test_refuses_strided_slice_shrink_masks():
    data = _strided_slice_file((1, 4, 6, 8), [0, 0, 0, 0], [1, 4, 6, 1], [1, 1, 1, 1], shrink_mask=0b1000)
    with pytest.raises(ConversionError, match="uses ellipsis, new-axis or shrink masks"):
        convert_tflite(data)
