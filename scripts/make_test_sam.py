#!/usr/bin/env python3
"""Write tiny ONNX models with SAM's exact encoder/decoder signatures, for Ashlar's tests.

No weights: the graphs compute things a test can check by hand.

encoder.onnx      image [1,3,1024,1024] f32 (SAM-preprocessed) -> image_embeddings
                  [1,256,64,64]: channel c is the 16x16 average of input channel c % 3, so
                  a test sees the normalisation, the channel order and the bottom-right pad.
encoder_raw.onnx  input_image [H,W,3] u8 (a "preprocess-included" export) ->
                  image_embeddings filled with the mean of the red channel.
decoder.onnx      SAM's ONNX decoder signature with M = 4 masks; decoder_single.onnx: M = 1.
                  masks[1,M,H,W] are logits at the ORIGINAL size orig_im_size = [H, W]:
                  the union of disks of radius 20 px * sqrt(f_m * (1 + has_mask_input))
                  around the positive points (label 1), mapped back from the 1024 frame by
                  1024 / max(H, W), with f = [1, 0.5, 1, 1.5]; union the box (labels 2, 3);
                  minus disks of radius 10 px around negative points (label 0). The logits
                  are all -1 unless exactly one of "a padding point (label -1) is present"
                  and "a box is present" holds, as SAM's ONNX example prescribes.
                  iou_predictions = [0.8, 0.5, 0.95, 0.7] (M = 4) or [0.8];
                  low_res_masks = mask_input * has_mask_input + 1 for every m.
decoder_post.onnx SAM's signature with M = 1 whose masks are made from low_res_masks exactly
                  as SAM's export post-processes them (Resize linear half_pixel to 1024x1024,
                  crop to the resized image, Resize to orig_im_size): low_res_masks =
                  12^2 - |q - p/4|^2 over the 256 grid q, p = first point in the 1024 frame.

Usage: make_test_sam.py OUT_DIR
"""

import os
import sys

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper

OPSET = 17
BIG = 1e9


def const(name, value, dtype=np.float32):
    return helper.make_node(
        "Constant", [], [name], value=numpy_helper.from_array(np.array(value, dtype=dtype), name)
    )


def save(graph, path):
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)])
    model.ir_version = 8
    onnx.checker.check_model(model)
    onnx.save(model, path)


def encoder(path):
    weight = np.zeros((256, 3, 1, 1), np.float32)
    for c in range(256):
        weight[c, c % 3, 0, 0] = 1.0
    nodes = [
        helper.make_node("AveragePool", ["image"], ["pooled"], kernel_shape=[16, 16], strides=[16, 16]),
        helper.make_node("Conv", ["pooled", "weight"], ["image_embeddings"]),
    ]
    graph = helper.make_graph(
        nodes,
        "test_sam_encoder",
        [helper.make_tensor_value_info("image", TensorProto.FLOAT, [1, 3, 1024, 1024])],
        [helper.make_tensor_value_info("image_embeddings", TensorProto.FLOAT, [1, 256, 64, 64])],
        [numpy_helper.from_array(weight, "weight")],
    )
    save(graph, path)


def encoder_raw(path):
    nodes = [
        helper.make_node("Cast", ["input_image"], ["as_float"], to=TensorProto.FLOAT),
        const("red_index", 0, np.int64),
        helper.make_node("Gather", ["as_float", "red_index"], ["red"], axis=2),
        helper.make_node("ReduceMean", ["red"], ["mean"], keepdims=0),
        const("shape", [1, 256, 64, 64], np.int64),
        helper.make_node("Expand", ["mean", "shape"], ["image_embeddings"]),
    ]
    graph = helper.make_graph(
        nodes,
        "test_sam_encoder_raw",
        [helper.make_tensor_value_info("input_image", TensorProto.UINT8, ["H", "W", 3])],
        [helper.make_tensor_value_info("image_embeddings", TensorProto.FLOAT, [1, 256, 64, 64])],
    )
    save(graph, path)


def save_decoder(nodes, name, masks, path):
    """Saves `nodes` as a decoder graph with SAM's exact ONNX decoder signature and `masks`
    output masks (1 or the multimask 3)."""
    f = TensorProto.FLOAT
    graph = helper.make_graph(
        nodes,
        name,
        [
            helper.make_tensor_value_info("image_embeddings", f, [1, 256, 64, 64]),
            helper.make_tensor_value_info("point_coords", f, [1, "N", 2]),
            helper.make_tensor_value_info("point_labels", f, [1, "N"]),
            helper.make_tensor_value_info("mask_input", f, [1, 1, 256, 256]),
            helper.make_tensor_value_info("has_mask_input", f, [1]),
            helper.make_tensor_value_info("orig_im_size", f, [2]),
        ],
        [
            helper.make_tensor_value_info("masks", f, [1, masks, "H", "W"]),
            helper.make_tensor_value_info("iou_predictions", f, [1, masks]),
            helper.make_tensor_value_info("low_res_masks", f, [1, masks, 256, 256]),
        ],
    )
    save(graph, path)


