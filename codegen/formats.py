"""Formats: ranges and word lengths for one instance, chosen to meet the error targets.

For each instance, in the system's data-flow order:

1. Boundary ranges: inputs take the format and range of what feeds them (a raw
   register or an upstream output), parameters likewise or their declared range,
   states their declared range, the fixed point of their update, or [0, 360) for
   angles; design.toml's [ranges] win over all of these (Fixed-Point Designer's
   design min/max) and outputs are saturated to them.
2. A first lowering at full precision gives every output's derived range.
3. Word lengths: every knob (each multiplication's operands, each atan2 result,
   each output) starts at 32 bits; the error bound of every output, including the
   steady state of fed-back states, must meet its target (design.toml [codegen]).
   Then, in a fixed order, each knob is narrowed to 16 bits if the targets still
   hold: the narrowest code that meets the targets, deterministically.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

from inclino.models.design import Design
from inclino.models.system import FreeParameter, Instance, Source, design_range

from .errors import CodegenError
from .fmt import CTYPE_BITS, Fmt, best_exp
from .graph import Graph, build
from .ir import BlockIR, Constant, Signal
from .lower import Knobs, Lowered, Lowerer, LowererFactory, Val

BAM_DEG = 360.0


def budget(design: Design, unit: str) -> float:
    """The error target of an output of this unit (design.toml [codegen])."""
    t = design.codegen
    return {
        "deg": t.angle_error_deg,
        "count": t.count_error,
        "deg/s": t.rate_error_dps,
        "1": t.scale_error,
    }.get(unit, t.count_error)


def source_signal(name: str, src: Source) -> Signal:
    bits, signed = CTYPE_BITS[src.ctype]
    return Signal(name, "input", Fmt(bits, signed, 1.0, 0), float(src.lo), float(src.hi), src.unit)


@dataclass
class _Ctx:
    inst: Instance
    graph: Graph
    design: Design
    inputs: dict[str, Signal]
    params: dict[str, Signal]
    states: dict[str, Signal]  # keyed by the state input name (*_prev)
    angle_outputs: set[str]
    factory: LowererFactory


def _param_signal(
    design: Design,
    inst: Instance,
    name: str,
    ref: str | FreeParameter,
    upstream: dict[str, Signal],
    bits: int,
) -> Signal:
    unit = inst.block.units[name]
    dr = design_range(design, f"{inst.name}.{name}")
    if isinstance(ref, FreeParameter):
        lo, hi = dr if dr else (ref.lo, ref.hi)
        e = best_exp(lo, hi, 1.0, bits, lo < 0)
        return Signal(
            name,
            "param",
            Fmt(bits, lo < 0, 1.0, e),
            lo,
            hi,
            unit,
            design_range=dr,
            default=ref.default,
        )
    up = upstream[ref]
    lo, hi = dr if dr else (up.lo, up.hi)
    return Signal(name, "param", up.fmt, lo, hi, unit, design_range=dr)


def _boundary(ctx: _Ctx) -> dict[str, Signal]:
    return {**ctx.inputs, **ctx.params, **ctx.states}


def _out_spec(
    ctx: _Ctx,
    name: str,
    bits: int,
    lo: float,
    hi: float,
    base: float,
    sim: tuple[float, float] | None = None,
) -> Signal:
    unit = ctx.inst.block.units[name]
    dr = design_range(ctx.design, f"{ctx.inst.name}.{name}")
    derived = (lo, hi)
    if sim is not None and dr is None and name not in ctx.angle_outputs:
        # Merge with the simulation range (design ranges win). The derived range is a
        # proven bound: a simulation inside it adds nothing; one that leaves it means
        # the analysis missed something, and the simulated range plus the stated
        # safety margin is taken as well.
        if sim[0] < lo or sim[1] > hi:
            width = max(sim[1] - sim[0], abs(sim[0]), abs(sim[1]))
            margin = ctx.design.codegen.range_margin * width
            lo, hi = min(lo, sim[0] - margin), max(hi, sim[1] + margin)
    if name in ctx.angle_outputs:
        return Signal(
            name,
            "output",
            Fmt.of(bits, False, BAM_DEG / (1 << bits)),
            0.0,
            BAM_DEG,
            unit,
            modular=True,
        )
    rlo, rhi = dr if dr else (lo, hi)
    if unit == "deg":
        fmt = Fmt.of(bits, rlo < 0, BAM_DEG / (1 << bits))
    else:
        fmt = Fmt(bits, rlo < 0, base, best_exp(rlo, rhi, base, bits, rlo < 0))
    return Signal(
        name,
        "output",
        fmt,
        rlo,
        rhi,
        unit,
        design_range=dr,
        derived_range=derived,
        sim_range=sim,
        saturated=bool(dr and (lo < dr[0] or hi > dr[1])),
    )


def _lower(
    ctx: _Ctx, knobs: Knobs, out_specs: dict[str, Signal], state_err: dict[str, float]
) -> Lowered:
    return ctx.factory.make(_boundary(ctx), knobs, out_specs, state_err).lower()


def loop_gains(ctx: _Ctx) -> dict[str, float]:
    """max |d state_out / d state_prev| of each state, from the model's Jacobian.

    Interval error propagation cannot see that the filter's state enters its update
    twice with opposite signs (psi + b0 (m - psi) has gain 1 - b0, not 1 + b0); the
    derivative of the model can. It is evaluated at the corners and at seeded
    random points of the boundary ranges (angles over [0, 360)); for the blocks
    here it is constant.
    """
    import casadi as ca
    import numpy as np

    blk = ctx.inst.block
    fn = blk.function
    sym = [ca.SX.sym(fn.name_in(i)) for i in range(fn.n_in())]
    res = fn.call(sym)
    rng = np.random.default_rng(20261214)
    bounds = _boundary(ctx)
    lo = np.array([bounds[n].lo for n in fn.name_in()])
    hi = np.array([bounds[n].hi for n in fn.name_in()])
    pts = [lo, hi] + [lo + (hi - lo) * rng.random(lo.size) for _ in range(62)]
    gains: dict[str, float] = {}
    for out, prev in blk.states.items():
        i_out = fn.name_out().index(out)
        i_in = fn.name_in().index(prev)
        jac = ca.Function("j", sym, [ca.jacobian(res[i_out], sym[i_in])])
        gains[out] = max(abs(float(jac(*p))) for p in pts)
    return gains


def _bounds(ctx: _Ctx, knobs: Knobs, specs: dict[str, Signal], horizon: int) -> dict[str, float]:
    """Error bound of every output, with fed-back states at their worst-case error.

    A state's error obeys e_k <= alpha e_(k-1) + beta, beta its bound with an exact
    previous state and alpha the loop gain (:func:`loop_gains`): the bound is
    beta / (1 - alpha) for alpha < 1 and beta * horizon for an integrator.
    """
    pairs = ctx.inst.block.states  # output -> prev input
    errs = {prev: 0.0 for prev in pairs.values()}
    if not pairs:
        return {k: v.total for k, v in _lower(ctx, knobs, specs, errs).outputs.items()}
    gains = loop_gains(ctx)
    fixed: dict[str, float] = {}
    for _ in range(3):
        for out, prev in pairs.items():
            beta = _lower(ctx, knobs, specs, {**errs, prev: 0.0}).outputs[out].total
            alpha = gains[out]
            if alpha < 1.0 - 1e-12:
                e = beta / (1.0 - alpha)
            elif alpha <= 1.0 + 1e-12:
                e = beta * horizon
            else:
                raise CodegenError(
                    f"instance {ctx.inst.name}: state {out}: unstable update (gain {alpha:.6g})"
                )
            errs[prev] = e
            fixed[out] = e
    final = _lower(ctx, knobs, specs, errs)
    return {k: fixed.get(k, v.total) for k, v in final.outputs.items()}


def _meets(ctx: _Ctx, bounds: dict[str, float]) -> list[str]:
    bad = []
    for name, err in bounds.items():
        target = ctx.inst.error_targets.get(name, budget(ctx.design, ctx.inst.block.units[name]))
        if not err <= target:
            bad.append(f"{name}: bound {err:.6g} > target {target:g} {ctx.inst.block.units[name]}")
    return bad


def lowerer_factory(inst: Instance, graph: Graph) -> LowererFactory:
    """The Lowerer settings that follow from the instance (its graph, operating bounds)."""
    coefs = tuple((c.name, c.value, c.origin) for c in inst.block.coefficients)
    return LowererFactory(inst.name, graph, inst.atan2_min_radius,
                          inst.block.runs == "per_batch", inst.sqrt_min, coefs)


# --- stage 1: boundary formats ------------------------------------------------------


def boundary_inputs(design: Design, inst: Instance, upstream: dict[str, Signal]
                    ) -> dict[str, Signal]:
    """The signal inputs: the format and range of what feeds them, design ranges first."""
    blk = inst.block
    inputs: dict[str, Signal] = {}
    for name in blk.signal_inputs:
        up = upstream[inst.inputs[name]]
        dr = design_range(design, f"{inst.name}.{name}")
        lo, hi = dr if dr else (up.lo, up.hi)
        inputs[name] = Signal(name, "input", up.fmt, lo, hi, blk.units[name],
                              modular=up.modular or name in blk.all_angle_inputs,
                              design_range=dr)
    return inputs


def bam_signal(name: str, unit: str, bits: int) -> Signal:
    """An angle output or state: a binary angle of ``bits`` bits over [0, 360)."""
    return Signal(name, "output", Fmt.of(bits, False, BAM_DEG / (1 << bits)), 0.0, BAM_DEG,
                  unit, modular=True)


def initial_state_specs(inst: Instance, graph: Graph, inputs: dict[str, Signal]
                        ) -> dict[str, Signal]:
    """The states' first formats: 32-bit binary angles, held inputs' own formats, or
    the inputs' binary point over the declared range (else the inputs' hull)."""
    blk = inst.block
    hull_lo = min((s.lo for s in inputs.values()), default=0.0)
    hull_hi = max((s.hi for s in inputs.values()), default=0.0)
    in_base = next(iter(inputs.values())).fmt.base if inputs else 1.0
    in_exp = min((s.fmt.exp for s in inputs.values()), default=0)
    specs: dict[str, Signal] = {}
    for out in blk.states:
        lo, hi = inst.state_ranges.get(out, (hull_lo, hull_hi))
        src = graph.node(graph.outputs[out])
        if out in blk.angle_outputs:
            specs[out] = bam_signal(out, blk.units[out], 32)  # the search narrows it
        elif src.op == "input" and src.name in inputs and out not in inst.state_ranges:
            # a held copy of an input (the previous sample): its format and range
            held = inputs[src.name]
            specs[out] = Signal(out, "output", held.fmt, held.lo, held.hi, blk.units[out])
        else:
            # integer-valued updates keep the inputs' binary point
            specs[out] = Signal(out, "output", Fmt(32, lo < 0, in_base, in_exp), lo, hi,
                                blk.units[out])
    return specs


# --- the search state ---------------------------------------------------------------


@dataclass
class FormatSearch:
    """Everything the stages of one instance share: the boundary and the knobs.

    ``param_bits``, ``out_bits``, ``state_specs`` and ``knobs`` are what the stages
    change; :meth:`ctx` is the boundary they give.
    """

    design: Design
    inst: Instance
    graph: Graph
    upstream: dict[str, Signal]
    inputs: dict[str, Signal]
    state_specs: dict[str, Signal]
    sim_ranges: dict[str, tuple[float, float]]
    factory: LowererFactory
    knobs: Knobs = field(default_factory=Knobs)
    param_bits: dict[str, int] = field(default_factory=dict)
    out_bits: dict[str, int] = field(default_factory=dict)
    derived: dict[str, Val] = field(default_factory=dict)

    @classmethod
    def start(cls, design: Design, inst: Instance, upstream: dict[str, Signal],
              sim_ranges: dict[str, tuple[float, float]]) -> FormatSearch:
        graph = build(inst.block.function, inst.block.name)
        inputs = boundary_inputs(design, inst, upstream)
        return cls(design, inst, graph, upstream, inputs,
                   initial_state_specs(inst, graph, inputs), sim_ranges,
                   lowerer_factory(inst, graph),
                   param_bits={p: 32 for p in inst.block.parameters},
                   out_bits={o: 32 for o in inst.block.outputs})

    @property
    def horizon(self) -> int:
        fs = self.design.sampling.sample_rate_hz
        return max(1, round(self.design.operating.error_horizon_s * fs))

    def ctx(self) -> _Ctx:
        blk, inst = self.inst.block, self.inst
        params = {
            p: _param_signal(self.design, inst, p, inst.parameters[p], self.upstream,
                             self.param_bits.get(p, 32))
            for p in blk.parameters
        }
        states = {prev: replace(self.state_specs[out], name=prev, role="state")
                  for out, prev in blk.states.items()}
        return _Ctx(inst, self.graph, self.design, self.inputs, params, states,
                    set(blk.angle_outputs), self.factory)

    def probe(self) -> dict[str, Val]:
        """The outputs' natural values and ranges at the current boundary."""
        return _probe_outputs(self.factory.make(_boundary(self.ctx()), self.knobs))

    def out_specs(self) -> dict[str, Signal]:
        """The output formats for the current ``out_bits`` over the derived ranges."""
        blk = self.inst.block
        ctx = self.ctx()
        sp: dict[str, Signal] = {}
        for name in blk.outputs:
            v = self.derived[name]
            base = v.fmt.base if v.fmt is not None else 1.0
            if name in blk.states and name not in blk.angle_outputs:
                sp[name] = replace(self.state_specs[name], derived_range=(v.lo, v.hi))
                continue
            sp[name] = _out_spec(ctx, name, self.out_bits.get(name, 32), v.lo, v.hi, base,
                                 self.sim_ranges.get(f"{self.inst.name}.{name}"))
        return sp

    def evaluate(self) -> tuple[dict[str, Signal], dict[str, float]]:
        """Output formats and their error bounds (states at their fixed point)."""
        sp = self.out_specs()
        for out in self.inst.block.states:
            if out in self.inst.block.angle_outputs:
                self.state_specs[out] = replace(sp[out])
        return sp, _bounds(self.ctx(), self.knobs, sp, self.horizon)

    def failures(self) -> list[str]:
        """The outputs that miss their error target, in words (none: the knobs are ok)."""
        try:
            _, bounds = self.evaluate()
        except CodegenError as e:
            return [str(e)]
        return _meets(self.ctx(), bounds)


