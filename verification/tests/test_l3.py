"""Level L3 (the generated C on a 16-bit-int AVR in simavr) = L1 (twin) = L2 (host C), bit for bit.

The C is a fresh export of the current generator, built with avr-gcc for the
ATmega1284P and run in simavr through verification/l3.py; the same export is
built on the host (L2) and run as the twin (L1). Per instance: single steps
with random full-range inputs, parameters and states (one batch each, extremes
forced at a good rate); whole series through the batched L3 runner, longer than
one batch so the state is carried across batches, from the initial state of
``inc_<instance>_init`` for stateful instances. Then the smoke scenario through
the whole chain at L3 and L1. Values outside a signal's declared range are out
of contract and never drawn. Skips when avr-gcc, simavr or libsimavr-dev are
missing.
"""

from __future__ import annotations

import functools
import random
import struct
import subprocess
import zlib
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from inclino.codegen.cbuild import AVR_CC, AVR_MCU, have_compiler
from inclino.codegen.clib import CBlock, build_library
from inclino.codegen.generate import Export, export, write
from inclino.codegen.ir import BlockIR, Signal
from inclino.codegen.twin import Twin
from inclino.models.design import load_design
from inclino.models.plant.scenario import load_scenario, run_plant
from inclino.verification.draws import draw, raw_range
from inclino.verification.l3 import L3, build_l3, have_l3, missing_tools
from inclino.verification.levels import run_chain

#: single steps per instance, each its own batch (random params and state)
SINGLE_STEPS = 1000
#: whole series: records beyond one batch (so at least two batches)
SERIES_EXTRA = 150
#: held-input sequences of stateful instances (accumulators to their range ends)
HELD_STEPS = 300

pytestmark = pytest.mark.skipif(
    not (have_l3() and have_compiler()),
    reason="L3 needs " + "; ".join(missing_tools() or ["a host C compiler"]),
)


@functools.cache
def _export() -> Export:
    return export(load_design())


def _instances() -> list[str]:
    return [ir.instance for ir in _export().irs]


def _ir(instance: str) -> BlockIR:
    return next(ir for ir in _export().irs if ir.instance == instance)











def _state_signals(ir: BlockIR) -> dict[str, Signal]:
    return {out: ir.signal(prev) for out, prev in ir.state_pairs.items()}


def _seed(instance: str, what: str) -> int:
    return zlib.crc32(f"l3/{instance}/{what}".encode())


@pytest.fixture(scope="module")
def gen_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    gen = tmp_path_factory.mktemp("l3_export")
    write(_export(), gen)
    return gen


