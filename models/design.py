"""Load ``models/design.toml`` into typed, validated objects.

The design file is the single place a user edits. Every value is checked here,
once, so later stages can trust it: a wrong key, a wrong type or a value out of
range raises :class:`DesignError` naming the file, the key, the value and what
was expected.
"""

from __future__ import annotations

import hashlib
import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

DEFAULT_DESIGN_PATH = Path(__file__).with_name("design.toml")

#: accel full scale [g] -> sensitivity [LSB/g] (IIM-42652 ACCEL_FS_SEL, docs/parts.md)
ACCEL_LSB_PER_G = {16: 2048.0, 8: 4096.0, 4: 8192.0, 2: 16384.0}
#: accel full scale [g] -> ACCEL_FS_SEL code
ACCEL_FS_SEL = {16: 0, 8: 1, 4: 2, 2: 3}
#: gyro full scale [dps] -> sensitivity [LSB/(deg/s)] (IIM-42652 GYRO_FS_SEL)
GYRO_LSB_PER_DPS = {
    2000.0: 16.4,
    1000.0: 32.8,
    500.0: 65.5,
    250.0: 131.0,
    125.0: 262.0,
    62.5: 524.3,
    31.25: 1048.6,
    15.625: 2097.2,
}
GYRO_FS_SEL = {fs: i for i, fs in enumerate(GYRO_LSB_PER_DPS)}
#: MMC5633NJL resolution [bits] -> (counts per gauss, zero-field count)
MMC_COUNTS = {16: (1024.0, 32768), 18: (4096.0, 131072), 20: (16384.0, 524288)}
#: BM1422AGMV resolution [bits] -> counts per microtesla
BM_LSB_PER_UT = {14: 24.0, 12: 6.0}

DISCRETISATIONS = ("backward_diff", "bilinear", "zoh")
CONVENTIONS = ("device", "compass")
AXES = ("x", "y", "z")


class DesignError(ValueError):
    """A design file is unreadable or holds a value that is not allowed."""


@dataclass(frozen=True)
class Sampling:
    sample_rate_hz: float
    calibration_samples: int

    @property
    def dt_s(self) -> float:
        return 1.0 / self.sample_rate_hz


@dataclass(frozen=True)
class FilterDesign:
    crossover_hz: float
    discretisation: str

    @property
    def tau_s(self) -> float:
        """Time constant of the first-order split, tau = 1 / (2 pi f_c)."""
        return 1.0 / (2.0 * math.pi * self.crossover_hz)


@dataclass(frozen=True)
class AccelConfig:
    full_scale_g: int
    gravity_axis: str
    gravity_m_s2: float

    @property
    def lsb_per_g(self) -> float:
        return ACCEL_LSB_PER_G[self.full_scale_g]

    @property
    def fs_sel(self) -> int:
        return ACCEL_FS_SEL[self.full_scale_g]


@dataclass(frozen=True)
class GyroConfig:
    full_scale_dps: float

    @property
    def lsb_per_dps(self) -> float:
        return GYRO_LSB_PER_DPS[self.full_scale_dps]

    @property
    def fs_sel(self) -> int:
        return GYRO_FS_SEL[self.full_scale_dps]


@dataclass(frozen=True)
class MmcConfig:
    resolution_bits: int

    @property
    def counts_per_gauss(self) -> float:
        return MMC_COUNTS[self.resolution_bits][0]

    @property
    def zero_field_count(self) -> int:
        return MMC_COUNTS[self.resolution_bits][1]

    @property
    def max_count(self) -> int:
        return (1 << self.resolution_bits) - 1


@dataclass(frozen=True)
class BmConfig:
    resolution_bits: int

    @property
    def lsb_per_ut(self) -> float:
        return BM_LSB_PER_UT[self.resolution_bits]

    @property
    def max_count(self) -> int:
        return (1 << (self.resolution_bits - 1)) - 1


@dataclass(frozen=True)
class OutputConfig:
    azimuth_convention: str


