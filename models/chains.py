"""The signal chains the firmware runs: which outputs each command and mode reads.

A chain is a set of outputs of models/system.py's signal flow under stable names
(the names the firmware prints and the C fields it reads): the code generator
(codegen/chains.py) takes every instance those outputs need, in data-flow order,
and emits one C function per chain (``inc_chain_<name>_step``, and for a
calibration batch ``_finish``). So what a command or battery mode computes is
decided here and by design.toml, never in firmware/app: switching
``[calibration]`` changes which instances a chain holds
(:func:`inclino.models.system.accel_calibration`, ``mag_calibration``), and the
device runs the new path after ``inclino generate`` with no edit of the
application.

Kinds:

* ``sample``: every sample runs the chain's instances; its outputs are one CSV row
  (terminal streams e, j, m, n, the batches c, d, h, i, l) or the value a battery
  mode logs (compass, gyro_azimuth, tilt).
* ``batch``: a calibration batch (k, a, b, f, g and the gyro offsets at rest of
  battery operation). Its per-sample instances (the accumulators, and whatever
  its CSV rows show) run every sample; ``_finish`` runs its per-batch instances
  once on the accumulators' last outputs, and writes every parameter of the
  system that is wired to one of their outputs (models/system.py) into the
  parameter set. ``results`` are what the command prints after the batch.

States start by the one start rule of models/system.py (``Instance.initial_from``):
a state starts from the first value of the signal named there when the chain
computes that signal, else from its ``initial_state`` (the gyro azimuth mode has
no magnetometer, so its integrator starts at 0: "no reference to north",
SYSTEM.md 3.3 as the device describes it).
"""

from __future__ import annotations

from dataclasses import dataclass

from .design import Design
from .system import accel_calibration, mag_calibration, system


@dataclass(frozen=True)
class Output:
    """One value a chain exposes.

    Attributes:
        name: the C field and CSV column / result key, stable across designs.
        signal: "instance.output" or "raw.<channel>" of models/system.py.
        bam16: the value as a 16-bit binary angle (a 32-bit angle rounded to its
            top 16 bits, ties up; the wrap at 360 deg is free): what the log stores.
    """

    name: str
    signal: str
    bam16: bool = False


@dataclass(frozen=True)
class Chain:
    """A generated chain.

    Attributes:
        name: C name stem ``inc_chain_<name>``.
        purpose: one line: which command or mode runs it.
        kind: "sample" or "batch".
        outputs: per-sample outputs (a CSV row, a logged value).
        results: batch only: the values printed after the batch (outputs of its
            per-batch instances, or the last per-sample outputs).
        sensors: which parts the chain reads, derived from its raw channels.
    """

    name: str
    purpose: str
    kind: str
    outputs: tuple[Output, ...]
    results: tuple[Output, ...] = ()

    def signals(self) -> list[str]:
        return [o.signal for o in (*self.outputs, *self.results)]


AXES = "xyz"


def _axes(name: str, signal: str, axes: str = AXES) -> tuple[Output, ...]:
    """``name`` and ``signal`` with ``{a}`` for each axis."""
    return tuple(Output(name.format(a=a), signal.format(a=a)) for a in axes)


def _mag_chains(design: Design, part: str, letters: str) -> list[Chain]:
    """The five commands of one magnetometer (SYSTEM.md 3.2 a..e, f..j)."""
    cal = mag_calibration(design, part)
    raw = _axes("m{a}_raw", f"raw.{part}_{{a}}")
    hi = _axes("m{a}_hi", f"{part}_hard_iron_apply.m{{a}}_cal_cnt")
    extremes = (
        *_axes("max_{a}", f"{part}_minmax.max_{{a}}_cnt"),
        *_axes("min_{a}", f"{part}_minmax.min_{{a}}_cnt"),
    )
    a, b, c, d, e = letters
    return [
        Chain(f"{part}_hard_iron", f"command {a}: hard-iron offsets (1.11) over a turn",
              "batch", raw,
              (*extremes, *_axes("offset_{a}", f"{part}_hard_iron.offset_{{a}}_cnt"))),
        Chain(f"{part}_soft_iron", f"command {b}: per-axis soft-iron scales (1.19)..(1.21)",
              "batch", hi,
              (*extremes, *_axes("scale_{a}", f"{part}_soft_iron.scale_{{a}}", "xy"))),
        Chain(f"{part}_hard_iron_check", f"command {c}: raw and hard-iron corrected (1.12)",
              "sample", raw + hi),
        Chain(f"{part}_calibrated", f"command {d}: calibrated counts ({cal})", "sample",
              _axes("m{a}_cal", f"{cal}.m{{a}}_cal_cnt")),
        Chain(f"{part}_compass", f"command {e}: calibrated x, y and the azimuth (2.12)",
              "sample",
              (*_axes("m{a}_cal", f"{cal}.m{{a}}_cal_cnt", "xy"),
               Output("azimuth_deg", f"{part}_azimuth.azimuth_deg"))),
    ]


