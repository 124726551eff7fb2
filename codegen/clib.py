"""Level L2: the generated C built on the host and called from Python.

As acados loads the library it rendered, inclino builds generated/ into one
shared library (codegen/cbuild.py) and calls each ``inc_<instance>_step``
through ctypes, with structures laid out from the block's IR, so the C can be
compared with the twin value for value. :class:`CBlock` has the same ``step``
and ``run`` as :class:`inclino.codegen.twin.Twin`.
"""

from __future__ import annotations

import ctypes
from collections.abc import Mapping
from pathlib import Path

from .cbuild import build_shared
from .ir import BlockIR, Signal
from .twin import run_steps

_CTYPES: dict[str, type] = {
    "int16_t": ctypes.c_int16,
    "uint16_t": ctypes.c_uint16,
    "int32_t": ctypes.c_int32,
    "uint32_t": ctypes.c_uint32,
}


def _struct(name: str, signals: list[Signal]) -> type[ctypes.Structure]:
    fields = [(s.name, _CTYPES[s.ctype]) for s in signals]
    return type(name, (ctypes.Structure,), {"_fields_": fields})


class CBlock:
    """One instance's generated C function, called through ctypes."""

    def __init__(self, lib: ctypes.CDLL, ir: BlockIR) -> None:
        self.ir = ir
        self.In = _struct(f"{ir.instance}_in", ir.inputs)
        self.Out = _struct(f"{ir.instance}_out", ir.outputs)
        self.Params = _struct(f"{ir.instance}_params", ir.params) if ir.params else None
        state_sigs = [next(s for s in ir.outputs if s.name == o) for o in ir.state_pairs]
        self.State = _struct(f"{ir.instance}_state", state_sigs) if state_sigs else None
        self._step = getattr(lib, f"inc_{ir.instance}_step")
        argtypes: list[type] = []
        if self.State is not None:
            argtypes.append(ctypes.POINTER(self.State))
        if self.Params is not None:
            argtypes.append(ctypes.POINTER(self.Params))
        argtypes += [ctypes.POINTER(self.In), ctypes.POINTER(self.Out)]
        self._step.argtypes = argtypes
        self._step.restype = None
        self._init = getattr(lib, f"inc_{ir.instance}_init") if self.State is not None else None
        if self._init is not None:
            self._init.argtypes = [ctypes.POINTER(self.State)]
            self._init.restype = None

    def initial_state(self) -> dict[str, int]:
        """The state ``inc_<instance>_init`` sets."""
        if self.State is None or self._init is None:
            return {}
        st = self.State()
        self._init(ctypes.byref(st))
        return {name: int(getattr(st, name)) for name, _ in self.State._fields_}

    def step(
        self,
        inputs: Mapping[str, int],
        params: Mapping[str, int] | None = None,
        state: Mapping[str, int] | None = None,
    ) -> tuple[dict[str, int], dict[str, int]]:
        args: list[object] = []
        st = None
        if self.State is not None:
            st = self.State(**{k: int(v) for k, v in (state or {}).items()})
            args.append(ctypes.byref(st))
        if self.Params is not None:
            args.append(ctypes.byref(self.Params(**{k: int(v) for k, v in (params or {}).items()})))
        inp = self.In(**{k: int(v) for k, v in inputs.items()})
        out = self.Out()
        args += [ctypes.byref(inp), ctypes.byref(out)]
        self._step(*args)
        outs = {name: int(getattr(out, name)) for name, _ in self.Out._fields_}
        new_state = (
            {name: int(getattr(st, name)) for name, _ in self.State._fields_}
            if st is not None and self.State is not None
            else {}
        )
        return outs, new_state

    def run(
        self,
        inputs: Mapping[str, list[int]],
        params: Mapping[str, int] | None = None,
        state: Mapping[str, int] | None = None,
    ) -> dict[str, list[int]]:
        """Run over whole series, as :meth:`inclino.codegen.twin.Twin.run`."""
        return run_steps(self.step, [s.name for s in self.ir.outputs], inputs, params, state)


def build_library(
    gen_dir: Path,
    build_dir: Path,
    name: str = "inclino_generated",
    extra_flags: tuple[str, ...] = (),
) -> ctypes.CDLL:
    """Every .c of ``gen_dir`` in one host shared library."""
    sources = sorted(gen_dir.glob("*.c"))
    return build_shared(sources, [gen_dir], build_dir, name, extra_flags)