@pytest.fixture(scope="module")
def l3(gen_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> Iterator[L3]:
    with build_l3(gen_dir, tmp_path_factory.mktemp("l3_build"), _export().irs) as sim:
        yield sim


@pytest.fixture(scope="module")
def lib(gen_dir: Path, tmp_path_factory: pytest.TempPathFactory) -> object:
    return build_library(gen_dir, tmp_path_factory.mktemp("l3_l2_build"), name="l3_l2")


def _threaded(step: object, ir: BlockIR, inputs: dict[str, list[int]], params: dict[str, int],
              state: dict[str, int]) -> tuple[dict[str, list[int]], dict[str, int]]:
    outs: dict[str, list[int]] = {s.name: [] for s in ir.outputs}
    st = dict(state)
    n = len(next(iter(inputs.values())))
    for k in range(n):
        o, st = step({nm: col[k] for nm, col in inputs.items()}, params, st)  # type: ignore[operator]
        for key, v in o.items():
            outs[key].append(v)
    return outs, st


def _check(ir: BlockIR, what: str, l3_out: dict[str, list[int]], l3_state: dict[str, int],
           ref: dict[str, tuple[dict[str, list[int]], dict[str, int]]]) -> None:
    for level, (outs, st) in ref.items():
        for name, vals in outs.items():
            got = l3_out[name]
            if got != vals:
                k = next(i for i, (a, b) in enumerate(zip(got, vals, strict=True)) if a != b)
                pytest.fail(f"{ir.instance} {what}: L3 and {level} differ at record {k}, "
                            f"output {name}: L3 {got[k]}, {level} {vals[k]}")
        assert l3_state == st, f"{ir.instance} {what}: final state L3 {l3_state}, {level} {st}"


@pytest.mark.parametrize("instance", _instances())
def test_random_single_steps_agree_with_l1_and_l2(l3: L3, lib: object, instance: str) -> None:
    ir = _ir(instance)
    twin, cblk = Twin(ir), CBlock(lib, ir)  # type: ignore[arg-type]
    states = _state_signals(ir)
    rng = random.Random(_seed(instance, "single"))
    for k in range(SINGLE_STEPS):
        inputs = {s.name: draw(rng, s) for s in ir.inputs}
        params = {s.name: draw(rng, s) for s in ir.params}
        state = {o: draw(rng, s) for o, s in states.items()}
        b = l3.batch(ir, {n: np.array([v], np.int64) for n, v in inputs.items()}, params, state)
        got = {n: v.tolist() for n, v in b.outputs.items()}
        where = f"single step {k} (inputs {inputs}, params {params}, state {state})"
        _check(ir, where, got, b.state, {
            "L1": _threaded(twin.step, ir, {n: [v] for n, v in inputs.items()}, params, state),
            "L2": _threaded(cblk.step, ir, {n: [v] for n, v in inputs.items()}, params, state),
        })


@pytest.mark.parametrize("instance", _instances())
def test_series_across_batches_agree_with_l1_and_l2(l3: L3, lib: object, instance: str) -> None:
    """Random records over more than one batch; held top/bottom inputs for stateful ones."""
    ir = _ir(instance)
    twin, cblk = Twin(ir), CBlock(lib, ir)  # type: ignore[arg-type]
    rng = random.Random(_seed(instance, "series"))
    n = l3.layout(ir).n_max + SERIES_EXTRA
    params = {s.name: draw(rng, s) for s in ir.params}
    init = cblk.initial_state()
    runs = {"random": {s.name: [draw(rng, s) for _ in range(n)] for s in ir.inputs}}
    if ir.state_pairs:
        for kind, end in (("all_hi", 1), ("all_lo", 0)):
            runs[kind] = {s.name: [raw_range(s)[end]] * HELD_STEPS for s in ir.inputs}
    for kind, inputs in runs.items():
        arrays = {k: np.asarray(v, np.int64) for k, v in inputs.items()}
        series = l3.series(ir)(arrays, params, init)
        got = {k: v.tolist() for k, v in series.items()}
        assert all(len(v) == len(next(iter(inputs.values()))) for v in got.values())
        final = {o: got[o][-1] for o in ir.state_pairs}
        _check(ir, f"{kind} series of {len(got[ir.outputs[0].name])}", got, final, {
            "L1": _threaded(twin.step, ir, inputs, params, init),
            "L2": _threaded(cblk.step, ir, inputs, params, init),
        })
    stats = l3.cycles(ir)
    assert 0 < stats.min <= stats.median <= stats.max


def test_smoke_scenario_chain_at_l3_equals_l1(l3: L3) -> None:
    design = load_design()
    irs = _export().irs
    plant = run_plant(load_scenario("smoke"), design)
    c3 = run_chain(design, irs, plant, series_for=l3.series)
    c1 = run_chain(design, irs, plant, step_for=lambda ir: Twin(ir).step)
    assert set(c3.runs) == set(c1.runs) and c1.runs, (sorted(c3.runs), sorted(c1.runs))
    for name, r1 in c1.runs.items():
        r3 = c3.runs[name]
        for out, v1 in r1.outputs.items():
            v3 = r3.outputs[out]
            assert v3.shape == v1.shape, f"{name}.{out}: {v3.shape} vs {v1.shape}"
            bad = np.flatnonzero(v3 != v1)
            assert bad.size == 0, (
                f"{name}.{out}: L3 and L1 differ at {bad.size} samples, first {bad[0]}: "
                f"L3 {v3[bad[0]]}, L1 {v1[bad[0]]}"
            )


# -- the host's error paths -------------------------------------------------


def _host(l3: L3, elf: Path, data: bytes, *budgets: str) -> tuple[int, bytes, str]:
    proc = subprocess.run([str(l3.host), str(elf), *budgets], input=data, capture_output=True,
                          timeout=60, check=False)
    return proc.returncode, proc.stdout, proc.stderr.decode(errors="replace")


def _hello_len(stdout: bytes) -> int:
    return 4 + struct.unpack_from("<I", stdout)[0]


def test_host_rejects_a_bad_frame(l3: L3) -> None:
    rc, out, err = _host(l3, l3.elf, struct.pack("<I", 3) + b"\x07\x00\x00")
    assert rc == 2 and "bad frame" in err, (rc, err)
    assert out[4:8] == b"IL3H" and len(out) == _hello_len(out)
    # a batch whose header promises more input records than it carries
    req = struct.pack("<BBHHHHH", 1, 0, 10, 6, 14, 0, 14) + bytes(14 + 6 * 3)
    rc, _, err = _host(l3, l3.elf, struct.pack("<I", len(req)) + req)
    assert rc == 2 and "header implies" in err, (rc, err)


def test_host_reports_an_unknown_instance_as_status(l3: L3) -> None:
    req = struct.pack("<BBHHHHH", 1, 250, 1, 2, 2, 0, 0) + bytes(2)
    frames = struct.pack("<I", len(req)) + req + struct.pack("<IB", 1, 0)
    rc, out, _ = _host(l3, l3.elf, frames)
    assert rc == 0
    assert out[_hello_len(out) + 4] == 1  # status: unknown instance


def test_host_detects_a_server_that_never_gets_ready(l3: L3, tmp_path: Path) -> None:
    src = tmp_path / "spin.c"
    src.write_text("int main(void)\n{\n    for (;;) {\n    }\n}\n")
    elf = tmp_path / "spin.elf"
    subprocess.run([AVR_CC, f"-mmcu={AVR_MCU}", "-Os", str(src), "-o", str(elf)], check=True)
    rc, out, err = _host(l3, elf, b"", "1000", "200000")
    assert rc == 3 and "ready" in err and out == b"", (rc, err)


def test_host_detects_a_batch_over_its_cycle_budget(l3: L3) -> None:
    ir = next(ir for ir in _export().irs if ir.instance == "attitude")
    lay = l3.layout(ir)
    req = struct.pack("<BBHHHHH", 1, lay.id, 4, lay.inputs.itemsize, lay.outputs.itemsize, 0, 0)
    req += bytes(4 * lay.inputs.itemsize)
    rc, _, err = _host(l3, l3.elf, struct.pack("<I", len(req)) + req, "50")
    assert rc == 4 and "within" in err, (rc, err)
