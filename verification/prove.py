"""Proof of absence of runtime errors: Frama-C Eva over the generated code and the parsers.

For every entry of ``generated/manifest.json`` that has a step function (blocks, and
chains once they are generated) a driver is rendered from
``templates/prove/block_driver.c.j2``: every input and parameter over its declared range
and every state over its proven state range (``Frama_C_*_interval``), then the block's
``init`` and ``step``. An entry with ``max_steps`` (an accumulator whose state range
holds only for that many steps after ``init``, the manifest's operating condition) is
analysed as ``init`` followed by up to ``max_steps`` steps with every input free at each
step instead. The kernels of ``generated/inc_kernels.h`` are driven alone over their
whole argument domain (``templates/prove/kernels_driver.c.j2``), and the firmware's
parsers by the fixed drivers ``firmware/prove/eva_*.c`` (their buffers fully unknown
bytes), each with an ``eva_*.deps`` file listing the sources it links.

Everything runs under Eva with ``-machdep x86_16`` (16-bit ``int``, as on the PIC24)
and ``-warn-signed-downcast`` (an out-of-range conversion to a signed type is
implementation-defined: the generated code has none). Results come from Frama-C's
property report (``-report-csv``): an *alarm* is a property Eva emitted for a possible
runtime error that it could not prove; every ``range_*`` assertion of a driver (the
declared ranges) must be *Valid*. The interval Eva computes for each output
(``Frama_C_show_each_out_*``) is shown next to the declared range.
"""

from __future__ import annotations

import csv
import json
import math
import re
import shutil
import subprocess
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jinja2

import inclino

GENERATED = inclino.REPO_ROOT / "generated"
FIRMWARE_PROVE = inclino.REPO_ROOT / "firmware" / "prove"
#: false alarms of the generated code and output ranges Eva's intervals cannot show,
#: each with the reason (explained_alarms); every other alarm fails
GENERATED_EXPLAINED = inclino.REPO_ROOT / "verification" / "prove_explained.txt"
FRAMA_C = "frama-c"

#: the options of every analysis
EVA_OPTIONS: tuple[str, ...] = (
    "-machdep", "x86_16",
    "-warn-signed-downcast",
    "-eva",
    "-eva-no-print",
    "-eva-no-show-progress",
    "-eva-slevel", "100",
)

#: property kinds of Frama-C's alarms (the RTE categories Eva emits, Alarms module)
ALARM_KINDS = frozenset({
    "division_by_zero", "mem_access", "index_bound", "pointer_value", "shift",
    "signed_overflow", "unsigned_overflow", "signed_downcast", "unsigned_downcast",
    "float_to_int", "is_nan_or_infinite", "is_nan", "dangling_pointer", "initialization",
    "differing_blocks", "separation", "overlap", "bool_value", "function_pointer",
    "uninitialized_union", "invalid_pointer", "pointer_comparison", "ptr_comparison",
    "pointer_downcast", "special_float", "not_separated", "ptr_downcast",
})
#: statuses that count as proved (Dead: the property's statement is unreachable)
PROVED = frozenset({"Valid", "Considered valid", "Dead", "Valid but dead", "Unknown but dead"})

CTYPES = {
    "int8_t": (8, True), "uint8_t": (8, False),
    "int16_t": (16, True), "uint16_t": (16, False),
    "int32_t": (32, True), "uint32_t": (32, False),
}
#: signed driver values split by sign (block_driver)
MAX_SPLITS = 4
#: a real range bound this close (in LSB) to an integer is that integer (float noise)
LSB_TOL = 1e-6


class ProveError(Exception):
    """The analysis could not run (no Frama-C, a driver that does not parse, ...)."""


# ---------------------------------------------------------------------------------------
# Drivers
# ---------------------------------------------------------------------------------------


def raw_range(sig: dict[str, Any]) -> tuple[int, int]:
    """A signal's declared range in raw units of its C type (inclusive)."""
    fmt = sig["format"]
    ctype = fmt["ctype"]
    if ctype not in CTYPES:
        raise ProveError(f"{sig['name']}: C type {ctype!r} has no range")
    bits, signed = CTYPES[ctype]
    tlo, thi = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)
    if sig.get("binary_angle"):
        return tlo, thi  # a binary angle takes every value of its type (it wraps)
    lo_r, hi_r = (float(v) / float(fmt["scale"]) for v in sig["range"])
    lo = round(lo_r) if abs(lo_r - round(lo_r)) < LSB_TOL else math.ceil(lo_r)
    hi = round(hi_r) if abs(hi_r - round(hi_r)) < LSB_TOL else math.floor(hi_r)
    lo, hi = max(lo, tlo), min(hi, thi)
    if lo > hi:
        raise ProveError(f"{sig['name']}: declared range {sig['range']} holds no {ctype} value")
    return lo, hi


