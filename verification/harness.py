"""``inclino verify``: every scenario through every level, every output compared.

For each scenario the signal flow runs at L1 (the Python twin), L2 (the
generated C on the host, through ctypes) and, where avr-gcc and simavr are
installed, L3 (the generated C built for the ATmega1284P, int = 16 bits, run in
simavr). The criteria, per output of every instance:

* L1 = L2 and L2 = L3, bit for bit, sample by sample;
* L2 = L5: the firmware application on the virtual device (verification/
  firmware_level.py) prints, for every command that runs a generated chain, the
  values of that chain at L2 on the same raw counts and parameters, bit for bit;
* |L0 - L2| <= the bound manifest.json states, where L0 is the CasADi block
  evaluated on L2's own inputs (its quantisation error alone).

A failure names the scenario, instance (and its model block), output, the first
failing sample, that sample's inputs and both values.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from inclino.codegen.clib import CBlock, build_library
from inclino.codegen.generate import Export, export, write
from inclino.codegen.ir import BlockIR
from inclino.codegen.twin import Twin
from inclino.models.design import Design
from inclino.models.plant.scenario import PlantRun, list_scenarios, load_scenario, run_plant

from .levels import ChainRun, StepFn, float_model_errors, run_chain
from .strict import skipped

#: scenarios short enough for every `make test`
SHORT_SAMPLES = 2500


@dataclass
class Row:
    scenario: str
    instance: str
    block: str
    samples: int
    l1_l2: bool | None
    l2_l3: bool | None
    max_error: float  # worst over outputs of |L0 - L2| / bound (1.0 = at the bound)
    worst_output: str
    failures: list[str] = field(default_factory=list)
    l2_l5: bool | None = None  # the firmware's printed values = the chain at L2

    @property
    def ok(self) -> bool:
        return not self.failures


def _first_mismatch(scenario: str, a: ChainRun, b: ChainRun, la: str, lb: str,
                    instance: str) -> list[str]:
    ra, rb = a.runs[instance], b.runs.get(instance)
    if rb is None:
        return [f"{scenario}: {instance}: ran at {la} but not at {lb}"]
    out = []
    for name, va in ra.outputs.items():
        vb = rb.outputs[name]
        bad = np.flatnonzero(va != vb)
        if bad.size:
            k = int(bad[0])
            inputs = {n: int(v[k]) for n, v in ra.inputs.items()}
            out.append(
                f"{scenario}: {instance} (block {ra.ir.block}).{name}: {la} != {lb} first at "
                f"sample {k} of {va.size}: inputs {inputs}, {la} {int(va[k])}, {lb} {int(vb[k])}"
            )
    return out


def short_scenarios(design: Design) -> list[str]:
    out = []
    for name in list_scenarios():
        n = run_plant(load_scenario(name), design).trace.n
        if n <= SHORT_SAMPLES:
            out.append(name)
    return out


def firmware_rows(design: Design, sc: str, plant: PlantRun, exp: Export, gen: Path,
                  c_blocks: dict[str, CBlock], say: Callable[[str], None],
                  exe: Path) -> list[Row]:
    """Level L5: every chain command on the virtual device against the chain at L2."""
    from .cosim import calibration_keys
    from .firmware_level import load_manifest, run_battery_level, run_firmware_level

    def step_for(ir: BlockIR) -> StepFn:
        return c_blocks[ir.instance].step

    def initial_for(ir: BlockIR) -> dict[str, int]:
        return c_blocks[ir.instance].initial_state()

    flat = calibration_keys(design, exp.irs, plant, step_for)
    man = load_manifest(gen)
    checks = run_firmware_level(design, sc, plant, man, exp.irs, step_for, initial_for, flat,
                                progress=say, exe=exe)
    checks += run_battery_level(design, sc, plant, man, exp.irs, step_for, initial_for, flat,
                                progress=say, exe=exe)
    return [Row(sc, f"firmware {c.command}: {c.chain}", "app", c.samples, None, None, 0.0, "",
                c.failures, l2_l5=c.ok) for c in checks]


def verify(
    design: Design,
    scenarios: Iterable[str],
    build_dir: Path,
    exp: Export | None = None,
    l3: bool | None = None,
    progress: Callable[[str], None] | None = None,
    l5: bool = True,
) -> list[Row]:
    """Run and compare; ``l3`` None means: when the tools are installed; ``l5``: run
    the firmware level (the virtual device) too."""
    say = progress or (lambda _m: None)
    exp = exp or export(design)
    gen = build_dir / "generated"
    write(exp, gen)
    lib = build_library(gen, build_dir / "lib")
    c_blocks = {ir.instance: CBlock(lib, ir) for ir in exp.irs}
    twins = {ir.instance: Twin(ir) for ir in exp.irs}
    l3_ctx = None
    if l3 is not False:
        try:
            from . import l3 as l3mod

            if l3mod.have_l3():
                l3_ctx = l3mod.build_l3(gen, build_dir / "l3", exp.irs)
            elif l3:
                raise RuntimeError("L3 requested but avr-gcc/simavr/libsimavr are missing")
            else:
                skipped("verify: level L3 (simavr)",
                        "missing " + "; ".join(l3mod.missing_tools() or ["libsimavr"]))
        except ImportError as e:
            if l3:
                raise
            skipped("verify: level L3 (simavr)", f"cannot import verification.l3: {e}")
    rows: list[Row] = []
    exe: Path | None = None
    try:
        for sc in scenarios:
            if l5 and exe is None:
                from .firmware_level import build_device

                say("L5: the virtual device built against the generated code verified")
                exe = build_device(gen, build_dir / "firmware")
            plant = run_plant(load_scenario(sc), design)
            say(f"{sc}: {plant.trace.n} samples: L1")
            r1 = run_chain(design, exp.irs, plant, step_for=lambda ir: twins[ir.instance].step)
            say(f"{sc}: L2")
            r2 = run_chain(design, exp.irs, plant, step_for=lambda ir: c_blocks[ir.instance].step)
            r3 = None
            if l3_ctx is not None:
                say(f"{sc}: L3 (simavr)")
                r3 = run_chain(design, exp.irs, plant, series_for=l3_ctx.series)
            checks = float_model_errors(r2)
            for name, run in r2.runs.items():
                fails = _first_mismatch(sc, r1, r2, "L1", "L2", name)
                l1l2 = not fails
                l2l3 = None
                if r3 is not None:
                    f3 = _first_mismatch(sc, r2, r3, "L2", "L3", name)
                    l2l3 = not f3
                    fails += f3
                worst, worst_out = 0.0, ""
                for c in (c for c in checks if c.instance == name):
                    ratio = c.max_error / c.bound if c.bound > 0 else (0.0 if c.max_error == 0
                                                                         else float("inf"))
                    if ratio >= worst:
                        worst, worst_out = ratio, c.output
                    if not c.ok:
                        k = c.worst_sample
                        inputs = {n: int(v[k]) for n, v in run.inputs.items()}
                        fails.append(
                            f"{sc}: {name} (block {run.ir.block}).{c.output}: |L0 - L2| = "
                            f"{c.max_error:.6g} > bound {c.bound:.6g} at sample {k}: "
                            f"inputs {inputs}"
                        )
                rows.append(Row(sc, name, run.ir.block, int(run.samples.size), l1l2, l2l3,
                                worst, worst_out, fails))
            if exe is not None:
                rows += firmware_rows(design, sc, plant, exp, gen, c_blocks, say, exe)
    finally:
        if l3_ctx is not None:
            l3_ctx.close()
    return rows


def _mark(v: bool | None) -> str:
    return "-" if v is None else ("yes" if v else "NO")


def format_table(rows: list[Row]) -> str:
    head = (f"{'scenario':<16} {'instance / firmware command':<32} {'samples':>7} "
            f"{'L1=L2':>5} {'L2=L3':>5} {'L2=L5':>5} {'max|L0-L2|/bound':>16}  "
            f"{'output':<14} result")
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r.scenario:<16} {r.instance:<32} {r.samples:7d} {_mark(r.l1_l2):>5} "
            f"{_mark(r.l2_l3):>5} {_mark(r.l2_l5):>5} {r.max_error:16.3f}  "
            f"{r.worst_output:<14} {'pass' if r.ok else 'FAIL'}"
        )
    n_fail = sum(not r.ok for r in rows)
    lines.append(f"{len(rows)} rows, {n_fail} failing")
    for r in rows:
        lines += [f"  {f}" for f in r.failures]
    return "\n".join(lines)


def write_json(rows: list[Row], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    data = [asdict(r) | {"ok": r.ok} for r in rows]
    path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
