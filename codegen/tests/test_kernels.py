"""The non-linear kernels: error bounds against float references, C == twin.

The rendered inc_kernels.c is built with a shim of array wrappers, so the C
runs over large input sets in C loops; the float reference (numpy) is
vectorised. The twins (pure Python, slower) are compared with the C bit for
bit on the edge cases, the small-vector region and a random subset; the
arctangent's core also through its vectorised parts (the reciprocal over every
divisor, the polynomial over every ratio: the exhaustive measurements its
stated bound is built from) over every divisor and a million random pairs.
"""

from __future__ import annotations

import ctypes
import hashlib
import itertools
import math
import subprocess
from fractions import Fraction
from pathlib import Path

import jinja2
import numpy as np
import pytest
from inclino.codegen import cbuild, kernels

import inclino

I32_MIN = -(1 << 31)
I32_MAX = (1 << 31) - 1

SHIM = r"""
#include <stddef.h>
#include <stdint.h>
#include "inc_kernels.h"

void v_atan2_bam32(size_t len, const int32_t *y, const int32_t *x, uint32_t *out);
void v_atan2_bam32(size_t len, const int32_t *y, const int32_t *x, uint32_t *out)
{
    size_t i;
    for (i = 0u; i < len; i++) {
        out[i] = inc_atan2_bam32(y[i], x[i]);
    }
}

void v_atan2_bam16(size_t len, const int32_t *y, const int32_t *x, uint16_t *out);
void v_atan2_bam16(size_t len, const int32_t *y, const int32_t *x, uint16_t *out)
{
    size_t i;
    for (i = 0u; i < len; i++) {
        out[i] = inc_atan2_bam16(y[i], x[i]);
    }
}

void v_isqrt32(size_t len, const uint32_t *x, uint16_t *out, uint16_t *out_round);
void v_isqrt32(size_t len, const uint32_t *x, uint16_t *out, uint16_t *out_round)
{
    size_t i;
    for (i = 0u; i < len; i++) {
        out[i] = inc_isqrt32(x[i]);
        out_round[i] = inc_isqrt32_round(x[i]);
    }
}

void v_hypot16(size_t len, const int16_t *a, const int16_t *b, uint16_t *out);
void v_hypot16(size_t len, const int16_t *a, const int16_t *b, uint16_t *out)
{
    size_t i;
    for (i = 0u; i < len; i++) {
        out[i] = inc_hypot16(a[i], b[i]);
    }
}
"""


@pytest.fixture(scope="module")
def runtime_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("runtime")
    for fname, text in kernels.render_runtime("test").items():
        (out / fname).write_text(text)
    return out


@pytest.fixture(scope="module")
def clib(runtime_dir: Path) -> ctypes.CDLL:
    if not cbuild.have_compiler():
        pytest.skip("no host C compiler")
    shim = runtime_dir / "kernels_shim.c"
    shim.write_text(SHIM)
    return cbuild.build_shared(
        [runtime_dir / "inc_kernels.c", shim], [runtime_dir], runtime_dir / "lib", "kernels"
    )


def _ptr(a: np.ndarray) -> ctypes.c_void_p:
    return ctypes.c_void_p(a.ctypes.data)


def c_atan2(lib: ctypes.CDLL, y: np.ndarray, x: np.ndarray, bits: int) -> np.ndarray:
    y = np.ascontiguousarray(y, dtype=np.int32)
    x = np.ascontiguousarray(x, dtype=np.int32)
    out = np.zeros(len(y), dtype=np.uint32 if bits == 32 else np.uint16)
    fn = lib.v_atan2_bam32 if bits == 32 else lib.v_atan2_bam16
    fn.restype = None
    fn(ctypes.c_size_t(len(y)), _ptr(y), _ptr(x), _ptr(out))
    return out


