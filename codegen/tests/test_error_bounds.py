"""The error bounds of manifest.json hold: float model (L0) vs twin (L1), same inputs.

On every scenario (through the whole signal flow, block by block) and on random
inputs over each block's declared range that satisfy its operating conditions
(restated here from design.toml, independently of models/system.py). On the
scenarios the generated C (L2) must also equal the twin bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from inclino.codegen import cbuild
from inclino.codegen.clib import CBlock, build_library
from inclino.codegen.generate import export, write
from inclino.codegen.twin import Twin
from inclino.models.angles import wrap180
from inclino.models.design import load_design
from inclino.models.evaluate import evaluate_block
from inclino.models.plant.scenario import list_scenarios, load_scenario, run_plant
from inclino.models.rotations import body_to_world
from inclino.models.system import system
from inclino.verification.draws import raw_range
from inclino.verification.levels import float_model_errors, run_chain


@pytest.fixture(scope="module")
def design():
    return load_design()


@pytest.fixture(scope="module")
def exp(design):
    return export(design)


@pytest.fixture(scope="module")
def twins(exp):
    return {ir.instance: Twin(ir) for ir in exp.irs}


@pytest.fixture(scope="module")
def clib(exp, tmp_path_factory):
    if not cbuild.have_compiler():
        pytest.skip("no host C compiler")
    gen = tmp_path_factory.mktemp("gen")
    write(exp, gen)
    lib = build_library(gen, tmp_path_factory.mktemp("lib"))
    return {ir.instance: CBlock(lib, ir) for ir in exp.irs}


@pytest.mark.parametrize("scenario", list_scenarios())
def test_bounds_hold_and_c_equals_twin_on_every_scenario(design, exp, twins, clib, scenario):
    plant = run_plant(load_scenario(scenario), design)
    l1 = run_chain(design, exp.irs, plant, lambda ir: twins[ir.instance].step)
    for check in float_model_errors(l1):
        assert check.ok, (
            f"{scenario}: {check.instance}.{check.output}: |L0 - L1| = {check.max_error:.6g} "
            f"> bound {check.bound:.6g} at sample {check.worst_sample}")
    l2 = run_chain(design, exp.irs, plant, lambda ir: clib[ir.instance].step)
    assert set(l2.runs) == set(l1.runs)
    for name, r1 in l1.runs.items():
        r2 = l2.runs[name]
        for out, v1 in r1.outputs.items():
            v2 = r2.outputs[out]
            bad = np.flatnonzero(v1 != v2)
            assert bad.size == 0, (
                f"{scenario}: {name}.{out}: L1 != L2 first at sample {bad[0]}: "
                f"inputs {({k: int(v[bad[0]]) for k, v in r1.inputs.items()})}, "
                f"L1 {v1[bad[0]]}, L2 {v2[bad[0]]}")


# --- random inputs within the operating conditions ---------------------------


def _quant(s, value):
    return int(min(max(round(value / s.fmt.scale), s.fmt.raw_min), s.fmt.raw_max))


def _field_sensor(inst, by_name):
    """The magnetometer ("mmc", "bm") whose raw counts feed ``inst``'s field inputs."""
    ref = inst.inputs["mx_cnt"]
    while not ref.startswith("raw."):
        ref = next(iter(by_name[ref.split(".", 1)[0]].inputs.values()))
    return ref.split(".", 1)[1].split("_", 1)[0]


def _physical_inputs(design, ir, inst, by_name, rng):
    """Inputs of the atan2 blocks built from a board orientation that meets [operating]
    (the instance's ``operating_model``, models/system.py)."""
    op = design.operating
    model = inst.operating_model
    lsb_g = design.accel.lsb_per_g
    sig = {s.name: s for s in ir.inputs}
    h = rng.uniform(0, 360)
    pitch_max = op.pitch_max_deg if model == "tilted_field" else 180.0
    a = rng.uniform(-min(pitch_max, 89.0), min(pitch_max, 89.0))
    b = rng.uniform(-180, 180) if model != "flat_field" else 0.0
    r = body_to_world(h, a, b)
    g = rng.uniform(op.accel_min_g, 1.9) * lsb_g
    acc = g * (r.T @ np.array([0.0, 0.0, 1.0]))
    bm = model != "gravity" and _field_sensor(inst, by_name) == "bm"
    cpg = design.bm1422.lsb_per_ut if bm else design.mmc5633.counts_per_gauss
    h_min = op.bm_horizontal_min_ut if bm else op.mmc_horizontal_min_gauss
    h_mag = rng.uniform(h_min, 3 * h_min) * cpg
    v_mag = rng.uniform(-2, 2) * h_mag
    mag = r.T @ np.array([0.0, h_mag, v_mag])
    if model == "flat_field":
        # a flat board's (2.12): the horizontal field is x, y
        mag = np.array([-h_mag * math.sin(math.radians(h)), h_mag * math.cos(math.radians(h)), 0])
    values = {"ax_cnt": acc[0], "ay_cnt": acc[1], "az_cnt": acc[2],
              "mx_cnt": mag[0], "my_cnt": mag[1], "mz_cnt": mag[2]}
    return {n: _quant(s, values[n]) for n, s in sig.items()}