# --- stage 2: the state-range fixed point -------------------------------------------


def state_range_fixed_point(search: FormatSearch, rounds: int = 6) -> None:
    """Widen the undeclared non-angle state ranges until one step maps them into
    themselves (min/max keep the input hull); then record the derived output ranges."""
    blk, inst = search.inst.block, search.inst
    for _ in range(rounds):
        vals = search.probe()
        changed = False
        for out in blk.states:
            if out in blk.angle_outputs or out in inst.state_ranges:
                continue
            v, s = vals[out], search.state_specs[out]
            if v.lo < s.lo - 1e-9 or v.hi > s.hi + 1e-9:
                search.state_specs[out] = replace(s, lo=min(s.lo, v.lo), hi=max(s.hi, v.hi))
                changed = True
        if not changed:
            break
    else:
        raise CodegenError(
            f"instance {inst.name}: state ranges do not converge; declare them "
            "(models/system.py Instance.state_ranges)"
        )
    search.derived = search.probe()


# --- stage 3: the narrowing search --------------------------------------------------


def narrowing_trials(search: FormatSearch) -> list[tuple[str, object]]:
    """Every knob that may go to 16 bits, in the fixed order the search tries them."""
    blk, inst, graph = search.inst.block, search.inst, search.graph
    angle = set(blk.angle_outputs)
    # (a square has one operand: its knob is (node, 0))
    mul_nodes = [n.id for n in graph.nodes if n.op in ("mul", "sq")]
    atan_nodes = [n.id for n in graph.nodes if n.op == "atan2"]
    wide = search.factory.make(_boundary(search.ctx()), search.knobs, search.out_specs())
    wide.lower()
    return (
        [("state", o) for o in blk.states if o not in angle]
        + [("atan2", i) for i in atan_nodes]
        + [("out", o) for o in blk.outputs if o not in blk.states or o in angle]
        + [("param", p) for p in blk.parameters if isinstance(inst.parameters[p], FreeParameter)]
        + [("mul", (i, k)) for i in mul_nodes for k in (0, 1)]
        + [("const", i) for i in sorted(wide.wide_constants)]
    )


