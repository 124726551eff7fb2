"""The float baseline at L3: CasADi's single-precision C of the update on the AVR in simavr.

:func:`inclino.verification.float_baseline.generate_c` writes the per-sample
update (the same CasADi blocks the fixed-point code is generated from) as
CasADi C with ``casadi_real = float``; here it is built with the flags of the
L3 server (avr-gcc -mmcu=atmega1284p -std=c99 -Os, soft float from avr-libc's
libm and libgcc) into a server rendered from ``templates/verify/avr_float.c.j2``,
which speaks the protocol of the L3 server, so the same host program
(``verification/sim/avr_host.c``) runs it and measures every call the same way:
GPIOR0 markers around the call, simavr's cycle counter, the marker pair's own
cycles subtracted, the stack painted.

CasADi's C is compiled with the strict warnings of the project except
``-Wunused-parameter`` (its functions take work arrays and a memory index the
update does not use); the server itself gets every warning as an error.

The update's inputs are split by name: ``raw_*`` are the per-sample inputs (raw
counts, as float), ``*_prev`` the state (the previous value of the output of
the same name, threaded from record to record by the server), the rest the
calibration parameters.
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from inclino.codegen.cbuild import AVR_CC
from inclino.models.design import Design
from numpy.typing import NDArray

import inclino

from . import l3
from .float_baseline import generate_c, update_function

TEMPLATE = "verify/avr_float.c.j2"
#: bytes of the server's record buffer (inputs and outputs of one batch)
IO_BYTES = 8192
STATE_SUFFIX = "_prev"
INPUT_PREFIX = "raw_"
#: CasADi's code has parameters the update does not use
CASADI_EXTRA_FLAGS = ("-Wno-unused-parameter",)


@dataclass(frozen=True)
class FloatLayout:
    """The float update's arguments sorted into the server's records."""

    inputs: tuple[str, ...]
    params: tuple[str, ...]
    states: tuple[str, ...]  # the state inputs (``<output>_prev``)
    outputs: tuple[str, ...]
    args: tuple[tuple[str, str, int], ...]  # per CasADi argument: (name, array, index)
    sz_iw: int
    sz_w: int

    @property
    def n_max(self) -> int:
        return IO_BYTES // (4 * (len(self.inputs) + len(self.outputs)))

    def state_output(self, state: str) -> str:
        return state[: -len(STATE_SUFFIX)]


def float_layout(design: Design) -> FloatLayout:
    fn = update_function(design)
    names = [fn.name_in(i) for i in range(fn.n_in())]
    outputs = tuple(fn.name_out(i) for i in range(fn.n_out()))
    inputs, params, states = [], [], []
    args = []
    for n in names:
        if fn.size1_in(n) * fn.size2_in(n) != 1:
            raise l3.L3Error(f"float update: input {n} is not a scalar")
        if n.startswith(INPUT_PREFIX):
            args.append((n, "in", len(inputs)))
            inputs.append(n)
        elif n.endswith(STATE_SUFFIX):
            if n[: -len(STATE_SUFFIX)] not in outputs:
                raise l3.L3Error(f"float update: state {n} has no output {n[:-5]}")
            args.append((n, "st", len(states)))
            states.append(n)
        else:
            args.append((n, "p", len(params)))
            params.append(n)
    return FloatLayout(tuple(inputs), tuple(params), tuple(states), outputs, tuple(args),
                       int(fn.sz_iw()), int(fn.sz_w()))


def render_server(lay: FloatLayout) -> str:
    return l3._environment().get_template(TEMPLATE).render(
        version=l3.VERSION,
        marks=l3.MARKS,
        status=l3.STATUS,
        inputs=lay.inputs,
        params=lay.params,
        states=[{"name": s, "output": lay.outputs.index(lay.state_output(s))}
                for s in lay.states],
        outputs=lay.outputs,
        args=[{"name": n, "array": a, "index": i} for n, a, i in lay.args],
        sz_iw=lay.sz_iw,
        sz_w=lay.sz_w,
        params_bytes=max(1, 4 * len(lay.params)),
        state_bytes=max(1, 4 * len(lay.states)),
        io_bytes=IO_BYTES,
        n_max=lay.n_max,
    )


def _build_server(design: Design, lay: FloatLayout, build_dir: Path) -> Path:
    build_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=build_dir, prefix=".l3-float-") as tmp:
        work = Path(tmp)
        src = generate_c(design, work / "gen")
        server = work / "avr_float.c"
        server.write_text(render_server(lay))
        template = (inclino.REPO_ROOT / "templates" / TEMPLATE).read_bytes()
        key = l3._digest(template, Path(__file__).read_bytes(), src.read_bytes(),
                         server.read_bytes(), "\0".join([AVR_CC, *l3.AVR_FLAGS]).encode())
        out = build_dir / f"l3-float-{key}"
        elf = out / "avr_float.elf"
        if elf.is_file():
            return elf
        obj = work / "inc_float_update.o"
        l3._run([AVR_CC, *l3.AVR_FLAGS, *CASADI_EXTRA_FLAGS, "-c", str(src), "-o", str(obj)],
                "avr-gcc compile of inc_float_update.c")
        target = work / "avr_float.elf"
        l3._run([AVR_CC, *l3.AVR_FLAGS, f"-I{src.parent}", str(server), str(obj), "-lm",
                 "-o", str(target), f"-Wl,-Map={target.with_suffix('.map')}"],
                "avr-gcc build of the float server")
        used = l3._sram_use(target)
        if used + l3.STACK_RESERVE > l3.SRAM_BYTES:
            raise l3.L3Error(f"the float server takes {used} bytes of SRAM")
        staged = work / "out"
        staged.mkdir()
        for f in (target, target.with_suffix(".map"), server, src):
            shutil.copy2(f, staged / f.name)
        try:
            staged.rename(out)
        except OSError:
            if not elf.is_file():
                raise
    return elf


@dataclass(frozen=True)
class FloatRun:
    outputs: dict[str, NDArray[np.float32]]
    state: dict[str, float]
    cycles: NDArray[np.uint32]  # per call of inc_float_update
    stack: int  # the most stack of a batch (the server's frames included)
    call_stack: int  # the most stack of one call of inc_float_update


class FloatL3(l3.L3):
    """A running simavr host serving the float update (instance 0)."""

    def __init__(self, host: Path, elf: Path, lay: FloatLayout) -> None:
        super().__init__(host, elf, [])
        self.lay = lay

    def run(self, inputs: Mapping[str, NDArray[np.float64]], params: Mapping[str, float],
            state: Mapping[str, float]) -> FloatRun:
        """The update over a series of inputs, the state threaded, in batches."""
        lay = self.lay
        cols = np.stack([np.asarray(inputs[k], np.float32) for k in lay.inputs], axis=1)
        p = np.array([params[k] for k in lay.params], "<f4").tobytes()
        st = np.array([state[k] for k in lay.states], "<f4")
        outs: list[NDArray[np.float32]] = []
        cycles: list[NDArray[np.uint32]] = []
        stack = call_stack = 0
        in_size, out_size = 4 * len(lay.inputs), 4 * len(lay.outputs)
        for start in range(0, len(cols), lay.n_max):
            chunk = np.ascontiguousarray(cols[start:start + lay.n_max], "<f4")
            raw = self.raw_batch(0, len(chunk), in_size, out_size, p, st.tobytes(),
                                 chunk.tobytes(), f"float update batch of {len(chunk)}")
            outs.append(np.frombuffer(raw.outputs, "<f4").reshape(len(chunk), -1))
            st = np.frombuffer(raw.state, "<f4").copy()
            cycles.append(raw.cycles)
            stack = max(stack, raw.stack)
            call_stack = max(call_stack, raw.stack - raw.call_site)
        o = np.concatenate(outs) if outs else np.zeros((0, len(lay.outputs)), np.float32)
        return FloatRun({k: o[:, i] for i, k in enumerate(lay.outputs)},
                        {k: float(v) for k, v in zip(lay.states, st, strict=True)},
                        np.concatenate(cycles) if cycles else np.zeros(0, np.uint32),
                        stack, call_stack)


def build_float_l3(design: Design, build_dir: Path) -> FloatL3:
    """Generate and build the float update's server and the host; start it."""
    missing = l3.missing_tools()
    if missing:
        raise l3.L3Unavailable("L3 needs: " + "; ".join(missing))
    lay = float_layout(design)
    elf = _build_server(design, lay, Path(build_dir))
    host = l3._build_host(Path(build_dir))
    return FloatL3(host, elf, lay)