def _in_contract(ir, blk, rows, state):
    """Random rows and state made to meet the block's contract (Block.ordered, at_least)."""
    sig = {s.name: s for s in ir.inputs}
    for lo, hi, span_real in blk.ordered:
        if lo in state:  # a min and a max state: min <= max, as the running state is
            state[lo], state[hi] = sorted((state[lo], state[hi]))
            continue
        span = math.ceil(span_real / sig[hi].fmt.scale)  # in raw steps
        for row in rows:
            lo_, hi_ = sorted((row[lo], row[hi]))
            if span:
                hi_ = lo_ + max(hi_ - lo_, span)
                hi_ = min(hi_, raw_range(sig[hi])[1])
                lo_ = hi_ - max(hi_ - lo_, span)
            row[lo], row[hi] = lo_, hi_
    for name, least in blk.at_least.items():
        for row in rows:
            row[name] = max(row[name], math.ceil(least / sig[name].fmt.scale))


@pytest.mark.parametrize("instance", [i.name for i in system(load_design())])
def test_bounds_hold_on_random_inputs(design, exp, twins, instance):
    ir = next(i for i in exp.irs if i.instance == instance)
    by_name = {i.name: i for i in system(design)}
    inst = by_name[instance]
    blk = inst.block
    rng = np.random.default_rng(sum(map(ord, instance)))
    n = 400
    if inst.operating_model:
        rows = [_physical_inputs(design, ir, inst, by_name, rng) for _ in range(n)]
    else:
        rows = []
        for k in range(n):
            row = {}
            for s in ir.inputs:
                lo, hi = raw_range(s)
                row[s.name] = int([lo, hi, rng.integers(lo, hi + 1)][min(k, 2)]
                                  if k < 2 else rng.integers(lo, hi + 1))
            rows.append(row)
    params = {}
    for s in ir.params:
        lo, hi = raw_range(s)
        params[s.name] = int(rng.integers(lo, hi + 1))
    outs = {s.name: s for s in ir.outputs}
    state = {}
    for o, s in zip(ir.state_pairs, ir.states, strict=True):
        lo, hi = raw_range(s)
        state[o] = int(rng.integers(lo, hi + 1))
    _in_contract(ir, blk, rows, state)
    twin = twins[instance]
    st = dict(state)
    fixed: dict[str, list[int]] = {s.name: [] for s in ir.outputs}
    for row in rows:
        o, st = twin.step(row, params, st)
        for k, v in o.items():
            fixed[k].append(v)
    sig = {s.name: s for s in (*ir.inputs, *ir.params)}
    real_in = {k: np.array([r[k] for r in rows], dtype=float) * sig[k].fmt.scale for k in rows[0]}
    real_par = {k: v * sig[k].fmt.scale for k, v in params.items()}
    init = {o: state[o] * outs[o].fmt.scale for o in ir.state_pairs}
    l0 = evaluate_block(blk, real_in, real_par, init)
    for s in ir.outputs:
        got = np.array(fixed[s.name], dtype=float) * s.fmt.scale
        ref = l0[s.name]
        if s.design_range is not None and not s.modular:
            ref = np.clip(ref, *s.design_range)  # the C saturates to the design range
        diff = np.abs(wrap180(got - ref)) if s.modular else np.abs(got - ref)
        assert diff.max() <= s.error * (1 + 1e-9) + 1e-12, (
            f"{instance}.{s.name}: |L0 - L1| = {diff.max():.6g} > bound {s.error:.6g} "
            f"(inputs {rows[int(np.argmax(diff))]}, params {params})")