@dataclass(frozen=True)
class EarthField:
    total_ut: float
    inclination_deg: float

    @property
    def horizontal_ut(self) -> float:
        return self.total_ut * math.cos(math.radians(self.inclination_deg))

    @property
    def vertical_down_ut(self) -> float:
        return self.total_ut * math.sin(math.radians(self.inclination_deg))


MAG_CALIBRATIONS = ("per_axis", "ellipse")
ACCEL_CALIBRATIONS = ("one_position", "six_position")


@dataclass(frozen=True)
class CalibrationMethods:
    """How the magnetometers and the accelerometer are calibrated (models/fits.py)."""

    magnetometer: str
    accelerometer: str


@dataclass(frozen=True)
class Operating:
    """Operating conditions the generated code's error bounds assume."""

    accel_min_g: float
    pitch_max_deg: float
    mmc_horizontal_min_gauss: float
    bm_horizontal_min_ut: float
    error_horizon_s: float


@dataclass(frozen=True)
class CodegenTargets:
    """Error targets the fixed-point formats must meet, and the range margin."""

    angle_error_deg: float
    count_error: float
    rate_error_dps: float
    scale_error: float
    range_margin: float


@dataclass(frozen=True)
class MagDisturbance:
    """Magnetic disturbance of the heading in use (design.toml [disturbance]).

    A first-order Gauss-Markov heading error d added to the direction of the
    horizontal field the magnetometers see: stationary RMS ``heading_rms_deg``,
    corner ``corner_hz`` (correlation time T_c = 1 / (2 pi f_d)), one-sided PSD
    S_d(f) = 4 sigma^2 T_c / (1 + (2 pi f T_c)^2) [deg^2/Hz]. Present on the test
    segments only: the calibration segments are taken away from disturbances.
    """

    heading_rms_deg: float
    corner_hz: float

    @property
    def correlation_time_s(self) -> float:
        return 1.0 / (2.0 * math.pi * self.corner_hz)


@dataclass(frozen=True)
class Design:
    sampling: Sampling
    filter: FilterDesign
    accel: AccelConfig
    gyro: GyroConfig
    mmc5633: MmcConfig
    bm1422: BmConfig
    output: OutputConfig
    earth_field: EarthField
    calibration: CalibrationMethods
    operating: Operating
    codegen: CodegenTargets
    disturbance: MagDisturbance
    ranges: tuple[tuple[str, float, float], ...]  # (pattern, min, max), file order
    source: str
    sha256: str


# --- validation helpers -----------------------------------------------------

Check = Callable[[Any], str | None]


def _number(lo: float | None = None, hi: float | None = None, lo_open: bool = True) -> Check:
    def check(v: Any) -> str | None:
        if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
            return "a finite number"
        if lo is not None and (v <= lo if lo_open else v < lo):
            return f"a number {'>' if lo_open else '>='} {lo:g}"
        if hi is not None and v > hi:
            return f"a number <= {hi:g}"
        return None

    return check


def _integer(lo: int, hi: int) -> Check:
    def check(v: Any) -> str | None:
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            return f"an integer from {lo} to {hi}"
        return None

    return check


def _one_of(options: Any) -> Check:
    opts = list(options)

    def check(v: Any) -> str | None:
        if isinstance(v, bool) or v not in opts:
            return "one of " + ", ".join(repr(o) for o in opts)
        return None

    return check


