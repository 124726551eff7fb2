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


def _physical_inputs(design, ir, rng):
    """Inputs of the atan2 blocks built from a board orientation that meets [operating]."""
    op = design.operating
    lsb_g = design.accel.lsb_per_g
    sig = {s.name: s for s in ir.inputs}
    h = rng.uniform(0, 360)
    pitch_max = op.pitch_max_deg if ir.instance == "tilt_heading" else 180.0
    a = rng.uniform(-min(pitch_max, 89.0), min(pitch_max, 89.0))
    b = rng.uniform(-180, 180) if ir.instance != "mmc_azimuth" else 0.0
    r = body_to_world(h, a, b)
    g = rng.uniform(op.accel_min_g, 1.9) * lsb_g
    acc = g * (r.T @ np.array([0.0, 0.0, 1.0]))
    cpg = design.mmc5633.counts_per_gauss if not ir.instance.startswith("bm") else \
        design.bm1422.lsb_per_ut
    h_min = (op.mmc_horizontal_min_gauss if not ir.instance.startswith("bm")
             else op.bm_horizontal_min_ut)
    h_mag = rng.uniform(h_min, 3 * h_min) * cpg
    v_mag = rng.uniform(-2, 2) * h_mag
    mag = r.T @ np.array([0.0, h_mag, v_mag])
    if ir.instance.endswith("azimuth"):
        # a flat board's (2.12): the horizontal field is x, y
        mag = np.array([-h_mag * math.sin(math.radians(h)), h_mag * math.cos(math.radians(h)), 0])
    values = {"ax_cnt": acc[0], "ay_cnt": acc[1], "az_cnt": acc[2],
              "mx_cnt": mag[0], "my_cnt": mag[1], "mz_cnt": mag[2]}
    return {n: _quant(s, values[n]) for n, s in sig.items()}


PHYSICAL = {"attitude", "mmc_azimuth", "bm_azimuth", "tilt_heading"}


@pytest.mark.parametrize("instance", [i.name for i in system(load_design())])
def test_bounds_hold_on_random_inputs(design, exp, twins, instance):
    ir = next(i for i in exp.irs if i.instance == instance)
    blk = next(i.block for i in system(design) if i.name == instance)
    rng = np.random.default_rng(sum(map(ord, instance)))
    n = 400
    if instance in PHYSICAL:
        rows = [_physical_inputs(design, ir, rng) for _ in range(n)]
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
    if instance.endswith("_minmax"):
        # min <= max, as the running state always is
        for a in "xyz":
            lo_, hi_ = sorted((state[f"min_{a}_cnt"], state[f"max_{a}_cnt"]))
            state[f"min_{a}_cnt"], state[f"max_{a}_cnt"] = lo_, hi_
    if instance.endswith("_offset_finalize"):
        for row in rows:
            row["n"] = max(row["n"], 1)
    if instance.endswith("_soft_iron") or instance.endswith("_hard_iron"):
        for row in rows:
            for a in "xy" if instance.endswith("_soft_iron") else "xyz":
                lo_, hi_ = sorted((row[f"min_{a}_cnt"], row[f"max_{a}_cnt"]))
                if instance.endswith("_soft_iron"):
                    hi_ = lo_ + max(hi_ - lo_, 400)  # a span the scales' design range admits
                    hi_ = min(hi_, raw_range(next(s for s in ir.inputs
                                                    if s.name == f"max_{a}_cnt"))[1])
                    lo_ = hi_ - max(hi_ - lo_, 400)
                row[f"min_{a}_cnt"], row[f"max_{a}_cnt"] = lo_, hi_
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