def _narrow_state(search: FormatSearch, key: str) -> bool:
    """State ``key`` in 16 bits, or False when its range does not fit them."""
    st = search.state_specs[key]
    signed = st.lo < 0
    try:
        e = max(best_exp(st.lo, st.hi, st.fmt.base, 16, signed), st.fmt.exp)
    except CodegenError:
        return False
    narrowed = replace(st, fmt=Fmt(16, signed, st.fmt.base, e))
    lo_raw, hi_raw = st.lo / narrowed.fmt.scale, st.hi / narrowed.fmt.scale
    if not (narrowed.fmt.raw_min <= lo_raw and hi_raw <= narrowed.fmt.raw_max):
        return False
    search.state_specs[key] = narrowed
    return True


def apply_trial(search: FormatSearch, kind: str, key: object) -> bool:
    """Set one knob to 16 bits; False when the knob cannot take them at all."""
    k = search.knobs
    if kind == "state":
        return _narrow_state(search, str(key))
    table: dict[str, dict[Any, int]] = {"atan2": k.atan2_bits, "mul": k.operand_bits,
                                        "const": k.const_bits, "out": search.out_bits,
                                        "param": search.param_bits}
    table[kind][key] = 16
    return True


def narrowing_search(search: FormatSearch) -> None:
    """Greedy: each knob in turn goes to 16 bits if every target still holds."""
    bad = search.failures()
    if bad:
        raise CodegenError(
            f"instance {search.inst.name}: even at 32 bits the error targets are not met: "
            + "; ".join(bad)
        )
    for kind, key in narrowing_trials(search):
        k = search.knobs
        saved = (dict(k.operand_bits), dict(k.atan2_bits), dict(k.const_bits),
                 dict(search.out_bits), dict(search.param_bits), dict(search.state_specs))
        if not apply_trial(search, kind, key):
            continue
        if search.failures():
            k.operand_bits, k.atan2_bits, k.const_bits = saved[0], saved[1], saved[2]
            for live, old in zip((search.out_bits, search.param_bits, search.state_specs),
                                 saved[3:], strict=True):
                live.clear()
                live.update(old)  # type: ignore[arg-type]


