"""``inclino cosim``: the plant FMU and the controller FMU co-simulated with fmpy (L4).

The master steps both FMUs at the sample period. Per sample ``k`` (time
``t_k``): the plant's outputs are sample ``k``'s raw counts; they are set as the
controller's inputs; one controller step computes sample ``k``; the plant
steps on to ``t_(k+1)``. The controller's calibration values (its tunable
parameters) come, as on the device, from a calibration run before the
measurement: the plant FMU is run once alone, the device's calibration chain
(the generated C at L2: accumulators, min/max, finalize blocks, and the
host-side fits of models/fits.py) turns its raw streams into parameters
(:func:`calibration`), and they are set into the controller before its
initialization. An SSP file (:func:`write_ssp`) describes the connection and
carries that calibration (a parameter binding of the controller to
``resources/calibration.ssv``), so any SSP importer runs the controller
calibrated; :func:`write_start_values` writes the same values for
``fmpy simulate --start-values`` and :func:`write_raw_csv` the plant's counts as
its ``--input-file``.
"""

from __future__ import annotations

import csv
import dataclasses
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np
from inclino.codegen.ir import BlockIR
from inclino.models.design import Design
from inclino.models.plant.scenario import PlantRun
from inclino.models.system import system
from numpy.typing import NDArray

from .fmu_build import FmuError
from .fmu_controller import RAW_CHANNELS, per_sample_instances
from .fmu_slave import IntPort, RealPort, Slave
from .levels import StepFn, resolve_params, run_chain

Progress = Callable[[str], None]


def calibration(
    design: Design, irs: list[BlockIR], plant: PlantRun, step_for: Callable[[BlockIR], StepFn]
) -> dict[str, dict[str, int]]:
    """Raw parameters of every per-sample instance, from the run's calibration phases."""
    insts = {i.name: i for i in system(design)}
    run_by_fmu = {i.name for i in per_sample_instances(design)}
    cal_irs = [ir for ir in irs if insts[ir.instance].phase != "sample"]
    chain = run_chain(design, cal_irs, plant, step_for=step_for)
    signals = {f"{n}.{k}": v for n, r in chain.runs.items() for k, v in r.outputs.items()}
    fits: dict[str, dict[str, float] | None] = {}
    notes: list[str] = []
    return {
        ir.instance: resolve_params(design, plant, insts[ir.instance], ir, signals, fits, notes)
        for ir in irs
        if ir.instance in run_by_fmu
    }


def calibration_keys(
    design: Design, irs: list[BlockIR], plant: PlantRun, step_for: Callable[[BlockIR], StepFn]
) -> dict[str, int]:
    """:func:`calibration` keyed "instance.parameter" (what the device's `w` takes)."""
    cal = calibration(design, irs, plant, step_for)
    return {f"{i}.{p}": v for i, ps in cal.items() for p, v in ps.items()}


def physical_params(irs: list[BlockIR], raw: Mapping[str, Mapping[str, int]]) -> dict[str, float]:
    """The controller FMU's parameter values: raw times LSB (exact, so the FMU gets raw back)."""
    by = {ir.instance: ir for ir in irs}
    out: dict[str, float] = {}
    for inst, params in raw.items():
        sig = {s.name: s for s in by[inst].params}
        for name, r in params.items():
            out[f"{inst}.{name}"] = float(r) * sig[name].fmt.scale
    return out


def raw_inputs(plant: PlantRun) -> dict[str, NDArray[np.int64]]:
    arrays = {"accel": plant.accel_raw, "gyro": plant.gyro_raw, "mmc": plant.mmc_raw,
              "bm": plant.bm_raw}
    return {f"raw.{p}_{a}": arrays[p][:, i].astype(np.int64)
            for p in arrays for i, a in enumerate("xyz")}


def output_names(slave: Slave) -> tuple[list[str], list[str]]:
    reals = [v.name for v in slave.md.modelVariables
             if v.causality == "output" and v.type == "Real"]
    ints = [v.name for v in slave.md.modelVariables
            if v.causality == "output" and v.type == "Integer"]
    return reals, ints


