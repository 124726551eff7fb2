"""``inclino tune`` and ``inclino retune``: the crossover, found and applied (issue 7).

``tune`` computes the complementary filter's heading error against the
crossover analytically (models/tuning.py) and by Monte Carlo over scenarios and
seeds (verification/tuning_mc.py, optimised by a sweep and by CasADi), prints both
optima and optionally writes the chosen one into the design file.

``retune`` applies a crossover in one go: design file (tomlkit, comments kept),
generated/, the firmware builds of the Makefile's ``RETUNE_BUILD_TARGETS``,
``verify --short``, the report (``inclino docs`` when it exists), and prints what
changed: coefficients, formats, error bounds and the filter's accuracy.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import inclino

Add = Callable[[str, Callable[[argparse.Namespace], int], str], argparse.ArgumentParser]

PICKS = ("casadi", "sweep", "analytic")


def _say(quiet: bool) -> Callable[[str], None]:
    def say(msg: str) -> None:
        if not quiet:
            print(f"[inclino] {msg}", file=sys.stderr, flush=True)

    return say


def _round3(x: float) -> float:
    return float(f"{x:.3g}")


# --- tune ---------------------------------------------------------------------------


def cmd_tune(args: argparse.Namespace) -> int:
    from .models.blocks import ModelError
    from .models.design import DEFAULT_DESIGN_PATH, load_design, write_crossover
    from .models.tuning import analytic_optimum, crossover_grid, noise_model
    from .verification import tuning_mc as mc

    if args.write and args.dry_run:
        raise ModelError("--write and --dry-run: give one of them, not both")
    say = _say(args.quiet)
    design_path = Path(args.design) if args.design else DEFAULT_DESIGN_PATH
    d = load_design(design_path)
    quick = args.quick
    scenarios = args.scenario if args.scenario is not None else list(
        mc.QUICK_SCENARIOS if quick else mc.DEFAULT_SCENARIOS)
    n_seeds = args.seeds if args.seeds is not None else (
        mc.QUICK_SEEDS if quick else mc.DEFAULT_SEEDS)
    if n_seeds < 1:
        raise ModelError(f"--seeds {n_seeds}: expected an integer >= 1")
    points = args.points if args.points is not None else (
        mc.QUICK_POINTS if quick else mc.DEFAULT_POINTS)
    lo = args.min_hz if args.min_hz is not None else mc.DEFAULT_RANGE_HZ[0]
    hi = args.max_hz if args.max_hz is not None else mc.DEFAULT_RANGE_HZ[1]
    nyq = 0.5 * d.sampling.sample_rate_hz
    grid = crossover_grid(lo, hi, points, nyq)
    scenarios = mc.check_scenarios(scenarios)
    seeds = list(range(args.first_seed, args.first_seed + n_seeds))

    say(f"analytic: heading error variance on {len(grid)} crossovers (python-control)")
    model = noise_model(d)
    ana = analytic_optimum(model, grid, mc.test_samples(d, scenarios))
    with mc.make_executor(args.scheduler, args.workers) as ex:
        say(f"Monte Carlo: {len(scenarios)} scenario(s) x {len(seeds)} seed(s) on {ex.name}")
        res, runs = mc.monte_carlo(d, scenarios, seeds, grid, ex, quiet=args.quiet)
    say(f"CasADi: the filter unrolled over {sum(r.gz_dps.size for r in runs)} samples, "
        f"nlpsol (Ipopt) from the analytic optimum {ana.optimum.crossover_hz:.4g} Hz")
    cas = mc.casadi_optimum(runs, d, grid[0], grid[-1], ana.optimum.crossover_hz)
    res.casadi = cas

    print(f"Complementary-filter crossover, {d.filter.discretisation}, "
          f"{d.sampling.sample_rate_hz:g} Hz; design {design_path}")
    print(f"scenarios {', '.join(scenarios)}; seeds {seeds[0]}..{seeds[-1]}; "
          f"{res.samples} test samples; disturbance {d.disturbance.heading_rms_deg:g} deg rms, "
          f"corner {d.disturbance.corner_hz:g} Hz")
    print(f"{'crossover Hz':>12}  {'analytic rms deg':>16}  {'simulated rms deg':>17}")
    for f, a, s in zip(grid, ana.rms_deg, res.rms_deg, strict=True):
        mark = " <- sweep optimum" if f == res.sweep_hz else ""
        print(f"{f:12.5g}  {a:16.4f}  {s:17.4f}{mark}")
    ob = ana.optimum
    print(f"analytic optimum   {ob.crossover_hz:.5g} Hz: {ob.rms_deg:.4f} deg rms "
          f"(gyro noise {math.sqrt(ob.gyro_white_var):.4f}, MMC noise "
          f"{math.sqrt(ob.mag_white_var):.4f}, disturbance {math.sqrt(ob.disturbance_var):.4f},"
          f" gyro bias {math.sqrt(ob.gyro_bias_var):.4f}, start {math.sqrt(ob.start_var):.4f})")
    edge = (grid[0], grid[-1])
    if min(abs(math.log(ob.crossover_hz / e)) for e in edge) < 1e-3:
        print("  note: the analytic optimum is at the edge of the range; the minimum may lie "
              "outside it (--min-hz / --max-hz)")
    print(f"simulated optimum  {res.sweep_hz:.5g} Hz: {res.sweep_rms_deg:.4f} deg rms (sweep)")
    print(f"simulated optimum  {cas.crossover_hz:.5g} Hz: {cas.rms_deg:.4f} deg rms (CasADi "
          f"nlpsol/Ipopt from the analytic optimum, {cas.iterations} iterations, {cas.status})")
    print("CasADi vs sweep: " + ("agree (CasADi within the sweep optimum's neighbouring grid "
                                 "cells, no worse)" if res.agree else "DISAGREE"))
    print(f"design value       {d.filter.crossover_hz:.5g} Hz")

    pick = {"casadi": cas.crossover_hz, "sweep": res.sweep_hz,
            "analytic": ob.crossover_hz}[args.pick]
    if args.json:
        data: dict[str, Any] = {
            "crossovers_hz": grid,
            "analytic_rms_deg": ana.rms_deg,
            "simulated_rms_deg": res.rms_deg,
            "analytic_optimum_hz": ob.crossover_hz,
            "analytic_optimum_rms_deg": ob.rms_deg,
            "simulated_optimum_hz": res.sweep_hz,
            "simulated_optimum_rms_deg": res.sweep_rms_deg,
            "casadi_optimum_hz": cas.crossover_hz,
            "casadi_optimum_rms_deg": cas.rms_deg,
            "casadi_start_hz": cas.start_hz,
            "casadi_status": cas.status,
            "casadi_agrees_with_sweep": res.agree,
            "chosen_hz": d.filter.crossover_hz,
            "pick": args.pick,
            "pick_hz": _round3(pick),
            "scenarios": scenarios,
            "seeds": seeds,
            "disturbance": {"heading_rms_deg": d.disturbance.heading_rms_deg,
                            "corner_hz": d.disturbance.corner_hz},
            "analytic_budget": [
                {"crossover_hz": b.crossover_hz, "gyro_white_var_deg2": b.gyro_white_var,
                 "mag_white_var_deg2": b.mag_white_var,
                 "disturbance_var_deg2": b.disturbance_var, "gyro_bias_var_deg2": b.gyro_bias_var,
                 "start_var_deg2": b.start_var}
                for b in ana.budgets],
            "simulated_rms_deg_per_scenario": res.per_scenario_rms_deg,
            "test_samples": res.samples,
            "executor": res.executor,
            "discretisation": d.filter.discretisation,
            "sample_rate_hz": d.sampling.sample_rate_hz,
            "design_file": str(design_path),
        }
        p = Path(args.json)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
        say(f"wrote {p}")
    if args.write:
        old, new = write_crossover(design_path, _round3(pick))
        print(f"wrote {design_path}: filter.crossover_hz {old:g} -> {new:g} Hz ({args.pick} "
              "optimum, 3 significant digits); regenerate with "
              f"`make retune CROSSOVER_HZ={new:g}`")
    else:
        print(f"dry run: {design_path} unchanged ({args.pick} optimum {_round3(pick):g} Hz; "
              "--write to set it)")
    return 0


# --- retune -------------------------------------------------------------------------

_COEF_RE = re.compile(r"\b(b0|b1|g0|g1)=([-+0-9.eE]+)")


def filter_instance() -> str:
    """The complementary filter's instance: the one the report shows as "filter"
    (models/system.py Instance.reported)."""
    from inclino.models.design import load_design
    from inclino.verification.accuracy import output_sources

    return output_sources(load_design())["filter"].instance


def filter_coefficients(manifest: dict[str, Any]) -> dict[str, float]:
    """b0, b1, g0, g1 of the filter block as the manifest (inc_blocks.h) states them."""
    name = filter_instance()
    blk = next((b for b in manifest.get("blocks", []) if b.get("instance") == name), None)
    if blk is None:
        return {}
    return {k: float(v) for k, v in _COEF_RE.findall(blk.get("summary", ""))}


def _signals(manifest: dict[str, Any]) -> dict[str, dict[str, Any]]:
    out = {}
    for b in manifest.get("blocks", []):
        for kind in ("inputs", "states", "outputs"):
            for s in b.get(kind, []):
                out[f"{b['instance']}.{s['name']}"] = s
    return out


def manifest_changes(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    """Lines naming every format and error bound that differ between two manifests."""
    lines = []
    so, sn = _signals(old), _signals(new)
    for key in sorted(set(so) | set(sn)):
        a, b = so.get(key), sn.get(key)
        if a is None or b is None:
            lines.append(f"  {key}: {'added' if a is None else 'removed'}")
            continue
        fa, fb = a.get("format", {}).get("text"), b.get("format", {}).get("text")
        if fa != fb:
            lines.append(f"  {key}: format {fa} -> {fb}")
        ea, eb = a.get("error_bound"), b.get("error_bound")
        if ea != eb:
            lines.append(f"  {key}: error bound {ea:.6g} -> {eb:.6g} {b.get('unit', '')}"
                         if ea is not None and eb is not None
                         else f"  {key}: error bound {ea} -> {eb}")
    return lines


def filter_accuracy(design: Any) -> dict[str, tuple[float, float]]:
    """Filter azimuth max / mean |error| [deg] per azimuth test, float model (accuracy.py)."""
    from .verification.accuracy import AZIMUTH_TESTS, error_stats, run_tests

    runs = run_tests(design, AZIMUTH_TESTS, fixed_point=False)
    out = {}
    for name, run in runs.items():
        s = error_stats(run.series("filter", "L0"), run.truth("filter"), run.mask, True)
        out[name] = (s.max_deg, s.mean_deg)
    return out


def cmd_retune(args: argparse.Namespace) -> int:
    from .codegen.generate import DEFAULT_OUT, export, write
    from .models.blocks import ModelError
    from .models.design import DEFAULT_DESIGN_PATH, DesignError, load_design, write_crossover
    from .models.tuning import check_crossover
    from .verification.harness import format_table, short_scenarios, verify

    say = _say(args.quiet)
    design_path = Path(args.design) if args.design else DEFAULT_DESIGN_PATH
    out = Path(args.generated_out) if args.generated_out else DEFAULT_OUT
    old_design = load_design(design_path)
    fc = args.crossover_hz
    check_crossover(fc, 0.5 * old_design.sampling.sample_rate_hz, "--crossover-hz")
    man_path = out / "manifest.json"
    old_man: dict[str, Any] = {}
    if man_path.is_file():
        old_man = json.loads(man_path.read_text(encoding="utf-8"))

    say("accuracy before: filter azimuth on the azimuth tests (float model)")
    acc_old = filter_accuracy(old_design)
    old_text = design_path.read_text(encoding="utf-8")
    old_fc, new_fc = write_crossover(design_path, fc)
    try:
        d = load_design(design_path)
    except DesignError:  # pragma: no cover - write_crossover validated the text
        design_path.write_text(old_text, encoding="utf-8", newline="")
        raise
    print(f"1/5 design: {design_path}: filter.crossover_hz {old_fc:g} -> {new_fc:g} Hz")

    exp = export(d, progress=say)
    write(exp, out)
    new_man = json.loads((out / "manifest.json").read_text(encoding="utf-8"))
    print(f"2/5 generate: {len(exp.files)} files into {out}")

    ok = True
    if args.no_build:
        print("3/5 build: skipped (--no-build)")
    else:
        make = shutil.which("make")
        if make is None:
            raise ModelError("retune: `make` not found: it builds the firmware targets")
        root = inclino.REPO_ROOT
        cmd = [make, "-C", str(root), "--no-print-directory", "retune-build"]
        if args.generated_out:
            cmd.append(f"C_MODULE_DIRS={out.resolve()}")
        if args.design:
            cmd.append(f"DESIGN={design_path.resolve()}")
        if args.build_dir:
            cmd.append(f"BUILD={Path(args.build_dir).resolve()}")
            unity = root / "build" / "_deps" / "unity"
            if (unity / "unity.c").is_file():
                cmd.append(f"UNITY_DIR={unity}")
        say("build: " + " ".join(cmd))
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        log = (proc.stdout + proc.stderr).strip().splitlines()
        summary, current = [], ""
        for ln in log:
            if ln.startswith("== "):
                current = Path(ln[3:].strip()).parent.name + "/" + Path(ln[3:].strip()).name
            elif "Tests" in ln and "Failures" in ln:
                summary.append(f"{current}: {ln.strip()}")
            elif "avr-gcc (" in ln or "SKIPPED" in ln:
                summary.append(ln.strip())
        if proc.returncode != 0:
            ok = False
            print("3/5 build: FAILED (make retune-build):")
            print("\n".join("    " + ln for ln in log[-30:]))
        else:
            print("3/5 build: make retune-build ok")
            for ln in summary:
                print(f"    {ln}")

    if args.no_verify:
        print("4/5 verify: skipped (--no-verify)")
    else:
        names = short_scenarios(d)
        with tempfile.TemporaryDirectory(prefix="inclino-retune-") as tmp:
            rows = verify(d, names, Path(tmp), l3=None, progress=say)
        bad = [r for r in rows if not r.ok]
        ok = ok and not bad
        print(f"4/5 verify --short: {len(rows)} rows, {len(bad)} failing")
        if bad:
            print(format_table(bad))

    if args.no_docs:
        print("5/5 docs: skipped (--no-docs)")
    else:
        # the report plots the crossover study of the new design: remake it first
        build_dir = Path(args.build_dir) if args.build_dir else inclino.REPO_ROOT / "build"
        build_dir.mkdir(parents=True, exist_ok=True)
        tune_json = build_dir / "tune.json"
        base = [sys.executable, "-m", "inclino"]
        dflag = ["--design", str(design_path)] if args.design else []
        steps = [
            ("inclino tune", [*base, "tune", "--json", str(tune_json), *dflag]),
            ("inclino docs", [*base, "docs", "--out", str(build_dir / "docs"),
                              "--tune-json", str(tune_json), *dflag]),
        ]
        for name, cmd in steps:
            say(f"docs: {name}")
            proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
            if proc.returncode != 0:
                ok = False
                print(f"5/5 docs: `{name}` FAILED")
                tail = (proc.stdout + proc.stderr).splitlines()[-20:]
                print("\n".join("    " + ln for ln in tail))
                break
        else:
            print(f"5/5 docs: `inclino docs` ok ({build_dir / 'docs' / 'index.html'})")

    acc_new = filter_accuracy(d)
    print("")
    print(f"What changed (crossover {old_fc:g} -> {new_fc:g} Hz):")
    co, cn = filter_coefficients(old_man), filter_coefficients(new_man)
    print("  filter coefficients (generated/inc_blocks.h, manifest.json):")
    for k in ("b0", "b1", "g0", "g1"):
        a = f"{co[k]:.9g}" if k in co else "-"
        b = f"{cn[k]:.9g}" if k in cn else "-"
        print(f"    {k}: {a} -> {b}")
    cf = filter_instance()
    print(f"  filter formats ({cf}):")
    fo, fn = _signals(old_man), _signals(new_man)
    for key in (k for k in fn if k.startswith(cf + ".")):
        a = fo.get(key, {}).get("format", {}).get("text", "-")
        b = fn[key]["format"]["text"]
        print(f"    {key[len(cf) + 1:]:<18} {a} -> {b}" + ("" if a != b else " (unchanged)"))
    changes = manifest_changes(old_man, new_man) if old_man else ["  (no old manifest.json)"]
    print("  every changed format and error bound:" + ("" if changes else " none"))
    for ln in changes:
        print("  " + ln)
    print("  filter azimuth accuracy, float model (max / mean |error| deg):")
    for name in acc_new:
        a, b = acc_old.get(name, (math.nan, math.nan)), acc_new[name]
        print(f"    {name:<16} {a[0]:.3f} / {a[1]:.3f} -> {b[0]:.3f} / {b[1]:.3f}")
    print("retune: " + ("done" if ok else "FAILED (see above)"))
    return 0 if ok else 1


# --- parser -------------------------------------------------------------------------


def add_commands(add: Add) -> None:
    """Register ``tune`` and ``retune`` with the CLI's ``add`` helper."""
    sp = add("tune", cmd_tune,
             "find the filter crossover: analytic and Monte Carlo optima (sweep and CasADi)")
    sp.add_argument("--scenario", action="append", metavar="NAME",
                    help="a scenario to simulate (repeatable; default: the flat azimuth tests, "
                         "handheld and still)")
    sp.add_argument("--seeds", type=int, default=None, help="seeds per scenario (default 8)")
    sp.add_argument("--first-seed", type=int, default=0, help="first seed (default 0)")
    sp.add_argument("--min-hz", type=float, default=None, help="lowest crossover (0.002)")
    sp.add_argument("--max-hz", type=float, default=None, help="highest crossover (1.0)")
    sp.add_argument("--points", type=int, default=None, help="grid points, log-spaced (25)")
    sp.add_argument("--quick", action="store_true",
                    help="short scenarios, 2 seeds, 9 points (seconds; what `make docs` uses)")
    sp.add_argument("--workers", type=int, default=None,
                    help="local processes (default: every core)")
    sp.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                    help="run the Monte Carlo on this Dask scheduler instead")
    sp.add_argument("--pick", choices=PICKS, default="casadi",
                    help="which optimum --write uses (default casadi)")
    sp.add_argument("--write", action="store_true",
                    help="write the picked crossover into the design file (tomlkit)")
    sp.add_argument("--dry-run", action="store_true", help="do not write (the default)")
    sp.add_argument("--json", metavar="FILE", help="write the results as JSON")
    sp.add_argument("--quiet", action="store_true", help="no progress on stderr")

    sp = add("retune", cmd_retune,
             "set the crossover, regenerate, rebuild, verify, re-render; print what changed")
    sp.add_argument("--crossover-hz", type=float, required=True, help="the new crossover [Hz]")
    sp.add_argument("--generated-out", metavar="DIR",
                    help="generated folder to rewrite (default generated/)")
    sp.add_argument("--build-dir", metavar="DIR", help="build folder for make (default build/)")
    sp.add_argument("--no-build", action="store_true", help="skip make retune-build")
    sp.add_argument("--no-verify", action="store_true", help="skip verify --short")
    sp.add_argument("--no-docs", action="store_true",
                    help="skip re-rendering the design report (inclino tune + inclino docs)")
    sp.add_argument("--quiet", action="store_true", help="no progress on stderr")
