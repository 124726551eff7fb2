"""Level L3: the generated C built for a 16-bit-int, no-FPU core and run in simavr.

The generated C is compiled with avr-gcc for the ATmega1284P (int is 16 bits,
as on the PIC24) together with a small batch server rendered from
``templates/verify/avr_server.c.j2``; a host program,
``verification/sim/avr_host.c`` (gcc + libsimavr), runs that ELF in simavr and
exchanges batches with this module over its stdin/stdout. A batch is one
instance's step over up to ``n_max`` input records, the state threaded from the
state given; the host writes the request straight into the AVR's SRAM and reads
the outputs, the final state and the cycles of every step call back out of it.

Records are the C structs of the generated headers, packed little-endian
without padding (the AVR's layout; the server checks each size). Cycles per
call are read from simavr's cycle counter at two marker writes around the step
call, less the cycles of the same marker pair around nothing (measured once at
start-up): what remains is the call as the firmware would make it (argument
set-up, call, body, return).

:func:`build_l3` builds both programs (cached by content hash under the build
folder) and starts the host; :meth:`L3.series` is a
:data:`inclino.verification.levels.SeriesFn`, so ``run_chain(...,
series_for=l3.series)`` runs the whole chain at L3.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import struct
import subprocess
import tempfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import IO, Any

import jinja2
import numpy as np
from inclino.codegen.cbuild import AVR_CC, AVR_MCU, HOST_CC, WARNING_FLAGS
from inclino.codegen.ir import BlockIR, Signal
from numpy.typing import NDArray

import inclino

from .levels import SeriesFn

TEMPLATE = "verify/avr_server.c.j2"
HOST_SOURCE = Path(__file__).resolve().parent / "sim" / "avr_host.c"
PKG_CONFIG = os.environ.get("PKG_CONFIG", "pkg-config")

#: protocol version (server header, host hello)
VERSION = 1
MARKS = {"start": 1, "end": 2, "ready": 0xA5, "done": 0x5A}
STATUS = {"ok": 0, "instance": 1, "count": 2, "layout": 3}
STATUS_TEXT = {
    1: "unknown instance id",
    2: "more records than the instance's buffer holds",
    3: "record sizes differ from the C structs",
}

#: ATmega1284P SRAM, and what is kept free of the command block (stack, other data)
SRAM_BYTES = 16384
STACK_RESERVE = 512
#: command block header (l3_cmd_t up to params)
HEADER_BYTES = 30
#: first-pass io buffer, to measure what else the program keeps in SRAM
PROBE_IO_BYTES = 1024
#: simulated cycles allowed per record of a batch before the host gives up
BUDGET_PER_RECORD = 2_000_000

AVR_FLAGS: tuple[str, ...] = (f"-mmcu={AVR_MCU}", "-std=c99", "-Os", *WARNING_FLAGS)
HOST_FLAGS: tuple[str, ...] = ("-std=c99", "-O2", *WARNING_FLAGS)

_DTYPE = {"int16_t": "<i2", "uint16_t": "<u2", "int32_t": "<i4", "uint32_t": "<u4"}
_LIMITS = {
    "int16_t": (-(1 << 15), (1 << 15) - 1),
    "uint16_t": (0, (1 << 16) - 1),
    "int32_t": (-(1 << 31), (1 << 31) - 1),
    "uint32_t": (0, (1 << 32) - 1),
}


class L3Error(RuntimeError):
    """The L3 build, the simulator host or the AVR program failed."""


class L3Unavailable(L3Error):
    """A tool L3 needs is not installed; the message names what is missing."""


# ---------------------------------------------------------------------------
# tools
# ---------------------------------------------------------------------------


def _pkg_config(*args: str) -> str | None:
    try:
        proc = subprocess.run(
            [PKG_CONFIG, *args, "simavr"], capture_output=True, text=True, check=False
        )
    except OSError:
        return None
    return proc.stdout.strip() if proc.returncode == 0 else None


def simavr_flags() -> tuple[list[str], list[str]]:
    """(include dirs, link flags) for libsimavr, from pkg-config.

    Debian's simavr.pc lists libelf as a private requirement, so
    ``pkg-config --cflags simavr`` fails when libelf-dev (libelf.pc) is absent
    although nothing of libelf is needed to compile against the headers; the
    include folder then comes from the ``includedir`` variable.
    """
    cflags = _pkg_config("--cflags")
    if cflags is not None:
        incs = [f[2:] for f in cflags.split() if f.startswith("-I")]
    else:
        incdir = _pkg_config("--variable=includedir")
        incs = [str(Path(incdir) / "simavr")] if incdir else []
    libs = _pkg_config("--libs")
    return incs, (libs.split() if libs is not None else [])


def missing_tools() -> list[str]:
    """What L3 needs and this machine lacks (empty when L3 can run)."""
    missing = []
    if shutil.which(AVR_CC) is None:
        missing.append(f"{AVR_CC} (Debian: gcc-avr avr-libc)")
    if shutil.which(HOST_CC) is None:
        missing.append(f"{HOST_CC} (the host C compiler)")
    if shutil.which(PKG_CONFIG) is None:
        missing.append(f"{PKG_CONFIG} (Debian: pkg-config)")
        return missing
    incs, libs = simavr_flags()
    if not libs:
        missing.append("libsimavr (pkg-config simavr; Debian: libsimavr-dev)")
    if not any((Path(d) / "sim_avr.h").is_file() and (Path(d) / "sim_elf.h").is_file()
               for d in incs):
        missing.append("libsimavr-dev headers sim_avr.h, sim_elf.h (Debian: libsimavr-dev)")
    return missing


def have_l3() -> bool:
    """True when avr-gcc, gcc, pkg-config and libsimavr-dev are all there."""
    return not missing_tools()


def _run(cmd: Sequence[str], what: str) -> str:
    try:
        proc = subprocess.run(list(cmd), capture_output=True, text=True, check=False)
    except OSError as exc:
        raise L3Error(f"{what}: cannot run {cmd[0]}: {exc}") from exc
    if proc.returncode != 0:
        out = (proc.stdout + proc.stderr).strip()
        raise L3Error(f"{what} failed (exit {proc.returncode}):\n  {' '.join(cmd)}\n{out}")
    return proc.stdout


# ---------------------------------------------------------------------------
# records
# ---------------------------------------------------------------------------


def _dtype(signals: Sequence[Signal]) -> np.dtype[Any]:
    return np.dtype([(s.name, _DTYPE[s.ctype]) for s in signals])


@dataclass(frozen=True)
class Layout:
    """One instance's records as the server sees them."""

    id: int
    instance: str
    inputs: np.dtype[Any]
    outputs: np.dtype[Any]
    params: np.dtype[Any]
    state: np.dtype[Any]
    ctypes: dict[str, str]  # field name -> C type, every record
    n_max: int

    @staticmethod
    def of(index: int, ir: BlockIR, io_bytes: int) -> Layout:
        outs = {s.name: s for s in ir.outputs}
        state_sigs = [outs[o] for o in ir.state_pairs]
        inp, out = _dtype(ir.inputs), _dtype(ir.outputs)
        ctypes = {s.name: s.ctype for s in (*ir.inputs, *ir.params, *ir.outputs)}
        n_max = min(io_bytes // (inp.itemsize + out.itemsize), 0xFFFF)
        return Layout(index, ir.instance, inp, out, _dtype(ir.params), _dtype(state_sigs),
                      ctypes, n_max)

    def key(self) -> tuple[object, ...]:
        return (self.instance, self.inputs.descr, self.outputs.descr, self.params.descr,
                self.state.descr)


def _record(dtype: np.dtype[Any], values: Mapping[str, int], what: str,
            ctypes: Mapping[str, str]) -> bytes:
    names = dtype.names or ()
    missing = [n for n in names if n not in values]
    if missing:
        raise KeyError(f"{what}: missing {', '.join(missing)}")
    rec = np.zeros(1, dtype)
    for n in names:
        v = int(values[n])
        lo, hi = _LIMITS[ctypes[n]]
        if not lo <= v <= hi:
            raise ValueError(f"{what} {n} = {v} does not fit {ctypes[n]}")
        rec[n] = v
    return rec.tobytes()


def _records(dtype: np.dtype[Any], columns: Mapping[str, NDArray[np.int64]], n: int,
             what: str, ctypes: Mapping[str, str]) -> bytes:
    recs = np.zeros(n, dtype)
    for name in dtype.names or ():
        if name not in columns:
            raise KeyError(f"{what}: missing input {name}")
        col = np.asarray(columns[name], dtype=np.int64)
        if col.shape != (n,):
            raise ValueError(f"{what}: input {name} has shape {col.shape}, expected ({n},)")
        lo, hi = _LIMITS[ctypes[name]]
        if n and (int(col.min()) < lo or int(col.max()) > hi):
            raise ValueError(f"{what}: input {name} outside {ctypes[name]} [{lo}, {hi}]")
        recs[name] = col
    return recs.tobytes()


# ---------------------------------------------------------------------------
# rendering and building
# ---------------------------------------------------------------------------


def _environment() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(inclino.REPO_ROOT / "templates"),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        autoescape=False,
    )


