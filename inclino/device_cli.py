"""``inclino device ...`` and ``inclino replay``: the host tool of a board (issue 12).

Every command talks to the board (or the virtual device's pty) through
verification/terminal_client.py. Errors: the device's ``ERR`` gives exit status 1
with its message; a port that cannot be opened, that is not an inclino board,
that goes silent or vanishes gives exit status 2 with what was wrong and, where
an output file was asked for, what was received so far is written to it.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .verification import terminal_client as tc

Add = Callable[[str, Callable[[argparse.Namespace], int], str], argparse.ArgumentParser]

#: where the README's virtual-device example puts its pty link (`--link`)
DEFAULT_VDEV_LINK = "build/inclino-device.tty"
STREAM_MODES = ("n", "m", "e", "j")


def _err(msg: str) -> None:
    print(f"inclino device: error: {msg}", file=sys.stderr)


def _note(msg: str) -> None:
    print(f"[inclino] {msg}", file=sys.stderr, flush=True)


def _open(args: argparse.Namespace) -> tc.TerminalClient:
    return tc.open_port(args.port, timeout=args.timeout)


def _save_partial(reply: tc.Reply | None, out: str | None) -> None:
    if reply is None or out is None:
        return
    path = reply.write(Path(out))
    _note(f"kept what was received in {path} ({len(reply.rows)} rows, "
          f"{len(reply.results)} results, complete={reply.complete})")


def _guard(fn: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    """Terminal errors as one line and an exit status, keeping the partial reply."""

    def run(args: argparse.Namespace) -> int:
        try:
            return fn(args)
        except tc.DeviceError as e:
            _err(str(e))
            _save_partial(e.reply, getattr(args, "out", None))
            return 1
        except tc.TerminalError as e:
            _err(str(e))
            _save_partial(e.reply, getattr(args, "out", None))
            return 2
        except KeyboardInterrupt:  # during a batch (streams stop on their letter)
            _err("interrupted; the device finishes its batch on its own")
            return 130

    return run


def _progress_bar(total: int | None, desc: str, quiet: bool) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="line", disable=quiet, leave=False,
                file=sys.stderr)


def run_with_progress(client: tc.TerminalClient, letter: str, quiet: bool = False,
                      **kw: Any) -> tc.Reply:
    """One command with a progress bar over its rows (batch: samples=N; o: slots_used=N;
    p: erased_pages of pages=N)."""
    bar: Any = None

    def on_line(reply: tc.Reply, ln: str) -> bool | None:
        nonlocal bar
        if bar is None and reply.name:
            total = reply.attrs.get("samples") or reply.attrs.get("slots_used") \
                or reply.attrs.get("pages")
            bar = _progress_bar(int(total) if total else None, f"{letter} {reply.name}", quiet)
        if bar is not None:
            if "pages" in reply.attrs and ln.startswith("erased_pages="):
                bar.n = int(ln.split("=", 1)[1])
                bar.refresh()
            elif reply.rows and ln[:1].isdigit():
                bar.update(1)
        user = kw.get("on_line")
        return user(reply, ln) if user is not None else None

    kw2 = {k: v for k, v in kw.items() if k != "on_line"}
    try:
        return client.command(letter, on_line=on_line, **kw2)
    finally:
        if bar is not None:
            bar.close()


# --- ports --------------------------------------------------------------------


def cmd_ports(args: argparse.Namespace) -> int:
    from serial.tools import list_ports

    found: list[tuple[str, str]] = [(p.device, p.description or "") for p in list_ports.comports()]
    extra = list(args.also or [])
    if Path(DEFAULT_VDEV_LINK).is_symlink():
        extra.append(DEFAULT_VDEV_LINK)
    for e in extra:
        if e not in (f[0] for f in found):
            target = str(Path(e).resolve()) if Path(e).is_symlink() else ""
            found.append((e, f"link to {target}" if target else "given"))
    if not found:
        print("no serial ports found (a virtual device: inclino-device --link PATH, "
              "then inclino device ports --also PATH)")
        return 1
    boards = 0
    for dev, desc in found:
        if args.no_probe:
            print(f"{dev:<28} {desc}")
            continue
        p = tc.probe_port(dev, timeout=args.timeout)
        boards += p.inclino
        mark = "inclino" if p.inclino else "-"
        print(f"{dev:<28} {mark:<8} {desc}  ({p.detail})")
    if not args.no_probe:
        print(f"{boards} inclino board(s) of {len(found)} port(s)")
    return 0


# --- run ------------------------------------------------------------------------


def cmd_run(args: argparse.Namespace) -> int:
    letter = args.cmd.strip()
    if len(letter) != 1:
        _err(f"CMD is one command letter (see `inclino device run ?`), got {args.cmd!r}")
        return 2
    with _open(args) as c:
        rows = args.samples
        if rows is None and args.seconds is not None:
            rows = round(args.seconds * _sample_rate())
        reply = run_with_progress(c, letter, args.quiet, stop_after_rows=rows)
    _print_reply(reply, args.out is None)
    if args.out:
        path = reply.write(Path(args.out))
        _note(f"wrote {path} ({len(reply.rows)} rows, {len(reply.results)} results)")
    if reply.dropped_lines:
        _note(f"the device dropped {reply.dropped_lines} lines (host read too slowly)")
    return 0


def _print_reply(reply: tc.Reply, rows_too: bool) -> None:
    for n in reply.notices:
        print(n)
    if reply.header is not None:
        print(f"{reply.letter} {reply.name}: {len(reply.rows)} rows of {','.join(reply.header)}")
        if rows_too:
            for r in reply.rows[:5]:
                print("  " + ",".join(r))
            if len(reply.rows) > 5:
                print(f"  ... ({len(reply.rows) - 5} more; --out FILE keeps them all)")
    for t in reply.text:
        print(t)
    for k, v in reply.results:
        print(f"{k}={v}")


def _sample_rate() -> float:
    from .models.design import load_design

    return load_design().sampling.sample_rate_hz


# --- record -------------------------------------------------------------------------


def cmd_record(args: argparse.Namespace) -> int:
    rows = round(args.seconds * _sample_rate())
    with _open(args) as c:
        before = c.set_exact(True)  # integers bit for bit, when the firmware has `x`
        try:
            cal = c.command("s")
            reply = run_with_progress(c, args.mode, args.quiet, stop_after_rows=rows)
        finally:
            if before is False:
                c.set_exact(False)
    write_recording(Path(args.out), reply, cal, exact=before is not None)
    _note(f"wrote {args.out}: {len(reply.rows)} rows of {args.mode} {reply.name}, "
          f"dropped_lines={reply.dropped_lines}")
    return 0


def write_recording(path: Path, reply: tc.Reply, cal: tc.Reply, exact: bool = False) -> None:
    """A recording: '# key=value' lines (the mode, exact output on or off, the
    calibration in use from `s`), then the stream's CSV header and rows, as the
    device printed them."""
    path.parent.mkdir(parents=True, exist_ok=True)
    head = [f"# mode={reply.letter}", f"# name={reply.name}",
            f"# exact={'on' if exact else 'off'}", f"# dropped_lines={reply.dropped_lines}"]
    head += [f"# s.{k}={v}" for k, v in cal.results]
    body = [",".join(reply.header or [])] + [",".join(r) for r in reply.rows]
    path.write_text("\n".join(head + body) + "\n")


def read_recording(path: Path) -> tuple[dict[str, str], list[str], list[list[str]]]:
    meta: dict[str, str] = {}
    header: list[str] = []
    rows: list[list[str]] = []
    for n, ln in enumerate(Path(path).read_text().splitlines(), 1):
        if ln.startswith("#"):
            k, _, v = ln[1:].strip().partition("=")
            meta[k] = v
        elif not header:
            header = ln.split(",")
        elif ln:
            r = ln.split(",")
            if len(r) != len(header):
                raise ValueError(f"{path}:{n}: {len(r)} fields, the header has {len(header)}")
            rows.append(r)
    if not header:
        raise ValueError(f"{path}: no CSV header (not a recording of `inclino device record`)")
    return meta, header, rows


# --- log ---------------------------------------------------------------------------


def cmd_log(args: argparse.Namespace) -> int:
    with _open(args) as c:
        reply = run_with_progress(c, "o", args.quiet)
    v = reply.values
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    cols = ["slot", "seq", "type", "index", "value_deg", "time_ms", "run"]
    recs = log_records(reply)
    path.write_text("\n".join([",".join(cols)] + [
        f"{r['slot']},{r['seq']},{r['type']},{r['index']},{r['value_deg']:.2f},{r['time_ms']},"
        f"{r['run']}" for r in recs]) + "\n")
    used, total = int(v.get("slots_used", "0")), int(v.get("slots_total", "0") or 0)
    fill = 100.0 * used / total if total else float("nan")
    print(f"records={len(recs)} torn_skipped={v.get('torn_skipped', '?')} "
          f"slots_used={used} slots_total={total} fill={fill:.1f}% "
          f"log_status={v.get('log_status', '?')} "
          f"power_ups={max((r['run'] for r in recs), default=0)}")
    if "read_errors" in v:
        print(f"read_errors={v['read_errors']} (slots the EEPROM did not return)")
    _note(f"wrote {path}")
    if args.plot:
        plot_log(recs, Path(args.plot))
        _note(f"wrote {args.plot}")
    return 0


def log_records(reply: tc.Reply) -> list[dict[str, Any]]:
    """The `o` rows typed; `run` numbers the power-ups (a power-up marker record, or
    time_ms going back, starts a new one)."""
    out: list[dict[str, Any]] = []
    run, last_t = 1, -1
    for row in reply.rows:
        d = dict(zip(reply.header or [], row, strict=True))
        t = int(d["time_ms"])
        if out and (t < last_t or "power" in d["type"]):
            run += 1
        last_t = t
        out.append({"slot": int(d["slot"]), "seq": int(d["seq"]), "type": d["type"],
                    "index": int(d["index"]), "value_deg": float(d["value_deg"]),
                    "time_ms": t, "run": run})
    return out


def plot_log(recs: list[dict[str, Any]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4))
    for typ in sorted({r["type"] for r in recs}):
        for run in sorted({r["run"] for r in recs}):
            pts = [r for r in recs if r["type"] == typ and r["run"] == run]
            if pts:
                ax.plot([p["time_ms"] / 1000.0 for p in pts], [p["value_deg"] for p in pts],
                        ".", ms=3, label=f"{typ} (power-up {run})")
    ax.set_xlabel("time since power-up [s]")
    ax.set_ylabel("value [deg]")
    ax.set_title(f"EEPROM log: {len(recs)} records")
    if recs:
        ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --- erase-log, reset-calibration -----------------------------------------------------


def _confirm(args: argparse.Namespace, what: str) -> bool:
    if args.yes:
        return True
    if not sys.stdin.isatty():
        _err(f"{what}: not confirmed (no terminal to ask on); pass --yes")
        return False
    answer = input(f"{what} on {args.port}? Type yes to go on: ").strip().lower()
    if answer != "yes":
        _err(f"{what}: not confirmed, nothing done")
        return False
    return True


def cmd_erase_log(args: argparse.Namespace) -> int:
    if not _confirm(args, "erase the whole EEPROM log (the calibration is written back)"):
        return 1
    with _open(args) as c:
        reply = run_with_progress(c, "p", args.quiet)
    v = reply.values
    print(f"erase={v.get('erase')} erased_pages={v.get('erased_pages')} "
          f"calibration_rewritten={v.get('calibration_rewritten')}")
    return 0 if v.get("erase") == "ok" else 1


def cmd_reset_calibration(args: argparse.Namespace) -> int:
    if not _confirm(args, "reset the stored calibration to the generated defaults"):
        return 1
    with _open(args) as c:
        reply = c.command("r")
    v = reply.values
    print(f"reset={v.get('reset')} calibration_source={v.get('calibration_source')}")
    return 0 if v.get("reset") == "ok" else 1


# --- wiring -------------------------------------------------------------------------


def add_commands(add: Add) -> None:
    dev = add("device", _no_sub, "talk to a board (or the virtual device) over its serial port")
    sub = dev.add_subparsers(dest="device_command", metavar="SUBCOMMAND", required=True)

    def sp(name: str, fn: Callable[[argparse.Namespace], int], help_: str,
           port: bool = True) -> argparse.ArgumentParser:
        p = sub.add_parser(name, help=help_, description=help_)
        if port:
            p.add_argument("--port", required=True, help="serial port (or the virtual device's "
                           "--link path)")
        p.add_argument("--timeout", type=float, default=tc.DEFAULT_TIMEOUT_S,
                       help=f"longest silence accepted, s (default {tc.DEFAULT_TIMEOUT_S:g})")
        p.add_argument("--quiet", action="store_true", help="no progress bars")
        p.set_defaults(func=_guard(fn))
        return p

    p = sp("ports", cmd_ports, "list serial ports and say which answer like an inclino board",
           port=False)
    p.add_argument("--also", action="append", metavar="PATH",
                   help=f"also probe this port (repeatable; {DEFAULT_VDEV_LINK} is when present)")
    p.add_argument("--no-probe", action="store_true", help="list only, send nothing")
    p = sp("run", cmd_run, "run one terminal command; its reply as CSV or JSON")
    p.add_argument("cmd", metavar="CMD", help="the command letter (`?` lists them)")
    p.add_argument("--out", metavar="FILE", help=".csv (rows, or key,value) or .json (all)")
    p.add_argument("--samples", type=int, help="streams: stop after this many rows")
    p.add_argument("--seconds", type=float, help="streams: stop after this many seconds "
                   "of samples (default: Ctrl-C stops)")
    p = sp("record", cmd_record, "record a stream's columns for a given time")
    p.add_argument("--mode", choices=STREAM_MODES, required=True)
    p.add_argument("--seconds", type=float, required=True)
    p.add_argument("--out", required=True, metavar="CSV")
    p = sp("log", cmd_log, "read the EEPROM log (o) into typed columns, optionally plot it")
    p.add_argument("--out", required=True, metavar="CSV")
    p.add_argument("--plot", metavar="PNG")
    p = sp("erase-log", cmd_erase_log, "erase the EEPROM log (p); asks unless --yes")
    p.add_argument("--yes", action="store_true", help="do not ask")
    p = sp("reset-calibration", cmd_reset_calibration,
           "reset the stored calibration to the generated defaults (r); asks unless --yes")
    p.add_argument("--yes", action="store_true", help="do not ask")
    from . import calibrate_cli, replay_cli  # noqa: F401  (they register in _EXTRA)

    for extra in _EXTRA:
        extra(sp, add)


#: more commands (calibrate, replay) register here from their modules
_EXTRA: list[Callable[[Any, Add], None]] = []


def _no_sub(args: argparse.Namespace) -> int:  # pragma: no cover - argparse requires one
    return 2