def decoder(path, factors, scores):
    m = len(factors)
    n = []
    add = lambda op, ins, out, **kw: n.append(helper.make_node(op, ins, [out], **kw)) or out
    n += [
        const("i0", 0, np.int64),
        const("i1", 1, np.int64),
        const("axis0", [0], np.int64),
        const("zero", 0.0),
        const("one", 1.0),
        const("two", 2.0),
        const("three", 3.0),
        const("minus_one", -1.0),
        const("half", 0.5),
        const("side", 1024.0),
        const("big", BIG),
        const("neg_big", -BIG),
        const("r2", 400.0),
        const("neg_r2", 100.0),
        const("factors", np.array(factors, np.float32).reshape(m, 1, 1)),
        const("iou", np.array(scores, np.float32).reshape(1, m)),
        const("col3", [-1, 1, 1], np.int64),
        const("row3", [1, -1, 1], np.int64),
        const("lin3", [1, 1, -1], np.int64),
        const("col2", [-1, 1], np.int64),
        const("row2", [1, -1], np.int64),
        const("low_shape", [1, m, 256, 256], np.int64),
    ]
    h = add("Gather", ["orig_im_size", "i0"], "h", axis=0)
    w = add("Gather", ["orig_im_size", "i1"], "w", axis=0)
    scale = add("Div", ["side", add("Max", [h, w], "long")], "scale")
    coords = add("Div", [add("Squeeze", ["point_coords", "axis0"], "coords1024"), scale], "coords")
    px = add("Gather", [coords, "i0"], "px", axis=1)
    py = add("Gather", [coords, "i1"], "py", axis=1)
    labels = add("Squeeze", ["point_labels", "axis0"], "labels")
    xs = add("Range", ["zero", w, "one"], "xs")
    ys = add("Range", ["zero", h, "one"], "ys")
    dx = add("Sub", [add("Reshape", [xs, "lin3"], "xs3"), add("Reshape", [px, "col3"], "px3")], "dx")
    dy = add("Sub", [add("Reshape", [ys, "row3"], "ys3"), add("Reshape", [py, "col3"], "py3")], "dy")
    d2 = add("Add", [add("Mul", [dx, dx], "dx2"), add("Mul", [dy, dy], "dy2")], "d2")
    lab3 = add("Reshape", [labels, "col3"], "lab3")
    pos = add(
        "ReduceMax",
        [add("Where", [add("Equal", [lab3, "one"], "is_pos"), add("Neg", [d2], "nd2"), "neg_big"], "pos_w")],
        "pos_term",
        axes=[0],
        keepdims=0,
    )
    neg = add(
        "ReduceMin",
        [add("Where", [add("Equal", [lab3, "zero"], "is_neg"), d2, "big"], "neg_w")],
        "neg_term",
        axes=[0],
        keepdims=0,
    )

    def pick(label, values, name):
        mask = add("Equal", [labels, label], name + "_is")
        return add("ReduceSum", [add("Where", [mask, values, "zero"], name + "_w"), "axis0"], name, keepdims=0)

    bx0, by0 = pick("two", px, "bx0"), pick("two", py, "by0")
    bx1, by1 = pick("three", px, "bx1"), pick("three", py, "by1")

    def present(label, name):
        flags = add("Cast", [add("Equal", [labels, label], name + "_eq")], name + "_f", to=TensorProto.FLOAT)
        return add("Greater", [add("ReduceSum", [flags, "axis0"], name + "_n", keepdims=0), "half"], name)

    has_box = present("two", "has_box")
    has_pad = present("minus_one", "has_pad")
    xs2 = add("Reshape", [xs, "row2"], "xs2")
    ys2 = add("Reshape", [ys, "col2"], "ys2")
    bx = add("Min", [add("Sub", [xs2, bx0], "bl"), add("Sub", [bx1, xs2], "br")], "bx")
    by = add("Min", [add("Sub", [ys2, by0], "bt"), add("Sub", [by1, ys2], "bb")], "by")
    box = add("Where", [has_box, add("Min", [bx, by], "box_d"), "neg_big"], "box_term")
    radius2 = add("Mul", [add("Mul", ["r2", add("Add", ["one", "has_mask_input"], "grow")], "r2g"), "factors"], "r2k")
    combined = add("Max", [add("Add", [radius2, pos], "pos_k"), box], "with_box")
    combined = add("Min", [combined, add("Sub", [neg, "neg_r2"], "neg_lim")], "with_neg")
    emb_zero = add("Mul", [add("ReduceMean", ["image_embeddings"], "emb_mean", keepdims=0), "zero"], "emb_zero")
    combined = add("Add", [combined, emb_zero], "with_emb")
    valid = add("Xor", [has_pad, has_box], "valid")
    final = add("Where", [valid, combined, "minus_one"], "final")
    add("Unsqueeze", [final, "axis0"], "masks")
    add("Identity", ["iou"], "iou_predictions")
    low = add("Add", [add("Mul", ["mask_input", "has_mask_input"], "low_in"), "one"], "low")
    add("Expand", [low, "low_shape"], "low_res_masks")
    save_decoder(n, "test_sam_decoder", m, path)