def layouts(irs: Sequence[BlockIR], io_bytes: int) -> list[Layout]:
    if len(irs) > 255:
        raise L3Error(f"{len(irs)} instances: the server takes at most 255")
    return [Layout.of(k, ir, io_bytes) for k, ir in enumerate(irs)]


def render_server(irs: Sequence[BlockIR], io_bytes: int) -> str:
    """The C of the batch server for these instances."""
    blocks = []
    for lay, ir in zip(layouts(irs, io_bytes), irs, strict=True):
        args = (["&st"] if ir.state_pairs else []) + (["&p"] if ir.params else [])
        blocks.append({
            "id": lay.id,
            "name": ir.instance,
            "has_state": bool(ir.state_pairs),
            "has_params": bool(ir.params),
            "in_size": lay.inputs.itemsize,
            "out_size": lay.outputs.itemsize,
            "params_size": lay.params.itemsize,
            "state_size": lay.state.itemsize,
            "n_max": lay.n_max,
            "args": ", ".join([*args, "&in", "&out"]),
        })
    return _environment().get_template(TEMPLATE).render(
        version=VERSION,
        marks=MARKS,
        status=STATUS,
        instances=blocks,
        params_bytes=max([1, *(b["params_size"] for b in blocks)]),
        state_bytes=max([1, *(b["state_size"] for b in blocks)]),
        io_bytes=io_bytes,
    )