# --- stage 4: the block's IR --------------------------------------------------------


def block_ir(search: FormatSearch) -> BlockIR:
    """The IR at the chosen knobs (the requantisations fused), with its error bounds."""
    inst, blk = search.inst, search.inst.block
    specs, bounds = search.evaluate()
    ctx = search.ctx()
    final = _lower(ctx, search.knobs, specs, {})
    # state error bounds at their fixed point, reported on the outputs
    outputs = [
        replace(specs[o], error=bounds[o], sim_range=search.sim_ranges.get(f"{inst.name}.{o}"))
        for o in blk.outputs
    ]
    return BlockIR(
        instance=inst.name,
        block=blk.name,
        equations=blk.equations,
        summary=blk.summary,
        runs=blk.runs,
        inputs=[ctx.inputs[n] for n in blk.signal_inputs],
        params=[ctx.params[p] for p in blk.parameters],
        states=[ctx.states[prev] for prev in blk.states.values()],
        state_pairs=dict(blk.states),
        outputs=outputs,
        ops=final.ops,
        kernels=final.kernels,
        notes=final.notes,
        operating=inst.operating,
        warnings=[w for s in outputs if (w := range_warning(inst.name, s))],
        constants=_used_constants(final),
    )


def _used_constants(low: Lowered) -> list[Constant]:
    """The constants of the final ops (a fused product keeps its constant)."""
    used = {op.const for op in low.ops if op.const}
    return [k for k in low.constants if k.name in used]


