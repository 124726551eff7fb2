"""Peer comparison: the same raw streams through published attitude filters.

Peers (float, host side):

* ``fusion``: xio Fusion's AHRS (pip ``imufusion``), library defaults (gain 0.5)
  with the 10 deg acceleration / magnetic rejection its documentation recommends,
  a 5 s rejection timeout and the gyro range of the design;
* ``ahrs_complementary``: ``ahrs.filters.Complementary``, a per-sample blend of
  gyro-integrated roll/pitch/yaw with the accelerometer/magnetometer angles; its
  gain is set to our crossover (``gain = tau / (tau + dt)``) so that it is the same
  first-order split as ours in 3-D (its default 0.9 is a 1.8 Hz crossover at
  100 Hz, nearly the magnetometer alone);
* ``ahrs_mahony``: ``ahrs.filters.Mahony``, the non-linear complementary filter
  with proportional and integral gains (the integral part estimates the gyro bias;
  docs/device.md 4.8 names it without implementing it), library gains k_P = 1, k_I = 0.3.

Inputs: the raw counts calibrated with the float model's own calibration
(``FloatRun.calibration``: IMU offsets (1.4)(1.8), MMC hard iron (1.11) and
per-axis soft iron (1.19)..(1.22)), converted to each library's units. The
magnetometer is the MMC (the filter's). On the flat tests the peers use the
magnetometer; on the tilt tests (turntable on edge) they run without it, as our
tilt uses the accelerometer alone and the flat-turn calibration of the vertical
axis does not hold on edge (it centres mz on the vertical field, so a tipped
board's field is wrong).

Frames. Ours: body x/y/z of the PCB, z up when flat; world ENU; the heading is
the compass heading of the body y axis, the tilt the angle of body z from up
(models/plant/motion.py). Each peer's output is turned into the rotation matrix
``R`` (body -> world ENU, ``v_w = R v_b``), then heading = atan2(R[0, 1], R[1, 1])
(east and north parts of body y) and tilt = acos(R[2, 2]):

* Fusion with ``convention = ENU`` returns the sensor-to-Earth quaternion
  (w, x, y, z) in ENU: ``R = quaternion_to_matrix(q)`` directly;
* ahrs Mahony's Earth frame is x east, y north, z up (its references are
  gravity (0, 0, 1) and a field (0, |h_xy|, h_z)) and its quaternion (w, x, y, z)
  maps body to Earth: ``R = Quaternion(q).to_DCM()``;
* ahrs Complementary returns roll, pitch, yaw (Z-Y-X) with yaw = atan2(-m_y, m_x):
  the counter-clockwise angle of body x from north about up, i.e. the North-West-Up
  frame; ``R_ENU = T R_NWU`` with T taking (north, west, up) to (east, north, up).

The tests in verification/tests/test_peers.py pin each mapping on noise-free
boards pointing north, east, south and west, flat and upside down.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import ahrs
import imufusion
import numpy as np
from inclino.models.angles import RAD2DEG, angle_error
from inclino.models.azimuth import compass_to_convention
from inclino.models.design import Design
from inclino.models.pipeline import FloatRun
from inclino.verification.accuracy import (
    ALL_TESTS,
    AZIMUTH_TESTS,
    ErrorStats,
    Report,
    ScenarioRun,
    error_stats,
    run_tests,
)
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

FloatArray = NDArray[np.float64]

PEERS = ("fusion", "ahrs_complementary", "ahrs_mahony")
PEER_LABELS = {
    "fusion": "xio Fusion (imufusion)",
    "ahrs_complementary": "ahrs Complementary",
    "ahrs_mahony": "ahrs Mahony",
}
#: Fusion settings from its documentation: 10 deg rejection thresholds, 5 s timeout
FUSION_REJECTION_DEG = 10.0
FUSION_REJECTION_TIMEOUT_S = 5.0
#: (north, west, up) -> (east, north, up)
NWU_TO_ENU = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
#: |heading rate| below this counts as "at rest" in the diagnostics [deg/s]
REST_RATE_DPS = 1.0


@dataclass(frozen=True)
class PeerInput:
    """Calibrated sensor streams in physical units, one row per sample."""

    gyro_dps: FloatArray  # (N, 3)
    accel_g: FloatArray  # (N, 3)
    mag_ut: FloatArray | None  # (N, 3), None for IMU-only runs
    dt_s: float

    @property
    def n(self) -> int:
        return int(self.gyro_dps.shape[0])


def peer_input(design: Design, floats: FloatRun, use_mag: bool = True) -> PeerInput:
    """The run's samples as the float model calibrated them (the design's own methods:
    design.toml [calibration]), in physical units: every filter gets the same data."""
    s = floats.signals

    def xyz(prefix: str, suffix: str) -> FloatArray:
        return np.column_stack([s[f"{prefix}{a}{suffix}"] for a in "xyz"])

    gyro = xyz("gyro_", "_dps")
    accel = xyz("accel_cal_", "_cnt") / design.accel.lsb_per_g
    mag = None
    if use_mag:
        mmc = xyz("mmc_cal_", "_cnt")
        mag = mmc / design.mmc5633.counts_per_gauss * 100.0  # 1 G = 100 uT
    return PeerInput(gyro, accel, mag, design.sampling.dt_s)


# --- frames -------------------------------------------------------------------------


def heading_tilt_from_matrix(rot: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Compass heading of body y and tilt of body z [deg] from R (N, 3, 3) body -> ENU."""
    r = np.asarray(rot, dtype=float)
    heading = np.mod(RAD2DEG * np.arctan2(r[:, 0, 1], r[:, 1, 1]), 360.0)
    heading[heading >= 360.0] = 0.0  # mod of a tiny negative angle
    tilt = RAD2DEG * np.arccos(np.clip(r[:, 2, 2], -1.0, 1.0))
    return heading, tilt


