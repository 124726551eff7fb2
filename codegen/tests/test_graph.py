from __future__ import annotations

import casadi as ca
import pytest
from inclino.codegen.errors import CodegenError
from inclino.codegen.graph import OPS, build, live_nodes, walk
from inclino.models.angles import wrap180_sx, wrap360_sx
from inclino.models.catalog import all_blocks
from inclino.models.design import load_design


def fn(inputs, outputs):
    return ca.Function("f", list(inputs.values()), list(outputs.values()), list(inputs),
                       list(outputs))


def test_walk_reads_every_instruction_into_named_nodes():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    g = walk(fn({"x": x, "y": y}, {"s": x * y + 3.0, "r": ca.atan2(y, x)}), "demo")
    ops = [n.op for n in g.nodes]
    assert ops.count("input") == 2 and "mul" in ops and "add" in ops and "atan2" in ops
    assert set(g.outputs) == {"s", "r"} and set(g.inputs) == {"x", "y"}
    consts = [n.value for n in g.nodes if n.op == "const"]
    assert consts == [3.0]


def test_unsupported_op_names_the_op_and_the_block():
    x = ca.SX.sym("x")
    with pytest.raises(CodegenError, match=r"block my_block: unsupported operation OP_EXP"):
        walk(fn({"x": x}, {"y": ca.exp(x)}), "my_block")


@pytest.mark.parametrize(("wrap", "lo"), [(wrap360_sx, 0.0), (wrap180_sx, -180.0)])
def test_angle_wraps_are_lifted_into_one_node(wrap, lo):
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    g = build(fn({"a": a, "b": b}, {"w": wrap(a - b)}), "w")
    live = live_nodes(g)
    wraps = [n for n in live if n.op == "wrap"]
    assert len(wraps) == 1 and wraps[0].wrap_lo == lo and wraps[0].wrap_period == 360.0
    assert not any(n.op == "floor" for n in live)


def test_a_floor_outside_a_wrap_is_an_error():
    x = ca.SX.sym("x")
    with pytest.raises(CodegenError, match="floor used outside an angle wrap"):
        build(fn({"x": x}, {"y": ca.floor(x / 3.0) * 2.0}), "f")


def test_every_device_block_walks_with_the_supported_ops():
    d = load_design()
    names = {v[0] for v in OPS.values()} | {"input", "const", "wrap"}
    for blk in all_blocks(d):
        g = build(blk.function, blk.name)
        assert {n.op for n in live_nodes(g)} <= names, blk.name
