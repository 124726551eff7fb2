"""``inclino generate``: design.toml + models -> generated/ (C, headers, manifest).

The whole export is a pure function of design.toml, the model sources, the
templates and the generator: files are written in a fixed order, with no dates,
paths or machine facts in them, so regenerating gives byte-identical files.
"""

from __future__ import annotations

import functools
import hashlib
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from inclino.models.catalog import block_sources
from inclino.models.design import Design
from inclino.models.plant.scenario import list_scenarios, load_scenario, run_plant
from inclino.models.system import FreeParameter, Instance, check_design_ranges, raw_sources, system
from inclino.models.system_run import run_system

import inclino

from . import checks, kernels
from .chains import render_chains
from .emit import block_data, defaults_data, environment, shared_data
from .formats import lower_instance, signals_of, source_signal
from .ir import BlockIR, Signal
from .share import SharedStep, shared_steps

GENERATOR_VERSION = inclino.__version__
DEFAULT_OUT = inclino.REPO_ROOT / "generated"
#: folders whose sources enter the manifest's input hash: what generation reads
#: (codegen/ holds the verbatim runtime, codegen/runtime/)
_HASHED = ("models", "codegen", "templates/c")


@dataclass
class Export:
    irs: list[BlockIR]
    files: dict[str, str]  # file name -> text


def inputs_hash(design: Design) -> str:
    """sha256 over design.toml and every model, generator and template source file."""
    h = hashlib.sha256()
    h.update(design.sha256.encode())
    root = inclino.REPO_ROOT
    for folder in _HASHED:
        for p in sorted((root / folder).rglob("*")):
            if p.is_file() and p.suffix in (".py", ".j2", ".toml", ".h", ".c") \
                    and "tests" not in p.parts:
                h.update(p.relative_to(root).as_posix().encode())
                h.update(p.read_bytes())
    return h.hexdigest()


@functools.lru_cache(maxsize=8)
def simulation_ranges(design: Design) -> dict[str, tuple[float, float]]:
    """Min and max of every signal of the float model over every bundled scenario."""
    ranges: dict[str, tuple[float, float]] = {}
    for name in list_scenarios():
        run = run_system(design, run_plant(load_scenario(name), design))
        for key, v in run.signals.items():
            if v.size == 0 or key.startswith("raw."):
                continue
            # 7 significant digits: the manifest must not depend on the last bits
            # of a libm result
            lo, hi = (float(f"{float(np.min(v)):.7g}"), float(f"{float(np.max(v)):.7g}"))
            if key in ranges:
                lo, hi = min(lo, ranges[key][0]), max(hi, ranges[key][1])
            ranges[key] = (lo, hi)
    return ranges


def lower_system(design: Design, progress: Callable[[str], None] | None = None) -> list[BlockIR]:
    """Formats and IR for every instance, in data-flow order."""
    check_design_ranges(design)
    if progress:
        progress("simulation ranges: every scenario through the float model")
    sim = simulation_ranges(design)
    upstream: dict[str, Signal] = {n: source_signal(n, s) for n, s in raw_sources(design).items()}
    irs = []
    insts = system(design)
    for k, inst in enumerate(insts, start=1):
        if progress:
            progress(f"[{k}/{len(insts)}] {inst.name}")
        ir = lower_instance(design, inst, upstream, sim)
        upstream.update(signals_of(ir))
        irs.append(ir)
    return irs


def _signal_json(s: Signal) -> dict[str, object]:
    d: dict[str, object] = {
        "name": s.name,
        "unit": s.unit,
        "format": s.fmt.to_json(),
        "range": [s.lo, s.hi],
        "binary_angle": s.modular,
    }
    if s.role == "output":
        d["error_bound"] = s.error
    if s.design_range is not None:
        d["design_range"] = list(s.design_range)
    if s.derived_range is not None:
        d["derived_range"] = list(s.derived_range)
    if s.sim_range is not None:
        d["simulation_range"] = list(s.sim_range)
    if s.saturated:
        d["saturated"] = True
    if s.default is not None:
        d["default"] = s.default
    return d


def _block_json(ir: BlockIR, inst: Instance, shared: SharedStep | None) -> dict[str, object]:
    """One instance's manifest entry: files, functions, signals with their sources."""
    files = [f"inc_{ir.instance}.h", f"inc_{ir.instance}.c"]
    if shared is not None:
        files += [f"inc_{shared.name}.h", f"inc_{shared.name}.c"]

    def param_source(name: str) -> str:
        ref = inst.parameters[name]
        return ref if isinstance(ref, str) else "free"

    return {
        "instance": ir.instance,
        "block": ir.block,
        "equations": list(ir.equations),
        "summary": ir.summary,
        "runs": ir.runs,
        "files": files,
        "functions": {
            "init": f"inc_{ir.instance}_init" if ir.states else None,
            "step": f"inc_{ir.instance}_step",
        }
        | ({"shared_step": f"inc_{shared.name}_step"} if shared else {}),
        "inputs": [_signal_json(s) | {"source": inst.inputs[s.name]} for s in ir.inputs],
        "params": [_signal_json(s) | {"source": param_source(s.name)} for s in ir.params],
        "states": [
            _signal_json(s)
            | {"initial": inst.initial_state.get(o, 0.0)}
            | ({"initial_from": inst.initial_from[o]} if o in inst.initial_from else {})
            for o, s in zip(ir.state_pairs, ir.states, strict=True)
        ],
        "outputs": [_signal_json(s) for s in ir.outputs],
        "operating": ir.operating,
        # the most steps after init the state ranges hold for (None: any)
        **({"max_steps": inst.max_steps} if inst.max_steps is not None else {}),
        "ops": len(ir.ops),
        "kernels": sorted(ir.kernels),
        "notes": ir.notes,
    }


