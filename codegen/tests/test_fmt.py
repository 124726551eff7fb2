from __future__ import annotations

import math

import pytest
from inclino.codegen.errors import CodegenError
from inclino.codegen.fmt import Fmt, best_exp, normalise_scale, smallest_container
from inclino.codegen.lower import div_round, shift_round


def test_scales_normalise_to_a_base_in_1_2():
    assert normalise_scale(1.0) == (1.0, 0)
    assert normalise_scale(0.25) == (1.0, -2)
    assert normalise_scale(360.0 / 65536) == (1.40625, -8)  # BAM16 in degrees
    base, exp = normalise_scale(1 / 65.5)  # gyro counts at +-500 dps
    assert 1.0 <= base < 2.0 and math.isclose(base * 2.0**exp, 1 / 65.5)


def test_best_exp_is_the_finest_binary_point_that_holds_the_range():
    # [-4096, 4096] in int16: 4096 * 4 = 16384 fits, * 8 = 32768 does not
    assert best_exp(-4096, 4096, 1.0, 16, True) == -2
    assert best_exp(0, 65535, 1.0, 16, False) == 0
    assert best_exp(0.25, 4.0, 1.0, 16, False) == -13  # soft-iron scale uQ3.13
    with pytest.raises(CodegenError):
        best_exp(-1.0, 1.0, 1.0, 16, False)


def test_describe_gives_q_notation():
    assert Fmt(16, True, 1.0, -2).describe() == "int16_t sQ13.2"
    assert Fmt(16, False, 1.0, -13).describe() == "uint16_t uQ3.13"


def test_containers_prefer_signed_16_bits():
    assert smallest_container(-5, 5) == (16, True)
    assert smallest_container(0, 65535) == (16, False)
    assert smallest_container(-1, 40000) == (32, True)
    assert smallest_container(0, 2**32 - 1) == (32, False)


@pytest.mark.parametrize(("x", "n", "want"), [(3, 1, 2), (-3, 1, -1), (5, 2, 1), (6, 2, 2),
                                              (-6, 2, -1), (7, 0, 7), (3, -2, 12)])
def test_shift_round_is_round_half_up(x, n, want):
    assert shift_round(x, n) == want


@pytest.mark.parametrize(("num", "den", "want"), [(7, 2, 4), (-7, 2, -4), (5, 3, 2), (-5, 3, -2),
                                                  (1, 3, 0)])
def test_div_round_ties_away_from_zero(num, den, want):
    assert div_round(num, den) == want
