"""The block registry: every symbolic block of SYSTEM.md section 4 in one list.

A block is a CasADi SX :class:`casadi.Function` with scalar, named inputs and
outputs, plus the metadata later stages need (equation numbers, units, which
inputs are parameters and which are state). The code generator walks this list
and nothing else, so adding a block means writing its Function in a model module
and listing it here: there are no per-block branches downstream.

Conventions shared by all blocks:

* Scalar inputs and outputs only (one SX symbol per channel), named with their
  unit: ``ax_cnt``, ``gz_dps``, ``tilt_deg``.
* Parameters (calibration values, filter coefficients) are inputs listed in
  :attr:`Block.parameters`; they are data, never literals.
* Stateful blocks take their previous state as inputs named ``*_prev`` and return
  the new state under the same name without the suffix; :attr:`Block.states`
  maps output name -> input name.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca


class ModelError(ValueError):
    """A model or block is used in a way its definition does not allow."""


@dataclass(frozen=True)
class Coefficient:
    """A named constant of a block's Function (a filter coefficient, a period).

    The generated C names the fixed-point constant a coefficient enters after it
    (``INC_COMP_FILTER_B0``) and states ``origin``: where the value comes from.
    """

    name: str  # C-friendly: "b0", "dt"
    value: float
    origin: str  # e.g. "the bilinear filter at crossover_hz = 0.05 Hz, dt = 0.01 s (...)"


@dataclass(frozen=True)
class Block:
    """One symbolic block of the device.

    Attributes:
        name: the block's identifier (C name stem: ``inc_<name>_step``).
        function: the CasADi SX Function; its input and output names are the signals.
        equations: the device's equation numbers the block implements, e.g. ("(2.7)",).
        summary: one line saying what the block computes.
        units: unit of every input and output signal, by name.
        parameters: names of inputs that are parameters (calibration, coefficients).
        states: new-state output name -> previous-state input name.
        angle_outputs: outputs that are angles wrapped to 0..360 deg (binary angles in C).
        angle_inputs: signal inputs that are such angles (states of angle outputs are too).
        runs: "per_sample" for blocks in the per-sample update, "per_batch" for blocks
            run once per calibration batch (the finalize steps; division by a
            non-constant is allowed there, ARCHITECTURE.md "Fixed-point rules").
        coefficients: the named constants of the Function, for the generated C's
            named constants (found in the graph by value, in the order listed).
        source: the file that defines the block, for one outside the catalog's
            modules (models/catalog.py names theirs).
        ordered: (lo, hi, span) signal pairs (inputs or states) with lo <= hi, and
            hi - lo >= span, in every call the device makes (a min and a max).
        at_least: input -> its least value in every call (a count it divides by).
    """

    name: str
    function: ca.Function
    equations: tuple[str, ...]
    summary: str
    units: dict[str, str]
    parameters: tuple[str, ...] = ()
    states: dict[str, str] = field(default_factory=dict)
    angle_outputs: tuple[str, ...] = ()
    angle_inputs: tuple[str, ...] = ()
    runs: str = "per_sample"
    coefficients: tuple[Coefficient, ...] = ()
    source: str = ""
    ordered: tuple[tuple[str, str, float], ...] = ()
    at_least: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.runs not in ("per_sample", "per_batch"):
            raise ModelError(f"block {self.name}: runs = {self.runs!r}")
        for lo, hi, _ in self.ordered:
            for n in (lo, hi):
                if n not in self.function.name_in() and n not in self.states:
                    raise ModelError(f"block {self.name}: ordered signal {n!r} is not an "
                                     "input or a state")
        for n in self.at_least:
            if n not in self.function.name_in():
                raise ModelError(f"block {self.name}: at_least input {n!r} is not an input")
        for c in self.coefficients:
            if not c.name.isidentifier():
                raise ModelError(f"block {self.name}: coefficient name {c.name!r}")
        for a in self.angle_outputs:
            if a not in self.function.name_out():
                raise ModelError(f"block {self.name}: angle output {a!r} is not an output")
        for a in self.angle_inputs:
            if a not in self.function.name_in():
                raise ModelError(f"block {self.name}: angle input {a!r} is not an input")
        names = set(self.function.name_in()) | set(self.function.name_out())
        missing = names - set(self.units)
        if missing:
            raise ModelError(f"block {self.name}: no unit for {sorted(missing)}")
        for p in self.parameters:
            if p not in self.function.name_in():
                raise ModelError(f"block {self.name}: parameter {p!r} is not an input")
        for out, inp in self.states.items():
            if out not in self.function.name_out() or inp not in self.function.name_in():
                raise ModelError(f"block {self.name}: state {out!r}/{inp!r} not a signal pair")
        for i in range(self.function.n_in()):
            if self.function.size_in(i) != (1, 1):
                raise ModelError(f"block {self.name}: input {self.function.name_in(i)} not scalar")
        for i in range(self.function.n_out()):
            if self.function.size_out(i) != (1, 1):
                raise ModelError(
                    f"block {self.name}: output {self.function.name_out(i)} not scalar"
                )

    @property
    def all_angle_inputs(self) -> set[str]:
        """Angle inputs, including the previous-state inputs of angle outputs."""
        prev = {self.states[o] for o in self.angle_outputs if o in self.states}
        return set(self.angle_inputs) | prev

    @property
    def inputs(self) -> list[str]:
        return list(self.function.name_in())

    @property
    def outputs(self) -> list[str]:
        return list(self.function.name_out())

    @property
    def signal_inputs(self) -> list[str]:
        """Inputs that are neither parameters nor previous state."""
        skip = set(self.parameters) | set(self.states.values())
        return [n for n in self.inputs if n not in skip]

    def __call__(self, **kwargs: float) -> dict[str, float]:
        """Evaluate numerically with keyword inputs; returns outputs as floats."""
        unknown = set(kwargs) - set(self.inputs)
        if unknown:
            raise ModelError(f"block {self.name}: unknown inputs {sorted(unknown)}")
        absent = set(self.inputs) - set(kwargs)
        if absent:
            raise ModelError(f"block {self.name}: missing inputs {sorted(absent)}")
        res = self.function(**kwargs)
        return {k: float(v) for k, v in res.items()}


def scalar_function(name: str, inputs: dict[str, ca.SX], outputs: dict[str, ca.SX]) -> ca.Function:
    """Build an SX Function from named scalar symbols and named expressions."""
    return ca.Function(
        name,
        list(inputs.values()),
        list(outputs.values()),
        list(inputs.keys()),
        list(outputs.keys()),
    )