def _any(ctype: str, lo: int, hi: int) -> str:
    if CTYPES[ctype][1]:
        return f"any_signed({lo}LL, {hi}LL)"
    return f"any_unsigned({lo}ULL, {hi}ULL)"


def _sig(sig: dict[str, Any], field_name: str | None = None) -> dict[str, Any]:
    lo, hi = raw_range(sig)
    ctype = sig["format"]["ctype"]
    return {
        "name": sig["name"],
        "field": field_name or sig["name"],
        "tag": re.sub(r"\W", "_", field_name or sig["name"]),
        "ctype": ctype,
        "lo": lo,
        "hi": hi,
        "any": _any(ctype, lo, hi),
        "declared": list(sig["range"]),
        "unit": sig.get("unit", ""),
        "scale": float(sig["format"]["scale"]),
    }


def state_field(state: dict[str, Any]) -> str:
    """The state struct member of a manifest state: ``field`` if given, else the state
    input's name without its ``_prev`` (the output it is updated from)."""
    return str(state.get("field") or state["name"].removesuffix("_prev"))


def block_driver(entry: dict[str, Any]) -> dict[str, Any]:
    """The template variables of one manifest entry's driver."""
    instance = entry["instance"]
    fns = entry.get("functions") or {}
    step = fns.get("step")
    if not step or not step.endswith("_step"):
        raise ProveError(f"manifest entry {instance!r}: no step function named *_step")
    prefix = step.removesuffix("_step")
    types = {k: f"{prefix}_{k}_t" for k in ("in", "params", "state", "out")}
    types |= entry.get("types") or {}
    states = [_sig(s, state_field(s)) for s in entry.get("states") or []]
    params = [_sig(p) for p in entry.get("params") or []]
    inputs = [_sig(i) for i in entry.get("inputs") or []]
    outputs = [_sig(o) for o in entry.get("outputs") or []]
    if not outputs:
        raise ProveError(f"manifest entry {instance!r}: no outputs")
    # Eva keeps the two signs of a signed value apart where it is split: a negative
    # value cast to unsigned (the generated shifts work on unsigned bit patterns) is
    # then one interval, not the whole type. Inputs first, then states, then
    # at most MAX_SPLITS of them (2^MAX_SPLITS states at most). Parameters are not
    # split: they enter products, where a split does not help and costs time.
    # The analysis of `max_steps` runs splits nothing: its states multiply per step.
    steps = entry.get("max_steps")
    budget = 0 if steps else MAX_SPLITS
    for sig in (*inputs, *states):
        sig["split"] = budget > 0 and CTYPES[sig["ctype"]][1] and sig["lo"] < 0 < sig["hi"]
        budget -= int(sig["split"])
    for sig in params:
        sig["split"] = False
    args = (["&state"] if states else []) + (["&params"] if params else []) + ["&in", "&out"]
    if steps is not None and not fns.get("init"):
        raise ProveError(f"manifest entry {instance!r}: max_steps without an init function")
    headers = [f for f in entry.get("files") or [] if f.endswith(".h")] or [f"{prefix}.h"]
    mode = (
        f"Operating condition: init, then up to {steps} steps with every input free at each."
        if steps
        else "One step from any state in its proven range, with any input and parameter."
    )
    return {
        "file": f"{instance}.c",
        "instance": instance,
        "block": entry.get("block", instance),
        "equations": " ".join(entry.get("equations") or []) or "(no equation number)",
        "mode_doc": mode,
        "headers": headers,
        "state_t": types["state"] if states else None,
        "params_t": types["params"] if params else None,
        "in_t": types["in"],
        "out_t": types["out"],
        "init_fn": fns.get("init") if states else None,
        "states": states,
        "params": params,
        "inputs": inputs,
        "outputs": outputs,
        "steps": int(steps) if steps else 0,
        "step_call": f"{step}({', '.join(args)})",
    }