def run_controller(
    fmu: Path, raw: Mapping[str, NDArray[np.int64]], params: Mapping[str, float]
) -> dict[str, NDArray[np.float64] | NDArray[np.int64]]:
    """The controller FMU alone on given raw series: every output, one row per sample."""
    n = len(next(iter(raw.values())))
    with Slave(fmu, "controller") as s:
        h = float(s.vars["sample_period_s"].start)
        s.start(dict(params))
        reals, ints = output_names(s)
        inp = IntPort(s, list(RAW_CHANNELS))
        rout, iout = RealPort(s, reals), IntPort(s, ints)
        cols = [np.asarray(raw[c]).tolist() for c in RAW_CHANNELS]
        rv = np.empty((n, len(reals)))
        iv = np.empty((n, len(ints)), dtype=np.int64)
        for k in range(n):
            inp.set([col[k] for col in cols])
            s.step(k * h, h)
            rv[k] = rout.get()
            iv[k] = iout.get()
    out: dict[str, NDArray[np.float64] | NDArray[np.int64]] = {}
    out.update({nm: rv[:, j] for j, nm in enumerate(reals)})
    out.update({nm: iv[:, j] for j, nm in enumerate(ints)})
    return out


def run_plant_fmu(
    fmu: Path, params: Mapping[str, float] | None = None
) -> dict[str, NDArray[np.int64] | NDArray[np.float64]]:
    """The plant FMU alone over its whole run: raw counts and truth per sample."""
    with Slave(fmu, "plant") as s:
        h = float(s.vars["sample_period_s"].start)
        n = round(float(s.md.defaultExperiment.stopTime) / h) + 1
        s.start(dict(params) if params else None)
        raw = IntPort(s, list(RAW_CHANNELS))
        truth = RealPort(s, ["truth.azimuth_deg", "truth.tilt_deg"])
        rv = np.empty((n, len(RAW_CHANNELS)), dtype=np.int64)
        tv = np.empty((n, 2))
        for k in range(n):
            rv[k] = raw.get()
            tv[k] = truth.get()
            if k + 1 < n:
                s.step(k * h, h)
    out: dict[str, NDArray[np.int64] | NDArray[np.float64]] = {
        c: rv[:, j] for j, c in enumerate(RAW_CHANNELS)}
    out["truth.azimuth_deg"] = tv[:, 0]
    out["truth.tilt_deg"] = tv[:, 1]
    return out


@dataclasses.dataclass
class CosimResult:
    time_s: NDArray[np.float64]
    plant: dict[str, NDArray[np.int64] | NDArray[np.float64]]
    controller: dict[str, NDArray[np.float64] | NDArray[np.int64]]
    params: dict[str, float]