def _digest(*parts: bytes) -> str:
    h = hashlib.sha256()
    for p in parts:
        h.update(len(p).to_bytes(8, "little"))
        h.update(p)
    return h.hexdigest()[:20]


def _sram_use(elf: Path) -> int:
    """.data + .bss of an AVR ELF (bytes of SRAM taken before the stack)."""
    size_tool = shutil.which(AVR_CC.replace("gcc", "size")) or shutil.which("avr-size")
    if size_tool is None:
        raise L3Unavailable("avr-size (Debian: binutils-avr) is needed to size the io buffer")
    out = _run([size_tool, "-A", str(elf)], "avr-size")
    total = 0
    for line in out.splitlines():
        cols = line.split()
        if len(cols) >= 2 and cols[0] in (".data", ".bss", ".noinit"):
            total += int(cols[1])
    return total


def _build_server(gen_dir: Path, irs: Sequence[BlockIR], build_dir: Path) -> Path:
    sources = sorted(gen_dir.glob("*.c"))
    if not sources:
        raise L3Error(f"no generated C in {gen_dir}")
    gen_files = sorted([*sources, *gen_dir.glob("*.h")])
    gen_bytes = b"".join(f.name.encode() + b"\0" + f.read_bytes() for f in gen_files)
    template = (inclino.REPO_ROOT / "templates" / TEMPLATE).read_bytes()
    key = _digest(template, Path(__file__).read_bytes(), gen_bytes,
                  "\0".join([AVR_CC, *AVR_FLAGS]).encode(),
                  repr([Layout.of(0, ir, 1).key() for ir in irs]).encode())
    out = build_dir / f"l3-server-{key}"
    elf = out / "avr_server.elf"
    if elf.is_file():
        return elf
    build_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=build_dir, prefix=".l3-server-") as tmp:
        work = Path(tmp)
        # compile the generated C once; link the server twice: a probe with a
        # small io buffer measures the rest of the program's SRAM
        objs = []
        for src in sources:
            obj = work / f"{src.stem}.o"
            _run([AVR_CC, *AVR_FLAGS, f"-I{gen_dir}", "-c", str(src), "-o", str(obj)],
                 f"avr-gcc compile of {src.name}")
            objs.append(str(obj))

        def link(io_bytes: int, name: str) -> Path:
            c = work / f"{name}.c"
            c.write_text(render_server(irs, io_bytes))
            target = work / f"{name}.elf"
            _run([AVR_CC, *AVR_FLAGS, f"-I{gen_dir}", str(c), *objs, "-o", str(target),
                  f"-Wl,-Map={target.with_suffix('.map')}"],
                 f"avr-gcc build of the L3 server ({name})")
            return target

        probe = link(PROBE_IO_BYTES, "probe")
        other = _sram_use(probe) - PROBE_IO_BYTES
        io_bytes = SRAM_BYTES - STACK_RESERVE - other
        if io_bytes < 256:
            raise L3Error(f"the L3 server leaves {io_bytes} bytes of SRAM for its buffers")
        final = link(io_bytes, "avr_server")
        used = _sram_use(final)
        if used + STACK_RESERVE > SRAM_BYTES:
            raise L3Error(f"the L3 server takes {used} bytes of SRAM, {STACK_RESERVE} are "
                          f"kept for the stack of {SRAM_BYTES}")
        staged = work / "out"
        staged.mkdir()
        shutil.copy2(final, staged / "avr_server.elf")
        shutil.copy2(work / "avr_server.c", staged / "avr_server.c")
        shutil.copy2(work / "avr_server.map", staged / "avr_server.map")
        try:
            staged.rename(out)
        except OSError:
            if not elf.is_file():  # not another build of the same content
                raise
    return elf


