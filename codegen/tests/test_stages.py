"""The generator's stages one by one (codegen/formats.py, share.py, emit.py).

Boundary formats, the state-range fixed point, the narrowing search, the shared
steps and the emission rules (named constants, comments), each on its own, against
expectations worked out from the stage's contract rather than from its output.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import casadi as ca
import pytest
from inclino.codegen import formats
from inclino.codegen.emit import comment
from inclino.codegen.errors import CodegenError
from inclino.codegen.generate import lower_system
from inclino.codegen.ir import BlockIR, Op
from inclino.codegen.share import shared_steps
from inclino.models.blocks import Block, scalar_function
from inclino.models.design import Design, load_design
from inclino.models.system import Instance, raw_sources, system


@functools.cache
def _design() -> Design:
    return load_design()


@functools.cache
def _irs() -> tuple[BlockIR, ...]:
    return tuple(lower_system(_design()))


def _upstream() -> dict[str, formats.Signal]:
    up = {n: formats.source_signal(n, s) for n, s in raw_sources(_design()).items()}
    for ir in _irs():
        up.update(formats.signals_of(ir))
    return up


def _inst(name: str) -> Instance:
    return next(i for i in system(_design()) if i.name == name)


# --- stage 1: boundary formats -------------------------------------------------------


def test_inputs_take_the_format_and_range_of_what_feeds_them():
    inst, up = _inst("gyro_to_dps"), _upstream()
    got = formats.boundary_inputs(_design(), inst, up)
    for name, ref in inst.inputs.items():
        assert got[name].fmt == up[ref].fmt
        assert (got[name].lo, got[name].hi) == (up[ref].lo, up[ref].hi)
        assert got[name].design_range is None


def test_a_design_range_wins_over_the_upstream_range():
    d = dataclasses.replace(_design(), ranges=(("gyro_to_dps.gx_cnt", -10.0, 12.0),))
    got = formats.boundary_inputs(d, _inst("gyro_to_dps"), _upstream())
    assert (got["gx_cnt"].lo, got["gx_cnt"].hi) == (-10.0, 12.0)
    assert got["gx_cnt"].design_range == (-10.0, 12.0)
    assert got["gy_cnt"].design_range is None


def test_first_state_formats_angle_held_input_and_declared():
    inst = _inst("comp_filter")
    search = formats.FormatSearch.start(_design(), inst, _upstream(), {})
    az = search.state_specs["azimuth_deg"]
    assert az.modular and az.fmt.bits == 32 and math.isclose(az.fmt.scale, 360.0 / 2**32)
    held = search.state_specs["gz_hold_dps"]  # a copy of the input gz_dps
    assert held.fmt == search.inputs["gz_dps"].fmt
    acc = formats.FormatSearch.start(_design(), _inst("accel_offset_accumulate"), _upstream(), {})
    lo, hi = _inst("accel_offset_accumulate").state_ranges["sum_x_cnt"]
    s = acc.state_specs["sum_x_cnt"]
    assert (s.lo, s.hi) == (lo, hi) and s.fmt.bits == 32 and s.fmt.scale == 1.0


# --- stage 2: the state-range fixed point ----------------------------------------------


def _toy(name: str, update: ca.SX, x: ca.SX, prev: ca.SX) -> Instance:
    fn = scalar_function(name, {"x_cnt": x, "y_cnt_prev": prev}, {"y_cnt": update})
    blk = Block(name, fn, (), "toy", {"x_cnt": "count", "y_cnt_prev": "count",
                                     "y_cnt": "count"}, states={"y_cnt": "y_cnt_prev"})
    return Instance(name, blk, {"x_cnt": "raw.accel_x"})


def test_a_min_state_stays_in_the_input_hull():
    x, prev = ca.SX.sym("x_cnt"), ca.SX.sym("y_cnt_prev")
    search = formats.FormatSearch.start(_design(), _toy("t_min", ca.fmin(prev, x), x, prev),
                                        _upstream(), {})
    formats.state_range_fixed_point(search)
    s = search.state_specs["y_cnt"]
    assert (s.lo, s.hi) == (-32768.0, 32767.0)  # raw.accel_x, int16


def test_a_state_that_grows_without_bound_is_named():
    x, prev = ca.SX.sym("x_cnt"), ca.SX.sym("y_cnt_prev")
    search = formats.FormatSearch.start(_design(), _toy("t_sum", prev + x, x, prev),
                                        _upstream(), {})
    with pytest.raises(CodegenError, match="t_sum: state ranges do not converge"):
        formats.state_range_fixed_point(search)


# --- stage 3: the narrowing search -------------------------------------------------------


@pytest.mark.parametrize("name", ["gyro_to_dps", "comp_filter"])
def test_the_search_meets_the_targets_and_no_wide_knob_could_be_narrowed(name):
    search = formats.FormatSearch.start(_design(), _inst(name), _upstream(), {})
    formats.state_range_fixed_point(search)
    formats.narrowing_search(search)
    assert search.failures() == []
    narrowed = 0
    for kind, key in formats.narrowing_trials(search):
        saved = dataclasses.replace(search, knobs=dataclasses.replace(search.knobs))
        table = {"atan2": search.knobs.atan2_bits, "mul": search.knobs.operand_bits,
                 "const": search.knobs.const_bits, "out": search.out_bits,
                 "param": search.param_bits}
        if kind != "state" and table[kind].get(key, 32) == 16:
            narrowed += 1
            continue
        if kind == "state" and search.state_specs[str(key)].fmt.bits == 16:
            narrowed += 1
            continue
        trial = dataclasses.replace(
            saved, knobs=dataclasses.replace(
                search.knobs, operand_bits=dict(search.knobs.operand_bits),
                atan2_bits=dict(search.knobs.atan2_bits),
                const_bits=dict(search.knobs.const_bits)),
            out_bits=dict(search.out_bits), param_bits=dict(search.param_bits),
            state_specs=dict(search.state_specs))
        # a knob left at 32 bits: narrowing it now breaks a target (or cannot be done)
        assert not formats.apply_trial(trial, kind, key) or trial.failures(), (kind, key)
    assert narrowed > 0


# --- shared steps --------------------------------------------------------------------------


def test_instances_with_the_same_ir_share_one_step():
    steps = {s.name: s.instances for s in shared_steps(list(_irs()))}
    assert steps["mag_azimuth"] == ("mmc_azimuth", "bm_azimuth")
    assert steps["imu_offset_accumulate"] == ("accel_offset_accumulate",
                                              "gyro_offset_accumulate")
    # uint16 MMC counts and int16 BM counts: different C, no shared step
    assert not any("mmc_minmax" in v for v in steps.values())


def test_a_shared_step_named_like_an_instance_is_an_error():
    irs = list(_irs())
    twin = next(ir for ir in irs if ir.instance == "bm_azimuth")
    clash = dataclasses.replace(twin, instance="mag_azimuth")
    with pytest.raises(CodegenError, match="inc_mag_azimuth is an instance's"):
        shared_steps([*irs, clash])


# --- emission: constants and comments --------------------------------------------------------


def test_filter_constants_are_named_after_the_coefficients_and_round_their_value():
    ir = next(ir for ir in _irs() if ir.instance == "comp_filter")
    consts = {k.name: k for k in ir.constants}
    assert set(consts) >= {"b0", "g0"}
    for k in consts.values():
        assert abs(k.raw / 2.0**k.frac - k.exact) <= 2.0 ** (-k.frac - 1)
        assert -(1 << (k.bits - 1)) <= k.raw < 1 << (k.bits - 1)
    assert "crossover_hz = 0.05 Hz" in consts["b0"].origin
    used = {op.const for op in ir.ops if op.kind == "mulc"}
    assert used == set(consts)


@pytest.mark.parametrize(("op", "text"), [
    (Op("add", "t2", "int32_t", ("t0", "t1"), note="+"), ""),
    (Op("load", "t0", "int16_t", ("in.gz_dps",), note="gz_dps"), ""),
    (Op("store", "out.a", "int16_t", ("t3",), note="a"), ""),
    (Op("sub", "t3", "uint32_t", ("t1", "t2"), modular=True,
        note="- (modulo 2^32: wrapped below)"), "modulo 2^32: wrapped below"),
    (Op("mulc", "t7", "int32_t", ("t4",), (1, 16, 3, 0),
        note="node 15: align scales, node 15: align binary point"),
     "node 15: align scales, align binary point"),
    (Op("mul", "t5", "int32_t", ("t1", "t2"), (3, 0), note="*, node 4: align binary point"),
     "node 4: align binary point"),
    (Op("const", "t5", "uint16_t", imm=(32768,), note="180"), "180"),
])
def test_comments_keep_what_the_statement_does_not_say(op, text):
    assert comment(op) == text