def _signals(manifest: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """``instance.name`` -> signal of every block input, parameter and output, and
    ``raw.<channel>`` -> the range and format of a raw channel (a block input fed by it)."""
    out: dict[str, dict[str, Any]] = {}
    for e in manifest.get("blocks", []):
        for role in ("inputs", "params", "outputs"):
            for sig in e.get(role) or []:
                out[f"{e['instance']}.{sig['name']}"] = sig
                src = sig.get("source", "")
                if role == "inputs" and isinstance(src, str) and src.startswith("raw."):
                    out.setdefault(src, sig)
    return out


def chain_driver(chain: dict[str, Any], manifest: dict[str, Any]) -> dict[str, Any]:
    """The template variables of a generated chain's driver (manifest ``chains``):
    parameters and raw channels over their ranges, from init through the samples."""
    name = chain["name"]
    sigs = _signals(manifest)
    table = manifest.get("chains") or {}
    by_inst = {e["instance"]: e for e in manifest.get("blocks", [])}

    def signal(key: str, what: str) -> dict[str, Any]:
        if key not in sigs:
            raise ProveError(f"chain {name!r}: {what} {key!r} is no signal of the manifest")
        return sigs[key]

    params = []
    for q in table.get("params") or []:
        sig = signal(q["key"], "parameter")
        d = _sig(sig, q["key"])
        if d["ctype"] != q.get("ctype", d["ctype"]):
            raise ProveError(f"chain {name!r}: parameter {q['key']} is {q['ctype']} in the "
                             f"table, {d['ctype']} in its block")
        params.append(d)
    raw = [_sig(signal(f"raw.{c}", "raw channel"), c) for c in table.get("raw") or []]

    def outs(items: list[dict[str, Any]]) -> list[dict[str, Any]]:
        res = []
        for o in items:
            sig = dict(signal(o["signal"], "output"))
            if o.get("bam16") or o.get("ctype", sig["format"]["ctype"]) != sig["format"]["ctype"]:
                # a binary angle narrowed to 16 bits (or retyped): every value of its type
                sig = sig | {"binary_angle": True,
                             "format": sig["format"] | {"ctype": o.get("ctype", "uint16_t")}}
            d = _sig(sig, o["name"])
            res.append(d)
        return res

    outputs = outs(chain.get("outputs") or [])
    results = outs(chain.get("results") or [])
    steps = max((by_inst[i].get("max_steps") or 0 for i in chain.get("instances", [])
                 if i in by_inst), default=0)
    prefix = f"inc_chain_{name}"
    mode = (f"Operating condition: init, then up to {steps} samples (a member block's "
            "max_steps)" if steps else "From init, any number of samples")
    if results:
        mode += ", then finish (the batch's results)."
    else:
        mode += "."
    return {
        "file": f"chain_{name}.c",
        "name": name,
        "purpose": chain.get("purpose", ""),
        "instances": list(chain.get("instances") or []),
        "mode_doc": mode,
        "header": f"{prefix}.h",
        "prefix": prefix,
        "state_t": f"{prefix}_state_t",
        "out_t": f"{prefix}_out_t",
        "result_t": f"{prefix}_result_t" if results else None,
        "params": params,
        "raw": raw,
        "outputs": outputs,
        "results": results,
        "steps": steps,
    }


_PROTO = re.compile(r"^\s*((?:u?int(?:8|16|32)_t))\s+(inc_\w+)\s*\(([^)]*)\)\s*;", re.M)


def kernel_prototypes(header: Path) -> list[dict[str, Any]]:
    """The kernels of ``inc_kernels.h``: result type, name, argument types and names."""
    out = []
    for m in _PROTO.finditer(header.read_text()):
        args = []
        for a in m.group(3).split(","):
            parts = a.split()
            if len(parts) != 2 or parts[0] not in CTYPES:
                raise ProveError(f"{header.name}: {m.group(2)}: argument {a.strip()!r}")
            bits, signed = CTYPES[parts[0]]
            lo, hi = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)
            args.append({"ctype": parts[0], "name": parts[1], "any": _any(parts[0], lo, hi)})
        out.append({"ret": m.group(1), "name": m.group(2), "args": args})
    if not out:
        raise ProveError(f"{header}: no kernel prototype found")
    return out


def environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(inclino.REPO_ROOT / "templates" / "prove"),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        autoescape=False,
    )


# ---------------------------------------------------------------------------------------
# Running Eva and reading its report
# ---------------------------------------------------------------------------------------


@dataclass
class Interval:
    lo: int | None  # None: unbounded (Eva's --)
    hi: int | None

    def text(self) -> str:
        lo = "--" if self.lo is None else str(self.lo)
        hi = "--" if self.hi is None else str(self.hi)
        return f"[{lo}..{hi}]"

    def within(self, lo: int, hi: int) -> bool:
        return self.lo is not None and self.hi is not None and lo <= self.lo and self.hi <= hi


@dataclass
class OutputCheck:
    name: str
    declared: tuple[int, int]  # raw
    declared_real: tuple[float, float]
    unit: str
    scale: float
    computed: Interval | None
    status: str  # of the range_out_ assertion
    explained: str = ""  # why the declared range holds where Eva's interval is wider

    @property
    def proved(self) -> bool:
        return (
            self.status == "Valid"
            and self.computed is not None
            and self.computed.within(*self.declared)
        )

    @property
    def ok(self) -> bool:
        return self.proved or (bool(self.explained) and self.computed is not None)


@dataclass
class Result:
    name: str
    kind: str  # block | chain | kernels | firmware
    analysis: str
    seconds: float
    alarms: list[dict[str, str]] = field(default_factory=list)
    unproved: list[dict[str, str]] = field(default_factory=list)  # non-alarm properties
    explained: list[dict[str, str]] = field(default_factory=list)  # false alarms, each why
    outputs: list[OutputCheck] = field(default_factory=list)
    shown: dict[str, Interval] = field(default_factory=dict)
    error: str = ""

    @property
    def ok(self) -> bool:
        return (
            not self.error
            and not self.alarms
            and not self.unproved
            and all(o.ok for o in self.outputs)
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "kind": self.kind,
            "analysis": self.analysis,
            "seconds": round(self.seconds, 2),
            "ok": self.ok,
            "error": self.error,
            "alarms": self.alarms,
            "unproved": self.unproved,
            "explained": self.explained,
            "outputs": [
                {
                    "name": o.name,
                    "declared_raw": list(o.declared),
                    "declared": list(o.declared_real),
                    "unit": o.unit,
                    "computed_raw": None if o.computed is None else [o.computed.lo, o.computed.hi],
                    "computed": None if o.computed is None else [
                        None if v is None else v * o.scale
                        for v in (o.computed.lo, o.computed.hi)
                    ],
                    "status": o.status,
                    "proved": o.proved,
                    "explained": o.explained,
                    "ok": o.ok,
                }
                for o in self.outputs
            ],
            "shown": {k: [v.lo, v.hi] for k, v in self.shown.items()},
        }


_SHOW = re.compile(r"Frama_C_show_each_(\w+):\s*(.*)$")
_NUM = r"-?\d+|--"
_RANGE = re.compile(rf"\[({_NUM})\s*\.\.\s*({_NUM})\]")
_SET = re.compile(r"\{([^}]*)\}")
_SUMMARY = re.compile(r"(\d+|No) alarms? generated by the analysis")


def parse_value(text: str) -> Interval | None:
    """Eva's printed integer value: ``{1; 2}``, ``[a..b]``, ``[a..b],r%m``, ``[--..--]``."""
    text = text.strip()
    m = _RANGE.match(text)
    if m:
        lo, hi = (None if g == "--" else int(g) for g in m.groups())
        return Interval(lo, hi)
    m = _SET.match(text)
    if m:
        vals = [int(v) for v in m.group(1).replace(";", " ").split() if v]
        if vals:
            return Interval(min(vals), max(vals))
    return None


def parse_shown(log: str) -> dict[str, Interval]:
    """The union of every ``Frama_C_show_each_<tag>`` value of the log, per tag."""
    out: dict[str, Interval] = {}
    lines = log.splitlines()
    for i, line in enumerate(lines):
        m = _SHOW.search(line)
        if not m:
            continue
        text = m.group(2)
        if not text.strip() and i + 1 < len(lines):
            text = lines[i + 1]  # Eva wraps a long message: the value on the next line
        v = parse_value(text)
        tag = m.group(1)
        if v is None:
            v = Interval(None, None)
        if tag in out:
            a = out[tag]
            lo = None if a.lo is None or v.lo is None else min(a.lo, v.lo)
            hi = None if a.hi is None or v.hi is None else max(a.hi, v.hi)
            v = Interval(lo, hi)
        out[tag] = v
    return out