def _build_host(build_dir: Path) -> Path:
    incs, libs = simavr_flags()
    if not libs or not incs:
        raise L3Unavailable("L3 needs: " + "; ".join(missing_tools() or ["libsimavr"]))
    flags = [*HOST_FLAGS, *(f for d in incs for f in ("-isystem", d))]
    key = _digest(HOST_SOURCE.read_bytes(), "\0".join([HOST_CC, *flags, *libs]).encode())
    out = build_dir / f"l3-host-{key}"
    exe = out / "avr_host"
    if exe.is_file():
        return exe
    build_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=build_dir, prefix=".l3-host-") as tmp:
        staged = Path(tmp) / "out"
        staged.mkdir()
        _run([HOST_CC, *flags, str(HOST_SOURCE), "-o", str(staged / "avr_host"), *libs],
             "host build of avr_host")
        try:
            staged.rename(out)
        except OSError:
            if not exe.is_file():
                raise
    return exe


def build_l3(gen_dir: Path, build_dir: Path, irs: list[BlockIR]) -> L3:
    """Build the server for ``irs`` from the C in ``gen_dir`` and the host; start it."""
    missing = missing_tools()
    if missing:
        raise L3Unavailable("L3 needs: " + "; ".join(missing))
    elf = _build_server(Path(gen_dir), irs, Path(build_dir))
    host = _build_host(Path(build_dir))
    return L3(host, elf, irs)


# ---------------------------------------------------------------------------
# running
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class CycleStats:
    """Cycles per step call (overhead subtracted) over every call L3 has made."""

    calls: int
    min: int
    max: int
    mean: float
    median: float


@dataclass(frozen=True)
class Batch:
    outputs: dict[str, NDArray[np.int64]]
    state: dict[str, int]
    cycles: NDArray[np.uint32]  # per call
    stack: int  # bytes of stack the server used in the batch (main's frame included)
    call_site: int = 0  # bytes of stack in use where the step is called (the server's frames)

    @property
    def call_stack(self) -> int:
        """Bytes of stack of the step call itself (return address, its frames, its callees)."""
        return self.stack - self.call_site


@dataclass(frozen=True)
class RawReply:
    """A batch reply as bytes: what any server speaking the protocol answered."""

    outputs: bytes  # count output records
    state: bytes  # the final state record
    cycles: NDArray[np.uint32]  # per call
    stack: int
    call_site: int


