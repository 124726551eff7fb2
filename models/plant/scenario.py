"""Scenarios: TOML files that say how the board moves and how its sensors err.

A scenario lives in ``verification/scenarios/<name>.toml``::

    name = "slow_two_turns"
    description = "..."
    seed = 1
    [[segment]]
    kind = "still"
    duration_s = 5
    label = "still"
    [[segment]]
    kind = "turn_z"
    turns = 2
    duration_s = 20
    [sensors.imu]                      # optional overrides of ImuErrors fields
    gyro_bias_dps = [0.3, -0.2, 0.4]
    [sensors.mmc]                      # MmcErrors fields
    [sensors.bm]                       # BmErrors fields

Segment kinds and keys are documented in :mod:`inclino.models.plant.motion`.
Labels the float pipeline relies on: ``"still"`` marks the gyro/accel offset
calibration batch (board flat and at rest, docs/device.md 4.2), ``"cal_turn"`` the
magnetometer calibration batch (a 360 deg turn, 4.3/4.4); any other label is
test data.

:func:`run_plant` turns a scenario into truth motion and raw counts of the
three parts. Seeding: one :class:`numpy.random.SeedSequence` per run, spawned
into fixed children (motion, IMU, MMC, BM), so changing one sensor's errors
never changes another sensor's counts, and the same seed gives the same counts.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import inclino.verification
import numpy as np
from inclino.models.design import Design

from .disturbance import HeadingDisturbance, rotate_field
from .motion import MotionTrace, ScenarioError, build_motion, validate_segments
from .sensors import (
    BmErrors,
    FloatArray,
    ImuErrors,
    IntArray,
    MmcErrors,
    earth_field_body_ut,
    simulate_bm,
    simulate_imu,
    simulate_mmc,
    with_overrides,
)

__all__ = [
    "PlantRun",
    "Scenario",
    "ScenarioError",
    "list_scenarios",
    "load_scenario",
    "parse_scenario",
    "run_plant",
    "scenarios_dir",
]

_TOP_KEYS = ("name", "description", "seed", "segment", "sensors")
_SENSOR_KEYS = ("imu", "mmc", "bm")
#: Fixed order of the per-run child seeds; append new streams at the end only.
_STREAMS = ("motion", "imu", "mmc", "bm", "disturbance")


def scenarios_dir() -> Path:
    """The folder of the bundled scenario files."""
    return Path(inclino.verification.__file__).parent / "scenarios"


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    seed: int
    segments: tuple[dict[str, Any], ...]  # validated, defaults filled in
    imu: ImuErrors
    mmc: MmcErrors
    bm: BmErrors
    source: str  # the file it came from


@dataclass(frozen=True)
class PlantRun:
    """Truth and raw counts of one simulated run (all arrays have N rows)."""

    scenario: Scenario
    seed: int
    trace: MotionTrace
    accel_raw: IntArray  # (N, 3) IIM-42652 accel counts
    gyro_raw: IntArray  # (N, 3) IIM-42652 gyro counts
    mmc_raw: IntArray  # (N, 3) MMC5633 counts, offset binary
    bm_raw: IntArray  # (N, 3) BM1422 counts, signed
    field_body_ut: FloatArray  # (N, 3) true Earth field in the body frame [uT]
    imu_errors: ImuErrors
    mmc_errors: MmcErrors
    bm_errors: BmErrors


def list_scenarios() -> list[str]:
    """Names of the bundled scenarios, sorted."""
    return sorted(p.stem for p in scenarios_dir().glob("*.toml"))


def parse_scenario(text: str, where: str = "scenario.toml") -> Scenario:
    """Parse and validate the text of a scenario file."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{where}: not valid TOML: {exc}") from exc
    for key in data:
        if key not in _TOP_KEYS:
            raise ScenarioError(
                f"{where}: unknown key {key!r}; expected one of " + ", ".join(_TOP_KEYS)
            )
    for key in ("name", "seed", "segment"):
        if key not in data:
            raise ScenarioError(f"{where}: missing key {key!r}")
    name, description, seed = data["name"], data.get("description", ""), data["seed"]
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"{where}: name = {name!r}: expected a non-empty string")
    if not isinstance(description, str):
        raise ScenarioError(f"{where}: description = {description!r}: expected a string")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ScenarioError(f"{where}: seed = {seed!r}: expected an integer >= 0")
    try:
        segments = validate_segments(data["segment"])
    except ScenarioError as exc:
        raise ScenarioError(f"{where}: {exc}") from exc
    sensors = data.get("sensors", {})
    if not isinstance(sensors, dict):
        raise ScenarioError(f"{where}: sensors must be a table")
    for key in sensors:
        if key not in _SENSOR_KEYS:
            raise ScenarioError(
                f"{where}: unknown key sensors.{key}; expected one of "
                + ", ".join(f"sensors.{k}" for k in _SENSOR_KEYS)
            )
    errors: dict[str, Any] = {}
    for key, base in (("imu", ImuErrors()), ("mmc", MmcErrors()), ("bm", BmErrors())):
        table = sensors.get(key, {})
        if not isinstance(table, dict):
            raise ScenarioError(f"{where}: sensors.{key} must be a table")
        errors[key] = with_overrides(base, table, f"{where}: sensors.{key}")
    return Scenario(
        name=name,
        description=description,
        seed=seed,
        segments=tuple(segments),
        imu=errors["imu"],
        mmc=errors["mmc"],
        bm=errors["bm"],
        source=where,
    )


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a bundled scenario by name, or a scenario file by path."""
    s = str(name_or_path)
    p = Path(s)
    if not (s.endswith(".toml") or "/" in s or "\\" in s or p.is_file()):
        p = scenarios_dir() / f"{s}.toml"
        if not p.is_file():
            raise ScenarioError(
                f"unknown scenario {s!r}; available: " + ", ".join(list_scenarios())
            )
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{p}: cannot read scenario file: {exc}") from exc
    return parse_scenario(text, str(p))


def run_plant(
    scenario: Scenario,
    design: Design,
    seed: int | None = None,
    disturbance: HeadingDisturbance | None = None,
) -> PlantRun:
    """Simulate ``scenario``: truth motion and raw counts (``seed`` overrides its own).

    With ``disturbance`` (models/plant/disturbance.py) both magnetometers see the
    Earth field turned about the vertical by a random heading disturbance on the
    test segments; without it (the default) they see the Earth field alone.
    """
    used_seed = scenario.seed if seed is None else seed
    children = np.random.SeedSequence(used_seed).spawn(len(_STREAMS))
    rngs = {
        k: np.random.Generator(np.random.PCG64(c))
        for k, c in zip(_STREAMS, children, strict=True)
    }
    fs = design.sampling.sample_rate_hz
    try:
        trace = build_motion(list(scenario.segments), fs, rngs["motion"])
    except ScenarioError as exc:
        raise ScenarioError(f"{scenario.source}: {exc}") from exc
    accel_raw, gyro_raw = simulate_imu(trace, design, scenario.imu, rngs["imu"])
    mag_trace = trace
    if disturbance is not None:
        mag_trace = rotate_field(trace, disturbance.heading_deg(trace, rngs["disturbance"]))
    return PlantRun(
        scenario=scenario,
        seed=used_seed,
        trace=trace,
        accel_raw=accel_raw,
        gyro_raw=gyro_raw,
        mmc_raw=simulate_mmc(mag_trace, design, scenario.mmc, rngs["mmc"]),
        bm_raw=simulate_bm(mag_trace, design, scenario.bm, rngs["bm"]),
        field_body_ut=earth_field_body_ut(trace, design),
        imu_errors=scenario.imu,
        mmc_errors=scenario.mmc,
        bm_errors=scenario.bm,
    )
