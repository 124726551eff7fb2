"""Cycles per call of every instance's step on the ATmega1284P in simavr (level L3).

    .venv/bin/python bench/l3_cycles.py [--calls N] [--seed S] [--gen DIR] [--build DIR]

Each call is one step with inputs, parameters and state drawn uniformly from
their declared raw ranges (binary angles: the whole container), run as its own
batch by verification/l3.py. The figures are simavr's cycle counter between
two marker writes around the call, less the same pair around nothing: the
argument set-up, call, body and return of ``inc_<instance>_step`` built with
avr-gcc -Os. The last lines sum the per-sample update of the device.
"""

from __future__ import annotations

import argparse
import math
import random
import sys
import tempfile
from pathlib import Path

import numpy as np
from inclino.codegen.generate import export, write
from inclino.codegen.ir import Signal
from inclino.models.design import load_design
from inclino.verification.float_baseline import UPDATE
from inclino.verification.l3 import build_l3, missing_tools

import inclino

#: the per-sample update of the default design (follows design.toml [calibration])
PER_SAMPLE = UPDATE


def raw_range(s: Signal) -> tuple[int, int]:
    if s.modular:
        return s.fmt.raw_min, s.fmt.raw_max
    lo = max(s.fmt.raw_min, math.ceil(s.lo / s.fmt.scale))
    hi = min(s.fmt.raw_max, math.floor(s.hi / s.fmt.scale))
    return lo, hi


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=400, help="random calls per instance")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--gen", type=Path, default=None,
                    help="generated C to build (default: a fresh export of models/design.toml)")
    ap.add_argument("--build", type=Path, default=inclino.REPO_ROOT / "build" / "l3")
    args = ap.parse_args(argv)
    missing = missing_tools()
    if missing:
        print("l3_cycles: L3 needs " + "; ".join(missing), file=sys.stderr)
        return 2
    exp = export(load_design())
    rng = random.Random(args.seed)
    with tempfile.TemporaryDirectory() as tmp:
        gen = args.gen
        if gen is None:
            gen = Path(tmp)
            write(exp, gen)
        with build_l3(gen, args.build, exp.irs) as l3:
            for ir in exp.irs:
                states = {o: ir.signal(p) for o, p in ir.state_pairs.items()}
                for _ in range(args.calls):
                    inputs = {s.name: np.array([rng.randint(*raw_range(s))], np.int64)
                              for s in ir.inputs}
                    params = {s.name: rng.randint(*raw_range(s)) for s in ir.params}
                    state = {o: rng.randint(*raw_range(s)) for o, s in states.items()}
                    l3.batch(ir, inputs, params, state)
            stats = {ir.instance: l3.cycles(ir) for ir in exp.irs}
            width = max(len(n) for n in stats)
            print(f"{'instance':<{width}}  {'calls':>6}  {'min':>7}  {'median':>8}  "
                  f"{'mean':>9}  {'max':>7}  {'stack':>5}")
            for name, st in stats.items():
                print(f"{name:<{width}}  {st.calls:>6}  {st.min:>7}  {st.median:>8.0f}  "
                      f"{st.mean:>9.1f}  {st.max:>7}  {l3.stack(name):>5}")
            med = sum(stats[n].median for n in PER_SAMPLE)
            worst = sum(stats[n].max for n in PER_SAMPLE)
            print(f"{'per-sample update':<{width}}  {'':>6}  {'':>7}  {med:>8.0f}  "
                  f"{sum(stats[n].mean for n in PER_SAMPLE):>9.1f}  {worst:>7}")
            print(f"overhead subtracted per call: {l3.overhead} cycles")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
