"""Fixed-point formats: a container (C integer type) and a real scale per value.

A value's real meaning is ``raw * scale`` with ``scale = base * 2**exp`` and
``base`` in [1, 2). For ordinary binary-point formats base is 1 and ``-exp`` is the
number of fraction bits (Q notation). Multiplying by a constant only changes the
base (the raw integer is unchanged), so the scale of a product of a sensor count
and a calibration constant, or of an angle in binary-angle units, is carried
exactly; two formats with the same base differ by a power of two and are aligned
by shifts; different bases are aligned by one rounded constant multiplication.

A binary angle (BAM16: 65536 = 360 deg) is the format with scale 360 / 2**16 deg
held modulo 2**16 in a ``uint16_t``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import CodegenError

#: container bits and signedness -> C type
CTYPES = {
    (16, True): "int16_t",
    (16, False): "uint16_t",
    (32, True): "int32_t",
    (32, False): "uint32_t",
}
CTYPE_BITS = {v: k for k, v in CTYPES.items()}

BASE_TOL = 1e-12


def container_range(bits: int, signed: bool) -> tuple[int, int]:
    if signed:
        return -(1 << (bits - 1)), (1 << (bits - 1)) - 1
    return 0, (1 << bits) - 1


def normalise_scale(scale: float) -> tuple[float, int]:
    """scale -> (base in [1, 2), exp) with scale = base * 2**exp."""
    if not (scale > 0.0 and math.isfinite(scale)):
        raise CodegenError(f"invalid scale {scale!r}")
    m, e = math.frexp(scale)  # scale = m * 2**e, m in [0.5, 1)
    base, exp = m * 2.0, e - 1
    if abs(base - round(base)) < BASE_TOL and round(base) in (1, 2):
        base = float(round(base))
        if base == 2.0:
            base, exp = 1.0, exp + 1
    return base, exp


@dataclass(frozen=True)
class Fmt:
    """Container and scale of a fixed-point value."""

    bits: int
    signed: bool
    base: float
    exp: int

    @staticmethod
    def of(bits: int, signed: bool, scale: float) -> Fmt:
        base, exp = normalise_scale(scale)
        return Fmt(bits, signed, base, exp)

    @property
    def scale(self) -> float:
        return math.ldexp(self.base, self.exp)

    @property
    def ctype(self) -> str:
        return CTYPES[(self.bits, self.signed)]

    @property
    def raw_min(self) -> int:
        return container_range(self.bits, self.signed)[0]

    @property
    def raw_max(self) -> int:
        return container_range(self.bits, self.signed)[1]

    def with_exp(self, exp: int, bits: int | None = None, signed: bool | None = None) -> Fmt:
        return Fmt(
            self.bits if bits is None else bits,
            self.signed if signed is None else signed,
            self.base,
            exp,
        )

    def same_base(self, other: Fmt) -> bool:
        return abs(self.base - other.base) <= BASE_TOL * self.base

    def describe(self) -> str:
        """Human-readable format, e.g. ``int16_t Q12.3`` or ``uint16_t BAM16``."""
        if self.base == 1.0:
            frac = -self.exp
            ints = self.bits - (1 if self.signed else 0) - frac
            return f"{self.ctype} {'s' if self.signed else 'u'}Q{ints}.{frac}"
        return f"{self.ctype} x {self.scale:.9g}"

    def to_json(self) -> dict[str, object]:
        return {
            "ctype": self.ctype,
            "scale": self.scale,
            "base": self.base,
            "exp": self.exp,
            "text": self.describe(),
        }


def best_exp(lo: float, hi: float, base: float, bits: int, signed: bool) -> int:
    """Smallest exp (finest scale) such that [lo, hi] / (base * 2**exp) fits the container."""
    cmin, cmax = container_range(bits, signed)
    mag = max(abs(lo), abs(hi))
    if mag == 0.0:
        return -(bits - 2)
    if not signed and lo < 0:
        raise CodegenError("a negative range in an unsigned container")
    e = math.floor(math.log2(mag / base)) - (bits - 1 if signed else bits) + 1
    # walk to the exact boundary (log2 rounding)
    while True:
        s = math.ldexp(base, e)
        if math.floor(lo / s) >= cmin and math.ceil(hi / s) <= cmax:
            break
        e += 1
    while True:
        s = math.ldexp(base, e - 1)
        if math.floor(lo / s) >= cmin and math.ceil(hi / s) <= cmax:
            e -= 1
        else:
            break
    return e


def fits(raw_lo: int, raw_hi: int, bits: int, signed: bool) -> bool:
    cmin, cmax = container_range(bits, signed)
    return cmin <= raw_lo and raw_hi <= cmax


def smallest_container(raw_lo: int, raw_hi: int, prefer_bits: int = 16) -> tuple[int, bool]:
    """The narrowest container (>= prefer_bits) holding [raw_lo, raw_hi]."""
    for bits in (16, 32):
        if bits < prefer_bits:
            continue
        for signed in (True, False) if raw_lo >= 0 else (True,):
            if fits(raw_lo, raw_hi, bits, signed):
                return bits, signed
    raise CodegenError(f"raw range [{raw_lo}, {raw_hi}] does not fit 32 bits")