def manifest(design: Design, irs: list[BlockIR], insts: list[Instance],
             steps: Sequence[SharedStep] = ()) -> dict[str, object]:
    by_name = {i.name: i for i in insts}
    step_of = {name: st for st in steps for name in st.instances}
    blocks = [_block_json(ir, by_name[ir.instance], step_of.get(ir.instance)) for ir in irs]
    return {
        "generator": "inclino",
        "generator_version": GENERATOR_VERSION,
        "design_file": "models/design.toml",
        "design_sha256": design.sha256,
        "inputs_sha256": inputs_hash(design),
        "sample_rate_hz": design.sampling.sample_rate_hz,
        "crossover_hz": design.filter.crossover_hz,
        "discretisation": design.filter.discretisation,
        "azimuth_convention": design.output.azimuth_convention,
        "error_targets": {
            "angle_deg": design.codegen.angle_error_deg,
            "count": design.codegen.count_error,
            "rate_dps": design.codegen.rate_error_dps,
            "scale": design.codegen.scale_error,
        },
        "error_horizon_s": design.operating.error_horizon_s,
        "range_margin": design.codegen.range_margin,
        "runtime_sha256": kernels.runtime_hashes(),
        "warnings": [w for ir in irs for w in ir.warnings],
        "kernels": {
            "atan2_bam16_error_deg": kernels.ATAN2_BAM16_ERROR_BOUND_DEG,
            "atan2_bam32_error_deg": kernels.ATAN2_BAM32_ERROR_BOUND_DEG,
            "atan2_method": "octant reduction, division-free reciprocal with "
            f"{kernels.ATAN2_ITERATIONS} Newton step(s), "
            f"{kernels.ATAN_TABLE_SEGMENTS}-segment arctangent table",
            "isqrt32": "floor, exact",
        },
        "blocks": blocks,
    }


def _block_files(design: Design, irs: list[BlockIR], insts: list[Instance],
                 steps: list[SharedStep]) -> tuple[dict[str, str], list[dict[str, Any]]]:
    """inc_<instance>.h/.c of every instance, inc_<shared>.h/.c of every shared step,
    and the default-parameter data of inc_defaults.c."""
    env = environment()
    sources = block_sources(design) | {i.block.name: i.block.source for i in insts
                                       if i.block.source}
    by_name = {i.name: i for i in insts}
    step_of = {name: st for st in steps for name in st.instances}
    files: dict[str, str] = {}
    defaults = []
    for ir in irs:
        inst = by_name[ir.instance]
        data = block_data(ir, sources[ir.block], inst.initial_state, step_of.get(ir.instance))
        ctx = {"b": data, "generator_version": GENERATOR_VERSION}
        files[f"inc_{ir.instance}.h"] = env.get_template("c/block.h.j2").render(**ctx)
        files[f"inc_{ir.instance}.c"] = env.get_template("c/block.c.j2").render(**ctx)
        free = {p: v.default for p, v in inst.parameters.items() if isinstance(v, FreeParameter)}
        dd = defaults_data(ir, {**inst.defaults, **free})
        if dd:
            defaults.append(dd)
    for st in steps:
        group = [ir for ir in irs if ir.instance in st.instances]
        ctx = {"b": shared_data(st, group, sources[st.block]),
               "generator_version": GENERATOR_VERSION}
        files[f"inc_{st.name}.h"] = env.get_template("c/shared.h.j2").render(**ctx)
        files[f"inc_{st.name}.c"] = env.get_template("c/shared.c.j2").render(**ctx)
    return files, defaults


def export(design: Design, progress: Callable[[str], None] | None = None) -> Export:
    """Everything generated/ holds, as text, without writing it."""
    insts = system(design)
    irs = lower_system(design, progress)
    steps = shared_steps(irs)
    env = environment()
    files: dict[str, str] = dict(kernels.render_runtime(GENERATOR_VERSION))
    block_files, defaults = _block_files(design, irs, insts, steps)
    files |= block_files
    common = {
        "generator_version": GENERATOR_VERSION,
        "design_file": "models/design.toml",
        "design_sha256": design.sha256,
    }
    files["inc_blocks.h"] = env.get_template("c/inc_blocks.h.j2").render(
        blocks=[ir.instance for ir in irs],
        summaries={ir.instance: ir.summary for ir in irs},
        **common,
    )
    files["inc_defaults.h"] = env.get_template("c/inc_defaults.h.j2").render(
        defaults=defaults, **common
    )
    files["inc_defaults.c"] = env.get_template("c/inc_defaults.c.j2").render(
        defaults=defaults, **common
    )
    files.update(checks.render(design, env, common))  # calibration checks (codegen/checks.py)
    chain_files, chain_section = render_chains(design, irs, env, common)
    files.update(chain_files)
    files["manifest.json"] = (
        json.dumps(manifest(design, irs, insts, steps) | {"chains": chain_section}, indent=2,
                   sort_keys=False) + "\n"
    )
    return Export(irs, dict(sorted(files.items())))


def write(exp: Export, out_dir: Path) -> list[Path]:
    """Write the export into ``out_dir``, removing generated files no longer produced."""
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in exp.files.items():
        p = out_dir / name
        p.write_text(text, encoding="utf-8", newline="\n")
        written.append(p)
    for p in out_dir.iterdir():
        if (
            p.is_file()
            and p.name not in exp.files
            and (p.name.startswith("inc_") or p.name == "manifest.json")
        ):
            p.unlink()
    return written
