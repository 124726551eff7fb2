"""Calibrations computed on the host from a run's calibration segments.

Two methods beyond the device's own (1.4) and (1.11)/(1.19)..(1.22), selected in
design.toml ``[calibration]``; their results are parameters of generated apply
blocks (``accel_calibrate_apply``, ``mag_calibrate_matrix_apply``), stored like the
device's own calibration:

* ``six_position`` (accelerometer): the board rests on each of its six faces
  (segments labelled ``face_x+``, ``face_x-``, ... ``face_z-``); for each axis the
  mean readings up and down give offset = (up + down) / 2 and the per-axis scale
  lsb_per_g / ((up - down) / 2), so that both faces read exactly +-1 g. Unlike the
  one-position offsets (1.4) this removes each axis' scale error.
* ``ellipse`` (magnetometers): a least-squares ellipse fit (models/ellipsoid.py) to
  the x, y samples of the ``cal_turn`` segment: centre and the symmetric 2x2
  soft-iron matrix, which the per-axis method (1.19)..(1.22) cannot represent when
  the soft iron couples the axes; z passes with its mean as offset.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .blocks import ModelError
from .design import Design
from .ellipsoid import fit_ellipse
from .plant.scenario import PlantRun

FACES = ("x+", "x-", "y+", "y-", "z+", "z-")
#: the first part of a face's samples is the placement; the rest is at rest
SETTLE_FRACTION = 0.5


def face_samples(phase: NDArray[np.str_], face: str) -> NDArray[np.int64]:
    idx = np.flatnonzero(phase == f"face_{face}")
    return idx[int(len(idx) * SETTLE_FRACTION):]


def has_faces(phase: NDArray[np.str_]) -> bool:
    return all(face_samples(phase, f).size for f in FACES)


def six_position(design: Design, accel_raw: NDArray[np.int64],
                 phase: NDArray[np.str_]) -> dict[str, float]:
    """``accel_calibrate_apply`` parameters: offset_{x,y,z}_cnt and scale_{x,y,z}."""
    if not has_faces(phase):
        raise ModelError("six-position calibration: the run has no face_x+ .. face_z- segments")
    out: dict[str, float] = {}
    for i, a in enumerate("xyz"):
        up = float(np.mean(accel_raw[face_samples(phase, f"{a}+"), i]))
        down = float(np.mean(accel_raw[face_samples(phase, f"{a}-"), i]))
        half_span = (up - down) / 2.0
        if half_span <= 0:
            raise ModelError(f"six-position calibration: axis {a} reads lower up than down")
        out[f"offset_{a}_cnt"] = (up + down) / 2.0
        out[f"scale_{a}"] = design.accel.lsb_per_g / half_span
    return out


def ellipse(mag_raw: NDArray[np.int64], phase: NDArray[np.str_]) -> dict[str, float]:
    """``mag_calibrate_matrix_apply`` parameters from the calibration turn."""
    idx = np.flatnonzero(phase == "cal_turn")
    if idx.size < 5:
        raise ModelError("ellipse calibration: the run has no cal_turn segment")
    pts = mag_raw[idx].astype(float)
    fit = fit_ellipse(pts[:, :2])
    return fit.calibration.parameters(z_offset_cnt=float(np.mean(pts[:, 2])))


def one_position(design: Design, accel_raw: NDArray[np.int64],
                 phase: NDArray[np.str_]) -> dict[str, float] | None:
    """(1.4) in ``accel_calibrate_apply``'s terms: offsets at rest, unit scales."""
    idx = np.flatnonzero(phase == "still")[: design.sampling.calibration_samples]
    if idx.size == 0:
        return None
    g = "xyz".index(design.accel.gravity_axis)
    out: dict[str, float] = {}
    for i, a in enumerate("xyz"):
        mean = float(np.mean(accel_raw[idx, i]))
        out[f"offset_{a}_cnt"] = mean - (design.accel.lsb_per_g if i == g else 0.0)
        out[f"scale_{a}"] = 1.0
    return out


def fit_parameters(design: Design, plant: PlantRun, fit: str) -> dict[str, float] | None:
    """The parameters a fit names ("six_position.accel", "ellipse.mmc", "ellipse.bm"),
    or None when the run lacks the segments it needs. A run without the six faces
    gets the one-position offsets (1.4) with unit scales, as the device would."""
    phase = plant.trace.phase
    method, part = fit.split(".", 1)
    if method == "six_position" and part == "accel":
        if has_faces(phase):
            return six_position(design, plant.accel_raw, phase)
        return one_position(design, plant.accel_raw, phase)
    if method == "ellipse" and part in ("mmc", "bm"):
        raw = plant.mmc_raw if part == "mmc" else plant.bm_raw
        if not np.any(phase == "cal_turn"):
            return None
        return ellipse(raw, phase)
    raise ModelError(f"unknown calibration fit {fit!r}")