def _wxyz_to_matrix(q: FloatArray) -> FloatArray:
    """Rotation matrices of (N, 4) unit quaternions (w, x, y, z), the active rotation."""
    q = np.asarray(q, dtype=float)
    return Rotation.from_quat(q[:, [1, 2, 3, 0]]).as_matrix()


def _matrix_to_wxyz(rot: FloatArray) -> FloatArray:
    x, y, z, w = Rotation.from_matrix(rot).as_quat()
    return np.array([w, x, y, z])


def triad_matrix(accel: FloatArray, mag: FloatArray | None) -> FloatArray:
    """R (body -> ENU) of one sample from gravity and the field (TRIAD); heading 0 without mag."""
    up = np.asarray(accel, dtype=float) / np.linalg.norm(accel)
    ref = np.asarray(mag, dtype=float) if mag is not None else np.array([0.0, 1.0, 0.0])
    east = np.cross(ref, up)
    if np.linalg.norm(east) < 1e-9:  # reference along gravity: pick body x
        east = np.cross(np.array([0.0, 1.0, 0.0]), up)
    east /= np.linalg.norm(east)
    north = np.cross(up, east)
    return np.vstack([east, north, up])  # rows: world axes in body coordinates


# --- the peers ----------------------------------------------------------------------


def run_fusion(inp: PeerInput, gyro_range_dps: float) -> FloatArray:
    """xio Fusion AHRS over the streams: R (N, 3, 3) body -> ENU."""
    settings = imufusion.AhrsSettings()
    # set through the properties: the installed 1.3.3 ignores keyword arguments of
    # the constructor (the convention stays NWU), checked below
    settings.sample_rate = 1.0 / inp.dt_s
    settings.convention = imufusion.CONVENTION_ENU
    settings.gain = 0.5
    settings.gyroscope_range = gyro_range_dps
    settings.acceleration_rejection = FUSION_REJECTION_DEG
    settings.magnetic_rejection = FUSION_REJECTION_DEG if inp.mag_ut is not None else 0.0
    settings.rejection_timeout = FUSION_REJECTION_TIMEOUT_S / inp.dt_s  # in samples
    if settings.convention != imufusion.CONVENTION_ENU:
        raise RuntimeError("imufusion: convention setting not applied")
    fusion = imufusion.Ahrs()
    fusion.set_settings(settings)
    q = np.empty((inp.n, 4))
    gyro = np.ascontiguousarray(inp.gyro_dps)
    accel = np.ascontiguousarray(inp.accel_g)
    mag = None if inp.mag_ut is None else np.ascontiguousarray(inp.mag_ut)
    for k in range(inp.n):
        if mag is None:
            fusion.update_no_magnetometer(gyro[k], accel[k])
        else:
            fusion.update(gyro[k], accel[k], mag[k])
        q[k] = fusion.get_quaternion()
    return _wxyz_to_matrix(q)


def complementary_gain(crossover_hz: float, dt_s: float) -> float:
    """ahrs Complementary's per-sample gyro weight for a first-order crossover."""
    tau = 1.0 / (2.0 * math.pi * crossover_hz)
    return tau / (tau + dt_s)