class L3:
    """A running simavr host serving the instances it was built for."""

    def __init__(self, host: Path, elf: Path, irs: Sequence[BlockIR],
                 budget_per_record: int = BUDGET_PER_RECORD) -> None:
        self.host, self.elf = host, elf
        self._stderr: IO[bytes] = tempfile.TemporaryFile()
        self._proc: subprocess.Popen[bytes] | None = subprocess.Popen(
            [str(host), str(elf), str(budget_per_record)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self._stderr,
        )
        hello = self._read_frame("start-up")
        if len(hello) != 26 or hello[:4] != b"IL3H":
            raise self._fail("start-up: not an avr_host hello frame")
        version, self.address, self.params_cap, self.state_cap, self.io_cap = struct.unpack_from(
            "<5H", hello, 4)
        self.overhead, self.startup_cycles = struct.unpack_from("<IQ", hello, 14)
        if version != VERSION:
            raise self._fail(f"avr_host speaks version {version}, expected {VERSION}")
        self._layouts = {lay.instance: lay for lay in layouts(irs, self.io_cap)}
        self._cycles: dict[str, list[NDArray[np.uint32]]] = {}
        self._stack: dict[str, int] = {}
        self._call_stack: dict[str, int] = {}

    # -- process --------------------------------------------------------------

    def _fail(self, what: str) -> L3Error:
        proc = self._proc
        rc = None
        if proc is not None:
            try:
                rc = proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                rc = proc.wait()
            self._proc = None
        self._stderr.seek(0)
        err = self._stderr.read().decode(errors="replace").strip()
        return L3Error(f"L3 ({self.elf}): {what}; avr_host exit {rc}: {err or '(no message)'}")

    def _read_exact(self, n: int, what: str) -> bytes:
        assert self._proc is not None and self._proc.stdout is not None
        data = self._proc.stdout.read(n)
        if data is None or len(data) != n:
            raise self._fail(f"{what}: the host stopped answering")
        return data

    def _read_frame(self, what: str) -> bytes:
        (n,) = struct.unpack("<I", self._read_exact(4, what))
        return self._read_exact(n, what)

    def _write_frame(self, payload: bytes, what: str) -> None:
        if self._proc is None or self._proc.stdin is None:
            raise L3Error("L3 is closed")
        try:
            self._proc.stdin.write(struct.pack("<I", len(payload)) + payload)
            self._proc.stdin.flush()
        except (BrokenPipeError, OSError) as exc:
            raise self._fail(f"{what}: cannot write to the host ({exc})") from exc

    def close(self) -> None:
        proc = self._proc
        if proc is not None:
            self._proc = None
            try:
                if proc.stdin is not None:
                    proc.stdin.write(struct.pack("<IB", 1, 0))
                    proc.stdin.close()
            except OSError:
                pass
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
            if proc.stdout is not None:
                proc.stdout.close()
        self._stderr.close()

    def __enter__(self) -> L3:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    # -- batches --------------------------------------------------------------

    def layout(self, ir: BlockIR) -> Layout:
        lay = self._layouts.get(ir.instance)
        if lay is None:
            raise L3Error(f"L3 was not built for instance {ir.instance}")
        if lay.key() != Layout.of(lay.id, ir, self.io_cap).key():
            raise L3Error(f"{ir.instance}: its IR differs from the one L3 was built for")
        return lay

    def batch(self, ir: BlockIR, inputs: Mapping[str, NDArray[np.int64]],
              params: Mapping[str, int], state: Mapping[str, int]) -> Batch:
        """One batch of at most ``layout(ir).n_max`` records."""
        lay = self.layout(ir)
        names = lay.inputs.names or ()
        n = len(np.asarray(inputs[names[0]])) if names else 0
        if n > lay.n_max:
            raise ValueError(f"{ir.instance}: {n} records, a batch holds {lay.n_max}")
        what = f"{ir.instance} batch of {n}"
        raw = self.raw_batch(
            lay.id, n, lay.inputs.itemsize, lay.outputs.itemsize,
            _record(lay.params, params, f"{ir.instance} params", lay.ctypes),
            _record(lay.state, state, f"{ir.instance} state", lay.ctypes),
            _records(lay.inputs, inputs, n, what, lay.ctypes),
            what,
        )
        recs = np.frombuffer(raw.outputs, lay.outputs, count=n)
        st = np.frombuffer(raw.state, lay.state, count=1) if lay.state.itemsize else None
        self._cycles.setdefault(ir.instance, []).append(raw.cycles)
        self._stack[ir.instance] = max(raw.stack, self._stack.get(ir.instance, 0))
        self._call_stack[ir.instance] = max(raw.stack - raw.call_site,
                                            self._call_stack.get(ir.instance, 0))
        outputs = {name: recs[name].astype(np.int64) for name in lay.outputs.names or ()}
        new_state = ({name: int(st[name][0]) for name in lay.state.names or ()}
                     if st is not None else {})
        return Batch(outputs, new_state, raw.cycles, raw.stack, raw.call_site)

    def raw_batch(self, instance_id: int, n: int, in_size: int, out_size: int,
                  params: bytes, state: bytes, records: bytes, what: str) -> RawReply:
        """One batch in the host's protocol, records as bytes (any server speaking it)."""
        if len(records) != n * in_size:
            raise ValueError(f"{what}: {len(records)} bytes of records, expected {n * in_size}")
        payload = b"".join([
            struct.pack("<BBHHHHH", 1, instance_id, n, in_size, out_size, len(params),
                        len(state)),
            params, state, records,
        ])
        self._write_frame(payload, what)
        rep = self._read_frame(what)
        status, _, count = struct.unpack_from("<BBH", rep, 0)
        if status != 0:
            raise L3Error(f"{what}: the AVR server answered status {status}: "
                          f"{STATUS_TEXT.get(status, 'unknown')}")
        if count != n:
            raise L3Error(f"{what}: the host answered for {count} records")
        pos = 4
        out_bytes = rep[pos:pos + n * out_size]
        pos += n * out_size
        st = rep[pos:pos + len(state)]
        pos += len(state)
        calls, _mn, _mx, _sum, stack, call_site = struct.unpack_from("<IIIQHH", rep, pos)
        pos += 24
        cycles = np.frombuffer(rep, "<u4", count=calls, offset=pos).astype(np.uint32)
        if calls != n or len(rep) != pos + 4 * calls:
            raise L3Error(f"{what}: malformed reply ({len(rep)} bytes, {calls} calls)")
        return RawReply(bytes(out_bytes), bytes(st), cycles, stack, call_site)

    def series(self, ir: BlockIR) -> SeriesFn:
        """The instance's whole-series run (batches of ``n_max``), state threaded."""
        lay = self.layout(ir)

        def run(inputs: Mapping[str, NDArray[np.int64]], params: Mapping[str, int],
                state: Mapping[str, int]) -> dict[str, NDArray[np.int64]]:
            names = lay.inputs.names or ()
            cols = {k: np.asarray(inputs[k], dtype=np.int64) for k in names}
            n = len(cols[names[0]]) if names else 0
            parts: dict[str, list[NDArray[np.int64]]] = {k: [] for k in lay.outputs.names or ()}
            st = dict(state)
            for start in range(0, n, lay.n_max):
                chunk = {k: v[start:start + lay.n_max] for k, v in cols.items()}
                b = self.batch(ir, chunk, params, st)
                for k, v in b.outputs.items():
                    parts[k].append(v)
                st = b.state
            return {k: (np.concatenate(v) if v else np.zeros(0, np.int64))
                    for k, v in parts.items()}

        return run

    def cycles(self, ir: BlockIR | str) -> CycleStats:
        """Cycles per call of the instance's step over every call made so far."""
        name = ir if isinstance(ir, str) else ir.instance
        got = self._cycles.get(name)
        if not got:
            raise L3Error(f"no L3 calls of {name} yet")
        c = np.concatenate(got).astype(np.int64)
        return CycleStats(int(c.size), int(c.min()), int(c.max()), float(c.mean()),
                          float(np.median(c)))

    def stack(self, ir: BlockIR | str) -> int:
        """The most stack (bytes, the server's main included) a batch of the instance used."""
        name = ir if isinstance(ir, str) else ir.instance
        if name not in self._stack:
            raise L3Error(f"no L3 calls of {name} yet")
        return self._stack[name]

    def call_stack(self, ir: BlockIR | str) -> int:
        """The most stack (bytes) one step call of the instance used, the server's frames not."""
        name = ir if isinstance(ir, str) else ir.instance
        if name not in self._call_stack:
            raise L3Error(f"no L3 calls of {name} yet")
        return self._call_stack[name]

    def reset_cycles(self) -> None:
        self._cycles.clear()
        self._stack.clear()
        self._call_stack.clear()
