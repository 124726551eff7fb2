"""The float reference (level L0): the device's processing chain on a plant run.

What the firmware does, in the same order, with the CasADi blocks themselves
(evaluated by :func:`inclino.models.evaluate.evaluate_block`):

1. calibration, as on the device, from the run's own labelled segments:
   ``still`` (board flat, at rest): accel and gyro offsets by the streaming
   accumulator (1.4)(1.8); ``cal_turn`` (a 360 deg turn): running min/max of each
   magnetometer, hard iron (1.11) and the 2-D per-axis soft iron (1.19)..(1.22)
   (x and y: the axes in use for a flat compass; z keeps scale 1);
2. per sample: offsets applied (1.5)(1.9); roll, pitch, tilt (2.5)..(2.7);
   magnetometer azimuth (2.12) of each part in the configured convention and the
   tilt-compensated heading; gyro azimuth by rectangle (2.9) and trapezoid (2.10);
   the complementary filter on the gyro z rate and the MMC azimuth (4.8).

A run without a ``still`` segment uses zero IMU offsets, one
without ``cal_turn`` uses the zero-field count and unit scales; the result says so.
The gyro azimuths and the filter start from the first MMC azimuth, so that all
azimuths share the magnetometer's north (the device's gyro azimuth has no north of
its own; starting it there makes its error against the truth readable).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from . import attitude, azimuth, calibration, complementary, fits, integrators, units
from .azimuth import compass_to_convention
from .design import Design
from .evaluate import evaluate_block
from .plant.scenario import PlantRun

FloatArray = NDArray[np.float64]

STILL_LABEL = "still"
CAL_TURN_LABEL = "cal_turn"
CALIBRATION_LABELS = (STILL_LABEL, CAL_TURN_LABEL)


@dataclass(frozen=True)
class MagCal:
    """Hard- and soft-iron parameters of one magnetometer, in its raw counts."""

    offset_cnt: FloatArray  # (3,) (1.11)
    scale: FloatArray  # (3,) (1.19)..(1.22); z = 1 for the 2-D method
    samples: int

    def parameters(self) -> dict[str, float]:
        p = {f"offset_{a}_cnt": float(v) for a, v in zip("xyz", self.offset_cnt, strict=True)}
        p |= {f"scale_{a}": float(v) for a, v in zip("xyz", self.scale, strict=True)}
        return p


@dataclass(frozen=True)
class Calibration:
    accel_offset_cnt: FloatArray  # (3,)
    gyro_offset_cnt: FloatArray  # (3,)
    mmc: MagCal
    bm: MagCal
    imu_samples: int
    notes: tuple[str, ...] = ()


@dataclass(frozen=True)
class FloatRun:
    """Outputs of the float model on one plant run; arrays have N rows."""

    plant: PlantRun
    calibration: Calibration
    signals: dict[str, FloatArray] = field(default_factory=dict)

    def test_mask(self) -> NDArray[np.bool_]:
        """Samples outside the calibration segments (still, cal_turn, the six faces)."""
        phase = self.plant.trace.phase
        faces = np.char.startswith(phase.astype(str), "face_") | (phase == "level")
        return ~(np.isin(phase, CALIBRATION_LABELS) | faces)


def _imu_offsets(
    design: Design, accel: NDArray[np.int64], gyro: NDArray[np.int64]
) -> tuple[FloatArray, FloatArray]:
    acc_blk = calibration.imu_offset_accumulate()
    state0 = calibration.accumulate_initial_state()

    def sums(raw: NDArray[np.int64]) -> dict[str, float]:
        res = evaluate_block(
            acc_blk,
            {"x_cnt": raw[:, 0], "y_cnt": raw[:, 1], "z_cnt": raw[:, 2]},
            {},
            state0,
        )
        return {k: float(v[-1]) for k, v in res.items()}

    a = calibration.accel_offset_finalize(design)(**sums(accel))
    g = calibration.gyro_offset_finalize()(**sums(gyro))
    return (
        np.array([a["ax_offset_cnt"], a["ay_offset_cnt"], a["az_offset_cnt"]]),
        np.array([g["gx_offset_cnt"], g["gy_offset_cnt"], g["gz_offset_cnt"]]),
    )


def _mag_cal(raw: NDArray[np.int64], lo_cnt: float, hi_cnt: float) -> MagCal:
    """(1.11), (1.19)..(1.22) by the running min/max over a turn; counts in lo..hi."""
    res = evaluate_block(
        calibration.mag_minmax_accumulate(),
        {"mx_cnt": raw[:, 0], "my_cnt": raw[:, 1], "mz_cnt": raw[:, 2]},
        {},
        calibration.minmax_initial_state(lo_cnt, hi_cnt),
    )
    last = {k: float(v[-1]) for k, v in res.items()}
    off = calibration.mag_hard_iron_finalize()(**last)
    xy = {k: v for k, v in last.items() if not k.endswith("z_cnt")}
    sc = calibration.mag_soft_iron_finalize("xy")(**xy)
    return MagCal(
        offset_cnt=np.array([off["offset_x_cnt"], off["offset_y_cnt"], off["offset_z_cnt"]]),
        scale=np.array([sc["scale_x"], sc["scale_y"], 1.0]),
        samples=int(raw.shape[0]),
    )


def calibrate(design: Design, run: PlantRun) -> Calibration:
    """Calibration from the run's ``still`` and ``cal_turn`` segments (module docstring)."""
    notes: list[str] = []
    phase = run.trace.phase
    still = np.flatnonzero(phase == STILL_LABEL)[: design.sampling.calibration_samples]
    if still.size:
        acc_off, gyr_off = _imu_offsets(design, run.accel_raw[still], run.gyro_raw[still])
    else:
        notes.append("no 'still' segment: IMU offsets are zero")
        acc_off, gyr_off = np.zeros(3), np.zeros(3)
    turn = np.flatnonzero(phase == CAL_TURN_LABEL)
    if turn.size:
        mmc = _mag_cal(run.mmc_raw[turn], 0.0, float(design.mmc5633.max_count))
        bm_max = float(design.bm1422.max_count)
        bm = _mag_cal(run.bm_raw[turn], -bm_max, bm_max)
    else:
        notes.append("no 'cal_turn' segment: magnetometers use zero field and unit scale")
        zero = float(design.mmc5633.zero_field_count)
        mmc = MagCal(np.full(3, zero), np.ones(3), 0)
        bm = MagCal(np.zeros(3), np.ones(3), 0)
    return Calibration(acc_off, gyr_off, mmc, bm, int(still.size), tuple(notes))


