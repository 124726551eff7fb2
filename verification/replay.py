"""Replay a recording of ``inclino device record`` through the model (``inclino replay``).

A recording holds the rows a terminal stream printed (firmware/app/README.md) and
the calibration in use (``s``). The stream's block inputs are printed exactly in
their Q format (e, j: the calibrated x, y; m: the calibrated accelerometer counts),
so the recording's own columns feed the block that made the stream's angle:

    e  mmc_azimuth (2.12) on mx_cal, my_cal  -> azimuth_deg
    j  bm_azimuth  (2.12) on mx_cal, my_cal  -> azimuth_deg
    m  attitude    (2.7)  on ax_cal..az_cal  -> tilt_deg

L1 (the Python twin of the generated C, codegen/twin.py) gives the binary angle.
A recording made in the firmware's exact output (``x``; ``# exact=on``) holds
every value as its integer, and L1 must equal it bit for bit; one made without
it holds degrees with 2 decimals, and L1 printed as the firmware prints
(app_fmt.c, centidegrees rounded half up) must equal it character for character.
L0 (the CasADi float model) gives the real angle; its
difference from the device stays inside the manifest's bound plus the printing's
half centidegree.

``n`` prints only outputs (no inputs of its chain): it cannot be replayed, and
the replay says so.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from inclino.codegen.ir import BlockIR
from inclino.codegen.twin import Twin
from inclino.models.angles import wrap180
from inclino.models.design import Design
from inclino.models.evaluate import evaluate_block
from inclino.models.system import system
from numpy.typing import NDArray

#: mode -> (instance, {block input: recording column}, block output, recording column)
REPLAYS: dict[str, tuple[str, dict[str, str], str, str]] = {
    "e": ("mmc_azimuth", {"mx_cnt": "mx_cal", "my_cnt": "my_cal"}, "azimuth_deg", "azimuth_deg"),
    "j": ("bm_azimuth", {"mx_cnt": "mx_cal", "my_cnt": "my_cal"}, "azimuth_deg", "azimuth_deg"),
    "m": ("attitude", {"ax_cnt": "ax_cal", "ay_cnt": "ay_cal", "az_cnt": "az_cal"}, "tilt_deg",
          "tilt_deg"),
}


class ReplayError(ValueError):
    pass


_IRS: dict[str, dict[str, BlockIR]] = {}


def bam16_text(bam: int) -> str:
    """A 16-bit binary angle in degrees as firmware/app/app_fmt.c prints it."""
    cdeg = (bam * 36000 + 32768) >> 16
    if cdeg >= 36000:
        cdeg -= 36000
    return f"{cdeg // 100}.{cdeg % 100:02d}"


@dataclass
class Replay:
    mode: str
    instance: str
    output: str
    n: int
    device: NDArray[np.float64]  # deg, as printed
    l1: NDArray[np.float64]  # deg, the twin's binary angle
    l0: NDArray[np.float64]  # deg, the float model
    l1_text_equal: int  # rows where L1 printed == the device's column
    first_difference: int | None  # row index
    l0_max_diff_deg: float
    bound_deg: float  # manifest bound + printing

    @property
    def bit_exact(self) -> bool:
        return self.l1_text_equal == self.n


def replay(design: Design, meta: dict[str, str], header: list[str],
           rows: list[list[str]]) -> Replay:
    from inclino.codegen.generate import lower_system

    mode = meta.get("mode", "")
    if mode not in REPLAYS:
        raise ReplayError(
            f"recording of mode {mode!r}: only e, j and m print the inputs of their block "
            f"(n prints outputs only, so its chain cannot be fed from the recording)")
    inst_name, inputs, out_name, col = REPLAYS[mode]
    missing = [c for c in [*inputs.values(), col] if c not in header]
    if missing:
        raise ReplayError(f"recording of {mode!r} lacks the column(s) {missing} (header {header})")
    if not rows:
        raise ReplayError("the recording has no rows")
    if design.sha256 not in _IRS:  # lowering walks every scenario: once per design
        _IRS[design.sha256] = {i.instance: i for i in lower_system(design)}
    ir = _IRS[design.sha256][inst_name]
    sig = {s.name: s for s in (*ir.inputs, *ir.outputs)}
    exact = meta.get("exact") == "on"  # every value printed as its raw integer
    raw_in: dict[str, list[int]] = {}
    real_in: dict[str, NDArray[np.float64]] = {}
    for name, c in inputs.items():
        j = header.index(c)
        scale = sig[name].fmt.scale
        vals = []
        for k, r in enumerate(rows):
            x = float(r[j]) / (1.0 if exact else scale)
            if abs(x - round(x)) > 1e-6:
                raise ReplayError(f"row {k + 1}, column {c}: {r[j]} is not a multiple of "
                                  f"{scale:g} ({sig[name].fmt.text})")
            vals.append(round(x))
        raw_in[name] = vals
        real_in[name] = np.array(vals, dtype=float) * scale
    outs = Twin(ir).run(raw_in)
    o = sig[out_name]
    l1_raw = outs[out_name]
    jcol = header.index(col)
    device_text = [r[jcol] for r in rows]
    l1_text = [str(int(v)) if exact else bam16_text(int(v)) for v in l1_raw]
    equal = sum(a == b for a, b in zip(l1_text, device_text, strict=True))
    first = next((k for k, (a, b) in enumerate(zip(l1_text, device_text, strict=True))
                  if a != b), None)
    blk = next(i for i in system(design) if i.name == inst_name).block
    l0 = evaluate_block(blk, real_in)[out_name]
    dev = np.array([float(t) * (o.fmt.scale if exact else 1.0) for t in device_text])
    diff = np.abs(wrap180(dev - l0)) if o.modular else np.abs(dev - l0)
    return Replay(mode, inst_name, out_name, len(rows), dev,
                  np.array(l1_raw, dtype=float) * o.fmt.scale, np.asarray(l0, dtype=float),
                  equal, first, float(diff.max()), float(o.error) + 0.005)


def plot(r: Replay, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    i = np.arange(r.n)
    a1.plot(i, r.device, ".", ms=3, label="device (as printed)")
    a1.plot(i, r.l1, "-", lw=0.8, label="L1 twin")
    a1.plot(i, r.l0, "--", lw=0.8, label="L0 float model")
    a1.set_ylabel(f"{r.output} [deg]")
    a1.legend(fontsize=8)
    a1.set_title(f"replay of {r.mode}: {r.instance}, {r.n} samples, "
                 f"L1 printed = device on {r.l1_text_equal}")
    d0 = wrap180(r.device - r.l0)
    a2.plot(i, d0, ".", ms=2, label="device - L0")
    a2.axhline(r.bound_deg, color="r", lw=0.6)
    a2.axhline(-r.bound_deg, color="r", lw=0.6, label="manifest bound + printing")
    a2.set_xlabel("sample")
    a2.set_ylabel("[deg]")
    a2.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


@dataclass
class ChainReplay:
    """A recording in exact output replayed through its whole chain at L1."""

    mode: str
    chain: str
    n: int
    equal: dict[str, int]  # output -> rows where L1 == the device
    first_difference: dict[str, int | None]

    @property
    def bit_exact(self) -> bool:
        return all(v == self.n for v in self.equal.values())


def replay_chain(design: Design, meta: dict[str, str], header: list[str],
                 rows: list[list[str]]) -> ChainReplay:
    """Every output of the recorded stream's chain (generated/manifest.json "chains")
    from the raw counts the exact rows carry (``raw_<channel>``), with the parameter
    set the recording's ``s`` holds, through the L1 twin of each block
    (verification/chain_run.py composes the chain as the generated one does)."""
    import json

    from inclino.codegen.generate import lower_system

    from inclino import REPO_ROOT

    from .chain_run import manifest_chain, run_chain_on
    from .levels import to_raw

    if meta.get("exact") != "on":
        raise ReplayError("not a recording in exact output (# exact=on): no raw counts")
    raw_cols = [h for h in header if h.startswith("raw_")]
    if not raw_cols:
        raise ReplayError("the recording's rows carry no raw_<channel> columns")
    manifest = json.loads((REPO_ROOT / "generated" / "manifest.json").read_text())
    try:
        chain = manifest_chain(manifest, meta.get("name", ""))
    except KeyError as e:
        raise ReplayError(str(e)) from e
    params: dict[str, int] = {}
    for p in manifest["chains"]["params"]:
        v = meta.get(f"s.{p['key']}")
        if v is None:
            raise ReplayError(f"the recording's calibration (# s.) lacks {p['key']}")
        try:
            params[p["key"]] = int(v)
        except ValueError as e:
            raise ReplayError(f"# s.{p['key']}={v}: not the raw integer of exact output") from e
    if design.sha256 not in _IRS:
        _IRS[design.sha256] = {i.instance: i for i in lower_system(design)}
    irs = _IRS[design.sha256]
    twins = {name: Twin(ir) for name, ir in irs.items()}
    insts = {i.name: i for i in system(design)}

    def initial_for(ir: BlockIR) -> dict[str, int]:
        inst = insts[ir.instance]
        return {o: to_raw(s, inst.initial_state.get(o, 0.0))
                for o, s in zip(ir.state_pairs, ir.states, strict=True)}

    def col(name: str) -> NDArray[np.int64]:
        j = header.index(name)
        try:
            return np.array([int(r[j]) for r in rows], dtype=np.int64)
        except ValueError as e:
            raise ReplayError(f"column {name}: {e}") from e

    raw = {c[4:]: col(c) for c in raw_cols}
    res = run_chain_on(design, chain, irs, lambda ir: twins[ir.instance].step, initial_for,
                       raw, params)
    equal: dict[str, int] = {}
    first: dict[str, int | None] = {}
    for name, want in res.outputs.items():
        if name not in header:
            raise ReplayError(f"the recording lacks the chain's output column {name}")
        got = col(name)
        bad = np.flatnonzero(got != want)
        equal[name] = int(len(rows) - bad.size)
        first[name] = int(bad[0]) if bad.size else None
    return ChainReplay(meta.get("mode", "?"), chain["name"], len(rows), equal, first)
