"""The ``inclino`` command: one entry point, one subcommand per stage.

Errors of the pipeline's own layers (design file, scenarios, models) are printed
as one line naming what is wrong and where, without a traceback, and the command
exits with status 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

from . import __version__

if TYPE_CHECKING:
    from .models.design import Design


def _progress(quiet: bool) -> Callable[[str], None]:
    def say(msg: str) -> None:
        if not quiet:
            print(f"[inclino] {msg}", file=sys.stderr, flush=True)

    return say


def _load_design(path: str | None) -> Design:
    from .models.design import load_design

    return load_design(path)


def cmd_simulate(args: argparse.Namespace) -> int:
    from .models.simulate import simulate, summary, write_csv

    design = _load_design(args.design)
    say = _progress(args.quiet)
    frun = simulate(args.scenario, design, args.seed, progress=say)
    if args.out:
        path = write_csv(frun, args.out)
        say(f"wrote {path} ({frun.plant.trace.n} rows)")
    print(summary(frun))
    return 0


def cmd_scenarios(args: argparse.Namespace) -> int:
    from .models.plant.scenario import list_scenarios, load_scenario, run_plant

    design = _load_design(args.design)
    for name in list_scenarios():
        sc = load_scenario(name)
        tr = run_plant(sc, design).trace
        labels = ", ".join(dict.fromkeys(str(p) for p in tr.phase))
        print(f"{name:<17} {tr.n / tr.sample_rate_hz:6.1f} s {tr.n:6d} samples  [{labels}]")
        print(f"{'':<17} {sc.description}")
    return 0


def cmd_design(args: argparse.Namespace) -> int:
    from .models.complementary import design_coefficients
    from .models.filter_lti import discrete_paths, minus3db_hz

    d = _load_design(args.design)
    c = design_coefficients(d)
    from_mag, _ = discrete_paths(c.crossover_hz, c.dt_s, c.method)
    print(f"design file       {d.source}")
    print(f"sha256            {d.sha256}")
    print(f"sample rate       {d.sampling.sample_rate_hz:g} Hz (dt = {d.sampling.dt_s:g} s)")
    print(
        f"crossover         {d.filter.crossover_hz:g} Hz (tau = {d.filter.tau_s:.6g} s), "
        f"{d.filter.discretisation}"
    )
    print(
        f"filter step       b0 = {c.b0:.9g}  b1 = {c.b1:.9g}  g0 = {c.g0:.9g} s  "
        f"g1 = {c.g1:.9g} s  pole = {c.pole:.9g}"
    )
    print(f"-3 dB (discrete)  {minus3db_hz(from_mag):.6g} Hz")
    print(
        f"accel             +-{d.accel.full_scale_g} g, {d.accel.lsb_per_g:g} LSB/g, "
        f"FS_SEL {d.accel.fs_sel}; gravity axis {d.accel.gravity_axis}"
    )
    print(
        f"gyro              +-{d.gyro.full_scale_dps:g} dps, {d.gyro.lsb_per_dps:g} LSB/dps, "
        f"FS_SEL {d.gyro.fs_sel}"
    )
    print(
        f"MMC5633           {d.mmc5633.resolution_bits}-bit, "
        f"{d.mmc5633.counts_per_gauss:g} counts/G, zero {d.mmc5633.zero_field_count}"
    )
    print(f"BM1422            {d.bm1422.resolution_bits}-bit, {d.bm1422.lsb_per_ut:g} LSB/uT")
    print(f"azimuth           {d.output.azimuth_convention} convention")
    print(
        f"Earth field       {d.earth_field.total_ut:g} uT, dip {d.earth_field.inclination_deg:g}"
        f" deg (horizontal {d.earth_field.horizontal_ut:.2f} uT)"
    )
    return 0


def cmd_blocks(args: argparse.Namespace) -> int:
    from .models.catalog import all_blocks

    d = _load_design(args.design)
    for b in all_blocks(d):
        eq = " ".join(b.equations) or "-"
        print(f"{b.name:<28} {eq:<24} {b.summary}")
        if args.verbose:
            print(f"    inputs:  {', '.join(b.inputs)}")
            print(f"    outputs: {', '.join(b.outputs)}")
            if b.parameters:
                print(f"    params:  {', '.join(b.parameters)}")
            if b.states:
                print(f"    states:  {', '.join(f'{o} <- {i}' for o, i in b.states.items())}")
    return 0


def cmd_filter(args: argparse.Namespace) -> int:
    from .models.complementary import cf_coefficients
    from .models.filter_lti import (
        discrete_paths,
        gyro_bias_error_deg,
        heading_noise,
        mag_azimuth_noise_deg,
        minus3db_hz,
    )
    from .models.plant.sensors import IIM42652_GYRO_NOISE_DPS_RTHZ, MMC5633_NOISE_G_RMS

    d = _load_design(args.design)
    fc = args.crossover_hz if args.crossover_hz is not None else d.filter.crossover_hz
    method = args.method or d.filter.discretisation
    c = cf_coefficients(fc, d.sampling.dt_s, method)
    from_mag, _ = discrete_paths(fc, d.sampling.dt_s, method)
    h_gauss = d.earth_field.horizontal_ut / 100.0  # 1 G = 100 uT
    mag_deg = mag_azimuth_noise_deg(MMC5633_NOISE_G_RMS, h_gauss)
    noise = heading_noise(fc, d.sampling.dt_s, method, IIM42652_GYRO_NOISE_DPS_RTHZ, mag_deg)
    print(f"crossover {fc:g} Hz, {method}, dt {d.sampling.dt_s:g} s")
    print(f"  coefficients  b0={c.b0:.9g} b1={c.b1:.9g} g0={c.g0:.9g} g1={c.g1:.9g}")
    print(f"  -3 dB         {minus3db_hz(from_mag):.6g} Hz (discrete low-pass)")
    print(
        f"  heading noise {noise.total_deg:.4f} deg rms (gyro {noise.from_gyro_deg:.4f}, "
        f"MMC {noise.from_mag_deg:.4f}; MMC azimuth noise {mag_deg:.3f} deg per sample)"
    )
    print(f"  gyro bias     {gyro_bias_error_deg(fc, 0.1):.3f} deg steady error per 0.1 dps")
    return 0


def cmd_generate(args: argparse.Namespace) -> int:
    import difflib
    import time
    from pathlib import Path

    from .codegen.generate import DEFAULT_OUT, export, write

    d = _load_design(args.design)
    say = _progress(args.quiet)
    t0 = time.perf_counter()
    exp = export(d, progress=say)
    if args.check:
        out = Path(args.out) if args.out else DEFAULT_OUT
        stale = []
        for name, text in exp.files.items():
            p = out / name
            old = p.read_text(encoding="utf-8") if p.exists() else ""
            if old != text:
                stale.append(name)
                diff = difflib.unified_diff(
                    old.splitlines(True),
                    text.splitlines(True),
                    f"{p} (committed)",
                    f"{p} (regenerated)",
                    n=2,
                )
                sys.stdout.writelines(list(diff)[:60])
        extra = sorted(p.name for p in out.glob("inc_*") if p.name not in exp.files)
        for name in extra:
            print(f"{out / name}: no longer generated")
        if stale or extra:
            print(
                f"inclino: error: {out} differs from the models in {len(stale) + len(extra)} "
                "file(s); run `make generate` and commit the result",
                file=sys.stderr,
            )
            return 1
        print(f"{out}: up to date ({len(exp.files)} files)")
        return 0
    out = Path(args.out) if args.out else DEFAULT_OUT
    write(exp, out)
    dt = time.perf_counter() - t0
    print(f"generated {len(exp.irs)} blocks, {len(exp.files)} files into {out} in {dt:.2f} s")
    for w in (w for ir in exp.irs for w in ir.warnings):
        print(f"warning: {w}", file=sys.stderr)
    for ir in exp.irs:
        outs = ", ".join(
            f"{s.name} {s.fmt.describe().split(' ')[0]} <= {s.error:.3g} {s.unit}"
            for s in ir.outputs
        )
        print(f"  {ir.instance:<24} {len(ir.ops):3d} ops  {outs}")
    return 0


def cmd_verify(args: argparse.Namespace) -> int:
    import tempfile
    from pathlib import Path

    from .models.plant.scenario import list_scenarios, load_scenario
    from .verification.harness import format_table, short_scenarios, verify, write_json

    d = _load_design(args.design)
    say = _progress(args.quiet)
    if args.scenario:
        names = [load_scenario(s).name for s in args.scenario]
    elif args.short:
        names = short_scenarios(d)
    else:
        names = list_scenarios()
    l3 = {"auto": None, "yes": True, "no": False}[args.l3]
    with tempfile.TemporaryDirectory(prefix="inclino-verify-") as tmp:
        rows = verify(d, names, Path(args.build_dir or tmp), l3=l3, progress=say,
                      l5=args.firmware == "yes")
    print(format_table(rows))
    if args.json:
        write_json(rows, Path(args.json))
        say(f"wrote {args.json}")
    return 0 if all(r.ok for r in rows) else 1


def cmd_prove(args: argparse.Namespace) -> int:
    """Frama-C Eva over every generated block, the kernels and the parsers."""
    from pathlib import Path

    from .verification import prove

    say = _progress(args.quiet)
    work = Path(args.out)
    try:
        version = prove.frama_c_version()
        say(f"prove: {version.splitlines()[0] if version else 'frama-c'}")
        results = prove.prove_all(work, only=args.only, progress=say,
                                  firmware=not args.no_firmware, jobs=args.jobs)
    except prove.ProveError as exc:
        print(f"inclino: error: {exc}", file=sys.stderr)
        return 2
    print(prove.table(results))
    bad = [r.name for r in results if not r.ok]
    total = sum(r.seconds for r in results)
    alarms = sum(len(r.alarms) for r in results)
    print(f"prove: {len(results) - len(bad)} of {len(results)} proved, {alarms} alarm(s), "
          f"{total:.1f} s of Eva" + (f"; not proved: {', '.join(bad)}" if bad else ""))
    json_path = Path(args.json) if args.json else work / "prove.json"
    prove.write_json(results, json_path, version)
    say(f"wrote {json_path}")
    return 0 if not bad else 1


def cmd_coverage(args: argparse.Namespace) -> int:
    """Line and branch coverage of generated/ (L2 in verify) and firmware/app (C tests)."""
    import json
    from pathlib import Path

    import inclino

    from .verification import coverage as cov

    root = inclino.REPO_ROOT
    l2 = Path(args.l2_dir).resolve()
    try:
        l2_rel = l2.relative_to(root).as_posix()
    except ValueError:
        print(f"inclino: error: --l2-dir {args.l2_dir} is not inside {root}", file=sys.stderr)
        return 2
    try:
        groups = [
            cov.group_from(cov.gcovr_json(l2, f"{l2_rel}/generated/", root), "generated",
                           f"{l2_rel}/", root),
            cov.group_from(cov.gcovr_json(Path(args.fw_dir).resolve(), "firmware/app/", root),
                           "firmware/app", "", root),
        ]
    except cov.CoverageError as exc:
        print(f"inclino: error: {exc}", file=sys.stderr)
        return 2
    print(cov.table(groups))
    print(cov.untaken_text(groups[0], limit=args.list))
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(cov.to_json(groups, {"verify": args.what}), indent=1) + "\n")
    print(f"wrote {out}")
    return 0
def cmd_pil(args: argparse.Namespace) -> int:
    import tempfile
    from pathlib import Path

    import numpy as np
    from tqdm import tqdm

    from . import REPO_ROOT
    from .codegen.clib import CBlock, build_library
    from .codegen.generate import export
    from .models.plant.scenario import load_scenario, run_plant
    from .models.system_run import raw_signals
    from .verification.firmware_level import load_manifest
    from .verification.harness import short_scenarios
    from .verification.pil import format_table, run_pil
    from .verification.terminal_client import TerminalError, open_port

    d = _load_design(args.design)
    say = _progress(args.quiet)
    names = args.scenario or short_scenarios(d)
    say("pil: lowering the models and building L2 (the generated C on this host)")
    exp = export(d)
    runs = []
    with tempfile.TemporaryDirectory(prefix="inclino-pil-") as tmp:
        lib = build_library(REPO_ROOT / "generated", Path(tmp))
        blocks = {ir.instance: CBlock(lib, ir) for ir in exp.irs}
        irs = {ir.instance: ir for ir in exp.irs}
        manifest = load_manifest(REPO_ROOT / "generated")
        try:
            client = open_port(args.port, timeout=args.timeout)
        except TerminalError as e:
            raise SystemExit(f"inclino pil: {e}") from None
        with client:
            client.drain(quiet_s=0.3, limit_s=2.0)
            for name in names:
                sc = load_scenario(name)
                raw = {k[4:]: v for k, v in raw_signals(run_plant(sc, d), np.int64).items()}
                if args.samples:
                    raw = {k: v[: args.samples] for k, v in raw.items()}
                n = len(next(iter(raw.values())))
                bar = tqdm(total=n, desc=f"pil {sc.name}", unit="sample", disable=args.quiet,
                           leave=False)
                try:
                    runs.append(run_pil(client, d, sc.name, raw, manifest, irs,
                                        lambda ir: blocks[ir.instance].step,
                                        lambda ir: blocks[ir.instance].initial_state(),
                                        progress=lambda _i, b=bar: b.update(1)))
                except TerminalError as e:
                    raise SystemExit(f"inclino pil: {args.port}: {sc.name}: {e}") from None
                finally:
                    bar.close()
    print(format_table(runs))
    return 0 if all(r.ok for r in runs) else 1


def cmd_vectors(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .verification.vectors import write

    d = _load_design(args.design)
    path = write(d, Path(args.out), args.count)
    print(f"wrote {path}")
    return 0


def cmd_accuracy(args: argparse.Namespace) -> int:
    from .verification.accuracy import main_report

    d = _load_design(args.design)
    _progress(args.quiet)("accuracy: the device's tests through L0 and L1, and the peer filters")
    print(main_report(d))
    return 0


# --- FMU co-simulation (level L4; verification/fmu_*.py, verification/cosim.py) ---


def cmd_fmu(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .models.plant.scenario import load_scenario
    from .verification.fmu_build import FmuError, validate
    from .verification.fmu_controller import build_controller
    from .verification.fmu_controller3 import build_controller3
    from .verification.fmu_plant import build_plant

    d = _load_design(args.design)
    say = _progress(args.quiet)
    out = Path(args.out)
    paths = [build_controller(d, out), build_controller3(d, out)]
    say(f"built {paths[0]} (FMI 2.0 CS) and {paths[1]} (FMI 3.0 CS)")
    for name in args.scenario or ["smoke"]:
        paths.append(build_plant(d, load_scenario(name), out))
        say(f"built {paths[-1]}")
    bad = 0
    for p in paths:
        problems = validate(p)
        print(f"{p}: fmpy validate_fmu: " + ("no problems" if not problems else
                                             f"{len(problems)} problem(s)"))
        for msg in problems:
            print(f"  {msg}")
        bad += len(problems)
    if bad:
        raise FmuError(f"fmpy.validation.validate_fmu reported {bad} problem(s)")
    return 0


def cmd_cosim(args: argparse.Namespace) -> int:
    from pathlib import Path

    from .verification.cosim import (
        run_scenario,
        write_csv,
        write_raw_csv,
        write_ssp,
        write_start_values,
    )

    d = _load_design(args.design)
    say = _progress(args.quiet)
    fmu_dir = Path(args.fmu_dir)
    run = run_scenario(d, args.scenario, fmu_dir, args.seed, check=not args.no_check,
                       rebuild_controller=True, progress=say, fmi3=args.fmi3)
    res = run.result
    if args.out:
        say(f"wrote {write_csv(res, Path(args.out))} ({res.time_s.size} rows)")
    stem = f"cosim_{run.plant_fmu.stem.removeprefix('plant_')}"
    period = float(res.time_s[1] - res.time_s[0]) if res.time_s.size > 1 else 0.0
    ssp = write_ssp(fmu_dir / f"{stem}.ssp", run.plant_fmu, run.controller_fmu, period,
                    res.params, float(res.time_s[-1]))
    start = write_start_values(fmu_dir / f"{stem}_start_values.txt", res.params)
    raw = write_raw_csv(fmu_dir / f"{stem}_raw.csv", res)
    print(f"{args.scenario}: {res.time_s.size} samples co-simulated: {run.plant_fmu.name} -> "
          f"{run.controller_fmu.name} (FMI 2.0 Co-Simulation, fmpy); SSP (calibration "
          f"bound): {ssp}")
    print(f"  the controller alone, calibrated: fmpy simulate {run.controller_fmu} "
          f"--input-file {raw} --stop-time {float(res.time_s[-1]) + period!r} "
          f"--start-values $(cat {start})")
    ok = True
    for what, bad in run.checks.items():
        print(f"  {what}: " + ("equal, bit for bit" if not bad else f"{len(bad)} DIFFER"))
        for line in bad[:10]:
            print(f"    {line}")
        ok = ok and not bad
    return 0 if ok else 1


# --- design report (issue 7): inclino docs ------------------------------------------


def cmd_docs(args: argparse.Namespace) -> int:
    import time
    from pathlib import Path

    from .verification.report import build
    from .verification.report_data import ReportError

    d = _load_design(args.design)
    say = _progress(args.quiet)
    t0 = time.perf_counter()
    try:
        built = build(
            d,
            Path(args.out),
            tune_json=Path(args.tune_json) if args.tune_json else None,
            verify_json=Path(args.verify_json) if args.verify_json else None,
            quick=args.quick,
            pdf=not args.no_pdf,
            progress=say,
        )
    except ReportError as exc:
        print(f"inclino: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {built.html}")
    if built.pdf is not None:
        print(f"wrote {built.pdf}")
    if built.screenshot is not None:
        print(f"wrote {built.screenshot}")
    if built.pdf_note:
        print(built.pdf_note)
    print(f"design report in {time.perf_counter() - t0:.1f} s")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="inclino",
        description="Model-based design pipeline for the tilt/azimuth sensor board.",
    )
    p.add_argument("--version", action="version", version=f"inclino {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)

    Handler = Callable[[argparse.Namespace], int]

    def add(name: str, fn: Handler, help_: str) -> argparse.ArgumentParser:
        sp = sub.add_parser(name, help=help_, description=help_)
        sp.add_argument("--design", metavar="TOML", help="design file (default models/design.toml)")
        sp.set_defaults(func=fn)
        return sp

    sp = add("simulate", cmd_simulate, "simulate a scenario: plant + float model, summary, CSV")
    sp.add_argument("scenario", help="a name under verification/scenarios/ or a scenario file")
    sp.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    sp.add_argument("--out", metavar="CSV", help="write every sample to this CSV file")
    sp.add_argument("--quiet", action="store_true", help="no progress lines on stderr")

    add("scenarios", cmd_scenarios, "list the bundled scenarios")
    add("design", cmd_design, "check the design file and print what follows from it")
    sp = add("blocks", cmd_blocks, "list the model blocks the code generator lowers")
    sp.add_argument("-v", "--verbose", action="store_true", help="show every signal")
    sp = add("generate", cmd_generate, "generate the fixed-point C, headers and manifest.json")
    sp.add_argument("--out", metavar="DIR", help="output folder (default generated/)")
    sp.add_argument(
        "--check", action="store_true", help="do not write: fail with a diff if the folder differs"
    )
    sp.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    sp = add("verify", cmd_verify,
             "back-to-back run of every scenario at L0, L1, L2, L3 and the firmware (L5)")
    sp.add_argument("--scenario", action="append", metavar="NAME",
                    help="a scenario (repeatable; default: all)")
    sp.add_argument("--short", action="store_true",
                    help="only the short scenarios (what `make test` runs)")
    sp.add_argument("--json", metavar="FILE", help="also write the rows as JSON")
    sp.add_argument("--l3", choices=("auto", "yes", "no"), default="auto",
                    help="run L3 in simavr: when installed (auto), required, or not")
    sp.add_argument("--firmware", choices=("yes", "no"), default="yes",
                    help="run L5, the firmware on the virtual device (default yes)")
    sp.add_argument("--build-dir", metavar="DIR", help="keep the builds here")
    sp.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    sp = add("prove", cmd_prove, "Frama-C Eva (16-bit int): every generated block over its "
             "declared ranges, the kernels, the firmware's parsers")
    sp.add_argument("--out", metavar="DIR", default="build/prove",
                    help="drivers, logs and prove.json (default build/prove)")
    sp.add_argument("--json", metavar="FILE", help="the results as JSON (default OUT/prove.json)")
    sp.add_argument("--only", action="append", metavar="NAME",
                    help="a block, chain, inc_kernels or firmware driver (repeatable)")
    sp.add_argument("--no-firmware", action="store_true", help="only the generated code")
    sp.add_argument("--jobs", type=int, default=2, metavar="N",
                    help="Frama-C runs at a time (default 2)")
    sp.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    sp = add("coverage", cmd_coverage, "line and branch coverage (gcov data via gcovr) of "
             "generated/ in the back-to-back run and of firmware/app in its tests")
    sp.add_argument("--l2-dir", required=True, metavar="DIR",
                    help="the verify --build-dir whose L2 library was built with --coverage")
    sp.add_argument("--fw-dir", required=True, metavar="DIR",
                    help="the firmware test build with --coverage")
    sp.add_argument("--json", metavar="FILE", default="build/coverage/coverage.json")
    sp.add_argument("--what", default="inclino verify", help="what ran (for the report)")
    sp.add_argument("--list", type=int, default=40, metavar="N",
                    help="list at most N untaken branches of generated/ (default 40; all in "
                    "the JSON)")
    sp = add("pil", cmd_pil, "processor in the loop: scenarios through the device's chain "
             "over its terminal, compared with L2 bit for bit")
    sp.add_argument("--port", required=True, help="the device's serial port (or the "
                    "virtual device's pty, inclino-device --link PATH)")
    sp.add_argument("scenario", nargs="*", help="scenarios (default: the short ones)")
    sp.add_argument("--samples", type=int, default=0, metavar="N",
                    help="only the first N samples of each scenario")
    sp.add_argument("--timeout", type=float, default=10.0, metavar="S",
                    help="seconds of silence before the device counts as gone")
    sp.add_argument("--quiet", action="store_true", help="no progress on stderr")
    sp = add("accuracy", cmd_accuracy,
             "accuracy against the truth on the device's tests, next to the original and peers")
    sp.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    sp = add("vectors", cmd_vectors, "write the twin's test vectors as a Unity test (C)")
    sp.add_argument("--out", metavar="DIR", required=True, help="output folder")
    sp.add_argument("--count", type=int, default=64, help="vectors per block (default 64)")
    sp = add("filter", cmd_filter, "complementary-filter analysis for a crossover")
    sp.add_argument("--crossover-hz", type=float, default=None, help="default: design.toml")
    sp.add_argument("--method", default=None, help="discretisation (default: design.toml)")
    # --- FMU co-simulation (L4) ---
    sp = add("fmu", cmd_fmu, "build the controller FMUs (FMI 2.0 and 3.0 CS) and the plant FMU, "
             "and validate them")
    sp.add_argument("--out", metavar="DIR", default="build/fmu", help="default build/fmu")
    sp.add_argument("--scenario", action="append", metavar="NAME",
                    help="plant FMU of this scenario (repeatable; default smoke)")
    sp.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    sp = add("cosim", cmd_cosim, "co-simulate the plant and controller FMUs with fmpy (L4)")
    sp.add_argument("scenario", help="a name under verification/scenarios/ or a scenario file")
    sp.add_argument("--out", metavar="CSV", help="write every sample to this CSV file")
    sp.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    sp.add_argument("--fmu-dir", metavar="DIR", default="build/fmu", help="default build/fmu")
    sp.add_argument("--no-check", action="store_true",
                    help="skip the comparison with inclino simulate and L2")
    sp.add_argument("--fmi3", action="store_true",
                    help="also compare the FMI 3.0 controller with L2 on the same counts")
    sp.add_argument("--quiet", action="store_true", help="no progress lines on stderr")

    # --- tune / retune (issue 7): inclino/tune_cli.py -------------------------------
    from .tune_cli import add_commands as add_tune_commands

    add_tune_commands(add)
    # --- end tune / retune -------------------------------------------------------------
    # --- design report (issue 7) ---
    sp = add("docs", cmd_docs, "write the design report: index.html and index.pdf")
    sp.add_argument("--out", metavar="DIR", default="build/docs",
                    help="output folder (default build/docs)")
    sp.add_argument("--tune-json", metavar="FILE",
                    help="tuning results (inclino tune --json FILE) for the crossover curve")
    sp.add_argument("--verify-json", metavar="FILE",
                    help="verification rows (inclino verify --json FILE); default: run "
                         "verify on the short scenarios")
    sp.add_argument("--quick", action="store_true",
                    help="reduced data: the device's tests at L0 only, no filter study")
    sp.add_argument("--no-pdf", action="store_true",
                    help="write the HTML only (no Chromium: no PDF, check or screenshot)")
    sp.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    # --- end design report ---
    # --- the host tool of a board (issue 12): inclino/device_cli.py ---
    from .device_cli import add_commands as add_device_commands

    add_device_commands(add)
    # --- end host tool ---
    return p


def main(argv: Sequence[str] | None = None) -> int:
    from .codegen.errors import CodegenError
    from .models.blocks import ModelError
    from .models.design import DesignError
    from .models.plant.scenario import ScenarioError

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except (DesignError, ScenarioError, ModelError, CodegenError) as exc:
        print(f"inclino: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader went away (e.g. `inclino blocks | head`): not an error of ours
        sys.stderr.close()
        return 0
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"inclino: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
