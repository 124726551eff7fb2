"""The device's calibration checks (firmware/app/app_calcheck.h) in Python, on the
raw counts a batch read: should the firmware refuse to store it?

- ``k``: the spread (max - min) of any raw accelerometer or gyro axis over the
  batch above its stillness limit (codegen/checks.py, generated/inc_checks.h);
- ``a``, ``b`` (MMC5633), ``f``, ``g`` (BM1422): the horizontal field's angle span
  about the batch's own min/max centre, over every 10th sample and the last,
  unwrapped, under one turn less 1/50 of a turn.

Written from the header's description with numpy's float atan2 (the firmware uses
its fixed-point atan2, within 0.007 deg), so comparing the two checks the firmware;
a span within 0.01 deg of the limit is too close to call and not held against it.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from inclino.codegen.checks import still_thresholds
from inclino.models.design import Design
from numpy.typing import NDArray

DECIMATION = 10
POINTS = 50
TURN_MIN_DEG = 360.0 * (1.0 - 1.0 / POINTS)
MAG = {"a": "mmc", "b": "mmc", "f": "bm", "g": "bm"}


def turn_span_deg(x: NDArray[np.int64], y: NDArray[np.int64]) -> float:
    n = len(x)
    if n < 2:
        return 0.0
    idx = list(range(0, min(n, DECIMATION * POINTS), DECIMATION))
    if idx[-1] != n - 1:
        idx.append(n - 1)
    cx, cy = (x.max() + x.min()) / 2.0, (y.max() + y.min()) / 2.0
    a = np.arctan2(y[idx] - cy, x[idx] - cx)
    d = (np.diff(a) + np.pi) % (2 * np.pi) - np.pi
    acc = np.concatenate([[0.0], np.cumsum(d)])
    return float(np.degrees(acc.max() - acc.min()))


def expected_refusal(design: Design, letter: str,
                     raw: Mapping[str, NDArray[np.int64]]) -> tuple[bool | None, str]:
    """(True: refuse, False: store, None: too close to call or no check; why)."""
    if letter == "k":
        t = still_thresholds(design)
        worst = []
        for part, lim in (("gyro", t.gyro_spread_max_cnt), ("accel", t.accel_spread_max_cnt)):
            for ax in "xyz":
                v = raw[f"{part}_{ax}"]
                worst.append((int(v.max() - v.min()) > lim, f"{part}_{ax} spread "
                              f"{int(v.max() - v.min())} counts, limit {lim}"))
        moved = [w for w in worst if w[0]]
        return (bool(moved), moved[0][1] if moved else "still")
    if letter in MAG:
        p = MAG[letter]
        span = turn_span_deg(raw[f"{p}_x"], raw[f"{p}_y"])
        why = f"coverage {span:.2f} deg, limit {TURN_MIN_DEG:.2f} deg"
        if abs(span - TURN_MIN_DEG) < 0.01:
            return None, why
        return span < TURN_MIN_DEG, why
    return False, "no check"
