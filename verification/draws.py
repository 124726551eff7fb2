"""Random full-range values of a signal, for the back-to-back tests and vectors.

"Full range" is a signal's declared range (its design range, or what feeds it),
within its C type; a binary angle takes every value of its container. Extremes are
forced at a fixed rate: the range ends, 0 where it lies inside, and for angles the
wrap points.
"""

from __future__ import annotations

import math
import random

from inclino.codegen.ir import Signal

#: the values around a binary angle's wraps, by container bits
ANGLE_EXTREMES = {
    16: (0, 1, 32767, 32768, 65535),
    32: (0, 1, (1 << 31) - 1, 1 << 31, (1 << 32) - 1),
}
#: how often :func:`draw` returns an extreme
P_EXTREME = 0.25


def raw_range(s: Signal) -> tuple[int, int]:
    """The raw values a signal may take: its declared range, within its container."""
    if s.modular:
        return s.fmt.raw_min, s.fmt.raw_max
    lo = max(s.fmt.raw_min, math.ceil(s.lo / s.fmt.scale - 1e-9))
    hi = min(s.fmt.raw_max, math.floor(s.hi / s.fmt.scale + 1e-9))
    if lo > hi:
        raise ValueError(f"{s.role} {s.name}: empty raw range [{lo}, {hi}]")
    return lo, hi


def extremes(s: Signal) -> tuple[int, ...]:
    """lo, hi and 0 when inside; for binary angles the wrap points."""
    if s.modular:
        return ANGLE_EXTREMES[s.fmt.bits]
    lo, hi = raw_range(s)
    return tuple(sorted({lo, hi, *([0] if lo < 0 < hi else [])}))


def draw(rng: random.Random, s: Signal) -> int:
    """One value: an extreme with probability P_EXTREME, else uniform over the range."""
    if rng.random() < P_EXTREME:
        return rng.choice(extremes(s))
    lo, hi = raw_range(s)
    return rng.randint(lo, hi)