_SCHEMA: dict[str, dict[str, Check]] = {
    "sampling": {
        "sample_rate_hz": _number(0.0, 1000.0),
        "calibration_samples": _integer(2, 65535),
    },
    "filter": {
        "crossover_hz": _number(0.0),
        "discretisation": _one_of(DISCRETISATIONS),
    },
    "accel": {
        "full_scale_g": _one_of(sorted(ACCEL_LSB_PER_G)),
        "gravity_axis": _one_of(AXES),
        "gravity_m_s2": _number(9.7, 9.9, lo_open=False),
    },
    "gyro": {"full_scale_dps": _one_of(sorted(GYRO_LSB_PER_DPS))},
    "mmc5633": {"resolution_bits": _one_of(sorted(MMC_COUNTS))},
    "bm1422": {"resolution_bits": _one_of(sorted(BM_LSB_PER_UT))},
    "output": {"azimuth_convention": _one_of(CONVENTIONS)},
    "earth_field": {
        "total_ut": _number(0.0, 100.0),
        "inclination_deg": _number(-90.0, 90.0, lo_open=False),
    },
    "calibration": {
        "magnetometer": _one_of(MAG_CALIBRATIONS),
        "accelerometer": _one_of(ACCEL_CALIBRATIONS),
    },
    "operating": {
        "accel_min_g": _number(0.0, 2.0),
        "pitch_max_deg": _number(0.0, 89.0),
        "mmc_horizontal_min_gauss": _number(0.0, 30.0),
        "bm_horizontal_min_ut": _number(0.0, 1000.0),
        "error_horizon_s": _number(0.0, 1e7),
    },
    "codegen": {
        "angle_error_deg": _number(0.0, 10.0),
        "count_error": _number(0.0, 100.0),
        "rate_error_dps": _number(0.0, 10.0),
        "scale_error": _number(0.0, 0.1),
        "range_margin": _number(0.0, 10.0, lo_open=False),
    },
    "disturbance": {
        "heading_rms_deg": _number(0.0, 90.0, lo_open=False),
        "corner_hz": _number(0.0),
    },
}
#: sections that hold free-form keys (validated by their consumer)
_FREE_SECTIONS = ("ranges",)


def _ranges(data: Mapping[str, Any], where: str) -> tuple[tuple[str, float, float], ...]:
    table = data.get("ranges", {})
    if not isinstance(table, dict):
        raise DesignError(f"{where}: [ranges] must be a table, got {table!r}")
    out = []
    for key, val in table.items():
        ok = (
            isinstance(val, list)
            and len(val) == 2
            and all(isinstance(v, int | float) and not isinstance(v, bool) for v in val)
            and all(math.isfinite(v) for v in val)
            and val[0] < val[1]
        )
        if not ok:
            raise DesignError(
                f"{where}: ranges.{key} = {val!r}: expected [min, max] with min < max"
            )
        if "." not in key:
            raise DesignError(
                f"{where}: ranges.{key}: expected a key \"instance.signal\" (patterns allowed)"
            )
        out.append((key, float(val[0]), float(val[1])))
    return tuple(out)


def _validated(data: Mapping[str, Any], where: str) -> dict[str, dict[str, Any]]:
    for section in data:
        if section not in _SCHEMA and section not in _FREE_SECTIONS:
            raise DesignError(
                f"{where}: unknown section [{section}]; expected one of "
                + ", ".join(f"[{s}]" for s in (*_SCHEMA, *_FREE_SECTIONS))
            )
    out: dict[str, dict[str, Any]] = {}
    for section, fields in _SCHEMA.items():
        table = data.get(section)
        if table is None:
            raise DesignError(f"{where}: missing section [{section}]")
        if not isinstance(table, dict):
            raise DesignError(f"{where}: [{section}] must be a table, got {table!r}")
        for key in table:
            if key not in fields:
                raise DesignError(
                    f"{where}: unknown key {section}.{key}; expected one of "
                    + ", ".join(fields)
                )
        values: dict[str, Any] = {}
        for key, check in fields.items():
            if key not in table:
                raise DesignError(f"{where}: missing key {section}.{key}")
            problem = check(table[key])
            if problem is not None:
                raise DesignError(
                    f"{where}: {section}.{key} = {table[key]!r}: expected {problem}"
                )
            values[key] = table[key]
        out[section] = values
    return out


