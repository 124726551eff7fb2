"""``inclino device calibrate``: the guided calibration (verification/calibrate.py)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from . import device_cli


class TerminalGuide:
    """Asks on the terminal (Enter to go on); --yes goes on without asking."""

    def __init__(self, yes: bool, quiet: bool) -> None:
        self.yes = yes
        self.quiet = quiet
        self._last = -1

    def ask(self, step: str, text: str) -> None:
        print(f"\n>>> {text}", flush=True)
        if not self.yes:
            input("    press Enter when ready ")
        self._last = -1

    def say(self, text: str) -> None:
        print(f"    {text}", flush=True)

    def coverage(self, part: str, share: float) -> None:
        pct = int(share * 100)
        if pct != self._last and not self.quiet:
            bar = "#" * (pct // 5) + "." * (20 - pct // 5)
            print(f"\r    {part} coverage [{bar}] {pct:3d}%", end="", file=sys.stderr, flush=True)
            self._last = pct
            if pct >= 97:
                print(file=sys.stderr)


def cmd_calibrate(args: argparse.Namespace) -> int:
    from .models.design import load_design
    from .verification import calibrate as C
    from .verification.params import ParamError

    design = load_design(args.design)
    guide = TerminalGuide(args.yes, args.quiet)
    with device_cli._open(args) as client:
        if args.method == "device":
            out = C.calibrate_on_device(client, guide)
            for letter, reply in out.items():
                if letter != "s":
                    print(f"{letter} {reply.name}: " + " ".join(
                        f"{k}={v}" for k, v in reply.results if k != "dropped_lines"))
            print(f"stored: generation={out['s'].values.get('generation')}")
            return 0
        try:
            cal = C.calibrate(client, guide, design, dry_run=args.dry_run,
                              plot_path=Path(args.plot) if args.plot else None,
                              max_batches=args.max_batches)
        except C.CalibrationError as e:
            device_cli._err(f"calibration refused: {e}")
            return 1
        except ParamError as e:
            device_cli._err(f"the fit gives a parameter the device cannot hold: {e}; "
                            "nothing was written")
            return 1
    print_summary(cal)
    if args.json:
        Path(args.json).write_text(json.dumps(summary_json(cal), indent=1) + "\n")
    if args.plot:
        print(f"plot: {args.plot}")
    if args.dry_run:
        print("dry run: nothing written to the board")
        return 0
    assert cal.readback is not None
    if not cal.readback.equal:
        for k, sent, got in cal.readback.mismatches:
            device_cli._err(f"read-back differs: {k} sent {sent}, the board has {got}")
        return 1
    print(f"written: {len(cal.raw)} parameters, generation={cal.generation}, "
          "read back with s: equal bit for bit")
    return 0


def print_summary(cal: Any) -> None:
    for part, t in cal.turns.items():
        r = cal.residuals[part]
        print(f"{part:<5} turn: {len(t.raw)} samples in {t.batches} batch(es), coverage "
              f"{t.coverage:.0%}; radius residual {r['radius_rms_pct_before']:.2f} % -> "
              f"{r['radius_rms_pct_after']:.2f} %; expected heading error (RMS) of the "
              f"calibration {r['heading_sys_deg_before']:.2f} -> "
              f"{r['heading_sys_deg_after']:.2f} deg, per sample with the noise "
              f"{r['heading_rms_deg_before']:.2f} -> {r['heading_rms_deg_after']:.2f} deg")
    a = cal.residuals["accel"]
    print(f"accel six faces: | |a| - 1 g | RMS {a['g_rms_mg_before']:.2f} -> "
          f"{a['g_rms_mg_after']:.2f} mg")
    print("parameters (value -> raw):")
    for k, v in cal.values.items():
        print(f"  {k:<36} {v:12.5f} -> {cal.raw[k]}")


def summary_json(cal: Any) -> dict[str, Any]:
    return {"values": cal.values, "raw": cal.raw, "residuals": cal.residuals,
            "coverage": {p: t.coverage for p, t in cal.turns.items()},
            "generation": cal.generation,
            "readback_equal": None if cal.readback is None else cal.readback.equal}


def add(sp: Any, add_top: Any) -> None:
    p = sp("calibrate", cmd_calibrate, "guided calibration: magnetometer turns and six "
           "accelerometer positions, fitted on the host, written with w and read back")
    p.add_argument("--method", choices=("host", "device"), default="host",
                   help="host: fits of models/fits.py (default); device: the board's own "
                   "k, a, b, f, g")
    p.add_argument("--dry-run", action="store_true", help="fit and report, write nothing")
    p.add_argument("--plot", metavar="PNG", help="raw against calibrated points")
    p.add_argument("--json", metavar="FILE", help="the fit, the raw values, the residuals")
    p.add_argument("--yes", action="store_true", help="do not wait for Enter between steps")
    p.add_argument("--max-batches", type=int, default=4,
                   help="500-sample batches per turn before refusing (default 4)")


device_cli._EXTRA.append(add)