def lower_instance(
    design: Design,
    inst: Instance,
    upstream: dict[str, Signal],
    sim_ranges: dict[str, tuple[float, float]] | None = None,
) -> BlockIR:
    """Choose formats for ``inst`` and lower it; ``upstream`` holds every earlier signal.

    ``sim_ranges`` ("instance.signal" -> (min, max)) are the ranges the float model
    showed on the scenarios; they are merged into the output ranges and reported.
    The stages: boundary formats (:meth:`FormatSearch.start`), the state-range fixed
    point, the narrowing search, the IR (fused, :func:`.lower.fuse_requantisations`).
    """
    search = FormatSearch.start(design, inst, upstream, sim_ranges or {})
    state_range_fixed_point(search)
    narrowing_search(search)
    return block_ir(search)


def range_warning(instance: str, s: Signal) -> str | None:
    """A warning when the simulated range reaches past 90 % of the derived one."""
    if s.sim_range is None or s.derived_range is None or s.modular:
        return None
    (slo, shi), (dlo, dhi) = s.sim_range, s.derived_range
    sides = []
    if dhi > 0 and shi > 0.9 * dhi:
        sides.append(f"max {shi:.6g} of {dhi:.6g}")
    if dlo < 0 and slo < 0.9 * dlo:
        sides.append(f"min {slo:.6g} of {dlo:.6g}")
    if not sides:
        return None
    return (
        f"{instance}.{s.name}: simulated range reaches past 90 % of the derived range ("
        + ", ".join(sides)
        + ")"
    )


def _probe_outputs(low: Lowerer) -> dict[str, Val]:
    """Lower without output conversion: the outputs' natural values and ranges."""
    from .graph import live_nodes

    for node in live_nodes(low.g):
        low.vals[node.id] = low.node(node)
    return {name: low.vals[nid] for name, nid in low.g.outputs.items()}


def signals_of(ir: BlockIR) -> dict[str, Signal]:
    """The instance's outputs as "instance.output" -> Signal, for downstream instances."""
    return {f"{ir.instance}.{s.name}": s for s in ir.outputs}