def _xyz(prefix: str, arr: NDArray[np.int64] | FloatArray, suffix: str) -> dict[str, FloatArray]:
    return {f"{prefix}{a}{suffix}": np.asarray(arr[:, i], dtype=float) for i, a in enumerate("xyz")}


def run_float_model(design: Design, run: PlantRun) -> FloatRun:
    """Calibrate on the run, then run every per-sample block over it (L0)."""
    cal = calibrate(design, run)
    conv = design.output.azimuth_convention
    s: dict[str, FloatArray] = {}

    six = (fits.fit_parameters(design, run, "six_position.accel")
           if design.calibration.accelerometer == "six_position" else None)
    if six is not None:
        acc = evaluate_block(
            calibration.accel_calibrate_apply(), _xyz("a", run.accel_raw, "_cnt"), six
        )
    else:
        acc = evaluate_block(
            calibration.accel_offset_apply(),
            _xyz("a", run.accel_raw, "_cnt"),
            {f"a{a}_offset_cnt": float(v)
             for a, v in zip("xyz", cal.accel_offset_cnt, strict=True)},
        )
    gyr = evaluate_block(
        calibration.gyro_offset_apply(),
        _xyz("g", run.gyro_raw, "_cnt"),
        {f"g{a}_offset_cnt": float(v) for a, v in zip("xyz", cal.gyro_offset_cnt, strict=True)},
    )
    acc_cal = np.column_stack([acc[f"a{a}_cal_cnt"] for a in "xyz"])
    gyr_cal = np.column_stack([gyr[f"g{a}_cal_cnt"] for a in "xyz"])
    s |= _xyz("accel_cal_", acc_cal, "_cnt") | _xyz("gyro_cal_", gyr_cal, "_cnt")
    dps = evaluate_block(units.gyro_to_dps(design), _xyz("g", gyr_cal, "_cnt"))
    s |= {f"gyro_{a}_dps": dps[f"g{a}_dps"] for a in "xyz"}

    att = evaluate_block(attitude.roll_pitch_tilt_block(design), _xyz("a", acc_cal, "_cnt"))
    s |= {"roll_deg": att["roll_deg"], "pitch_deg": att["pitch_deg"], "tilt_deg": att["tilt_deg"]}

    az_blk = azimuth.mag_azimuth_block(design)
    for part, raw, mc in (("mmc", run.mmc_raw, cal.mmc), ("bm", run.bm_raw, cal.bm)):
        ell = (fits.fit_parameters(design, run, f"ellipse.{part}")
               if design.calibration.magnetometer == "ellipse" else None)
        if ell is not None:
            m = evaluate_block(calibration.mag_calibrate_matrix_apply(),
                               _xyz("m", raw, "_cnt"), ell)
        else:
            m = evaluate_block(calibration.mag_calibrate_apply(), _xyz("m", raw, "_cnt"),
                               mc.parameters())
        mcal = np.column_stack([m[f"m{a}_cal_cnt"] for a in "xyz"])
        s |= _xyz(f"{part}_cal_", mcal, "_cnt")
        az = evaluate_block(az_blk, {"mx_cnt": mcal[:, 0], "my_cnt": mcal[:, 1]})
        s[f"azimuth_{part}_deg"] = az["azimuth_deg"]
    mmc_cal = np.column_stack([s[f"mmc_cal_{a}_cnt"] for a in "xyz"])
    tc = evaluate_block(
        azimuth.tilt_compensated_heading_block(design),
        _xyz("a", acc_cal, "_cnt") | _xyz("m", mmc_cal, "_cnt"),
    )
    s["azimuth_tilt_comp_deg"] = tc["azimuth_deg"]

    start = float(s["azimuth_mmc_deg"][0])
    gz = s["gyro_z_dps"]
    rect = evaluate_block(
        integrators.gyro_rectangle_block(design), {"gz_dps": gz}, {}, {"azimuth_deg": start}
    )
    trap = evaluate_block(
        integrators.gyro_trapezoid_block(design),
        {"gz_dps": gz},
        {},
        {"azimuth_deg": start, "gz_hold_dps": float(gz[0])},
    )
    s["azimuth_gyro_rect_deg"] = rect["azimuth_deg"]
    s["azimuth_gyro_trap_deg"] = trap["azimuth_deg"]

    cf_blk = complementary.complementary_filter_block(design)
    state0 = {"azimuth_deg": start}
    if "mag_hold_deg" in cf_blk.states:
        state0["mag_hold_deg"] = start
    if "gz_hold_dps" in cf_blk.states:
        state0["gz_hold_dps"] = float(gz[0])
    cf = evaluate_block(cf_blk, {"gz_dps": gz, "mag_azimuth_deg": s["azimuth_mmc_deg"]}, {}, state0)
    s["azimuth_filter_deg"] = cf["azimuth_deg"]

    s["truth_azimuth_deg"] = compass_to_convention(run.trace.azimuth_deg, conv)
    s["truth_tilt_deg"] = run.trace.tilt_deg
    return FloatRun(run, cal, s)
