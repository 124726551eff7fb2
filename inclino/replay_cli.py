"""``inclino replay run.csv``: a recording of ``inclino device record`` through L0 and L1
(verification/replay.py)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from . import device_cli


def cmd_replay(args: argparse.Namespace) -> int:
    from .models.design import load_design
    from .verification.replay import REPLAYS, ReplayError, plot, replay, replay_chain

    try:
        meta, header, rows = device_cli.read_recording(Path(args.recording))
        design = load_design(args.design)
        whole = replay_chain(design, meta, header, rows) if meta.get("exact") == "on" else None
        r = replay(design, meta, header, rows) if meta.get("mode") in REPLAYS else None
    except (ReplayError, ValueError) as e:
        print(f"inclino replay: error: {args.recording}: {e}", file=sys.stderr)
        return 2
    if whole is not None:
        print(f"{args.recording}: mode {whole.mode}, {whole.n} samples in exact output: chain "
              f"{whole.chain} at L1 on the recorded raw counts and calibration")
        for name, eq in whole.equal.items():
            diff = whole.first_difference[name]
            print(f"  {name:<20} equal to the device on {eq} of {whole.n} samples"
                  + ("" if diff is None else f", first difference at row {diff}"))
    if r is None:
        if whole is None:
            print(f"inclino replay: error: {args.recording}: mode {meta.get('mode')!r} "
                  "needs a recording in exact output (inclino device record does so when "
                  "the firmware has x)", file=sys.stderr)
            return 2
        return 0 if whole.bit_exact else 1
    print(f"{args.recording}: mode {r.mode}, {r.n} samples, block {r.instance} -> {r.output}")
    print(f"  L1 (twin) printed as the firmware prints: equal to the device on "
          f"{r.l1_text_equal} of {r.n} samples"
          + ("" if r.first_difference is None
             else f", first difference at row {r.first_difference}"))
    print(f"  L0 (float model) vs device: max {r.l0_max_diff_deg:.4f} deg "
          f"(bound {r.bound_deg:.4f} deg: manifest + printing)")
    if args.plot:
        plot(r, Path(args.plot))
        print(f"  plot: {args.plot}")
    ok = r.bit_exact and r.l0_max_diff_deg <= r.bound_deg and (whole is None or whole.bit_exact)
    return 0 if ok else 1


def add(sp: Any, add_top: Any) -> None:
    p = add_top("replay", cmd_replay, "replay a recording (inclino device record) through "
                "L0 and L1 and compare with the device's outputs")
    p.add_argument("recording", metavar="RUN.csv")
    p.add_argument("--plot", metavar="PNG", help="device, L1 and L0 against the sample")


device_cli._EXTRA.append(add)
