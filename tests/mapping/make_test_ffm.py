#!/usr/bin/python3
"""Writes the tiny feed-forward model that tests/mapping/test_ffm.cpp runs.

Usage: make_test_ffm.py OUT.onnx HEIGHT WIDTH

Inputs  "current", "previous": float [1, 3, H, W] (normalized images).
Outputs, all [1, C, H, W], every one depending on an input so no importer folds it away:
  "scale"    (3)  constant log(1), log(2), log(4)       -> exp gives 1, 2, 4
  "quat"     (4)  constant (2, 0, 2, 0), not unit norm  -> normalize gives (.7071, 0, .7071, 0)
  "opacity"  (1)  channel 0 of "previous"               -> sigmoid
  "sh"       (3)  "current" - 0.5                       (no activation)
  "extra"    (10) constant 7, then 0.1, 0.2, ..., 0.9   (higher SH from channel 1)
  "valid"    (1)  channel 0 of "current" > 0.5, as float
"""
import math
import sys

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper


def conv(name, source, weight, bias):
    """A 1x1 convolution node with its initializers: out[o] = sum_i weight[o][i] * in[i] + bias[o]."""
    w = np.asarray(weight, dtype=np.float32).reshape(len(bias), 3, 1, 1)
    b = np.asarray(bias, dtype=np.float32)
    inits = [numpy_helper.from_array(w, name + "_w"), numpy_helper.from_array(b, name + "_b")]
    node = helper.make_node("Conv", [source, name + "_w", name + "_b"], [name], kernel_shape=[1, 1])
    return node, inits


def main():
    out, h, w = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    nodes, inits = [], []

    def add(pair):
        nodes.append(pair[0])
        inits.extend(pair[1])

    zeros = lambda n: [[0.0] * 3 for _ in range(n)]
    add(conv("scale", "current", zeros(3), [math.log(1.0), math.log(2.0), math.log(4.0)]))
    add(conv("quat", "current", zeros(4), [2.0, 0.0, 2.0, 0.0]))
    add(conv("opacity", "previous", [[1.0, 0.0, 0.0]], [0.0]))
    add(conv("sh", "current", [[1, 0, 0], [0, 1, 0], [0, 0, 1]], [-0.5, -0.5, -0.5]))
    add(conv("extra", "current", zeros(10), [7.0] + [0.1 * k for k in range(1, 10)]))
    add(conv("red", "current", [[1.0, 0.0, 0.0]], [0.0]))
    inits.append(numpy_helper.from_array(np.array([0.5], dtype=np.float32), "half"))
    nodes.append(helper.make_node("Greater", ["red", "half"], ["is_red"]))
    nodes.append(helper.make_node("Cast", ["is_red"], ["valid"], to=TensorProto.FLOAT))

    image = lambda name: helper.make_tensor_value_info(name, TensorProto.FLOAT, [1, 3, h, w])
    output = lambda name, c: helper.make_tensor_value_info(name, TensorProto.FLOAT, [1, c, h, w])
    graph = helper.make_graph(
        nodes, "rmgs_test_ffm", [image("current"), image("previous")],
        [output("scale", 3), output("quat", 4), output("opacity", 1), output("sh", 3),
         output("extra", 10), output("valid", 1)], inits)
    # Opset 11: what OpenCV 4.6's importer knows best.
    model = helper.make_model(graph, producer_name="rmgs-test",
                              opset_imports=[helper.make_opsetid("", 11)])
    onnx.checker.check_model(model)
    onnx.save(model, out)


if __name__ == "__main__":
    main()