def parse_design(text: str, where: str = "design.toml") -> Design:
    """Parse and validate the text of a design file."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise DesignError(f"{where}: not valid TOML: {exc}") from exc
    v = _validated(data, where)
    s = v["sampling"]
    f = v["filter"]
    nyquist = float(s["sample_rate_hz"]) / 2.0
    if float(f["crossover_hz"]) >= nyquist:
        raise DesignError(
            f"{where}: filter.crossover_hz = {f['crossover_hz']!r}: expected a number > 0 "
            f"and below the Nyquist frequency {nyquist:g} Hz of sampling.sample_rate_hz"
        )
    dist = v["disturbance"]
    if float(dist["corner_hz"]) >= nyquist:
        raise DesignError(
            f"{where}: disturbance.corner_hz = {dist['corner_hz']!r}: expected a number > 0 "
            f"and below the Nyquist frequency {nyquist:g} Hz of sampling.sample_rate_hz"
        )
    a = v["accel"]
    return Design(
        sampling=Sampling(float(s["sample_rate_hz"]), int(s["calibration_samples"])),
        filter=FilterDesign(float(f["crossover_hz"]), str(f["discretisation"])),
        accel=AccelConfig(int(a["full_scale_g"]), str(a["gravity_axis"]), float(a["gravity_m_s2"])),
        gyro=GyroConfig(float(v["gyro"]["full_scale_dps"])),
        mmc5633=MmcConfig(int(v["mmc5633"]["resolution_bits"])),
        bm1422=BmConfig(int(v["bm1422"]["resolution_bits"])),
        output=OutputConfig(str(v["output"]["azimuth_convention"])),
        earth_field=EarthField(
            float(v["earth_field"]["total_ut"]), float(v["earth_field"]["inclination_deg"])
        ),
        calibration=CalibrationMethods(
            str(v["calibration"]["magnetometer"]), str(v["calibration"]["accelerometer"])
        ),
        operating=Operating(**{k: float(x) for k, x in v["operating"].items()}),
        codegen=CodegenTargets(**{k: float(x) for k, x in v["codegen"].items()}),
        disturbance=MagDisturbance(
            float(dist["heading_rms_deg"]), float(dist["corner_hz"])
        ),
        ranges=_ranges(data, where),
        source=where,
        sha256=hashlib.sha256(text.encode("utf-8")).hexdigest(),
    )


def load_design(path: str | Path | None = None) -> Design:
    """Read and validate a design file (default: ``models/design.toml``)."""
    p = Path(path) if path is not None else DEFAULT_DESIGN_PATH
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise DesignError(f"{p}: cannot read design file: {exc.strerror}") from exc
    return parse_design(text, str(p))


def set_crossover_text(text: str, crossover_hz: float, where: str = "design.toml") -> str:
    """``text`` with filter.crossover_hz replaced, comments and layout kept (tomlkit).

    The result is validated like any design file: a crossover that is not allowed
    raises :class:`DesignError` naming it, and nothing is returned.
    """
    import tomlkit  # the one TOML library that round-trips comments and layout
    from tomlkit.exceptions import TOMLKitError

    try:
        doc = tomlkit.parse(text)
    except TOMLKitError as exc:
        raise DesignError(f"{where}: not valid TOML: {exc}") from exc
    table = doc.get("filter")
    if not isinstance(table, dict) or "crossover_hz" not in table:
        raise DesignError(f"{where}: missing key filter.crossover_hz")
    table["crossover_hz"] = float(crossover_hz)
    out = tomlkit.dumps(doc)
    parse_design(out, where)
    return out


def write_crossover(path: str | Path, crossover_hz: float) -> tuple[float, float]:
    """Set filter.crossover_hz in a design file in place; returns (old, new) [Hz]."""
    p = Path(path)
    old = load_design(p)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:  # pragma: no cover - load_design read it just now
        raise DesignError(f"{p}: cannot read design file: {exc.strerror}") from exc
    new_text = set_crossover_text(text, crossover_hz, str(p))
    p.write_text(new_text, encoding="utf-8", newline="")
    return old.filter.crossover_hz, float(crossover_hz)