def read_report(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh, delimiter="\t"))


def _where(row: dict[str, str]) -> str:
    d = row.get("directory", "")
    f = row.get("file", "")
    root = str(inclino.REPO_ROOT)
    if d.startswith(root):
        d = d[len(root) + 1:]
    path = f if d in ("", ".") else f"{d}/{f}"
    return f"{path}:{row.get('line', '')}"


_ASSERT_TAG = re.compile(r"assert\s+(range_\w+)\s*:")


def assertion_tags(driver: Path) -> dict[tuple[str, int], str]:
    """(file name, line) -> name of each named ``range_*`` assertion of a driver (the
    report gives an assertion's place and predicate, not its name)."""
    return {
        (driver.name, n): m.group(1)
        for n, line in enumerate(driver.read_text().splitlines(), start=1)
        if (m := _ASSERT_TAG.search(line))
    }


def classify(
    rows: Iterable[dict[str, str]], tags: dict[tuple[str, int], str] | None = None
) -> tuple[list[dict[str, str]], list[dict[str, str]], dict[str, str]]:
    """(alarms, other unproved properties, status of each range_* assertion): one
    assertion seen several times (a loop unrolled) keeps its worst status."""
    alarms, unproved, ranges = [], [], {}
    tags = tags or {}
    for r in rows:
        kind, status = r.get("property kind", ""), r.get("status", "")
        prop, fn = r.get("property", ""), r.get("function", "")
        item = {"kind": kind, "where": _where(r), "function": fn, "status": status,
                "property": prop}
        line = int(r["line"]) if r.get("line", "").isdigit() else -1
        tag = tags.get((r.get("file", ""), line))
        if kind == "user assertion" and tag:
            if ranges.get(tag, "Valid") == "Valid":
                ranges[tag] = status
            continue
        if kind in ALARM_KINDS:
            if status != "Valid":
                alarms.append(item)
            continue
        if fn.startswith("Frama_C_"):
            continue  # the analyser's own built-ins (show_each has no contract to prove)
        if status not in PROVED:
            unproved.append(item)
    return alarms, unproved, ranges


def frama_c_version() -> str:
    exe = shutil.which(FRAMA_C)
    if exe is None:
        raise ProveError(
            "frama-c not found (Debian: apt-get install frama-c-base; `make` installs it as root)"
        )
    p = subprocess.run([exe, "-version"], capture_output=True, text=True, check=False)
    return p.stdout.strip()


def run_eva(
    sources: list[Path],
    work: Path,
    tag: str,
    includes: list[Path],
    extra: tuple[str, ...] = (),
) -> tuple[str, list[dict[str, str]], float]:
    """Run Eva on sources; (log, report rows, seconds). Raises ProveError if it fails."""
    work.mkdir(parents=True, exist_ok=True)
    csv_path = work / f"{tag}.csv"
    log_path = work / f"{tag}.log"
    csv_path.unlink(missing_ok=True)
    cpp = " ".join(f"-I{p}" for p in includes)
    cmd = [FRAMA_C, *EVA_OPTIONS, *extra, f"-cpp-extra-args={cpp}",
           *[str(s) for s in sources], "-report-csv", str(csv_path)]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, check=False)
    seconds = time.perf_counter() - t0
    log = p.stdout + p.stderr
    log_path.write_text(" ".join(cmd) + "\n\n" + log)
    if p.returncode != 0 or not csv_path.exists():
        tail = "\n".join(log.strip().splitlines()[-15:])
        raise ProveError(f"frama-c failed on {tag} (exit {p.returncode}, log {log_path}):\n{tail}")
    return log, read_report(csv_path), seconds


def _summary_check(log: str, alarms: list[dict[str, str]], tag: str) -> str:
    """An error when Eva's own summary disagrees with the alarms read from the report."""
    m = _SUMMARY.search(log)
    if not m:
        return f"{tag}: Eva printed no analysis summary"
    n = 0 if m.group(1) == "No" else int(m.group(1))
    if n != len(alarms):
        return f"{tag}: Eva's summary says {n} alarm(s), the report lists {len(alarms)}"
    return ""


