"""Unit conversions (docs/device.md 4.1): hand-derived vectors, blocks equal numpy."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from inclino.models import units
from inclino.models.blocks import ModelError
from inclino.models.design import AccelConfig, BmConfig, MmcConfig, load_design

DESIGN = load_design()


def test_design_operating_point_is_the_one_the_vectors_assume():
    assert DESIGN.accel.full_scale_g == 2
    assert DESIGN.mmc5633.resolution_bits == 16
    assert DESIGN.bm1422.resolution_bits == 14


def test_16384_accel_counts_are_1_g_and_9_81_m_s2_at_2_g():
    blk = units.accel_to_g(DESIGN)
    out = blk(ax_cnt=16384.0, ay_cnt=-8192.0, az_cnt=0.0)
    assert out["ax_g"] == pytest.approx(1.0, abs=1e-15)
    assert out["ay_g"] == pytest.approx(-0.5, abs=1e-15)
    assert out["az_g"] == 0.0
    assert out["ax_m_s2"] == pytest.approx(9.81, abs=1e-12)  # (1.1)
    assert out["ay_m_s2"] == pytest.approx(-4.905, abs=1e-12)


def test_accel_sensitivity_follows_the_full_scale():
    d16 = dataclasses.replace(DESIGN, accel=AccelConfig(16, "z", 9.81))
    assert units.accel_to_g(d16)(ax_cnt=2048.0, ay_cnt=0.0, az_cnt=0.0)["ax_g"] == 1.0
    assert units.accel_cnt_to_g([2048.0], d16)[0] == 1.0


def test_gyro_65_5_counts_are_1_dps_at_500_dps():
    assert DESIGN.gyro.full_scale_dps == 500.0
    out = units.gyro_to_dps(DESIGN)(gx_cnt=65.5, gy_cnt=-655.0, gz_cnt=0.0)
    assert out["gx_dps"] == pytest.approx(1.0, abs=1e-14)
    assert out["gy_dps"] == pytest.approx(-10.0, abs=1e-13)


def test_mmc_32768_plus_1024_counts_are_plus_1_gauss_at_16_bit():
    out = units.mmc_to_gauss(DESIGN)(mx_cnt=32768.0 + 1024.0, my_cnt=32768.0, mz_cnt=32768 - 512.0)
    assert out == pytest.approx({"mx_gauss": 1.0, "my_gauss": 0.0, "mz_gauss": -0.5}, abs=1e-15)
    assert units.mmc_signed_cnt_to_gauss([1024.0], DESIGN)[0] == 1.0


def test_mmc_20_bit_zero_field_is_524288():
    d20 = dataclasses.replace(DESIGN, mmc5633=MmcConfig(20))
    out = units.mmc_to_gauss(d20)(mx_cnt=524288.0 + 16384.0, my_cnt=524288.0, mz_cnt=0.0)
    assert out["mx_gauss"] == pytest.approx(1.0, abs=1e-15)
    assert out["my_gauss"] == 0.0
    assert out["mz_gauss"] == pytest.approx(-32.0, abs=1e-12)


def test_bm_24_counts_are_1_ut_at_14_bit_and_6_at_12_bit():
    out = units.bm_to_ut(DESIGN)(mx_cnt=24.0, my_cnt=-480.0, mz_cnt=0.0)
    assert out["mx_ut"] == pytest.approx(1.0, abs=1e-15)
    assert out["my_ut"] == pytest.approx(-20.0, abs=1e-13)
    d12 = dataclasses.replace(DESIGN, bm1422=BmConfig(12))
    assert units.bm_to_ut(d12)(mx_cnt=6.0, my_cnt=0.0, mz_cnt=0.0)["mx_ut"] == 1.0


def test_analog_form_worked_example():
    # (1.3): 12-bit ADC, Vref 3.3 V, ADC = 3003 -> 3003 * 3.3 / 4095 = 2.42 V;
    # V0g = 1.65 V, 0.385 V/g -> (2.42 - 1.65) / 0.385 = 2.0 g.
    a = units.analog_to_unit(3003, vref_v=3.3, bits=12, v0_v=1.65, sensitivity_v_per_unit=0.385)
    assert float(a) == pytest.approx(2.0, abs=1e-12)
    # (1.10): the same formula for a magnetometer; mid-scale of a 10-bit ADC at V_MAG0.
    mag = units.analog_to_unit([0, 1023], 5.0, 10, 2.5, 1.0)  # 1 V/G
    assert mag == pytest.approx([-2.5, 2.5], abs=1e-12)


def test_analog_form_rejects_nonsense():
    with pytest.raises(ModelError, match="bits"):
        units.analog_to_unit(1, 3.3, 0, 0.0, 1.0)
    with pytest.raises(ModelError, match="sensitivity"):
        units.analog_to_unit(1, 3.3, 12, 0.0, 0.0)
    with pytest.raises(ModelError, match="lsb_per_unit"):
        units.digital_to_unit(1, 0.0, 0.0)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(-32768, 32767), min_size=3, max_size=3))
def test_blocks_equal_the_numpy_conversions(raw):
    x, y, z = (float(v) for v in raw)
    a = units.accel_to_g(DESIGN)(ax_cnt=x, ay_cnt=y, az_cnt=z)
    np.testing.assert_allclose([a["ax_g"], a["ay_g"], a["az_g"]],
                               units.accel_cnt_to_g(raw, DESIGN), rtol=1e-15, atol=0)
    np.testing.assert_allclose([a["ax_m_s2"], a["ay_m_s2"], a["az_m_s2"]],
                               units.accel_cnt_to_m_s2(raw, DESIGN), rtol=1e-14, atol=0)
    g = units.gyro_to_dps(DESIGN)(gx_cnt=x, gy_cnt=y, gz_cnt=z)
    np.testing.assert_allclose([g["gx_dps"], g["gy_dps"], g["gz_dps"]],
                               units.gyro_cnt_to_dps(raw, DESIGN), rtol=1e-14, atol=1e-15)
    mraw = [v + 32768.0 for v in raw]
    m = units.mmc_to_gauss(DESIGN)(mx_cnt=mraw[0], my_cnt=mraw[1], mz_cnt=mraw[2])
    np.testing.assert_allclose([m["mx_gauss"], m["my_gauss"], m["mz_gauss"]],
                               units.mmc_cnt_to_gauss(mraw, DESIGN), rtol=1e-15, atol=0)
    b = units.bm_to_ut(DESIGN)(mx_cnt=x, my_cnt=y, mz_cnt=z)
    np.testing.assert_allclose([b["mx_ut"], b["my_ut"], b["mz_ut"]],
                               units.bm_cnt_to_ut(raw, DESIGN), rtol=1e-14, atol=1e-15)


def test_blocks_list_names_units_and_scalar_signals():
    names = [b.name for b in units.blocks(DESIGN)]
    assert names == ["accel_to_g", "gyro_to_dps", "mmc_to_gauss", "bm_to_ut"]
    blk = units.accel_to_g(DESIGN)
    assert blk.units["ax_cnt"] == "count"
    assert blk.units["ax_m_s2"] == "m/s^2"
    assert "(1.1)" in blk.equations