def c_isqrt(lib: ctypes.CDLL, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    x = np.ascontiguousarray(x, dtype=np.uint32)
    out = np.zeros(len(x), dtype=np.uint16)
    out_round = np.zeros(len(x), dtype=np.uint16)
    lib.v_isqrt32.restype = None
    lib.v_isqrt32(ctypes.c_size_t(len(x)), _ptr(x), _ptr(out), _ptr(out_round))
    return out, out_round


def atan2_error_deg(y: np.ndarray, x: np.ndarray, got: np.ndarray, bits: int) -> np.ndarray:
    """|got - atan2(y, x)| in degrees, wrapped (float64 reference, ~1e-13 deg)."""
    turn = float(1 << bits)
    ref = np.arctan2(y.astype(np.float64), x.astype(np.float64)) / (2 * math.pi) * turn
    diff = np.mod(got.astype(np.float64) - ref + turn / 2, turn) - turn / 2
    return np.abs(diff) * (360.0 / turn)


EDGE_PAIRS = [
    (0, 0), (0, 1), (1, 0), (0, -1), (-1, 0), (1, 1), (-1, 1), (1, -1), (-1, -1),
    (1, 2), (2, 1), (1, -2), (-2, 1), (1, 3), (3, -1), (1, I32_MAX), (I32_MAX, 1),
    (-1, I32_MAX), (1, I32_MIN), (-1, I32_MIN), (I32_MIN, 1), (I32_MIN, -1),
    (I32_MIN, I32_MIN), (I32_MIN, I32_MAX), (I32_MAX, I32_MIN), (I32_MAX, I32_MAX),
    (I32_MIN, 0), (0, I32_MIN), (I32_MAX, 0), (0, I32_MAX), (I32_MIN + 1, I32_MIN),
    (I32_MIN, I32_MIN + 1), (I32_MAX - 1, I32_MAX), (1 << 30, 1 << 30), ((1 << 30) - 1, 1 << 30),
    (-(1 << 30), (1 << 30) + 1), (32767, -32768), (-32768, -32768), (1, 1 << 29),
    (3, 1 << 30), (46341, 46340), (-7, 7), (7, -8),
]  # fmt: skip

# exact results on the axes and diagonals, BAM32
EXACT_BAM32 = {
    (0, 0): 0, (0, 1): 0, (1, 0): 1 << 30, (0, -1): 1 << 31, (-1, 0): 3 << 30,
    (1, 1): 1 << 29, (1, -1): 3 << 29, (-1, -1): 5 << 29, (-1, 1): 7 << 29,
    (I32_MIN, 0): 3 << 30, (0, I32_MIN): 1 << 31, (I32_MAX, 0): 1 << 30, (0, I32_MAX): 0,
    (I32_MIN, I32_MIN): 5 << 29, (-5, 0): 3 << 30, (0, -5): 1 << 31, (9, 9): 1 << 29,
}  # fmt: skip


def _grid() -> tuple[np.ndarray, np.ndarray]:
    """Every int16-grid pair with stride 97, the same scaled to int32, and -64..64 exhaustively."""
    g = np.arange(-32768, 32768, 97, dtype=np.int64)
    yy, xx = np.meshgrid(g, g, indexing="ij")
    s = np.arange(-64, 65, dtype=np.int64)
    sy, sx = np.meshgrid(s, s, indexing="ij")
    y = np.concatenate([yy.ravel(), yy.ravel() << 16, sy.ravel()])
    x = np.concatenate([xx.ravel(), xx.ravel() << 16, sx.ravel()])
    return y.astype(np.int32), x.astype(np.int32)


def _random_pairs(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Half uniform int32 pairs, half with independently drawn bit lengths (any ratio)."""
    rng = np.random.default_rng(seed)
    y = rng.integers(I32_MIN, I32_MAX + 1, n, dtype=np.int64)
    x = rng.integers(I32_MIN, I32_MAX + 1, n, dtype=np.int64)
    half = n // 2
    y[half:] >>= rng.integers(0, 32, n - half)  # numpy >> is floor on signed
    x[half:] >>= rng.integers(0, 32, n - half)
    return y.astype(np.int32), x.astype(np.int32)


def _edge_arrays() -> tuple[np.ndarray, np.ndarray]:
    y = np.array([p[0] for p in EDGE_PAIRS], dtype=np.int32)
    x = np.array([p[1] for p in EDGE_PAIRS], dtype=np.int32)
    return y, x


# ---- atan2 --------------------------------------------------------------------------


def test_atan2_exact_on_axes_and_diagonals(clib: ctypes.CDLL) -> None:
    pairs = list(EXACT_BAM32)
    y = np.array([p[0] for p in pairs], dtype=np.int32)
    x = np.array([p[1] for p in pairs], dtype=np.int32)
    got32 = c_atan2(clib, y, x, 32).tolist()
    got16 = c_atan2(clib, y, x, 16).tolist()
    assert got32 == [EXACT_BAM32[p] for p in pairs]
    assert got16 == [(EXACT_BAM32[p] >> 16) & 0xFFFF for p in pairs]
    assert [kernels.atan2_bam32(*p) for p in pairs] == got32


@pytest.mark.parametrize("bits", [32, 16])
def test_atan2_error_within_the_stated_bound(clib: ctypes.CDLL, bits: int) -> None:
    bound = (
        kernels.ATAN2_BAM32_ERROR_BOUND_DEG if bits == 32 else kernels.ATAN2_BAM16_ERROR_BOUND_DEG
    )
    worst = {}
    for label, (y, x) in {
        "edges": _edge_arrays(),
        "grid": _grid(),
        "random": _random_pairs(1_000_000, seed=2024),
    }.items():
        err = atan2_error_deg(y, x, c_atan2(clib, y, x, bits), bits)
        i = int(np.argmax(err))
        worst[label] = float(err[i])
        assert err[i] <= bound, (
            f"BAM{bits} {label}: error {err[i]:.3g} deg at (y, x) = ({y[i]}, {x[i]}), "
            f"stated bound {bound:.3g} deg"
        )
    print(f"\natan2 BAM{bits}: max error deg {worst}, stated bound {bound:.3g}")
    assert bound <= kernels.ATAN2_REQUIRED_DEG


def test_atan2_bam16_is_the_rounded_bam32(clib: ctypes.CDLL) -> None:
    y, x = _random_pairs(200_000, seed=5)
    b32 = c_atan2(clib, y, x, 32).astype(np.uint64)
    b16 = c_atan2(clib, y, x, 16)
    assert np.array_equal(((b32 + 0x8000) >> 16) & 0xFFFF, b16.astype(np.uint64))


def test_atan2_twin_equals_c_bit_for_bit(clib: ctypes.CDLL) -> None:
    ry, rx = _random_pairs(20_000, seed=99)
    s = np.arange(-64, 65, dtype=np.int32)
    sy, sx = (a.ravel() for a in np.meshgrid(s, s, indexing="ij"))
    ey, ex = _edge_arrays()
    y = np.concatenate([ey, sy, ry])
    x = np.concatenate([ex, sx, rx])
    got32 = c_atan2(clib, y, x, 32).tolist()
    got16 = c_atan2(clib, y, x, 16).tolist()
    pairs = list(zip(y.tolist(), x.tolist(), strict=True))
    twin32 = [kernels.atan2_bam32(yi, xi) for yi, xi in pairs]
    bad = [(p, c, t) for p, c, t in zip(pairs, got32, twin32, strict=True) if c != t]
    assert not bad, f"atan2_bam32 C != twin on {len(bad)} pairs, e.g. {bad[:5]}"
    for k in range(0, len(pairs), 17):  # the BAM16 twin: a subset suffices (it is one rounding)
        assert kernels.atan2_bam16(*pairs[k]) == got16[k]


def _octant_np(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The core of the twin, vectorised from its parts: atan(b / a) in BAM32, 0 < b < a."""
    a = a.astype(np.int64)
    b = b.astype(np.int64)
    for limit, shift in ((1 << 16, 16), (1 << 24, 8), (1 << 28, 4), (1 << 30, 2), (1 << 31, 1)):
        m = a < limit
        a = np.where(m, a << shift, a)
        b = np.where(m, b << shift, b)
    a16, b16 = a >> 16, b >> 16
    recip = kernels.recip_all()[1]
    r = recip[a16 - (1 << 15)]
    tq = np.minimum((b16 * r + (r >> 1) + (1 << 14)) >> 15, 0xFFFF)
    return kernels.table_all()[1][tq]


def test_atan2_c_equals_the_vectorised_twin_over_every_divisor(clib: ctypes.CDLL) -> None:
    """Every top-16-bit divisor A (every reciprocal line) with random B; 1M random pairs."""
    rng = np.random.default_rng(7)
    a16 = np.repeat(np.arange(1 << 15, 1 << 16, dtype=np.int64), 8)
    b16 = (rng.random(a16.size) * a16).astype(np.int64)
    x = (a16 << 15) + rng.integers(0, 1 << 15, a16.size)  # a in [2^30, 2^31): one shift
    y = np.minimum((b16 << 15) + rng.integers(0, 1 << 15, a16.size), x - 1)
    y = np.maximum(y, 1)
    ry, rx = _random_pairs(1_000_000, seed=123)
    ax, ay = np.abs(rx.astype(np.int64)), np.abs(ry.astype(np.int64))
    keep = (ay > 0) & (ay < ax)
    x = np.concatenate([x, ax[keep]])
    y = np.concatenate([y, ay[keep]])
    got = c_atan2(clib, y, x, 32).astype(np.int64)  # first octant: the core alone
    want = _octant_np(x, y)
    bad = np.flatnonzero(got != want)
    assert bad.size == 0, f"C != twin at (y, x) = ({y[bad[0]]}, {x[bad[0]]})"


def test_atan2_vectorised_parts_equal_the_scalar_twin() -> None:
    a16, r = kernels.recip_all()
    for k in range(0, a16.size, 41):
        assert kernels._recip(int(a16[k])) == int(r[k])
    tq, table = kernels.table_all()
    for k in [*range(0, tq.size, 37), 0, 1, 1023, 1024, 65534, 65535]:
        assert kernels._table_bam32(int(tq[k])) == int(table[k])


def test_atan2_reciprocal_is_accurate_and_in_range() -> None:
    a16, r = kernels.recip_all()
    assert int(r.min()) >= 1 << 15 and int(r.max()) <= 0xFFFF
    eps = kernels.recip_relative_error()
    # 64 minimax lines over [2^15, 2^16): the deviation of 1/x from a line over 2^9 steps
    # is (h / x)^2 / 8 ~ 2^-15 at most (halved by the minimax shift), plus rounding
    assert eps < 2.0**-14
    # and it is an independent check of the relative error: against exact rationals
    worst = max(abs(Fraction(int(r[k]) * (2 * int(a16[k]) + 1), 2**32) - 1)
                for k in range(0, a16.size, 97))
    assert float(worst) <= eps * (1 + 1e-12)


def test_atan2_table_error_and_the_stated_bound() -> None:
    tq, table = kernels.table_all()
    exact = np.arctan(tq / 65536.0) / (2 * math.pi) * 2**32
    err_lsb16 = float(np.abs(table - exact).max()) / 65536.0
    # chord of atan over 1/64: (1/64)^2 / 8 max|atan''| (0.65) = 0.21 BAM16 steps, plus the
    # floored slope (under 2^10 BAM32 at a segment's end: 1/64 BAM16 step)
    assert err_lsb16 < 0.21 + 1 / 64 + 1e-3
    assert int(table[0]) == 0 and int(table.max()) < 1 << 29  # in [0, 45) deg
    assert np.all(np.diff(table) >= 0)  # monotonic: no angle folds back
    assert kernels.ATAN_TABLE[-1] == 1 << 29  # 45 deg exactly
    assert max(kernels.ATAN_SLOPE) < 1 << 16  # a uint16_t factor
    b32 = kernels.ATAN2_BAM32_ERROR_BOUND_DEG
    parts = kernels.table_error_lsb32() * kernels.BAM32_LSB_DEG + math.degrees(
        kernels.ratio_error_rad(kernels.recip_relative_error()))
    assert parts <= b32 <= parts * 1.01
    assert kernels.ATAN2_BAM16_ERROR_BOUND_DEG == 0.5 * kernels.BAM16_LSB_DEG + b32
    assert kernels.ATAN2_BAM16_ERROR_BOUND_DEG <= kernels.ATAN2_REQUIRED_DEG


def test_isqrt32_seed_is_the_chord_table_and_close() -> None:
    u = kernels.ISQRT_SEED
    # sqrt(2^30) + 1, sqrt(2^32) (the last entry is not raised: the seed stays below 2^16)
    assert len(u) == 193 and u[0] == 1 and u[-1] == 1 << 15
    assert all(abs(u[j - 64] + 32768 - 1 - math.sqrt(j * 2**24)) <= 0.5 for j in range(64, 256))
    assert max(b - a for a, b in itertools.pairwise(u)) <= 255
    _top, s = kernels.isqrt_seed_all()
    assert int(s.max()) <= 0xFFFF  # the C's uint16_t holds every seed
    lo, hi = kernels.isqrt_seed_error()
    assert -2.0 < lo < 0.0 < hi < 2.0  # a few correction steps at most


def test_atan2_reciprocal_tables_are_the_rational_minimax_lines() -> None:
    t0, t1 = kernels._recip_tables()
    assert (t0, t1) == (kernels.ATAN_RECIP_T0, kernels.ATAN_RECIP_T1)
    assert len(t0) == len(t1) == 64 and max(t0) < 1 << 16 and max(t1) < 1 << 10
    # 2^32 / 65537 = 65535.0, less half the line's sag y'' h^2 / 8 (y'' = 2^35 / 65537^3,
    # h = 511): 65533.008
    assert t0[0] == 65533


# ---- isqrt, hypot ------------------------------------------------------------------------


def _nearest_sqrt(v: int) -> int:
    # floor(sqrt(v) + 1/2) = floor((floor(2 sqrt(v)) + 1) / 2), saturated to uint16
    return min((math.isqrt(4 * v) + 1) // 2, 65535)


def test_isqrt32_exhaustive_below_2_pow_20(clib: ctypes.CDLL) -> None:
    x = np.arange(0, (1 << 20) + 1, dtype=np.uint32)
    floor_c, round_c = c_isqrt(clib, x)
    want = np.floor(np.sqrt(x.astype(np.float64))).astype(np.uint16)  # exact below 2^52
    assert np.array_equal(floor_c, want)
    want_round = np.floor(np.sqrt(4.0 * x.astype(np.float64)))
    assert np.array_equal(round_c, ((want_round + 1) // 2).astype(np.uint16))


def test_isqrt32_random_and_edges(clib: ctypes.CDLL) -> None:
    rng = np.random.default_rng(11)
    k = np.concatenate([rng.integers(0, 65536, 20_000), np.arange(65000, 65536)])
    squares = (k * k).astype(np.int64)
    edges = np.concatenate([squares, squares - 1, squares + k, squares + k + 1, squares + 2 * k])
    edges = edges[(edges >= 0) & (edges <= 0xFFFFFFFF)]
    special = [0xFFFFFFFF, 0xFFFFFFFE, 0xFFFE0001, 0xFFFE0000, 0xFFFF0000, 0xFFFF0001,
               kernels.ISQRT32_ROUND_SATURATION_INPUT - 1, kernels.ISQRT32_ROUND_SATURATION_INPUT,
               1 << 30, (1 << 30) - 1, 1 << 31, 1, 2, 3, 4]  # fmt: skip
    x = np.concatenate(
        [rng.integers(0, 1 << 32, 200_000, dtype=np.int64), edges, np.array(special)]
    ).astype(np.uint32)
    floor_c, round_c = c_isqrt(clib, x)
    xs = x.tolist()
    assert floor_c.tolist() == [math.isqrt(v) for v in xs]
    assert round_c.tolist() == [_nearest_sqrt(v) for v in xs]
    # the twins
    assert [kernels.isqrt32(v) for v in xs] == floor_c.tolist()
    assert [kernels.isqrt32_round(v) for v in xs] == round_c.tolist()
    assert kernels.isqrt32_round(0xFFFFFFFF) == 65535  # saturated: the nearest is 65536
    assert kernels.isqrt32_round(kernels.ISQRT32_ROUND_SATURATION_INPUT - 1) == 65535
    assert kernels.isqrt32(0xFFFFFFFF) == 65535


def test_hypot16_exact_over_a_grid(clib: ctypes.CDLL) -> None:
    g = np.concatenate([np.arange(-32768, 32768, 61), [-32768, -1, 0, 1, 32767]]).astype(np.int16)
    a, b = (v.ravel() for v in np.meshgrid(g, g, indexing="ij"))
    a = np.ascontiguousarray(a)
    b = np.ascontiguousarray(b)
    out = np.zeros(len(a), dtype=np.uint16)
    clib.v_hypot16.restype = None
    clib.v_hypot16(ctypes.c_size_t(len(a)), _ptr(a), _ptr(b), _ptr(out))
    s = a.astype(np.float64) ** 2 + b.astype(np.float64) ** 2
    want = (np.floor(np.sqrt(4.0 * s)) + 1) // 2  # exact: 4 s < 2^34
    assert np.array_equal(out, want.astype(np.uint16))
    assert int(out.max()) == 46341
    for k in range(0, len(a), 997):
        assert kernels.hypot16(int(a[k]), int(b[k])) == int(out[k])


# ---- rendering, avr-gcc ---------------------------------------------------------------


def test_render_is_deterministic_and_fixmath_is_static_text() -> None:
    first = kernels.render_runtime("9.9.9")
    assert first == kernels.render_runtime("9.9.9")
    assert set(first) == {"inc_fixmath.h", "inc_kernels.h", "inc_kernels.c"}
    for text in first.values():
        assert "{{" not in text and "{%" not in text
    for name in ("inc_kernels.h", "inc_kernels.c"):
        assert "9.9.9" in first[name]
    # the static runtime is copied byte for byte, and hashed in the manifest
    static = (inclino.REPO_ROOT / "codegen/runtime/inc_fixmath.h").read_bytes()
    assert first["inc_fixmath.h"].encode() == static
    assert kernels.runtime_hashes()["inc_fixmath.h"] == hashlib.sha256(static).hexdigest()
    assert f"#define INC_ATAN2_ITERATIONS {kernels.ATAN2_ITERATIONS}u" in first["inc_kernels.h"]
    for v in (*kernels.ATAN_RECIP_T0, *kernels.ATAN_RECIP_T1):
        assert f"{v}u" in first["inc_kernels.c"]
    body = first["inc_kernels.c"].replace(" ", "").replace("\n", "")  # one entry a line
    assert ",".join(f"{v}u" for v in kernels.ATAN_TABLE) in body
    assert ",".join(f"{v}u" for v in kernels.ATAN_SLOPE) in body
    assert ",".join(f"{v}u" for v in kernels.ISQRT_SEED) in body


def test_render_fails_loudly_on_a_missing_variable() -> None:
    env = kernels._environment()
    with pytest.raises(jinja2.UndefinedError):
        env.get_template("c/inc_kernels.c.j2").render(generator_version="x")


@pytest.mark.skipif(not cbuild.have_avr_gcc(), reason="avr-gcc not installed")
def test_runtime_compiles_with_avr_gcc_16_bit_int(runtime_dir: Path, tmp_path: Path) -> None:
    tu = tmp_path / "fixmath_tu.c"
    tu.write_text('#include "inc_fixmath.h"\n#include "inc_kernels.h"\n')
    out = cbuild.avr_compile(
        [runtime_dir / "inc_kernels.c", tu],
        [runtime_dir],
        tmp_path / "avr",
        extra_flags=("-fkeep-inline-functions",),
    )
    assert (out / "inc_kernels.o").is_file() and (out / "fixmath_tu.o").is_file()


def test_build_errors_carry_the_compiler_output(tmp_path: Path) -> None:
    if not cbuild.have_compiler():
        pytest.skip("no host C compiler")
    bad = tmp_path / "bad.c"
    bad.write_text("int f(void) { int16_t x = 70000; return x; }\n")
    with pytest.raises(cbuild.CBuildError, match=r"bad\.c"):
        cbuild.build_shared([bad], [], tmp_path, "bad")


UB_DRIVER = r"""
#include <stdint.h>
#include <stdio.h>
#include "inc_fixmath.h"
#include "inc_kernels.h"

static uint32_t state = 2463534242u;

static uint32_t next_u32(void) /* xorshift32 */
{
    state ^= state << 13;
    state ^= state >> 17;
    state ^= state << 5;
    return state;
}

/* an int32 with a random bit length, so small values are as common as large */
static int32_t next_i32(void)
{
    const uint32_t u = next_u32() >> (next_u32() % 32u);
    return ((next_u32() & 1u) != 0u) ? inc_wrap_s32(0u - u) : inc_wrap_s32(u);
}

static const int32_t edges[] = {INT32_MIN, INT32_MIN + 1, -65536, -32768, -1, 0, 1,
                                32767, 65536, INT32_MAX - 1, INT32_MAX};

/* a signed result folded into the checksum (conversion to unsigned is defined) */
static uint32_t mix(int32_t v)
{
    return (uint32_t)v;
}

int main(void)
{
    uint32_t sink = 0u;
    uint32_t i;
    unsigned a;
    unsigned b;
    for (a = 0u; a < sizeof edges / sizeof edges[0]; a++) {
        for (b = 0u; b < sizeof edges / sizeof edges[0]; b++) {
            sink += inc_atan2_bam32(edges[a], edges[b]);
            sink += (uint32_t)inc_atan2_bam16(edges[b], edges[a]);
        }
    }
    for (i = 0u; i < 300000u; i++) {
        const int32_t y = next_i32();
        const int32_t x = next_i32();
        const uint8_t n = (uint8_t)next_u32();
        const uint32_t u = next_u32();
        const int16_t x16 = (int16_t)inc_asr32(x, 16u);
        sink += inc_atan2_bam32(y, x) + (uint32_t)inc_atan2_bam16(x, y);
        sink += (uint32_t)inc_isqrt32(u) + (uint32_t)inc_isqrt32_round(u);
        sink += (uint32_t)inc_isqrt32_round(0xFFFFFFFFu - (u >> 12));
        sink += (uint32_t)inc_hypot16((int16_t)inc_asr32(y, 16u), x16);
        sink += mix(inc_mul32x16_rshift_round(y, x16, n));
        sink += mix(inc_mul32x16_rshift_round(y, x16, (uint8_t)(n % 48u)));
        sink += mix(inc_mul32x32_rshift_round(y, x, n));
        sink += mix(inc_mul32x32_rshift_round(y, x, (uint8_t)(n % 63u)));
        sink += mix(inc_div_round32(y, x));
        sink += mix(inc_shift_round32(y, (int8_t)inc_wrap_s32(u >> 24 | 0xFFFFFF00u)));
        sink += mix(inc_shift_round32(y, (int8_t)(n & 0x7Fu)));
        sink += mix(inc_lsl32(y, (uint8_t)(n % 40u)));
        sink += mix(inc_rshift_round32(y, n)) + mix(inc_asr32(y, n));
        sink += mix(inc_sat32_add(y, x)) + mix(inc_sat32_sub(y, x));
        sink += mix(inc_sat16(y)) + mix(inc_sat32_from64((int64_t)y * x));
        sink += mix(inc_bam32_diff(u, (uint32_t)x)) + inc_bam32_add(u, y);
        sink += (uint32_t)inc_bam16_add((uint16_t)u, y);
        sink += mix(inc_bam16_diff((uint16_t)u, (uint16_t)x));
        sink += mix(inc_bam16_to_signed((uint16_t)u)) + mix(inc_bam32_to_signed(u));
        sink += (uint32_t)inc_bam32_to_bam16(u) + inc_bam16_to_bam32((uint16_t)u);
    }
    printf("%lu\n", (unsigned long)sink);
    return 0;
}
"""


def test_runtime_has_no_undefined_behaviour_under_ubsan(runtime_dir: Path, tmp_path: Path) -> None:
    """Random and edge inputs through every helper and kernel, ASan + UBSan aborting on a report."""
    if not cbuild.have_compiler():
        pytest.skip("no host C compiler")
    driver = tmp_path / "ub_driver.c"
    driver.write_text(UB_DRIVER)
    exe = cbuild.build_executable(
        [runtime_dir / "inc_kernels.c", driver],
        [runtime_dir],
        tmp_path,
        "ub_driver",
        extra_flags=("-fsanitize=address,undefined", "-fno-sanitize-recover=all"),
    )
    proc = subprocess.run(
        [str(exe)], capture_output=True, text=True, env={"ASAN_OPTIONS": "detect_leaks=0"}
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