def _degenerate(log: str) -> str:
    for bad in ("Degeneration occurred", "Neither code nor specification",
                "NON TERMINATING FUNCTION", "non-terminating"):
        if bad in log:
            return f"the analysis did not complete: {bad!r} (see the log)"
    return ""


def c_sources_for(entry_files: list[str], manifest: dict[str, Any], gen_dir: Path) -> list[Path]:
    """The entry's C files plus those of every manifest entry its code calls, the kernels,
    and the defaults when referenced (found from the call names in the sources)."""
    by_fn: dict[str, list[str]] = {}
    for e in manifest.get("blocks", []):
        for fn in (e.get("functions") or {}).values():
            if fn:
                by_fn[fn] = [f for f in e.get("files") or [] if f.endswith(".c")]
    todo = [f for f in entry_files if f.endswith(".c")]
    seen: list[str] = []
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.append(f)
        text = (gen_dir / f).read_text()
        for fn in re.findall(r"\b(inc_\w+_(?:step|init))\s*\(", text):
            todo += [g for g in by_fn.get(fn, []) if g not in seen]
        if "_DEFAULT_PARAMS" in text:
            todo.append("inc_defaults.c")
    if (gen_dir / "inc_kernels.c").exists() and "inc_kernels.c" not in seen:
        seen.append("inc_kernels.c")
    return [gen_dir / f for f in sorted(seen)]


def prove_entry(entry: dict[str, Any], manifest: dict[str, Any], work: Path,
                gen_dir: Path = GENERATED) -> Result:
    name = entry["instance"]
    kind = "chain" if name.startswith("chain") or entry.get("kind") == "chain" else "block"
    try:
        d = block_driver(entry)
    except (ProveError, KeyError, TypeError, ValueError) as exc:
        return Result(name, kind, "driver", 0.0, error=f"cannot render the driver: {exc}")
    analysis = f"init + {d['steps']} steps" if d["steps"] else (
        "init, step" if d["init_fn"] else "step")
    driver = work / "drivers" / d["file"]
    driver.parent.mkdir(parents=True, exist_ok=True)
    driver.write_text(environment().get_template("block_driver.c.j2").render(d=d))
    res = Result(name, kind, analysis, 0.0)
    try:
        srcs = c_sources_for(list(entry.get("files") or []), manifest, gen_dir)
        log, rows, res.seconds = run_eva([driver, *srcs], work / "out", name, [gen_dir])
    except (ProveError, OSError) as exc:
        res.error = str(exc)
        return res
    _read_results(res, driver, log, rows, d["outputs"], name)
    return res


def prove_chain(chain: dict[str, Any], manifest: dict[str, Any], work: Path,
                gen_dir: Path = GENERATED) -> Result:
    name = f"chain_{chain.get('name', '?')}"
    try:
        d = chain_driver(chain, manifest)
    except (ProveError, KeyError, TypeError, ValueError) as exc:
        return Result(name, "chain", "driver", 0.0, error=f"cannot render the driver: {exc}")
    analysis = (f"init + {d['steps']} samples" if d["steps"] else "init + any samples") + (
        ", finish" if d["results"] else "")
    driver = work / "drivers" / d["file"]
    driver.parent.mkdir(parents=True, exist_ok=True)
    driver.write_text(environment().get_template("chain_driver.c.j2").render(d=d))
    res = Result(name, "chain", analysis, 0.0)
    try:
        srcs = c_sources_for([f"{d['prefix']}.c"], manifest, gen_dir)
        log, rows, res.seconds = run_eva([driver, *srcs], work / "out", name, [gen_dir])
    except (ProveError, OSError) as exc:
        res.error = str(exc)
        return res
    _read_results(res, driver, log, rows, d["outputs"] + d["results"], name)
    return res