def decoder_post(path):
    n = []
    add = lambda op, ins, out, **kw: n.append(helper.make_node(op, ins, [out], **kw)) or out
    n += [
        const("i0", 0, np.int64),
        const("i1", 1, np.int64),
        const("half", 0.5),
        const("quarter", 0.25),
        const("side", 1024.0),
        const("r2", 144.0),
        const("grid", np.arange(256, dtype=np.float32)),
        const("col", [1, 256], np.int64),
        const("row", [256, 1], np.int64),
        const("low_shape", [1, 1, 256, 256], np.int64),
        const("up_sizes", [1, 1, 1024, 1024], np.int64),
        const("lead", [1, 1], np.int64),
        const("zeros2", [0, 0], np.int64),
        const("axes23", [2, 3], np.int64),
        const("unsq", [0], np.int64),
        const("iou", np.array([[0.9]], np.float32)),
    ]
    first = add("Gather", ["point_coords", "i0"], "first_all", axis=1)
    px = add("Mul", [add("Gather", [first, "i0"], "px1024", axis=1), "quarter"], "px")
    py = add("Mul", [add("Gather", [first, "i1"], "py1024", axis=1), "quarter"], "py")
    dx = add("Sub", [add("Reshape", ["grid", "col"], "gx"), px], "dx")
    dy = add("Sub", [add("Reshape", ["grid", "row"], "gy"), py], "dy")
    d2 = add("Add", [add("Mul", [dx, dx], "dx2"), add("Mul", [dy, dy], "dy2")], "d2")
    low = add("Reshape", [add("Sub", ["r2", d2], "low2d"), "low_shape"], "low_res_masks")
    up = add("Resize", [low, "", "", "up_sizes"], "up", mode="linear", coordinate_transformation_mode="half_pixel")
    h = add("Gather", ["orig_im_size", "i0"], "h", axis=0)
    w = add("Gather", ["orig_im_size", "i1"], "w", axis=0)
    scale = add("Div", ["side", add("Max", [h, w], "long")], "scale")
    rh = add("Floor", [add("Add", [add("Mul", [scale, h], "sh"), "half"], "sh5")], "rh")
    rw = add("Floor", [add("Add", [add("Mul", [scale, w], "sw"), "half"], "sw5")], "rw")
    ends = add(
        "Cast",
        [add("Concat", [add("Unsqueeze", [rh, "unsq"], "rh1"), add("Unsqueeze", [rw, "unsq"], "rw1")], "ends_f", axis=0)],
        "ends",
        to=TensorProto.INT64,
    )
    crop = add("Slice", [up, "zeros2", ends, "axes23"], "crop")
    size = add("Concat", ["lead", add("Cast", ["orig_im_size"], "orig_i", to=TensorProto.INT64)], "out_sizes", axis=0)
    add("Resize", [crop, "", "", size], "masks", mode="linear", coordinate_transformation_mode="half_pixel")
    add("Identity", ["iou"], "iou_predictions")
    save_decoder(n, "test_sam_decoder_post", 1, path)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    encoder(os.path.join(out, "encoder.onnx"))
    encoder_raw(os.path.join(out, "encoder_raw.onnx"))
    decoder(os.path.join(out, "decoder.onnx"), [1.0, 0.5, 1.0, 1.5], [0.8, 0.5, 0.95, 0.7])
    decoder(os.path.join(out, "decoder_single.onnx"), [1.0], [0.8])
    decoder_post(os.path.join(out, "decoder_post.onnx"))


if __name__ == "__main__":
    main()
