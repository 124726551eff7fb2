"""Evaluate a block's CasADi Function over a whole series: the L0 float model.

Stateless blocks are evaluated with ``Function.map``; stateful blocks with
``Function.mapaccum``, which threads the state through the samples inside
CasADi. Nothing is re-implemented in numpy: what runs is the block's own graph.
"""

from __future__ import annotations

from collections.abc import Mapping

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .blocks import Block, ModelError


def evaluate_block(
    block: Block,
    signals: Mapping[str, ArrayLike],
    parameters: Mapping[str, float] | None = None,
    initial_state: Mapping[str, float] | None = None,
) -> dict[str, NDArray[np.float64]]:
    """Run ``block`` over N samples.

    Args:
        signals: every signal input (not parameter, not state) as a length-N series.
        parameters: every parameter input as a scalar, constant over the run.
        initial_state: every state, the value before sample 0, keyed by its output name
            or by its ``*_prev`` input name.

    Returns:
        every output as a length-N series (states included: their value after each sample).
    """
    parameters = dict(parameters or {})
    prev_to_out = {v: k for k, v in block.states.items()}
    initial_state = {prev_to_out.get(k, k): v for k, v in (initial_state or {}).items()}
    sig_names = block.signal_inputs
    par_names = list(block.parameters)
    state_out = list(block.states)
    state_in = [block.states[o] for o in state_out]

    def check(given: Mapping[str, object], wanted: list[str], what: str) -> None:
        missing = [n for n in wanted if n not in given]
        extra = [n for n in given if n not in wanted]
        if missing or extra:
            raise ModelError(
                f"block {block.name}: {what}: missing {missing or '-'}, unexpected {extra or '-'}"
            )

    check(signals, sig_names, "signals")
    check(parameters, par_names, "parameters")
    check(initial_state, state_out, "initial state")

    series = [np.asarray(signals[n], dtype=float).ravel() for n in sig_names]
    lengths = {s.size for s in series}
    if len(lengths) != 1:
        raise ModelError(f"block {block.name}: signals differ in length {sorted(lengths)}")
    n = lengths.pop()
    if n == 0:
        return {o: np.empty(0) for o in block.outputs}

    x = ca.SX.sym("x", len(state_in))
    u = ca.SX.sym("u", len(sig_names))
    p = ca.SX.sym("p", len(par_names))
    args: dict[str, ca.SX] = {}
    args.update({name: x[i] for i, name in enumerate(state_in)})
    args.update({name: u[i] for i, name in enumerate(sig_names)})
    args.update({name: p[i] for i, name in enumerate(par_names)})
    res = block.function(**args)
    outs = block.outputs
    x_next = ca.vertcat(*[res[o] for o in state_out]) if state_out else ca.SX(0, 1)
    y = ca.vertcat(*[res[o] for o in outs])
    step = ca.Function(f"{block.name}_series_step", [x, u, p], [x_next, y])

    u_val = np.vstack(series)
    p_val = np.array([float(parameters[k]) for k in par_names]).reshape(-1, 1)
    x0 = np.array([float(initial_state[k]) for k in state_out]).reshape(-1, 1)
    if state_out:
        run = step.mapaccum(f"{block.name}_series", n)
        _, y_val = run(x0, u_val, p_val)
    else:
        run = step.map(n)
        _, y_val = run(x0, u_val, p_val)
    y_arr = np.asarray(y_val, dtype=float).reshape(len(outs), n)
    return {name: y_arr[i] for i, name in enumerate(outs)}
