"""Test vectors for the Unity tests of the generated code, computed by the twin.

``inclino vectors --out DIR`` writes ``DIR/test_generated_vectors.c``: for every
instance, seeded random inputs, parameters and states over each signal's declared
range (extremes forced), with the outputs and next state the Python twin (L1)
computes. The Makefile builds it with Unity and the generated C at build time.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from inclino.codegen.emit import c_literal, environment
from inclino.codegen.generate import export
from inclino.codegen.ir import BlockIR, Signal
from inclino.codegen.twin import Twin
from inclino.models.design import Design
from inclino.verification.draws import raw_range


def draw(s: Signal, rng: np.random.Generator, k: int) -> int:
    """Vector k of a signal: its extremes first, then uniform over its raw range."""
    lo, hi = raw_range(s)
    special = [lo, hi] + ([0] if lo <= 0 <= hi else [])
    if s.modular:
        half = 1 << (s.fmt.bits - 1)
        special += [1, half - 1, half, s.fmt.raw_max]
    if k < len(special):
        return int(special[k])
    return int(rng.integers(lo, hi + 1))


def _consistent(ir: BlockIR, row: dict[str, int], state: dict[str, int]) -> None:
    """Keep the accumulator contracts the firmware keeps (min <= max, n >= 1)."""
    for a in "xyz":
        lo_k, hi_k = f"min_{a}_cnt", f"max_{a}_cnt"
        for d in (row, state):
            if lo_k in d and hi_k in d and d[lo_k] > d[hi_k]:
                d[lo_k], d[hi_k] = d[hi_k], d[lo_k]
    if "n" in row:
        row["n"] = max(row["n"], 1)


def block_vectors(ir: BlockIR, count: int, seed: int) -> list[dict[str, dict[str, int]]]:
    twin = Twin(ir)
    rng = np.random.default_rng(seed)
    out = []
    states = dict(zip(ir.state_pairs, ir.states, strict=True))
    for k in range(count):
        row = {s.name: draw(s, rng, k) for s in ir.inputs}
        params = {s.name: draw(s, rng, k) for s in ir.params}
        state = {o: draw(s, rng, k) for o, s in states.items()}
        _consistent(ir, row, state)
        if ir.block.startswith("mag_soft_iron"):
            # half-spans the scales' design range [0.25, 4] admits (the twin checks)
            for a in "xy":
                lo = row[f"min_{a}_cnt"]
                row[f"max_{a}_cnt"] = lo + 400 + int(rng.integers(0, 800))
                row[f"min_{a}_cnt"] = lo
        try:
            outs, nxt = twin.step(row, params, state)
        except ArithmeticError:
            continue
        out.append({"in": row, "params": params, "state": state, "out": outs, "next": nxt})
    return out


def _init(values: dict[str, int], signals: list[Signal]) -> str:
    return ", ".join(c_literal(values[s.name], s.ctype) for s in signals)


def render(design: Design, count: int = 64) -> str:
    exp = export(design)
    blocks = []
    for n, ir in enumerate(exp.irs):
        vecs = block_vectors(ir, count, seed=1000 + n)
        state_sigs = [next(s for s in ir.outputs if s.name == o) for o in ir.state_pairs]
        call = []
        if state_sigs:
            call.append("&state")
        if ir.params:
            call.append("&v->params")
        call += ["&v->in", "&out"]
        blocks.append({
            "instance": ir.instance,
            "count": len(vecs),
            "params": bool(ir.params),
            "state": bool(state_sigs),
            "call": ", ".join(call),
            "outputs": [s.name for s in ir.outputs],
            "state_fields": [s.name for s in state_sigs],
            "vectors": [{
                "in": _init(v["in"], ir.inputs),
                "params": _init(v["params"], ir.params),
                "state": _init(v["state"], state_sigs),
                "next": _init(v["next"], state_sigs),
                "out": _init(v["out"], ir.outputs),
            } for v in vecs],
        })
    return environment().get_template("verify/test_vectors.c.j2").render(blocks=blocks)


def write(design: Design, out_dir: Path, count: int = 64) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    p = out_dir / "test_generated_vectors.c"
    p.write_text(render(design, count), encoding="utf-8")
    return p