def run_ahrs_complementary(inp: PeerInput, crossover_hz: float) -> FloatArray:
    """ahrs Complementary over the streams: R (N, 3, 3) body -> ENU."""
    flt = ahrs.filters.Complementary(
        gyr=np.deg2rad(inp.gyro_dps),
        acc=inp.accel_g * 9.81,
        mag=inp.mag_ut,
        frequency=1.0 / inp.dt_s,
        gain=complementary_gain(crossover_hz, inp.dt_s),
    )
    rpy = np.asarray(flt.W, dtype=float)  # roll, pitch, yaw [rad], NWU
    r_nwu = Rotation.from_euler("ZYX", rpy[:, ::-1]).as_matrix()
    return np.einsum("ij,njk->nik", NWU_TO_ENU, r_nwu)


def run_ahrs_mahony(inp: PeerInput, q0: FloatArray | None = None) -> FloatArray:
    """ahrs Mahony (k_P = 1, k_I = 0.3) over the streams: R (N, 3, 3) body -> ENU.

    Started from the first sample's TRIAD attitude unless ``q0`` (w, x, y, z) is given.
    """
    flt = ahrs.filters.Mahony(frequency=1.0 / inp.dt_s)
    gyr = np.deg2rad(inp.gyro_dps)
    acc = inp.accel_g * 9.81
    mag = inp.mag_ut
    q = np.empty((inp.n, 4))
    q[0] = q0 if q0 is not None else _matrix_to_wxyz(
        triad_matrix(acc[0], None if mag is None else mag[0])
    )
    for k in range(1, inp.n):
        if mag is None:
            q[k] = flt.updateIMU(q[k - 1], gyr[k], acc[k])
        else:
            q[k] = flt.updateMARG(q[k - 1], gyr[k], acc[k], mag[k])
    return _wxyz_to_matrix(q)


def run_peer(peer: str, inp: PeerInput, design: Design) -> FloatArray:
    if peer == "fusion":
        return run_fusion(inp, float(design.gyro.full_scale_dps))
    if peer == "ahrs_complementary":
        return run_ahrs_complementary(inp, design.filter.crossover_hz)
    if peer == "ahrs_mahony":
        return run_ahrs_mahony(inp)
    raise ValueError(f"unknown peer {peer!r}; expected one of " + ", ".join(PEERS))


# --- the report ---------------------------------------------------------------------


@dataclass(frozen=True)
class PeerRow:
    """One estimator's heading and tilt errors on one test."""

    test: str
    estimator: str  # a peer, or "ours L0" / "ours L1"
    heading: ErrorStats | None  # None on the tilt tests
    tilt: ErrorStats
    heading_rest: ErrorStats | None = None  # |heading rate| < REST_RATE_DPS
    heading_moving: ErrorStats | None = None


@dataclass(frozen=True)
class Shortfall:
    """Where ours is worse than a peer, by how much, and the computed reason."""

    test: str
    quantity: str  # "heading" | "tilt"
    metric: str  # "max" | "mean"
    peer: str
    ours_deg: float
    peer_deg: float
    reason: str

    @property
    def by_deg(self) -> float:
        return self.ours_deg - self.peer_deg


@dataclass
class PeerReport:
    convention: str
    crossover_hz: float
    rows: list[PeerRow] = field(default_factory=list)
    shortfalls: list[Shortfall] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def row(self, test: str, estimator: str) -> PeerRow:
        return next(r for r in self.rows if (r.test, r.estimator) == (test, estimator))


def _split_stats(
    meas: FloatArray, truth: FloatArray, mask: NDArray[np.bool_], rate_dps: FloatArray
) -> tuple[ErrorStats, ErrorStats, ErrorStats]:
    rest = np.abs(rate_dps) < REST_RATE_DPS
    return (
        error_stats(meas, truth, mask, True),
        error_stats(meas, truth, mask & rest, True),
        error_stats(meas, truth, mask & ~rest, True),
    )


def _row(run: ScenarioRun, name: str, heading_dev: FloatArray | None, tilt: FloatArray
         ) -> PeerRow:
    mask = run.mask
    s = run.floats.signals
    t = error_stats(tilt, s["truth_tilt_deg"], mask, False)
    if heading_dev is None:
        return PeerRow(run.name, name, None, t)
    h, hr, hm = _split_stats(heading_dev, s["truth_azimuth_deg"], mask,
                             run.plant.trace.heading_rate_dps)
    return PeerRow(run.name, name, h, t, hr, hm)