def chains(design: Design) -> list[Chain]:
    """Every chain the firmware runs, for the design's calibration path."""
    acal = accel_calibration(design)
    araw = _axes("a{a}_raw", "raw.accel_{a}")
    graw = _axes("g{a}_raw", "raw.gyro_{a}")
    acc = _axes("a{a}_cal", f"{acal}.a{{a}}_cal_cnt")
    gcal = _axes("g{a}_cal", "gyro_offset_apply.g{a}_cal_cnt")
    gyro_offsets = _axes("gyro_offset_{a}", "gyro_offset_finalize.g{a}_offset_cnt")
    out = [
        *_mag_chains(design, "mmc", "abcde"),
        *_mag_chains(design, "bm", "fghij"),
        Chain("imu_offsets", "command k: accelerometer and gyro offsets at rest (1.4) (1.8)",
              "batch", araw + graw,
              (*_axes("accel_offset_{a}", "accel_offset_finalize.a{a}_offset_cnt"),
               *gyro_offsets)),
        Chain("imu_calibrated", "command l: raw and calibrated IMU counts", "sample",
              araw + acc + graw + gcal),
        Chain("tilt", "command m and the tilt mode: calibrated counts and tilt (2.7)",
              "sample", (*acc, Output("tilt_deg", "attitude.tilt_deg"))),
        Chain("azimuth", "command n: filter, MMC, gyro and tilt-compensated azimuths",
              "sample",
              (Output("cf_azimuth_deg", "comp_filter.azimuth_deg"),
               Output("mmc_azimuth_deg", "mmc_azimuth.azimuth_deg"),
               Output("gyro_rect_deg", "gyro_rect.azimuth_deg"),
               Output("gyro_trap_deg", "gyro_trap.azimuth_deg"),
               Output("tilt_heading_deg", "tilt_heading.azimuth_deg"))),
        Chain("gyro_offsets", "battery start: gyro offsets at rest (1.8)", "batch", graw,
              gyro_offsets),
        Chain("compass", "battery compass mode: the filter azimuth (4.8), logged", "sample",
              (Output("value", "comp_filter.azimuth_deg", bam16=True),)),
        Chain("gyro_azimuth", "battery gyro-azimuth mode: rectangle integration (2.9), "
              "logged", "sample", (Output("value", "gyro_rect.azimuth_deg", bam16=True),)),
        Chain("tilt_mode", "battery tilt mode: the tilt (2.7), logged", "sample",
              (Output("value", "attitude.tilt_deg", bam16=True),)),
        device_chain(design),
    ]
    return out


def device_chain(design: Design) -> Chain:
    """Every per-sample output of the design's path: processor-in-the-loop (command t)
    and the controller FMU run this chain."""
    cal = {p: mag_calibration(design, p) for p in ("mmc", "bm")}
    path = {accel_calibration(design), *cal.values()}
    skip = {"accel_offset_apply", "accel_calibrate", "mmc_calibrate", "bm_calibrate",
            "mmc_calibrate_matrix", "bm_calibrate_matrix"} - path
    outs: list[Output] = []
    for inst in system(design):
        if inst.phase != "sample" or inst.name in skip:
            continue
        for o in inst.block.outputs:
            outs.append(Output(f"{inst.name}_{o}", f"{inst.name}.{o}"))
    return Chain("device", "command t (processor in the loop) and the controller FMU: "
                 "every per-sample output of the design's path", "sample", tuple(outs))


def chain(design: Design, name: str) -> Chain:
    """One chain by name; an unknown name lists the known ones."""
    found = {c.name: c for c in chains(design)}
    if name not in found:
        raise KeyError(f"unknown chain {name!r}; known: {', '.join(found)}")
    return found[name]
