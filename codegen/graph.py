"""Graph walk: a block's CasADi SX Function read instruction by instruction.

Every instruction of the Function (``instruction_id``, ``instruction_input``,
``instruction_output``, ``instruction_constant``) becomes one :class:`Node` of a
DAG in evaluation order. The supported operations are the rows of :data:`OPS`;
anything else is a :class:`CodegenError` naming the op and the block.

After the walk, :func:`lift_wraps` recognises the angle wraps the models write as
``x - P * floor((x + k) / P)`` (models/angles.py) and replaces each by one
``wrap`` node: in the generated code an angle's wrap is the integer wrap of a binary
angle, so it must be seen as one operation, not as a floor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca

from .errors import CodegenError

#: CasADi op code -> (IR name, arity). The one table of supported operations.
OPS: dict[int, tuple[str, int]] = {
    ca.OP_ADD: ("add", 2),
    ca.OP_SUB: ("sub", 2),
    ca.OP_MUL: ("mul", 2),
    ca.OP_DIV: ("div", 2),
    ca.OP_NEG: ("neg", 1),
    ca.OP_SQ: ("sq", 1),
    ca.OP_TWICE: ("twice", 1),
    ca.OP_SQRT: ("sqrt", 1),
    ca.OP_ATAN2: ("atan2", 2),
    ca.OP_FLOOR: ("floor", 1),
    ca.OP_FMIN: ("fmin", 2),
    ca.OP_FMAX: ("fmax", 2),
}
_OP_NAMES = {getattr(ca, n): n for n in dir(ca) if n.startswith("OP_")}


@dataclass
class Node:
    """One value of the graph: an input, a constant or an operation on earlier nodes."""

    id: int
    op: str  # "input", "const", an OPS name, or "wrap" after lifting
    args: tuple[int, ...] = ()
    value: float = 0.0  # const value
    name: str = ""  # input name
    wrap_lo: float = 0.0  # wrap: representative interval [lo, lo + period)
    wrap_period: float = 0.0


@dataclass
class Graph:
    """The DAG of one block: nodes in evaluation order, named inputs and outputs."""

    block: str
    nodes: list[Node]
    inputs: dict[str, int]
    outputs: dict[str, int]
    users: dict[int, list[int]] = field(default_factory=dict)

    def node(self, i: int) -> Node:
        return self.nodes[i]

    def compute_users(self) -> None:
        """Users of every node among the nodes that reach an output."""
        live = _live(self)
        self.users = {n.id: [] for n in self.nodes}
        for n in self.nodes:
            if n.id not in live:
                continue
            for a in n.args:
                self.users[a].append(n.id)
        for out in self.outputs.values():
            self.users[out].append(-1)  # an output is a use


def walk(fn: ca.Function, block: str) -> Graph:
    """Read ``fn`` instruction by instruction into a :class:`Graph`."""
    if not fn.is_a("SXFunction"):
        raise CodegenError(f"block {block}: expected an SX Function, got {fn.class_name()}")
    work: dict[int, int] = {}
    nodes: list[Node] = []
    inputs: dict[str, int] = {}
    outputs: dict[str, int] = {}
    consts: dict[float, int] = {}

    def new(node: Node) -> int:
        nodes.append(node)
        return node.id

    for k in range(fn.n_instructions()):
        op = fn.instruction_id(k)
        ins = fn.instruction_input(k)
        outs = fn.instruction_output(k)
        if op == ca.OP_INPUT:
            name = fn.name_in(ins[0])
            inputs[name] = new(Node(len(nodes), "input", name=name))
            work[outs[0]] = inputs[name]
        elif op == ca.OP_OUTPUT:
            outputs[fn.name_out(outs[0])] = work[ins[0]]
        elif op == ca.OP_CONST:
            v = float(fn.instruction_constant(k))
            if not math.isfinite(v):
                raise CodegenError(f"block {block}: non-finite constant {v!r}")
            if v not in consts:
                consts[v] = new(Node(len(nodes), "const", value=v))
            work[outs[0]] = consts[v]
        elif op in OPS:
            name, arity = OPS[op]
            args = tuple(work[i] for i in ins[:arity])
            work[outs[0]] = new(Node(len(nodes), name, args))
        else:
            raise CodegenError(
                f"block {block}: unsupported operation {_OP_NAMES.get(op, op)}; supported: "
                + ", ".join(_OP_NAMES[o] for o in OPS)
            )
    for i in range(fn.n_in()):
        name = fn.name_in(i)
        if name not in inputs:  # an input the expressions do not use
            inputs[name] = new(Node(len(nodes), "input", name=name))
    for i in range(fn.n_out()):
        if fn.name_out(i) not in outputs:
            raise CodegenError(f"block {block}: output {fn.name_out(i)} is structurally zero")
    g = Graph(block, nodes, inputs, outputs)
    g.compute_users()
    return g


def _const(g: Graph, i: int) -> float | None:
    n = g.node(i)
    return n.value if n.op == "const" else None


def _match_wrap(g: Graph, s: Node) -> tuple[int, float, float] | None:
    """Match ``x - P * floor((x + k) / P)``; return (x, lo = -k, P) or None."""
    if s.op != "sub":
        return None
    x, m = s.args
    mn = g.node(m)
    if mn.op != "mul":
        return None
    a, b = mn.args
    period = _const(g, a)
    fl = b
    if period is None:
        period, fl = _const(g, b), a
    if period is None or period <= 0 or g.node(fl).op != "floor":
        return None
    d = g.node(g.node(fl).args[0])
    if d.op == "div" and _const(g, d.args[1]) == period:
        inner = d.args[0]
    elif (
        d.op == "mul"
        and (c := _const(g, d.args[1])) is not None
        and math.isclose(c * period, 1.0, rel_tol=1e-15)
    ):
        inner = d.args[0]
    else:
        return None
    if inner == x:
        return x, 0.0, period
    n_in = g.node(inner)
    if n_in.op == "add" and x in n_in.args:
        other = n_in.args[1] if n_in.args[0] == x else n_in.args[0]
        k = _const(g, other)
        if k is not None:
            return x, -k, period
    return None


def lift_wraps(g: Graph) -> Graph:
    """Replace every matched wrap by a ``wrap`` node; a floor left over is an error."""
    for s in g.nodes:
        m = _match_wrap(g, s)
        if m is not None:
            x, lo, period = m
            s.op, s.args, s.wrap_lo, s.wrap_period = "wrap", (x,), lo, period
    g.compute_users()
    live = _live(g)
    for n in g.nodes:
        if n.id in live and n.op == "floor":
            raise CodegenError(
                f"block {g.block}: floor used outside an angle wrap "
                "x - P*floor((x + k)/P); only wraps are supported"
            )
    return g


def _live(g: Graph) -> set[int]:
    live: set[int] = set()
    stack = list(g.outputs.values())
    while stack:
        i = stack.pop()
        if i in live:
            continue
        live.add(i)
        stack.extend(g.node(i).args)
    return live


def live_nodes(g: Graph) -> list[Node]:
    """Nodes that reach an output, in evaluation order."""
    live = _live(g)
    return [n for n in g.nodes if n.id in live]


def common_subexpressions(fn: ca.Function) -> ca.Function:
    """The same Function with repeated subexpressions shared (``casadi.cse``).

    The models write e.g. ``ay * ay`` in two formulas; evaluating it once is what a
    hand-written kernel would do, and one node gives one rounding.
    """
    sym = fn.sx_in()
    res = ca.cse(fn.call(sym))
    return ca.Function(fn.name(), sym, res, fn.name_in(), fn.name_out())


def build(fn: ca.Function, block: str) -> Graph:
    """Share subexpressions, walk and lift: the graph the lowering consumes."""
    return lift_wraps(walk(common_subexpressions(fn), block))
