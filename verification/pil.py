"""``inclino pil``: processor-in-the-loop over the device's own terminal.

The device (the board on its USB port, or the virtual device on its pty) enters
its processor-in-the-loop mode (command ``t``, firmware/app/app_cmd.h): each
line the host sends is one raw sample (the twelve channels of
generated/manifest.json "chains.raw", comma-separated); the device runs the
generated chain ``device`` on it instead of reading its sensors, with the
calibration it holds, and answers with the chain's outputs as exact integers
and the time the chain took on its own timer (``hal_micros``). This module
streams scenarios through it and compares every output with the same chain at
L2 (verification/chain_run.py) on the same samples and the parameters the
device printed (``s`` in exact output). Nothing stored is touched.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from inclino.codegen.ir import BlockIR
from inclino.models.design import Design
from numpy.typing import NDArray

from .chain_run import manifest_chain, run_chain_on
from .levels import StepFn
from .terminal_client import DeviceError, ProtocolError, TerminalClient

SAMPLE_PERIOD_US = 10000  # design.toml [sampling] sample_rate_hz = 100


@dataclass
class PilRun:
    scenario: str
    samples: int = 0
    outputs: int = 0  # values compared
    equal: int = 0
    worst_us: int = 0
    failures: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.failures and self.outputs > 0 and self.equal == self.outputs


def _read_sample(client: TerminalClient, i: int, n_out: int) -> tuple[list[int], int]:
    """The reply lines of sample i: "<i>,<k>,<values from k>..." then "<i>,us,<t>"."""
    values: dict[int, int] = {}
    while True:
        ln = client.read_line()
        if ln.startswith("ERR "):
            raise DeviceError(ln[4:], "t")
        parts = ln.split(",")
        if len(parts) < 3 or parts[0] != str(i):
            raise ProtocolError(f"processor in the loop: sample {i}: unexpected line {ln!r}")
        if parts[1] == "us":
            got = [values[k] for k in range(n_out) if k in values]
            if len(got) != n_out:
                raise ProtocolError(f"sample {i}: {len(got)} outputs of {n_out} came")
            return got, int(parts[2])
        k0 = int(parts[1])
        for j, v in enumerate(parts[2:]):
            values[k0 + j] = int(v)


def stream(client: TerminalClient, raw: NDArray[np.int64], n_out: int,
           progress: Callable[[int], None] | None = None) -> tuple[NDArray[np.int64], list[int]]:
    """Every row of ``raw`` (samples x 12) through the device's chain; its outputs and
    the time of each sample."""
    client.send_line("t")
    while True:
        ln = client.read_line()
        if ln.startswith("BEGIN t "):
            break
        if ln.startswith("ERR "):
            raise DeviceError(ln[4:], "t")
    outs = np.zeros((raw.shape[0], n_out), dtype=np.int64)
    times = []
    try:
        for i in range(raw.shape[0]):
            client.send_line(",".join(str(int(v)) for v in raw[i]))
            row, us = _read_sample(client, i, n_out)
            outs[i] = row
            times.append(us)
            if progress is not None:
                progress(i)
    finally:
        client.send_line("t")
        while not client.read_line().startswith("END t"):
            pass
    return outs, times


def run_pil(
    client: TerminalClient, design: Design, scenario: str, raw: Mapping[str, NDArray[np.int64]],
    manifest: Mapping[str, Any], irs: Mapping[str, BlockIR],
    step_for: Callable[[BlockIR], StepFn], initial_for: Callable[[BlockIR], dict[str, int]],
    progress: Callable[[int], None] | None = None,
) -> PilRun:
    """One scenario's raw samples through the device, compared with L2."""
    chain = manifest_chain(manifest, "device")
    names = manifest["chains"]["raw"]
    keys = {p["key"] for p in manifest["chains"]["params"]}
    client.set_exact(True)
    params = {k: int(v) for k, v in client.command("s").results if k in keys}
    table = np.column_stack([raw[n] for n in names])
    got, times = stream(client, table, len(chain["outputs"]), progress)
    want = run_chain_on(design, chain, irs, step_for, initial_for,
                        {n: table[:, j] for j, n in enumerate(names)}, params)
    run = PilRun(scenario, samples=table.shape[0], worst_us=max(times, default=0))
    for j, o in enumerate(chain["outputs"]):
        w = want.outputs[o["name"]]
        bad = np.flatnonzero(got[:, j] != w)
        run.outputs += w.size
        run.equal += w.size - bad.size
        if bad.size:
            k = int(bad[0])
            run.failures.append(f"{scenario}: output {o['name']} ({o['signal']}) differs first "
                                f"at sample {k}: device {int(got[k, j])}, L2 {int(w[k])} "
                                f"({bad.size} samples differ)")
    return run


def format_table(runs: list[PilRun]) -> str:
    head = (f"{'scenario':<18} {'samples':>7} {'outputs equal':>18} "
            f"{'worst us/sample':>15} {'of period':>9} result")
    lines = [head, "-" * len(head)]
    for r in runs:
        lines.append(f"{r.scenario:<18} {r.samples:7d} {f'{r.equal}/{r.outputs}':>18} "
                     f"{r.worst_us:15d} {r.worst_us / SAMPLE_PERIOD_US:9.1%} "
                     f"{'pass' if r.ok else 'FAIL'}")
    lines.append(f"{len(runs)} scenarios, {sum(not r.ok for r in runs)} failing")
    for r in runs:
        lines += [f"  {f}" for f in r.failures]
    return "\n".join(lines)