def _read_results(res: Result, driver: Path, log: str, rows: list[dict[str, str]],
                  outputs: list[dict[str, Any]], name: str,
                  explained: Path = GENERATED_EXPLAINED) -> None:
    """Alarms, explained alarms, output checks and other range assertions of a run."""
    tags = assertion_tags(driver)
    res.alarms, res.unproved, ranges = classify(rows, tags)
    res.shown = parse_shown(log)
    res.error = _degenerate(log) or _summary_check(log, res.alarms, name)
    for tag in tags.values():
        ranges.setdefault(tag, "missing")
    why = explained_alarms(explained)
    for a in res.alarms:
        reason = why.get((a["where"], a["kind"]))
        if reason:
            a["explained"] = reason
    res.explained = [a for a in res.alarms if a.get("explained")]
    res.alarms = [a for a in res.alarms if not a.get("explained")]
    for o in outputs:
        res.outputs.append(OutputCheck(
            o["field"], (o["lo"], o["hi"]), tuple(o["declared"]), o["unit"], o["scale"],
            res.shown.get(f"out_{o['field']}"), ranges.get(f"range_out_{o['field']}", "missing"),
            why.get((f"{name}.{o['field']}", "output_range"), ""),
        ))
    for tag, status in sorted(ranges.items()):
        if not tag.startswith("range_out_") and status != "Valid":
            res.unproved.append({"kind": "user assertion", "where": driver.name,
                                 "function": "main", "status": status, "property": tag})


def prove_kernels(work: Path, gen_dir: Path = GENERATED) -> Result:
    res = Result("inc_kernels", "kernels", "every kernel, every argument value", 0.0)
    try:
        kernels = kernel_prototypes(gen_dir / "inc_kernels.h")
        driver = work / "drivers" / "inc_kernels.c"
        driver.parent.mkdir(parents=True, exist_ok=True)
        driver.write_text(environment().get_template("kernels_driver.c.j2").render(
            kernels=kernels))
        log, rows, res.seconds = run_eva([driver, gen_dir / "inc_kernels.c"], work / "out",
                                         "inc_kernels", [gen_dir])
    except (ProveError, OSError) as exc:
        res.error = str(exc)
        return res
    res.alarms, res.unproved, _ = classify(rows)
    res.shown = parse_shown(log)
    res.error = _degenerate(log) or _summary_check(log, res.alarms, "inc_kernels")
    missing = [k["name"] for k in kernels if f"ret_{k['name']}" not in res.shown]
    if missing:
        res.error = res.error or f"no result computed for {', '.join(missing)} (unreachable?)"
    return res