def _reason(ours: PeerRow, peer: PeerRow, metric: str, run: ScenarioRun, peer_name: str,
            peer_heading: FloatArray) -> str:
    """Why ours is worse on the heading, from where (at rest / turning) the gap is."""
    assert ours.heading_rest is not None and ours.heading_moving is not None
    assert peer.heading_rest is not None and peer.heading_moving is not None
    gap_rest = ours.heading_rest.metric(metric) - peer.heading_rest.metric(metric)
    gap_moving = ours.heading_moving.metric(metric) - peer.heading_moving.metric(metric)
    s = run.floats.signals
    truth = s["truth_azimuth_deg"]
    if gap_moving >= gap_rest:
        rect, trap = s["azimuth_gyro_rect_deg"], s["azimuth_gyro_trap_deg"]
        rt = float(np.abs(angle_error(rect, trap))[run.mask].max())
        peak = float(np.abs(run.plant.trace.heading_rate_dps[run.mask]).max())
        return (
            f"the gap is while turning ({metric} {ours.heading_moving.metric(metric):.2f} vs "
            f"{peer.heading_moving.metric(metric):.2f} deg; at rest {gap_rest:+.2f}): our "
            f"first-order filter integrates the gyro by the rectangle rule, which on this "
            f"test (peak {peak:.0f} dps) runs up to {rt:.2f} deg from the trapezoid"
        )
    rest = run.mask & (np.abs(run.plant.trace.heading_rate_dps) < REST_RATE_DPS)
    last = int(np.flatnonzero(run.mask)[-1])
    mmc_last = float(angle_error(s["azimuth_mmc_deg"][rest], truth[rest]).mean())
    ours_last = float(angle_error(s["azimuth_filter_deg"][last], truth[last]))
    peer_last = float(angle_error(peer_heading[last], truth[last]))
    return (
        f"the gap is at rest ({metric} {ours.heading_rest.metric(metric):.2f} vs "
        f"{peer.heading_rest.metric(metric):.2f} deg; turning {gap_moving:+.2f}), where both "
        f"settle on the same calibrated MMC azimuth (its mean error at rest {mmc_last:+.2f} deg; "
        f"at the last sample ours {ours_last:+.2f}, {PEER_LABELS[peer_name]} {peer_last:+.2f}): "
        "the difference is how far each has settled onto the MMC error after the turn, "
        "not a better heading; the MMC calibration limits both (filter study)"
    )


def complementary_wraps(inp: PeerInput) -> NDArray[np.int64]:
    """Samples where ahrs Complementary's accelerometer/magnetometer angles wrap.

    The library blends roll, pitch and yaw linearly (gyro-propagated angle times
    gain plus the accel/mag angle times 1 - gain); where the accel/mag roll or yaw
    jumps by a turn at +-180 deg, the blend is dragged the long way round.
    """
    flt = ahrs.filters.Complementary(frequency=1.0 / inp.dt_s)
    w2 = np.asarray(flt.am_estimation(inp.accel_g * 9.81, inp.mag_ut), dtype=float)
    jump = np.abs(np.diff(w2[:, [0, 2]], axis=0)).max(axis=1) > math.pi
    return np.flatnonzero(jump).astype(np.int64) + 1


