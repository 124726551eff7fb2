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

from dataclasses import dataclass, replace

from inclino.models.design import Design
from inclino.models.system import FreeParameter, Instance, Source, design_range

from .errors import CodegenError
from .fmt import CTYPE_BITS, Fmt, best_exp
from .graph import Graph, build
from .ir import BlockIR, Signal
from .lower import Knobs, Lowered, Lowerer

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
    low = Lowerer(
        ctx.inst.name,
        ctx.graph,
        _boundary(ctx),
        state_err,
        out_specs,
        knobs,
        ctx.inst.atan2_min_radius,
        ctx.inst.block.runs == "per_batch",
        ctx.inst.sqrt_min,
    )
    return low.lower()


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


def lower_instance(
    design: Design,
    inst: Instance,
    upstream: dict[str, Signal],
    sim_ranges: dict[str, tuple[float, float]] | None = None,
) -> BlockIR:
    """Choose formats for ``inst`` and lower it; ``upstream`` holds every earlier signal.

    ``sim_ranges`` ("instance.signal" -> (min, max)) are the ranges the float model
    showed on the scenarios; they are merged into the output ranges and reported.
    """
    sim_ranges = sim_ranges or {}
    blk = inst.block
    graph = build(blk.function, blk.name)
    inputs: dict[str, Signal] = {}
    for name in blk.signal_inputs:
        up = upstream[inst.inputs[name]]
        dr = design_range(design, f"{inst.name}.{name}")
        lo, hi = dr if dr else (up.lo, up.hi)
        inputs[name] = Signal(
            name,
            "input",
            up.fmt,
            lo,
            hi,
            blk.units[name],
            modular=up.modular or name in blk.all_angle_inputs,
            design_range=dr,
        )
    angle_outputs = set(blk.angle_outputs)
    knobs = Knobs()
    fs = design.sampling.sample_rate_hz
    horizon = max(1, round(design.operating.error_horizon_s * fs))

    def make_ctx(param_bits: dict[str, int], state_specs: dict[str, Signal]) -> _Ctx:
        params = {
            p: _param_signal(design, inst, p, inst.parameters[p], upstream, param_bits.get(p, 32))
            for p in blk.parameters
        }
        states = {
            prev: replace(state_specs[out], name=prev, role="state")
            for out, prev in blk.states.items()
        }
        return _Ctx(inst, graph, design, inputs, params, states, angle_outputs)

    def bam_state(out: str, bits: int) -> Signal:
        """An angle state: a binary angle of ``bits`` bits over [0, 360)."""
        return Signal(out, "output", Fmt.of(bits, False, BAM_DEG / (1 << bits)), 0.0, BAM_DEG,
                      blk.units[out], modular=True)

    hull_lo = min((s.lo for s in inputs.values()), default=0.0)
    hull_hi = max((s.hi for s in inputs.values()), default=0.0)
    in_base = next(iter(inputs.values())).fmt.base if inputs else 1.0
    in_exp = min((s.fmt.exp for s in inputs.values()), default=0)
    state_specs: dict[str, Signal] = {}
    for out in blk.states:
        lo, hi = inst.state_ranges.get(out, (hull_lo, hull_hi))
        src = graph.node(graph.outputs[out])
        if out in angle_outputs:
            state_specs[out] = bam_state(out, 32)  # provisional; the search narrows it
        elif src.op == "input" and src.name in inputs and out not in inst.state_ranges:
            # a held copy of an input (the previous sample): its format and range
            held = inputs[src.name]
            state_specs[out] = Signal(out, "output", held.fmt, held.lo, held.hi, blk.units[out])
        else:
            # integer-valued updates keep the inputs' binary point
            fmt = Fmt(32, lo < 0, in_base, in_exp)
            state_specs[out] = Signal(out, "output", fmt, lo, hi, blk.units[out])
    param_bits = {p: 32 for p in blk.parameters}

    # fixed point of the non-angle state ranges (min/max keep the input hull)
    ctx = make_ctx(param_bits, state_specs)
    for _ in range(6):
        probe = Lowerer(
            inst.name,
            graph,
            _boundary(ctx),
            {},
            {},
            knobs,
            inst.atan2_min_radius,
            blk.runs == "per_batch",
            inst.sqrt_min,
        )
        vals = _probe_outputs(probe)
        changed = False
        for out in blk.states:
            if out in angle_outputs or out in inst.state_ranges:
                continue
            v = vals[out]
            s = state_specs[out]
            if v.lo < s.lo - 1e-9 or v.hi > s.hi + 1e-9:
                state_specs[out] = replace(s, lo=min(s.lo, v.lo), hi=max(s.hi, v.hi))
                changed = True
        ctx = make_ctx(param_bits, state_specs)
        if not changed:
            break
    else:
        raise CodegenError(
            f"instance {inst.name}: state ranges do not converge; declare them "
            "(models/system.py Instance.state_ranges)"
        )

    probe = Lowerer(
        inst.name,
        graph,
        _boundary(ctx),
        {},
        {},
        knobs,
        inst.atan2_min_radius,
        blk.runs == "per_batch",
        inst.sqrt_min,
    )
    derived = _probe_outputs(probe)

    def specs_for(out_bits: dict[str, int]) -> dict[str, Signal]:
        sp: dict[str, Signal] = {}
        for name in blk.outputs:
            v = derived[name]
            base = v.fmt.base if v.fmt is not None else 1.0
            if name in blk.states and name not in angle_outputs:
                st = state_specs[name]
                sp[name] = replace(st, derived_range=(v.lo, v.hi))
                continue
            sp[name] = _out_spec(
                ctx,
                name,
                out_bits.get(name, 32),
                v.lo,
                v.hi,
                base,
                sim_ranges.get(f"{inst.name}.{name}"),
            )
        return sp

    out_bits = {name: 32 for name in blk.outputs}

    def evaluate() -> tuple[dict[str, Signal], dict[str, float]]:
        nonlocal ctx
        sp = specs_for(out_bits)
        for out in blk.states:
            if out in angle_outputs:
                state_specs[out] = replace(sp[out])
        ctx = make_ctx(param_bits, state_specs)
        return sp, _bounds(ctx, knobs, sp, horizon)

    specs, bounds = evaluate()
    bad = _meets(ctx, bounds)
    if bad:
        raise CodegenError(
            f"instance {inst.name}: even at 32 bits the error targets are not met: "
            + "; ".join(bad)
        )
    # greedy narrowing, in a fixed order
    mul_nodes = [n.id for n in graph.nodes if n.op in ("mul", "sq")]
    # (a square has one operand: its knob is (node, 0))
    atan_nodes = [n.id for n in graph.nodes if n.op == "atan2"]
    wide = Lowerer(inst.name, graph, _boundary(ctx), {}, specs, knobs, inst.atan2_min_radius,
                   blk.runs == "per_batch", inst.sqrt_min)
    wide.lower()
    trials: list[tuple[str, object]] = (
        [("state", o) for o in blk.states if o not in angle_outputs]
        + [("atan2", i) for i in atan_nodes]
        + [("out", o) for o in blk.outputs if o not in blk.states or o in angle_outputs]
        + [("param", p) for p in blk.parameters if isinstance(inst.parameters[p], FreeParameter)]
        + [("mul", (i, k)) for i in mul_nodes for k in (0, 1)]
        + [("const", i) for i in sorted(wide.wide_constants)]
    )
    for kind, key in trials:
        saved = (dict(knobs.operand_bits), dict(knobs.atan2_bits), dict(out_bits), dict(param_bits))
        saved_consts = dict(knobs.const_bits)
        saved_states = dict(state_specs)
        if kind == "state":
            st = state_specs[key]  # type: ignore[index]
            signed = st.lo < 0
            try:
                e = max(best_exp(st.lo, st.hi, st.fmt.base, 16, signed), st.fmt.exp)
            except CodegenError:
                continue
            narrowed = replace(st, fmt=Fmt(16, signed, st.fmt.base, e))
            lo_raw, hi_raw = st.lo / narrowed.fmt.scale, st.hi / narrowed.fmt.scale
            if not (narrowed.fmt.raw_min <= lo_raw and hi_raw <= narrowed.fmt.raw_max):
                continue
            state_specs[key] = narrowed  # type: ignore[index]
        elif kind == "atan2":
            knobs.atan2_bits[key] = 16  # type: ignore[index]
        elif kind == "mul":
            knobs.operand_bits[key] = 16  # type: ignore[index]
        elif kind == "const":
            knobs.const_bits[key] = 16  # type: ignore[index]
        elif kind == "out":
            out_bits[key] = 16  # type: ignore[index]
        else:
            param_bits[key] = 16  # type: ignore[index]
        try:
            specs, bounds = evaluate()
            ok = not _meets(ctx, bounds)
        except CodegenError:
            ok = False
        if not ok:
            knobs.const_bits = saved_consts
            state_specs.clear()
            state_specs.update(saved_states)
            knobs.operand_bits, knobs.atan2_bits = saved[0], saved[1]
            out_bits.clear()
            out_bits.update(saved[2])
            param_bits.clear()
            param_bits.update(saved[3])
    specs, bounds = evaluate()
    final = _lower(ctx, knobs, specs, {})
    # state error bounds at their fixed point, reported on the outputs
    outputs = [
        replace(specs[o], error=bounds[o], sim_range=sim_ranges.get(f"{inst.name}.{o}"))
        for o in blk.outputs
    ]
    warnings = [w for s in outputs if (w := range_warning(inst.name, s))]
    states = [ctx.states[prev] for prev in blk.states.values()]
    return BlockIR(
        instance=inst.name,
        block=blk.name,
        equations=blk.equations,
        summary=blk.summary,
        runs=blk.runs,
        inputs=[ctx.inputs[n] for n in blk.signal_inputs],
        params=[ctx.params[p] for p in blk.parameters],
        states=states,
        state_pairs={o: p for o, p in blk.states.items()},
        outputs=outputs,
        ops=final.ops,
        kernels=final.kernels,
        notes=final.notes,
        operating=inst.operating,
        warnings=warnings,
    )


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


def _probe_outputs(low: Lowerer) -> dict[str, object]:
    """Lower without output conversion: the outputs' natural values and ranges."""
    from .graph import live_nodes

    for node in live_nodes(low.g):
        low.vals[node.id] = low.node(node)
    return {name: low.vals[nid] for name, nid in low.g.outputs.items()}  # type: ignore[misc]


def signals_of(ir: BlockIR) -> dict[str, Signal]:
    """The instance's outputs as "instance.output" -> Signal, for downstream instances."""
    return {f"{ir.instance}.{s.name}": s for s in ir.outputs}
