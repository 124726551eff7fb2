"""Motion profiles: the truth pose, rates and specific force of the board.

Frames
------
- **World** frame ENU: x east, y north, z up.
- **Body** frame: the PCB's x/y/z axes, shared by all sensors (docs/device.md 2),
  z up when the board lies flat.

Orientation
-----------
``R`` rotates body vectors into the world frame (``v_w = R @ v_b``) and is
parameterised as ``R = Rz(-h) @ Rx(a) @ Ry(b)`` where

- ``h`` is the heading in degrees clockwise from north of the body y axis (the
  compass heading; unwrapped, so two turns end at 720),
- ``a`` and ``b`` are tip angles about body x and body y in degrees,

and ``Rx``, ``Ry``, ``Rz`` are the usual right-handed active rotations.

Truth outputs: azimuth = ``h`` wrapped to [0, 360) (compass convention, north
= 0, east = 90); tilt = ``degrees(arccos(R[2, 2]))`` in 0..180, the angle of
body z from world up (docs/device.md 4.5, (2.7)).

The board rotates about its own centre, so there is no linear acceleration: the
accelerometer's specific force is ``f_b = R^T @ (0, 0, +1)`` in g (flat board
reads +1 g on z). The body angular rate follows from ``R_dot = R @ skew(w_b)``:

    w_b = Ry(b)^T Rx(a)^T (0, 0, -h') + Ry(b)^T (a', 0, 0) + (0, b', 0)

so turning clockwise seen from above (h' > 0) makes gyro z negative.

Segments
--------
:func:`build_motion` runs a list of segments (plain dicts, as read from a
scenario file) one after the other, each starting from the previous end pose;
the first starts flat, pointing north (h = a = b = 0). Every move uses a
smooth velocity profile (cosine ramps), so rates and angular accelerations are
continuous. Kinds and keys (durations in s, angles in deg):

``still``      duration_s
``turn_z``     duration_s, turns | angle_deg (default 1 turn), direction "cw"/"ccw",
               ramp_s (cosine ramp up/down time, default min(1, duration_s / 4))
``set_angles`` start_deg=0, stop_deg=360, step_deg=10, dwell_s=1.5, move_s=0.5
               (turntable with degree marks: move to each set heading, dwell)
``tilt_turn``  duration_s, turns=1, direction "cw"/"ccw", ramp_s (rotation about
               body x, the turntable stood on edge: tilt 0 -> 180 -> 0)
``set_tilts``  start_deg=0, stop_deg=180, step_deg=10, dwell_s=1.5, move_s=0.5
               (tip about body x to each set tilt, dwell)
``handheld``   duration_s, heading_rms_deg=20, tilt_rms_deg=5, bandwidth_hz=0.5
               (random smooth motion from the generator)

Every segment also takes ``label`` (default: its kind), stored per sample in
:attr:`MotionTrace.phase`. ``set_angles`` and ``set_tilts`` store the set
value of each dwell per sample in :attr:`MotionTrace.set_value_deg` (NaN
elsewhere); their moves also level the other tip angle(s) so that the set
value is the truth during dwells. Set headings are compass headings.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
ArrayLike = float | Sequence[float] | FloatArray

#: The number of sinusoids summed per axis by a ``handheld`` segment.
HANDHELD_COMPONENTS = 16
#: Lowest frequency of a ``handheld`` component, as a fraction of bandwidth_hz.
HANDHELD_LOWEST_FRACTION = 0.05


class ScenarioError(ValueError):
    """A scenario, one of its segments or a sensor parameter is not allowed.

    The message names the file, segment index, kind and key at fault.
    """


@dataclass(frozen=True)
class MotionTrace:
    """Truth motion sampled at ``sample_rate_hz``; all arrays have N rows."""

    sample_rate_hz: float
    t_s: FloatArray  # (N,) time from the start [s]
    heading_deg: FloatArray  # (N,) h, unwrapped compass heading of body y [deg]
    tip_a_deg: FloatArray  # (N,) a, tip about body x [deg]
    tip_b_deg: FloatArray  # (N,) b, tip about body y [deg]
    R: FloatArray  # (N, 3, 3) body -> world rotation
    omega_b_dps: FloatArray  # (N, 3) body angular rate [deg/s]
    accel_true_g: FloatArray  # (N, 3) specific force in body frame [g]
    azimuth_deg: FloatArray  # (N,) truth azimuth, h wrapped to [0, 360) [deg]
    tilt_deg: FloatArray  # (N,) truth tilt of body z from up, 0..180 [deg]
    heading_rate_dps: FloatArray  # (N,) h', clockwise positive [deg/s]
    phase: NDArray[np.str_]  # (N,) segment label per sample
    segment_index: NDArray[np.int64]  # (N,) index of the segment per sample
    set_value_deg: FloatArray  # (N,) set heading / tilt during dwells, else NaN

    @property
    def n(self) -> int:
        return int(self.t_s.shape[0])

    @property
    def dt_s(self) -> float:
        return 1.0 / self.sample_rate_hz


# --- rotations ---------------------------------------------------------------


def _mat(rows: list[list[FloatArray]]) -> FloatArray:
    """Stack a 3x3 nested list of equal-shape arrays into shape (..., 3, 3)."""
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def _rx(a_rad: FloatArray) -> FloatArray:
    c, s = np.cos(a_rad), np.sin(a_rad)
    o, z = np.ones_like(c), np.zeros_like(c)
    return _mat([[o, z, z], [z, c, -s], [z, s, c]])


def _ry(b_rad: FloatArray) -> FloatArray:
    c, s = np.cos(b_rad), np.sin(b_rad)
    o, z = np.ones_like(c), np.zeros_like(c)
    return _mat([[c, z, s], [z, o, z], [-s, z, c]])


def _rz(t_rad: FloatArray) -> FloatArray:
    c, s = np.cos(t_rad), np.sin(t_rad)
    o, z = np.ones_like(c), np.zeros_like(c)
    return _mat([[c, -s, z], [s, c, z], [z, z, o]])


def rotation_body_to_world(
    heading_deg: ArrayLike, tip_a_deg: ArrayLike = 0.0, tip_b_deg: ArrayLike = 0.0
) -> FloatArray:
    """``R = Rz(-h) @ Rx(a) @ Ry(b)``, shape ``(..., 3, 3)`` (broadcast inputs)."""
    h, a, b = np.broadcast_arrays(
        np.asarray(heading_deg, float), np.asarray(tip_a_deg, float), np.asarray(tip_b_deg, float)
    )
    return _rz(-np.radians(h)) @ _rx(np.radians(a)) @ _ry(np.radians(b))


def body_rate_dps(
    tip_a_deg: FloatArray,
    tip_b_deg: FloatArray,
    heading_rate_dps: FloatArray,
    tip_a_rate_dps: FloatArray,
    tip_b_rate_dps: FloatArray,
) -> FloatArray:
    """Body angular rate (N, 3) [deg/s] consistent with ``R_dot = R @ skew(w_b)``."""
    ca, sa = np.cos(np.radians(tip_a_deg)), np.sin(np.radians(tip_a_deg))
    cb, sb = np.cos(np.radians(tip_b_deg)), np.sin(np.radians(tip_b_deg))
    hd, ad, bd = heading_rate_dps, tip_a_rate_dps, tip_b_rate_dps
    # Rx(a)^T (0, 0, -h') = -h' (0, sin a, cos a); then Ry(b)^T (x, y, z) =
    # (x cos b - z sin b, y, x sin b + z cos b).
    vx, vy, vz = ad, -hd * sa, -hd * ca
    wx = vx * cb - vz * sb
    wy = vy + bd
    wz = vx * sb + vz * cb
    return np.stack([wx, wy, wz], axis=-1)


# --- velocity profiles ----------------------------------------------------------


def _ramp_profile(t: FloatArray, T: float, Tr: float) -> tuple[FloatArray, FloatArray]:
    """Unit move over ``T`` with cosine-ramped rate: returns (s(t), s'(t) [1/s]).

    The rate rises as ``(1 - cos(pi t / Tr)) / 2`` over ``Tr``, holds, and falls
    symmetrically, so rate and its derivative are continuous and zero at both
    ends. ``Tr = T / 2`` gives a pure raised-cosine (Hann) rate.
    """
    w = 1.0 / (T - Tr)

    def up(u: FloatArray) -> tuple[FloatArray, FloatArray]:
        s = 0.5 * w * (u - Tr / math.pi * np.sin(math.pi * u / Tr))
        sd = 0.5 * w * (1.0 - np.cos(math.pi * u / Tr))
        return s, sd

    t = np.clip(t, 0.0, T)
    s = np.empty_like(t)
    sd = np.empty_like(t)
    m1 = t < Tr
    m3 = t > T - Tr
    m2 = ~(m1 | m3)
    s[m1], sd[m1] = up(t[m1])
    s[m2] = 0.5 * w * Tr + w * (t[m2] - Tr)
    sd[m2] = w
    s3, sd3 = up(T - t[m3])
    s[m3], sd[m3] = 1.0 - s3, sd3
    return s, sd


def _smoothstep(t: FloatArray, T: float) -> tuple[FloatArray, FloatArray]:
    """Minimum-jerk step 0 -> 1 over ``T``: (s, s' [1/s])."""
    u = np.clip(t / T, 0.0, 1.0)
    s = u**3 * (10.0 + u * (-15.0 + 6.0 * u))
    sd = 30.0 * u**2 * (1.0 - u) ** 2 / T
    return s, sd


# --- segment parsing -----------------------------------------------------------------

_Check = Callable[[Any], str | None]


def _pos_number(v: Any) -> str | None:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v <= 0:
        return "a finite number > 0"
    return None


def _nonneg_number(v: Any) -> str | None:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) or v < 0:
        return "a finite number >= 0"
    return None


def _any_number(v: Any) -> str | None:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        return "a finite number"
    return None


def _direction(v: Any) -> str | None:
    return None if v in ("cw", "ccw") else "'cw' or 'ccw'"


def _label(v: Any) -> str | None:
    return None if isinstance(v, str) and v else "a non-empty string"


#: kind -> {key: (check, default)}; a default of None means "required" for the
#: keys in _REQUIRED, else "worked out by validate_segment" (turns/angle_deg, ramp_s).
_KINDS: dict[str, dict[str, tuple[_Check, Any]]] = {
    "still": {"duration_s": (_pos_number, None)},
    "turn_z": {
        "duration_s": (_pos_number, None),
        "turns": (_pos_number, None),
        "angle_deg": (_pos_number, None),
        "direction": (_direction, "cw"),
        "ramp_s": (_pos_number, None),
    },
    "set_angles": {
        "start_deg": (_any_number, 0.0),
        "stop_deg": (_any_number, 360.0),
        "step_deg": (_pos_number, 10.0),
        "dwell_s": (_pos_number, 1.5),
        "move_s": (_pos_number, 0.5),
    },
    "tilt_turn": {
        "duration_s": (_pos_number, None),
        "turns": (_pos_number, 1.0),
        "direction": (_direction, "cw"),
        "ramp_s": (_pos_number, None),
    },
    "set_tilts": {
        "start_deg": (_nonneg_number, 0.0),
        "stop_deg": (_nonneg_number, 180.0),
        "step_deg": (_pos_number, 10.0),
        "dwell_s": (_pos_number, 1.5),
        "move_s": (_pos_number, 0.5),
    },
    "pose": {
        "dwell_s": (_pos_number, None),
        "move_s": (_pos_number, 1.0),
        "heading_deg": (_any_number, None),
        "tip_a_deg": (_any_number, 0.0),
        "tip_b_deg": (_any_number, 0.0),
    },
    "handheld": {
        "duration_s": (_pos_number, None),
        "heading_rms_deg": (_nonneg_number, 20.0),
        "tilt_rms_deg": (_nonneg_number, 5.0),
        "bandwidth_hz": (_pos_number, 0.5),
    },
}

_REQUIRED = {"duration_s", "dwell_s"}


def validate_segment(index: int, segment: Mapping[str, Any]) -> dict[str, Any]:
    """Check one segment and return it with defaults filled in.

    Raises :class:`ScenarioError` naming the segment index, kind and key.
    """
    if not isinstance(segment, Mapping):
        raise ScenarioError(f"segment {index}: must be a table, got {segment!r}")
    kind = segment.get("kind")
    if kind not in _KINDS:
        raise ScenarioError(
            f"segment {index}: kind = {kind!r}: expected one of " + ", ".join(map(repr, _KINDS))
        )
    where = f"segment {index} (kind {kind!r})"
    spec = _KINDS[kind]
    for key in segment:
        if key not in spec and key not in ("kind", "label"):
            raise ScenarioError(
                f"{where}: unknown key {key!r}; expected one of "
                + ", ".join(["label", *spec])
            )
    out: dict[str, Any] = {"kind": kind}
    label = segment.get("label", kind)
    if _label(label) is not None:
        raise ScenarioError(f"{where}: label = {label!r}: expected a non-empty string")
    out["label"] = label
    for key, (check, default) in spec.items():
        if key in segment:
            problem = check(segment[key])
            if problem is not None:
                raise ScenarioError(f"{where}: {key} = {segment[key]!r}: expected {problem}")
            v = segment[key]
            out[key] = float(v) if isinstance(v, int | float) else v
        elif key in _REQUIRED and default is None:
            raise ScenarioError(f"{where}: missing key {key!r}")
        elif default is not None:
            out[key] = default
    if kind == "turn_z":
        if "turns" in out and "angle_deg" in out:
            raise ScenarioError(f"{where}: give either 'turns' or 'angle_deg', not both")
        if "turns" not in out and "angle_deg" not in out:
            out["turns"] = 1.0
    if kind in ("turn_z", "tilt_turn"):
        if "ramp_s" not in out:
            out["ramp_s"] = min(1.0, out["duration_s"] / 4.0)
        elif out["ramp_s"] > out["duration_s"] / 2.0:
            raise ScenarioError(
                f"{where}: ramp_s = {out['ramp_s']!r}: expected at most duration_s / 2 = "
                f"{out['duration_s'] / 2.0:g}"
            )
    if kind in ("set_angles", "set_tilts") and out["stop_deg"] < out["start_deg"]:
        raise ScenarioError(
            f"{where}: stop_deg = {out['stop_deg']!r}: expected >= start_deg = {out['start_deg']!r}"
        )
    if kind == "set_tilts" and out["stop_deg"] > 180.0:
        raise ScenarioError(f"{where}: stop_deg = {out['stop_deg']!r}: expected a tilt <= 180")
    return out


def validate_segments(segments: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Check every segment (see :func:`validate_segment`); at least one is needed."""
    if isinstance(segments, str | bytes) or not isinstance(segments, Sequence):
        raise ScenarioError(f"segments must be a list of tables, got {segments!r}")
    if len(segments) == 0:
        raise ScenarioError("no segments: a scenario needs at least one [[segment]]")
    return [validate_segment(i, s) for i, s in enumerate(segments)]


# --- segment builders ----------------------------------------------------------------


@dataclass
class _Chunk:
    """Pose angles and their rates over one piece of a segment [deg, deg/s]."""

    pose: FloatArray  # (n, 3): h, a, b
    rate: FloatArray  # (n, 3): h', a', b'
    set_value: FloatArray  # (n,)


def _samples(duration_s: float, fs: float, where: str, key: str) -> int:
    n = round(duration_s * fs)
    if n < 1:
        raise ScenarioError(
            f"{where}: {key} = {duration_s!r}: shorter than one sample at {fs:g} Hz"
        )
    return n


def _move(
    p0: FloatArray, p1: FloatArray, n: int, fs: float, ramp_s: float | None = None,
    set_value: float = math.nan,
) -> _Chunk:
    """Move p0 -> p1 over n samples (reaching p1 at sample n, the next chunk's start)."""
    T = n / fs
    t = np.arange(n) / fs
    Tr = T / 2.0 if ramp_s is None else min(ramp_s, T / 2.0)
    s, sd = _ramp_profile(t, T, Tr)
    d = p1 - p0
    return _Chunk(p0 + s[:, None] * d, sd[:, None] * d, np.full(n, set_value))


def _hold(p: FloatArray, n: int, set_value: float = math.nan) -> _Chunk:
    return _Chunk(np.tile(p, (n, 1)), np.zeros((n, 3)), np.full(n, set_value))


def _wrap180(x: float) -> float:
    return (x + 180.0) % 360.0 - 180.0


def _wrap360(x: FloatArray) -> FloatArray:
    w = np.mod(x, 360.0)
    # mod of a tiny negative number rounds up to exactly 360.0
    return np.where(w >= 360.0, 0.0, w)


def _set_points(seg: Mapping[str, Any]) -> FloatArray:
    count = math.floor((seg["stop_deg"] - seg["start_deg"]) / seg["step_deg"] + 1e-9) + 1
    return seg["start_deg"] + seg["step_deg"] * np.arange(count)


def _handheld(
    p0: FloatArray, seg: Mapping[str, Any], n: int, fs: float, rng: np.random.Generator,
    where: str,
) -> _Chunk:
    bw = seg["bandwidth_hz"]
    if bw > fs / 4.0:
        raise ScenarioError(
            f"{where}: bandwidth_hz = {bw!r}: expected at most a quarter of the sample rate "
            f"({fs / 4.0:g} Hz)"
        )
    T = n / fs
    t = np.arange(n) / fs
    # Smooth envelope: fade the random deviation in and out so the segment
    # starts and ends at rest at its start pose, with continuous rates.
    Te = min(1.0, T / 4.0)
    s_in, sd_in = _smoothstep(t, Te)
    s_out, sd_out = _smoothstep(T - t, Te)
    env = s_in * s_out
    env_d = sd_in * s_out - s_in * sd_out

    def component(rms: float, red: bool) -> tuple[FloatArray, FloatArray]:
        f = bw * rng.uniform(HANDHELD_LOWEST_FRACTION, 1.0, HANDHELD_COMPONENTS)
        phi = rng.uniform(0.0, 2.0 * math.pi, HANDHELD_COMPONENTS)
        # A 1/f amplitude spectrum makes the heading wander like a random walk.
        amp = 1.0 / f if red else np.ones_like(f)
        amp = amp * rms / math.sqrt(0.5 * float(np.sum(amp**2)))
        arg = 2.0 * math.pi * f[None, :] * t[:, None] + phi[None, :]
        x = np.sin(arg) @ amp
        xd = np.cos(arg) @ (amp * 2.0 * math.pi * f)
        return x, xd

    xh, xhd = component(seg["heading_rms_deg"], red=True)
    xa, xad = component(seg["tilt_rms_deg"] / math.sqrt(2.0), red=False)
    xb, xbd = component(seg["tilt_rms_deg"] / math.sqrt(2.0), red=False)
    dev = np.stack([xh, xa, xb], axis=-1)
    dev_d = np.stack([xhd, xad, xbd], axis=-1)
    pose = p0 + env[:, None] * dev
    rate = env_d[:, None] * dev + env[:, None] * dev_d
    return _Chunk(pose, rate, np.full(n, math.nan))


def _build_segment(
    index: int, seg: Mapping[str, Any], p0: FloatArray, fs: float, rng: np.random.Generator
) -> tuple[list[_Chunk], FloatArray]:
    kind = seg["kind"]
    where = f"segment {index} (kind {kind!r})"
    if kind == "still":
        return [_hold(p0, _samples(seg["duration_s"], fs, where, "duration_s"))], p0
    if kind in ("turn_z", "tilt_turn"):
        n = _samples(seg["duration_s"], fs, where, "duration_s")
        if "turns" in seg:
            angle = 360.0 * seg["turns"]
        else:
            angle = seg["angle_deg"]
        sign = 1.0 if seg["direction"] == "cw" else -1.0
        axis = 0 if kind == "turn_z" else 1
        p1 = p0.copy()
        # turn_z: cw seen from above = increasing compass heading h.
        # tilt_turn: "cw" = positive rotation about body x (a increasing).
        p1[axis] += sign * angle
        return [_move(p0, p1, n, fs, seg["ramp_s"])], p1
    if kind in ("set_angles", "set_tilts"):
        n_move = _samples(seg["move_s"], fs, where, "move_s")
        n_dwell = _samples(seg["dwell_s"], fs, where, "dwell_s")
        chunks: list[_Chunk] = []
        p = p0.copy()
        for set_deg in _set_points(seg):
            q = p.copy()
            if kind == "set_angles":
                # Go the short way to the set heading, and level the board.
                q[0] = p[0] + _wrap180(set_deg - p[0])
                q[1] = p[1] + _wrap180(-p[1])
                q[2] = p[2] + _wrap180(-p[2])
            else:
                # Tilt = |a| once b is levelled: tip about body x to the set tilt.
                q[1] = p[1] + _wrap180(set_deg - p[1])
                q[2] = p[2] + _wrap180(-p[2])
            chunks.append(_move(p, q, n_move, fs))
            chunks.append(_hold(q, n_dwell, float(set_deg)))
            p = q
        return chunks, p
    if kind == "pose":
        # a placement at rest, e.g. one face of a six-position calibration: go the
        # short way to (heading, tip a, tip b), then hold
        q = p0.copy()
        if seg.get("heading_deg") is not None:
            q[0] = p0[0] + _wrap180(seg["heading_deg"] - p0[0])
        q[1] = p0[1] + _wrap180(seg["tip_a_deg"] - p0[1])
        q[2] = p0[2] + _wrap180(seg["tip_b_deg"] - p0[2])
        n_move = _samples(seg["move_s"], fs, where, "move_s")
        n_dwell = _samples(seg["dwell_s"], fs, where, "dwell_s")
        return [_move(p0, q, n_move, fs), _hold(q, n_dwell)], q
    if kind == "handheld":
        n = _samples(seg["duration_s"], fs, where, "duration_s")
        chunk = _handheld(p0, seg, n, fs, rng, where)
        return [chunk], p0
    raise ScenarioError(f"{where}: unknown kind")  # unreachable after validation


def build_motion(
    segments: Sequence[Mapping[str, Any]], sample_rate_hz: float, rng: np.random.Generator
) -> MotionTrace:
    """Run ``segments`` one after another and sample the truth at ``sample_rate_hz``."""
    if not (math.isfinite(sample_rate_hz) and sample_rate_hz > 0):
        raise ScenarioError(f"sample_rate_hz = {sample_rate_hz!r}: expected a number > 0")
    fs = float(sample_rate_hz)
    segs = validate_segments(segments)
    p = np.zeros(3)
    chunks: list[_Chunk] = []
    labels: list[NDArray[np.str_]] = []
    seg_idx: list[NDArray[np.int64]] = []
    for i, seg in enumerate(segs):
        cs, p = _build_segment(i, seg, p, fs, rng)
        n = sum(c.pose.shape[0] for c in cs)
        chunks.extend(cs)
        labels.append(np.full(n, seg["label"]))
        seg_idx.append(np.full(n, i, dtype=np.int64))
    pose = np.concatenate([c.pose for c in chunks])
    rate = np.concatenate([c.rate for c in chunks])
    set_value = np.concatenate([c.set_value for c in chunks])
    h, a, b = pose[:, 0], pose[:, 1], pose[:, 2]
    R = rotation_body_to_world(h, a, b)
    omega = body_rate_dps(a, b, rate[:, 0], rate[:, 1], rate[:, 2])
    n_total = pose.shape[0]
    return MotionTrace(
        sample_rate_hz=fs,
        t_s=np.arange(n_total) / fs,
        heading_deg=h,
        tip_a_deg=a,
        tip_b_deg=b,
        R=R,
        omega_b_dps=omega,
        # f_b = R^T (0, 0, 1): the third row of R.
        accel_true_g=R[:, 2, :].copy(),
        azimuth_deg=_wrap360(h),
        tilt_deg=np.degrees(np.arccos(np.clip(R[:, 2, 2], -1.0, 1.0))),
        heading_rate_dps=rate[:, 0],
        phase=np.concatenate(labels),
        segment_index=np.concatenate(seg_idx),
        set_value_deg=set_value,
    )
