"""One C step per distinct IR: instances whose lowering is the same share one function.

Two instances share a step when their IRs are the same program on the same C
types: the same ops (kinds, variables, C types, operands, immediates) and the
same interface (field names and C types of inputs, parameters, state and
outputs). Their formats may still differ in LSB where the ops do not see it (an
atan2 of x and y is the same for counts of 0.25 and of 0.5): each instance's
header keeps its own formats, ranges and error bounds; its types are the shared
step's, and its step forwards to it with its own parameters and state. Its init
stays its own (initial states are per instance).
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import CodegenError
from .ir import BlockIR, Signal


@dataclass(frozen=True)
class SharedStep:
    """A step function several instances call: C module ``inc_<name>``."""

    name: str
    block: str
    instances: tuple[str, ...]


def _iface(sigs: list[Signal]) -> tuple[tuple[str, str], ...]:
    return tuple((s.name, s.ctype) for s in sigs)


def step_signature(ir: BlockIR) -> tuple[object, ...]:
    """What decides the C of a step: ops and interface C types (no names, notes, LSBs)."""
    ops = tuple((o.kind, o.dst, o.ctype, o.args, o.imm, o.modular) for o in ir.ops)
    states = tuple(ir.state_pairs.items())
    return (ir.block, ops, _iface(ir.inputs), _iface(ir.params), _iface(ir.states),
            _iface(ir.outputs), states, tuple(sorted(ir.kernels)))


def shared_steps(irs: list[BlockIR]) -> list[SharedStep]:
    """The groups of two or more instances with one step, in data-flow order.

    The module is named after the block (``inc_mag_azimuth``), numbered when one
    block has several such groups; a name that is also an instance's is an error.
    """
    groups: dict[tuple[object, ...], list[BlockIR]] = {}
    for ir in irs:
        groups.setdefault(step_signature(ir), []).append(ir)
    multi = [g for g in groups.values() if len(g) > 1]
    per_block: dict[str, int] = {}
    for g in multi:
        per_block[g[0].block] = per_block.get(g[0].block, 0) + 1
    instances = {ir.instance for ir in irs}
    out: list[SharedStep] = []
    seen: dict[str, int] = {}
    for g in multi:
        blk = g[0].block
        seen[blk] = seen.get(blk, 0) + 1
        name = blk if per_block[blk] == 1 else f"{blk}_{seen[blk]}"
        if name in instances:
            raise CodegenError(
                f"shared step of block {blk} ({', '.join(i.instance for i in g)}): its module "
                f"name inc_{name} is an instance's; rename the instance in models/system.py"
            )
        out.append(SharedStep(name, blk, tuple(i.instance for i in g)))
    return out