def peer_report(
    design: Design,
    runs: Mapping[str, ScenarioRun] | None = None,
    ours: Report | None = None,
    peers: tuple[str, ...] = PEERS,
) -> PeerReport:
    """Heading and tilt errors of the peers beside ours (the filter and the tilt)."""
    if runs is None:
        runs = run_tests(design, fixed_point=False)
    conv = design.output.azimuth_convention
    rep = PeerReport(conv, design.filter.crossover_hz)
    levels = ("L0", "L1") if all(r.chain is not None for r in runs.values()) else ("L0",)
    headings: dict[tuple[str, str], FloatArray] = {}
    tilts: dict[tuple[str, str], FloatArray] = {}
    for name, run in runs.items():
        flat = name in AZIMUTH_TESTS
        for level in levels:
            rep.rows.append(_row(run, f"ours {level}",
                                 run.series("filter", level) if flat else None,
                                 run.series("tilt", level)))
        inp = peer_input(design, run.floats, use_mag=flat)
        for peer in peers:
            heading, tilt = heading_tilt_from_matrix(run_peer(peer, inp, design))
            dev_heading = compass_to_convention(heading, conv)
            headings[(name, peer)] = dev_heading
            tilts[(name, peer)] = tilt
            rep.rows.append(_row(run, peer, dev_heading if flat else None, tilt))
            if peer == "ahrs_complementary":
                wraps = complementary_wraps(inp)
                err = np.abs(angle_error(dev_heading, run.truth("filter")) if flat
                             else tilt - run.floats.signals["truth_tilt_deg"])
                first = int(wraps[0]) if wraps.size else inp.n
                rep.notes.append(
                    f"ahrs Complementary on {name}: its accel/mag {'yaw' if flat else 'roll'} "
                    f"wraps at +-180 deg {wraps.size} time(s); its "
                    f"{'heading' if flat else 'tilt'} error is {err[:first].max():.2f} deg max "
                    f"before the first wrap, {err[first:].max() if first < inp.n else 0.0:.2f} "
                    "after (it blends Euler angles linearly, with no wrap)"
                )
    for name, run in runs.items():
        o = rep.row(name, "ours L0")
        for peer in peers:
            p = rep.row(name, peer)
            for metric in ("max", "mean"):
                if o.heading is not None and p.heading is not None:
                    a, b = o.heading.metric(metric), p.heading.metric(metric)
                    if a > b:
                        rep.shortfalls.append(Shortfall(name, "heading", metric, peer, a, b,
                                                        _reason(o, p, metric, run, peer,
                                                                headings[(name, peer)])))
                a, b = o.tilt.metric(metric), p.tilt.metric(metric)
                if a > b:
                    truth = run.floats.signals["truth_tilt_deg"]
                    sd_o = float(np.std((run.series("tilt", "L0") - truth)[run.mask]))
                    sd_p = float(np.std((tilts[(name, peer)] - truth)[run.mask]))
                    rep.shortfalls.append(Shortfall(
                        name, "tilt", metric, peer, a, b,
                        f"the scatter of our tilt error is {sd_o:.3f} deg RMS about its mean vs "
                        f"{sd_p:.3f}: ours is the accelerometer alone (2.7), unfiltered, so its "
                        f"noise enters directly; {PEER_LABELS[peer]} smooths it with the gyro",
                    ))
    gain = complementary_gain(design.filter.crossover_hz, design.sampling.dt_s)
    rep.notes += [
        f"headings in the {conv!r} convention, as ours; peers' heading = body y axis",
        "peers use the MMC with the float model's calibration (hard iron (1.11), per-axis "
        "soft iron (1.19)..(1.22)); on the tilt tests they run without the magnetometer",
        f"ahrs Complementary gain {gain:.5f} = our crossover {design.filter.crossover_hz:g} Hz; "
        "Fusion gain 0.5, Mahony k_P 1, k_I 0.3",
    ]
    if ours is not None:
        rep.notes.append(f"our targets: {sum(c.ok for c in ours.targets)} of "
                         f"{len(ours.targets)} checks pass (accuracy table)")
    return rep


def format_peer_table(rep: PeerReport) -> str:
    def f(s: ErrorStats | None) -> str:
        return "-" if s is None else f"{s.max_deg:.2f} / {s.mean_deg:.2f}"

    rows = [[r.test, PEER_LABELS.get(r.estimator, r.estimator), f(r.heading), f(r.heading_rest),
             f(r.heading_moving), f(r.tilt)] for r in rep.rows]
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(
        ["test", "estimator", "heading max / mean", "at rest", "turning", "tilt max / mean"])]
    header = ["test", "estimator", "heading max / mean", "at rest", "turning", "tilt max / mean"]

    def line(cells: list[str]) -> str:
        return "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    out = [
        "Peer comparison: |error| in deg over the test segments, same raw streams and "
        "calibration; ours = complementary filter (heading) and accelerometer tilt.",
        line(header),
        "|" + "|".join("-" * (w + 2) for w in widths) + "|",
        *(line(r) for r in rows),
        "",
        "Where ours (L0) is worse:",
    ]
    if not rep.shortfalls:
        out.append("  nowhere")
    for s in rep.shortfalls:
        out.append(f"- {s.test}, {s.quantity} {s.metric}: ours {s.ours_deg:.2f} vs "
                   f"{PEER_LABELS[s.peer]} {s.peer_deg:.2f} deg (+{s.by_deg:.2f}): {s.reason}")
    out += ["", *(f"Note: {n}" for n in rep.notes)]
    return "\n".join(out)


__all__ = [
    "ALL_TESTS",
    "PEERS",
    "PeerInput",
    "PeerReport",
    "format_peer_table",
    "heading_tilt_from_matrix",
    "peer_input",
    "peer_report",
    "run_ahrs_complementary",
    "run_ahrs_mahony",
    "run_fusion",
    "triad_matrix",
]