def explained_alarms(path: Path) -> dict[tuple[str, str], str]:
    """``<file>:<line> <alarm kind> <reason>`` lines (``#`` comments): alarms shown not
    to occur, each with the reason (a false alarm of the analysis' precision); also
    ``<instance>.<output> output_range <reason>`` for a declared output range that
    holds although Eva's interval is wider. A listed alarm that Eva no longer raises
    is harmless; a changed line of generated code makes its alarm count again."""
    out: dict[tuple[str, str], str] = {}
    if not path.exists():
        return out
    for n, line in enumerate(path.read_text().splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        parts = line.split(None, 2)
        if len(parts) < 3:
            raise ProveError(f"{path.name}:{n}: expected '<file>:<line> <kind> <reason>'")
        out[(parts[0], parts[1])] = parts[2]
    return out


def firmware_drivers(folder: Path = FIRMWARE_PROVE) -> list[Path]:
    return sorted(folder.glob("eva_*.c"))


def prove_firmware(driver: Path, work: Path) -> Result:
    """A fixed driver of firmware/prove/: the sources its .deps lists, the firmware's
    include folders; every alarm counts."""
    name = driver.stem.removeprefix("eva_")
    res = Result(name, "firmware", "buffers of unknown bytes", 0.0)
    deps = driver.with_suffix(".deps")
    root = inclino.REPO_ROOT
    try:
        if not deps.exists():
            raise ProveError(f"{deps} missing (the sources the driver links)")
        srcs = [root / s for s in deps.read_text().split()]
        missing = [str(s) for s in srcs if not s.exists()]
        if missing:
            raise ProveError(f"{deps.name}: no such source: {', '.join(missing)}")
        inc = [root / p for p in ("generated", "firmware/hal", "firmware/drivers",
                                  "firmware/app", "firmware/prove")]
        head = driver.read_text()[:2000]
        extra = tuple(o for line in re.findall(r"eva-option:(.*)", head) for o in line.split())
        log, rows, res.seconds = run_eva([driver, *srcs], work / "out", f"fw_{name}", inc, extra)
    except (ProveError, OSError) as exc:
        res.error = str(exc)
        return res
    _read_results(res, driver, log, rows, [], name, driver.with_suffix(".explained"))
    return res


# ---------------------------------------------------------------------------------------
# All of it
# ---------------------------------------------------------------------------------------


def _g(x: float) -> str:
    return f"{x:.6g}"


def output_text(o: OutputCheck) -> str:
    comp = "?" if o.computed is None else (
        "[" + ("--" if o.computed.lo is None else _g(o.computed.lo * o.scale)) + ", "
        + ("--" if o.computed.hi is None else _g(o.computed.hi * o.scale)) + "]")
    mark = ("ok" if o.proved else "explained" if o.ok else
            "OUTSIDE" if o.status != "missing" else "MISSING")
    return (f"{o.name} {comp} in [{_g(o.declared_real[0])}, {_g(o.declared_real[1])}]"
            f" {o.unit} {mark}")


def table(results: list[Result]) -> str:
    lines = [f"{'name':<28} {'kind':<8} {'analysis':<22} {'alarms':>6} {'s':>6}  outputs "
             "(Eva's interval in the declared range)"]
    for r in results:
        outs = [output_text(o) for o in r.outputs] or [
            f"{k} {v.text()}" for k, v in r.shown.items()] or ["-"]
        alarms = "ERR" if r.error else str(len(r.alarms)) + (
            f"+{len(r.explained)}e" if r.explained else "")
        lines.append(f"{r.name:<28} {r.kind:<8} {r.analysis:<22} {alarms:>6} "
                     f"{r.seconds:>6.1f}  {outs[0]}")
        lines += [f"{'':<75}{o}" for o in outs[1:]]
        if r.error:
            lines += [f"    error: {ln}" for ln in r.error.splitlines()]
        for a in r.alarms + r.unproved:
            lines.append(f"    {a['status']}: {a['kind']} at {a['where']} ({a['function']}): "
                         f"{a['property']}")
        for a in r.explained:
            lines.append(f"    explained: {a['kind']} at {a['where']}: {a['explained']}")
        for o in r.outputs:
            if o.explained and not o.proved:
                lines.append(f"    explained: {r.name}.{o.name} range: {o.explained}")
    return "\n".join(lines)


def prove_all(
    work: Path,
    only: list[str] | None = None,
    progress: Callable[[str], None] | None = None,
    manifest_path: Path = GENERATED / "manifest.json",
    firmware: bool = True,
    jobs: int = 2,
) -> list[Result]:
    """Every analysis, ``jobs`` Frama-C processes at a time; results in a fixed order."""
    from concurrent.futures import ThreadPoolExecutor

    frama_c_version()  # fails early with how to install it
    manifest = json.loads(manifest_path.read_text())
    gen_dir = manifest_path.parent
    tasks: list[tuple[str, Callable[[], Result]]] = []

    def want(n: str) -> bool:
        return not only or n in only

    for entry in manifest.get("blocks", []):
        if (entry.get("functions") or {}).get("step") and want(entry["instance"]):
            tasks.append((entry["instance"],
                          lambda e=entry: prove_entry(e, manifest, work, gen_dir)))
    for chain in (manifest.get("chains") or {}).get("chains") or []:
        if want(f"chain_{chain.get('name')}"):
            tasks.append((f"chain {chain.get('name')}",
                          lambda c=chain: prove_chain(c, manifest, work, gen_dir)))
    if want("inc_kernels"):
        tasks.append(("inc_kernels", lambda: prove_kernels(work, gen_dir)))
    if firmware:
        for drv in firmware_drivers():
            if want(drv.stem.removeprefix("eva_")):
                tasks.append((f"firmware {drv.stem}", lambda d=drv: prove_firmware(d, work)))

    def run(task: tuple[str, Callable[[], Result]]) -> Result:
        if progress:
            progress(f"prove: {task[0]}")
        return task[1]()

    with ThreadPoolExecutor(max_workers=max(1, jobs)) as pool:
        results = list(pool.map(run, tasks))
    if only:
        names = {r.name for r in results}
        unknown = [n for n in only if n not in names]
        if unknown:
            raise ProveError(f"no manifest entry, kernel or firmware driver named: "
                             f"{', '.join(unknown)}")
    return results


def write_json(results: list[Result], path: Path, version: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({
        "frama_c": version,
        "options": list(EVA_OPTIONS),
        "ok": all(r.ok for r in results),
        "results": [r.to_json() for r in results],
    }, indent=2) + "\n")
