#!/usr/bin/python3
"""Writes a stand-in for an LPIPS export that tests/eval/test_lpips.cpp runs: the same
interface (inputs "in0", "in1": float [1, 3, H, W] in [-1, 1]; output "dist" [1, 1, 1, 1]),
with a known function instead of the trained network: dist = mean |in0 - in1|.

Usage: make_test_lpips.py OUT.onnx HEIGHT WIDTH
"""
import sys

import onnx
from onnx import TensorProto, helper


def main():
    out, h, w = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    nodes = [
        helper.make_node("Sub", ["in0", "in1"], ["diff"]),
        helper.make_node("Abs", ["diff"], ["absdiff"]),
        helper.make_node("ReduceMean", ["absdiff"], ["dist"], axes=[1, 2, 3], keepdims=1),
    ]
    image = lambda name: helper.make_tensor_value_info(name, TensorProto.FLOAT, [1, 3, h, w])
    graph = helper.make_graph(
        nodes, "rmgs_test_lpips", [image("in0"), image("in1")],
        [helper.make_tensor_value_info("dist", TensorProto.FLOAT, [1, 1, 1, 1])])
    model = helper.make_model(graph, producer_name="rmgs-test",
                              opset_imports=[helper.make_opsetid("", 11)])
    onnx.checker.check_model(model)
    onnx.save(model, out)


if __name__ == "__main__":
    main()
