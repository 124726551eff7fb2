"""Cost of the generated fixed-point C against the float baseline on the 16-bit AVR proxy.

    .venv/bin/python bench/cost.py [--scenario S] [--samples N] [--gen DIR]
                                   [--kernels-rev REV] [--build DIR]

Measured in one run, on the ATmega1284P in simavr (verification/l3.py and
verification/l3_float.py, the same host program for both):

(a) cycles per call of each of the ten per-sample instances' step (the
    generated C, avr-gcc -mmcu=atmega1284p -std=c99 -Os) and the per-sample
    update as the SUM of those ten calls, sample by sample (each call measured
    on its own; the glue between them is not counted);
(b) one measured call per sample of the same update in float C
    (verification/float_baseline.py: CasADi's own codegen of the same CasADi
    blocks, casadi_real = float, soft float from avr-libc/libgcc), same flags,
    same markers (GPIOR0 START/END around the call, simavr's cycle counter, the
    marker pair's own cycles subtracted);
(c) the ratio float / fixed;
(d) flash (.text + .data) and RAM (.data + .bss + stack) of each build.

Inputs: the raw counts of ``--samples`` samples of ``--scenario`` right after
its calibration segments (as float for the baseline); parameters and the
initial state from the same scenario's calibration, run at L2 (the generated
C on the host): the fixed build gets the raw values, the float build their
real values. Figures only, no asserts.

``--kernels-rev REV`` builds the blocks with ``generated/inc_kernels.{c,h}`` as
committed at REV (e.g. the previous kernels, for a before/after table).
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from inclino.codegen.cbuild import AVR_CC
from inclino.codegen.clib import CBlock, build_library
from inclino.codegen.generate import export, write
from inclino.codegen.ir import BlockIR
from inclino.models.angles import wrap180
from inclino.models.design import load_design
from inclino.models.plant.scenario import load_scenario, run_plant
from inclino.verification import l3 as l3mod
from inclino.verification.float_baseline import UPDATE
from inclino.verification.l3_float import build_float_l3
from inclino.verification.levels import ChainRun, run_chain, to_real

import inclino

#: input sections a build's own objects, or the library members they pull in, hold
RUNTIME_MEMBERS = ("_exit.o", "_copy_data.o", "_clear_bss.o", "_ctors.o", "_dtors.o",
                   "_tablejump2.o")
CALIBRATION_PHASES = ("still", "cal_turn")


# ---------------------------------------------------------------------------
# sizes from the linker map
# ---------------------------------------------------------------------------


@dataclass
class Sizes:
    text: int = 0  # .text (flash)
    data: int = 0  # .data and .rodata (flash and RAM: copied at start-up)
    bss: int = 0  # .bss and COMMON (RAM)

    @property
    def flash(self) -> int:
        return self.text + self.data

    @property
    def ram_static(self) -> int:
        return self.data + self.bss


_SECTION = re.compile(r"^ (\.text\S*|\.data\S*|\.rodata\S*|\.bss\S*|COMMON)(?:\s+(0x\S+)\s+(0x\S+)"
                      r"\s+(\S.*))?$")
_CONT = re.compile(r"^\s+(0x\S+)\s+(0x\S+)\s+(\S.*)$")


def map_sizes(map_file: Path, is_code: Callable[[str], bool]) -> tuple[Sizes, Sizes]:
    """(code under test, everything) from an avr-ld map: input sections by origin.

    ``is_code(origin)`` says whether an input file (an object path, or
    ``archive(member)``) belongs to the code under test.
    """
    code, total = Sizes(), Sizes()
    lines = map_file.read_text().splitlines()
    try:
        start = next(i for i, ln in enumerate(lines) if ln.startswith("Linker script and memory"))
    except StopIteration:
        return code, total
    pending: str | None = None
    for ln in lines[start:]:
        m = _SECTION.match(ln)
        if m:
            name, _addr, size, origin = m.groups()
            if size is None:
                pending = name
                continue
        elif pending is not None and (c := _CONT.match(ln)):
            name, (_addr, size, origin) = pending, c.groups()
        else:
            pending = None
            continue
        pending = None
        n = int(size, 16)
        if n == 0 or origin.startswith("*"):
            continue
        field = ("text" if name.startswith(".text") else
                 "bss" if name.startswith(".bss") or name == "COMMON" else "data")
        for s in (total, code) if is_code(origin.strip()) else (total,):
            setattr(s, field, getattr(s, field) + n)
    return code, total


def _is_library(origin: str) -> bool:
    return ".a(" in origin and not any(origin.endswith(m + ")") for m in RUNTIME_MEMBERS)


def avr_size(elf: Path) -> Sizes:
    tool = shutil.which(AVR_CC.replace("gcc", "size")) or "avr-size"
    out = subprocess.run([tool, "-A", str(elf)], capture_output=True, text=True, check=True)
    s = Sizes()
    for line in out.stdout.splitlines():
        cols = line.split()
        if len(cols) >= 2 and cols[0] in (".text", ".data", ".bss"):
            setattr(s, cols[0][1:], int(cols[1]))
    return s


# ---------------------------------------------------------------------------
# the scenario: calibration at L2, the window after it
# ---------------------------------------------------------------------------


def _window_start(chain: ChainRun) -> int:
    phase = np.asarray(chain.plant.trace.phase)
    cal = np.flatnonzero(np.isin(phase, CALIBRATION_PHASES))
    return int(cal.max()) + 1 if cal.size else 0


def _state_at(chain: ChainRun, ir: BlockIR, k0: int) -> dict[str, int]:
    run = chain.runs[ir.instance]
    if k0 == 0:
        return dict(run.initial_state)
    return {o: int(run.outputs[o][k0 - 1]) for o in ir.state_pairs}


def _subset_gen(gen: Path, irs: Sequence[BlockIR], out: Path) -> Path:
    """The generated C of these instances only (and the kernels), every header."""
    out.mkdir(parents=True, exist_ok=True)
    for f in gen.glob("*.h"):
        shutil.copy2(f, out / f.name)
    for name in ["inc_kernels", *(f"inc_{ir.instance}" for ir in irs)]:
        shutil.copy2(gen / f"{name}.c", out / f"{name}.c")
    return out


def _git_show(rev: str, path: str) -> str:
    proc = subprocess.run(["git", "-C", str(inclino.REPO_ROOT), "show", f"{rev}:{path}"],
                          capture_output=True, text=True, check=True)
    return proc.stdout


def _stats(c: np.ndarray) -> tuple[float, float, int, int]:
    return float(np.mean(c)), float(np.median(c)), int(np.min(c)), int(np.max(c))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="slow_two_turns")
    ap.add_argument("--samples", type=int, default=200, help="samples after the calibration")
    ap.add_argument("--gen", type=Path, default=None,
                    help="generated C to build (default: a fresh export of models/design.toml)")
    ap.add_argument("--kernels-rev", default=None,
                    help="use generated/inc_kernels.{c,h} as committed at this git revision")
    ap.add_argument("--build", type=Path, default=inclino.REPO_ROOT / "build" / "cost")
    args = ap.parse_args(argv)
    missing = l3mod.missing_tools()
    if missing:
        print("cost: L3 needs " + "; ".join(missing), file=sys.stderr)
        return 2
    design = load_design()
    exp = export(design)
    irs = {ir.instance: ir for ir in exp.irs}
    upd = [irs[n] for n in UPDATE]
    plant = run_plant(load_scenario(args.scenario), design)
    with tempfile.TemporaryDirectory() as tmp_s:
        tmp = Path(tmp_s)
        gen = args.gen
        if gen is None:
            gen = tmp / "generated"
            write(exp, gen)
        if args.kernels_rev:
            staged = tmp / "gen_rev"
            shutil.copytree(gen, staged)
            for f in ("inc_kernels.c", "inc_kernels.h"):
                (staged / f).write_text(_git_show(args.kernels_rev, f"generated/{f}"))
            gen = staged
        # calibration and the per-sample instances' inputs: the whole chain at L2
        lib = build_library(gen, tmp / "l2")
        blocks = {ir.instance: CBlock(lib, ir) for ir in exp.irs}
        chain = run_chain(design, exp.irs, plant, step_for=lambda ir: blocks[ir.instance].step)
        k0 = _window_start(chain)
        n = min(args.samples, plant.trace.n - k0)
        win = slice(k0, k0 + n)
        sub = _subset_gen(gen, upd, tmp / "gen_update")

        fixed_cycles: dict[str, np.ndarray] = {}
        fixed_stack: dict[str, int] = {}
        agree = True
        with l3mod.build_l3(sub, args.build, upd) as sim:
            elf_fixed = sim.elf
            for ir in upd:
                run = chain.runs[ir.instance]
                inputs = {k: v[win] for k, v in run.inputs.items()}
                state = _state_at(chain, ir, k0)
                lay = sim.layout(ir)
                parts = []
                for s0 in range(0, n, lay.n_max):
                    b = sim.batch(ir, {k: v[s0:s0 + lay.n_max] for k, v in inputs.items()},
                                  run.params, state)
                    parts.append(b.cycles)
                    for o, v in b.outputs.items():
                        agree &= bool(np.array_equal(v, run.outputs[o][win][s0:s0 + lay.n_max]))
                    state = b.state
                fixed_cycles[ir.instance] = np.concatenate(parts).astype(np.int64)
                fixed_stack[ir.instance] = sim.call_stack(ir)

        with build_float_l3(design, args.build) as fsim:
            elf_float = fsim.elf
            lay = fsim.lay
            sig_of = {(ir.instance, s.name): s for ir in upd for s in (*ir.params, *ir.outputs)}
            raw = {f"raw_{p}_{a}": getattr(plant, f"{p}_raw")[:, i]
                   for p in ("accel", "gyro", "mmc", "bm") for i, a in enumerate("xyz")}
            f_in = {k: raw[k][win].astype(np.float64) for k in lay.inputs}
            f_par: dict[str, float] = {}
            for k in lay.params:
                inst = next(i for i in UPDATE if k.startswith(i + "_"))
                p = k[len(inst) + 1:]
                f_par[k] = float(to_real(sig_of[(inst, p)], chain.runs[inst].params[p]))
            f_st: dict[str, float] = {}
            for k in lay.states:
                out = lay.state_output(k)
                inst = next(i for i in UPDATE if out.startswith(i + "_"))
                o = out[len(inst) + 1:]
                prev = _state_at(chain, irs[inst], k0)[o]
                f_st[k] = float(to_real(sig_of[(inst, o)], prev))
            frun = fsim.run(f_in, f_par, f_st)

    # -- figures -----------------------------------------------------------------------
    total = np.sum([fixed_cycles[n_] for n_ in UPDATE], axis=0)
    fc = frun.cycles.astype(np.int64)
    print(f"cost on the ATmega1284P (simavr, 16 MHz), avr-gcc -mmcu=atmega1284p -std=c99 -Os; "
          f"scenario {plant.scenario.name}, samples {k0}..{k0 + n - 1} "
          f"({n}, right after the calibration)")
    print("cycles per call, marker overhead subtracted; fixed = the generated blocks "
          f"(L3 outputs = L2 on every sample: {'yes' if agree else 'NO'})")
    w = max(len(x) for x in (*UPDATE, "fixed update (sum of the 10)"))
    print(f"{'':<{w}}  {'mean':>8}  {'median':>8}  {'min':>7}  {'max':>7}  {'stack B':>7}")
    for name in UPDATE:
        m, med, lo, hi = _stats(fixed_cycles[name])
        print(f"{name:<{w}}  {m:>8.1f}  {med:>8.0f}  {lo:>7}  {hi:>7}  {fixed_stack[name]:>7}")
    m, med, lo, hi = _stats(total)
    print(f"{'fixed update (sum of the 10)':<{w}}  {m:>8.1f}  {med:>8.0f}  {lo:>7}  {hi:>7}  "
          f"{max(fixed_stack.values()):>7}")
    fm, fmed, flo, fhi = _stats(fc)
    print(f"{'float update (one call)':<{w}}  {fm:>8.1f}  {fmed:>8.0f}  {flo:>7}  {fhi:>7}  "
          f"{frun.call_stack:>7}")
    print(f"ratio float / fixed: mean {fm / m:.2f}, median {fmed / med:.2f}, worst case "
          f"{fhi / hi:.2f} (target >= 4)")
    print(f"at 16 MHz: fixed {m / 16e3:.3f} ms, float {fm / 16e3:.3f} ms per sample")
    # float vs fixed outputs (a sanity check that both computed the same update)
    diffs = []
    for k, v in frun.outputs.items():
        inst = next(i for i in UPDATE if k.startswith(i + "_"))
        o = k[len(inst) + 1:]
        s = sig_of[(inst, o)]
        fx = to_real(s, chain.runs[inst].outputs[o][win])
        d = np.abs(wrap180(v - fx)) if s.modular or o.endswith("deg") else np.abs(v - fx)
        diffs.append(f"{k} {float(d.max()):.3g}")
    print("float - fixed, max |difference| per output: " + ", ".join(diffs))

    print()
    print("memory (bytes)                    flash (.text + .data)   RAM (.data + .bss + stack)")
    for label, elf, mine, stack in (
        ("fixed", elf_fixed, lambda o: o.endswith(".o") and Path(o).name.startswith("inc_"),
         max(fixed_stack.values())),
        ("float", elf_float, lambda o: Path(o).name == "inc_float_update.o", frun.call_stack),
    ):
        code, _ = map_sizes(elf.with_suffix(".map"), mine)
        lib, _ = map_sizes(elf.with_suffix(".map"), _is_library)
        whole = avr_size(elf)
        print(f"{label}: code under test            {code.flash:>8}   "
              f"{code.ram_static:>6} + stack {stack}")
        print(f"{label}: + library routines it pulls {code.flash + lib.flash:>8}   "
              f"{code.ram_static + lib.ram_static:>6} + stack {stack}")
        print(f"{label}: whole server ELF            {whole.flash:>8}   "
              f"(.data {whole.data} + .bss {whole.bss}: the server's record buffers fill the SRAM)")
    print("  code under test: the generated objects (fixed: the ten blocks and inc_kernels; "
          "float: inc_float_update.o);")
    print("  library routines: libgcc/libm/libc members in the link (multiply, soft float), "
          "start-up code excepted;")
    print("  stack: the deepest call (return address, frames, callees), the server's frames not.")
    print()
    print("note: the PIC24 has a barrel shifter (any shift in one cycle) and a 17x17 hardware "
          "multiplier (16x16 -> 32 in one instruction);")
    print("      the AVR shifts one bit per instruction and multiplies 8x8, so the generated "
          "code's shifts and 16/32-bit products cost")
    print("      it far more than they would on the PIC24, while soft float costs both alike: "
          "the AVR understates the fixed-point gain.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