def cosimulate(
    plant_fmu: Path, controller_fmu: Path, params: Mapping[str, float],
    progress: Progress | None = None,
) -> CosimResult:
    """Both FMUs stepped together at the sample period, plant outputs -> controller inputs."""
    say = progress or (lambda _m: None)
    with Slave(plant_fmu, "plant") as p, Slave(controller_fmu, "controller") as c:
        h = float(c.vars["sample_period_s"].start)
        hp = float(p.vars["sample_period_s"].start)
        if h != hp:
            raise FmuError(f"{plant_fmu.name} steps {hp!r} s, {controller_fmu.name} {h!r} s: "
                           "they must share the sample period")
        n = round(float(p.md.defaultExperiment.stopTime) / h) + 1
        p.start()
        c.start(dict(params))
        p_raw = IntPort(p, list(RAW_CHANNELS))
        p_truth = RealPort(p, ["truth.azimuth_deg", "truth.tilt_deg"])
        c_raw = IntPort(c, list(RAW_CHANNELS))
        reals, ints = output_names(c)
        c_r, c_i = RealPort(c, reals), IntPort(c, ints)
        rv = np.empty((n, len(RAW_CHANNELS)), dtype=np.int64)
        tv = np.empty((n, 2))
        cr = np.empty((n, len(reals)))
        ci = np.empty((n, len(ints)), dtype=np.int64)
        step = max(1, n // 10)
        for k in range(n):
            t = k * h
            counts = p_raw.get()
            rv[k] = counts
            tv[k] = p_truth.get()
            c_raw.set(counts)
            c.step(t, h)
            cr[k] = c_r.get()
            ci[k] = c_i.get()
            if k + 1 < n:
                p.step(t, h)
            if k % step == 0:
                say(f"cosim: sample {k} of {n}")
    plant: dict[str, NDArray[np.int64] | NDArray[np.float64]] = {
        ch: rv[:, j] for j, ch in enumerate(RAW_CHANNELS)}
    plant["truth.azimuth_deg"] = tv[:, 0]
    plant["truth.tilt_deg"] = tv[:, 1]
    ctrl: dict[str, NDArray[np.float64] | NDArray[np.int64]] = {}
    ctrl.update({nm: cr[:, j] for j, nm in enumerate(reals)})
    ctrl.update({nm: ci[:, j] for j, nm in enumerate(ints)})
    return CosimResult(np.arange(n) * h, plant, ctrl, dict(params))


def write_csv(res: CosimResult, path: Path) -> Path:
    """One row per sample: time, the plant's raw counts and truth, every controller output."""
    path.parent.mkdir(parents=True, exist_ok=True)
    cols: list[tuple[str, NDArray[np.float64] | NDArray[np.int64]]] = [("time", res.time_s)]
    cols += [(f"plant.{k}", v) for k, v in res.plant.items()]
    cols += [(f"controller.{k}", v) for k, v in res.controller.items()]
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow([c for c, _ in cols])
        lists = [v.tolist() for _, v in cols]
        for row in zip(*lists, strict=True):
            w.writerow([repr(x) if isinstance(x, float) else x for x in row])
    return path


#: the controller's parameter set inside the SSP (SSP 1.0 .ssv)
SSV_NAME = "calibration.ssv"


def _xml(text: object) -> str:
    return (str(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            .replace('"', "&quot;"))


def _ssd_component(name: str, fmu: Path, kind: str, bindings: str = "") -> str:
    """One FMU component of the .ssd with a connector of ``kind`` per raw channel."""
    connectors = "\n".join(f'          <ssd:Connector name="{c}" kind="{kind}"><ssc:Integer/>'
                            "</ssd:Connector>" for c in RAW_CHANNELS)
    return (f'      <ssd:Component name="{name}" type="application/x-fmu-sharedlibrary"\n'
            f'          source="resources/{fmu.name}">\n'
            "        <ssd:Connectors>\n"
            f"{connectors}\n"
            "        </ssd:Connectors>\n"
            f"{bindings}"
            "      </ssd:Component>")


def write_ssv(path: Path, params: Mapping[str, float], name: str = "calibration") -> Path:
    """An SSP 1.0 parameter set (.ssv): every controller parameter, by variable name."""
    rows = "\n".join(f'    <ssv:Parameter name="{_xml(k)}"><ssv:Real value="{float(v)!r}"/>'
                     "</ssv:Parameter>" for k, v in params.items())
    text = f"""<?xml version="1.0" encoding="UTF-8"?>
<!-- Generated by inclino (verification/cosim.py): the controller's calibration, each
     value in its unit (the raw value in its format times its LSB, exact). -->
<ssv:ParameterSet version="1.0" name="{_xml(name)}"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssv:Parameters>
{rows}
  </ssv:Parameters>
</ssv:ParameterSet>
"""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def write_ssd(path: Path, plant_fmu: Path, controller_fmu: Path, period_s: float,
              stop_s: float, calibrated: bool = True) -> Path:
    """An SSP 1.0 system structure (SystemStructure.ssd) of the connection.

    ``calibrated``: the controller binds ``resources/calibration.ssv`` (:func:`write_ssv`).
    """
    conns = "\n".join(
        f'        <ssd:Connection startElement="plant" startConnector="{c}" '
        f'endElement="controller" endConnector="{c}"/>' for c in RAW_CHANNELS)
    bindings = ("        <ssd:ParameterBindings>\n"
                f'          <ssd:ParameterBinding source="resources/{SSV_NAME}"/>\n'
                "        </ssd:ParameterBindings>\n") if calibrated else ""
    text = f"""<?xml version="1.0" encoding="UTF-8"?>
<!-- Generated by inclino (verification/cosim.py); the plant FMU's raw counts feed the
     controller FMU's inputs, both stepped at {period_s!r} s; the controller's
     calibration is bound from resources/{SSV_NAME}. -->
<ssd:SystemStructureDescription version="1.0" name="inclino_cosim"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription">
  <ssd:System name="inclino">
    <ssd:Elements>
{_ssd_component("plant", plant_fmu, "output")}
{_ssd_component("controller", controller_fmu, "input", bindings)}
    </ssd:Elements>
    <ssd:Connections>
{conns}
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0.0" stopTime="{stop_s!r}"/>
</ssd:SystemStructureDescription>
"""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def write_ssp(path: Path, plant_fmu: Path, controller_fmu: Path, period_s: float,
              params: Mapping[str, float], stop_s: float) -> Path:
    """An SSP 1.0 package: SystemStructure.ssd, both FMUs and the calibration (.ssv)."""
    import tempfile
    import zipfile

    with tempfile.TemporaryDirectory() as tmp:
        ssd = write_ssd(Path(tmp) / "SystemStructure.ssd", plant_fmu, controller_fmu, period_s,
                        stop_s)
        ssv = write_ssv(Path(tmp) / SSV_NAME, params)
        path.parent.mkdir(parents=True, exist_ok=True)
        with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.write(ssd, "SystemStructure.ssd")
            zf.write(ssv, f"resources/{SSV_NAME}")
            zf.write(plant_fmu, f"resources/{plant_fmu.name}")
            zf.write(controller_fmu, f"resources/{controller_fmu.name}")
    return path


def write_start_values(path: Path, params: Mapping[str, float]) -> Path:
    """The calibration as ``fmpy simulate --start-values`` pairs, one ``name value`` a line.

    ``fmpy simulate build/fmu/controller.fmu --input-file RAW.csv
    --start-values $(cat THIS)`` runs the controller calibrated.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(f"{k} {float(v)!r}\n" for k, v in params.items()),
                    encoding="utf-8")
    return path


def write_raw_csv(path: Path, res: CosimResult) -> Path:
    """The plant's raw counts per sample as an ``fmpy simulate --input-file`` CSV."""
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = [np.asarray(res.plant[c]).tolist() for c in RAW_CHANNELS]
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["time", *RAW_CHANNELS])
        for k, t in enumerate(res.time_s.tolist()):
            w.writerow([repr(t), *(col[k] for col in cols)])
    return path


def expected_outputs(
    chain_runs: Mapping[str, object], irs: list[BlockIR]
) -> dict[str, NDArray[np.float64] | NDArray[np.int64]]:
    """L2's per-sample outputs in the FMU's terms (raw x LSB; angles also as BAM16)."""
    out: dict[str, NDArray[np.float64] | NDArray[np.int64]] = {}
    for ir in irs:
        run = chain_runs.get(ir.instance)
        if run is None:
            continue
        for s in ir.outputs:
            raw = np.asarray(run.outputs[s.name], dtype=np.int64)  # type: ignore[attr-defined]
            out[f"{ir.instance}.{s.name}"] = raw.astype(np.float64) * s.fmt.scale
            if s.modular:
                out[f"{ir.instance}.{s.name}_bam16"] = raw >> (s.fmt.bits - 16)
    return out


def first_mismatch(
    got: Mapping[str, NDArray[np.float64] | NDArray[np.int64]],
    want: Mapping[str, NDArray[np.float64] | NDArray[np.int64]],
) -> list[str]:
    """Per name: where the two first differ (bit for bit), or that one lacks it."""
    bad: list[str] = []
    for name, w in want.items():
        g = got.get(name)
        if g is None:
            bad.append(f"{name}: missing")
            continue
        if g.shape != w.shape:
            bad.append(f"{name}: {g.shape[0]} samples, expected {w.shape[0]}")
            continue
        diff = np.flatnonzero(~((g == w) | (np.isnan(g.astype(float)) & np.isnan(w.astype(float)))))
        if diff.size:
            k = int(diff[0])
            bad.append(f"{name}: first differs at sample {k}: {g[k]!r} != {w[k]!r} "
                       f"({diff.size} samples differ)")
    return bad


@dataclasses.dataclass
class ScenarioRun:
    result: CosimResult
    plant_fmu: Path
    controller_fmu: Path
    checks: dict[str, list[str]]  # what was compared -> mismatches (empty: equal)


def run_scenario(
    design: Design, scenario: str, fmu_dir: Path, seed: int | None = None, check: bool = True,
    rebuild_controller: bool = True, progress: Progress | None = None, fmi3: bool = False,
) -> ScenarioRun:
    """Build the FMUs, calibrate on the plant FMU's run, co-simulate; optionally compare.

    ``check``: the plant FMU's raw streams against ``run_plant`` (what ``inclino
    simulate`` runs) for the same seed, and the controller FMU's outputs in the
    co-simulation against L2 (the generated C through ctypes) on those raw inputs,
    both bit for bit; with ``fmi3`` also the FMI 3.0 controller alone on those raw
    inputs against L2 (its binary angles in their own types).
    """
    from inclino.codegen.clib import CBlock, build_library
    from inclino.codegen.generate import export
    from inclino.models.plant.scenario import load_scenario, run_plant

    import inclino

    from .fmu_controller import build_controller
    from .fmu_plant import build_plant

    say = progress or (lambda _m: None)
    sc = load_scenario(scenario)
    ctrl = fmu_dir / "controller.fmu"
    if rebuild_controller or not ctrl.is_file():
        say(f"building {ctrl}")
        build_controller(design, fmu_dir)
    say(f"building the plant FMU of {sc.name}")
    pfmu = build_plant(design, sc, fmu_dir, seed)
    say("lowering the models for L2 (the calibration chain)")
    irs = export(design).irs
    lib = build_library(inclino.REPO_ROOT / "generated", fmu_dir / "l2")
    blocks = {ir.instance: CBlock(lib, ir) for ir in irs}

    def step_for(ir: BlockIR) -> StepFn:
        return blocks[ir.instance].step

    say("calibration run: the plant FMU alone")
    alone = run_plant_fmu(pfmu)
    ref = run_plant(sc, design, seed)
    arr = {p: np.column_stack([alone[f"raw.{p}_{a}"] for a in "xyz"])
           for p in ("accel", "gyro", "mmc", "bm")}
    fmu_plant = dataclasses.replace(ref, accel_raw=arr["accel"], gyro_raw=arr["gyro"],
                                    mmc_raw=arr["mmc"], bm_raw=arr["bm"])
    params = physical_params(irs, calibration(design, irs, fmu_plant, step_for))
    say("co-simulation")
    res = cosimulate(pfmu, ctrl, params, progress=say)
    checks: dict[str, list[str]] = {}
    if check:
        say("L2 on the same raw inputs")
        checks["plant FMU = inclino simulate (raw counts)"] = first_mismatch(
            {k: v for k, v in res.plant.items() if k.startswith("raw.")}, raw_inputs(ref))
        chain = run_chain(design, irs, fmu_plant, step_for=step_for)
        run_by_fmu = {i.name for i in per_sample_instances(design)}
        runs = {k: v for k, v in chain.runs.items() if k in run_by_fmu}
        want = expected_outputs(runs, irs)
        checks["controller FMU = L2 (every output)"] = first_mismatch(res.controller, want)
        if fmi3:
            from .fmu_controller3 import build_controller3, run_controller3

            say("the FMI 3.0 controller on the same raw inputs")
            got3, _ = run_controller3(build_controller3(design, fmu_dir),
                                      {k: v for k, v in res.plant.items()
                                       if k.startswith("raw.")}, params)
            want3 = {k: v for k, v in want.items() if not k.endswith("_bam16")}
            want3 |= {f"{ir.instance}.{s.name}_bam": np.asarray(runs[ir.instance].outputs[s.name])
                      for ir in irs if ir.instance in runs for s in ir.outputs if s.modular}
            checks["controller FMU, FMI 3.0 = L2 (every output)"] = first_mismatch(got3, want3)
    return ScenarioRun(res, pfmu, ctrl, checks)
