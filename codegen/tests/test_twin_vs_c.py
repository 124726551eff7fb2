"""Twins agree: the Python twin (L1) and the generated C on the host (L2), bit for bit.

The C is built from a fresh export of the current generator (written to a
temporary folder, not generated/), so the test checks what the generator
produces now. For every instance: seeded random single steps over the full
declared range of every input, parameter and state (extremes forced at a good
rate), the combinations of the extremes (all of them where that is cheap, a
seeded sample otherwise), and for stateful instances sequences of steps that
thread the state from ``inc_<instance>_init``. Values outside a signal's
declared range are out of contract and are never drawn.
"""

from __future__ import annotations

import ctypes
import functools
import itertools
import math
import random
import zlib

import pytest
from inclino.codegen.cbuild import have_compiler
from inclino.codegen.clib import CBlock, build_library
from inclino.codegen.generate import Export, export, write
from inclino.codegen.ir import BlockIR, Signal
from inclino.codegen.twin import Twin, TwinError
from inclino.models.design import load_design
from inclino.verification.draws import draw, extremes, raw_range

#: random single steps per instance (twin ~10-60 us a step, C ~10 us through ctypes)
RANDOM_STEPS = 5000
#: threaded sequences of stateful instances: steps per sequence
SEQUENCE_STEPS = 500
#: the product of the extremes is run in full up to this many combinations,
#: else a seeded sample of EXTREME_SAMPLE combinations is drawn from it
MAX_EXTREME_COMBOS = 20000
EXTREME_SAMPLE = 5000
#: share of random draws that take one of the signal's extremes



@functools.cache
def _export() -> Export:
    return export(load_design())


def _instances() -> list[str]:
    return [ir.instance for ir in _export().irs]











def _state_signals(ir: BlockIR) -> dict[str, Signal]:
    """State output name -> the state (previous value) signal it is kept in."""
    return {out: ir.signal(prev) for out, prev in ir.state_pairs.items()}


def _seed(instance: str, what: str) -> int:
    return zlib.crc32(f"{instance}/{what}".encode())


@pytest.fixture(scope="module")
def lib(tmp_path_factory: pytest.TempPathFactory) -> ctypes.CDLL:
    if not have_compiler():
        pytest.skip("no host C compiler")
    gen = tmp_path_factory.mktemp("fresh_export")
    write(_export(), gen)
    return build_library(gen, tmp_path_factory.mktemp("fresh_build"), name="twin_vs_c")


def _ir(instance: str) -> BlockIR:
    return next(ir for ir in _export().irs if ir.instance == instance)


class _Pair:
    """The twin and the C of one instance, stepped together and compared."""

    def __init__(self, lib: ctypes.CDLL, ir: BlockIR) -> None:
        self.ir = ir
        self.twin = Twin(ir)
        self.c = CBlock(lib, ir)

    def step(
        self,
        inputs: dict[str, int],
        params: dict[str, int],
        state: dict[str, int],
        c_state: dict[str, int] | None = None,
        context: str = "",
    ) -> tuple[dict[str, int], dict[str, int]]:
        """One step of both; the C starts from ``c_state`` when given. Returns the new states."""
        where = (
            f"instance {self.ir.instance}{context}\n  inputs {inputs}\n"
            f"  params {params}\n  state  {state}"
        )
        try:
            t_out, t_state = self.twin.step(inputs, params, state)
        except TwinError as exc:  # in-contract values must not overflow
            pytest.fail(f"twin overflow on in-contract values: {exc}\n{where}")
        c_out, c_state_new = self.c.step(inputs, params, state if c_state is None else c_state)
        if (t_out, t_state) != (c_out, c_state_new):
            diff = {k: (t_out[k], c_out[k]) for k in t_out if t_out[k] != c_out.get(k)}
            pytest.fail(
                f"twin and C disagree: {where}\n"
                f"  twin out {t_out} state {t_state}\n"
                f"  C    out {c_out} state {c_state_new}\n"
                f"  differing outputs (twin, C): {diff}"
            )
        return t_state, c_state_new


def _draw_all(rng: random.Random, ir: BlockIR) -> tuple[dict, dict, dict]:
    inputs = {s.name: draw(rng, s) for s in ir.inputs}
    params = {s.name: draw(rng, s) for s in ir.params}
    state = {o: draw(rng, s) for o, s in _state_signals(ir).items()}
    return inputs, params, state


@pytest.mark.parametrize("instance", _instances())
def test_random_steps_agree_bit_for_bit(lib: ctypes.CDLL, instance: str) -> None:
    ir = _ir(instance)
    pair = _Pair(lib, ir)
    rng = random.Random(_seed(instance, "random"))
    for k in range(RANDOM_STEPS):
        inputs, params, state = _draw_all(rng, ir)
        pair.step(inputs, params, state, context=f", random step {k}")


@pytest.mark.parametrize("instance", _instances())
def test_extreme_combinations_agree_bit_for_bit(lib: ctypes.CDLL, instance: str) -> None:
    ir = _ir(instance)
    pair = _Pair(lib, ir)
    states = _state_signals(ir)
    keys = (
        [("in", s.name, extremes(s)) for s in ir.inputs]
        + [("p", s.name, extremes(s)) for s in ir.params]
        + [("s", o, extremes(s)) for o, s in states.items()]
    )
    total = math.prod(len(v) for _, _, v in keys)
    if total <= MAX_EXTREME_COMBOS:
        combos = itertools.product(*(v for _, _, v in keys))
    else:  # a seeded sample of the product, drawn index by index
        rng = random.Random(_seed(instance, "extremes"))
        combos = (tuple(rng.choice(v) for _, _, v in keys) for _ in range(EXTREME_SAMPLE))
    for k, combo in enumerate(combos):
        group: dict[str, dict[str, int]] = {"in": {}, "p": {}, "s": {}}
        for (role, name, _), v in zip(keys, combo, strict=True):
            group[role][name] = v
        pair.step(
            group["in"], group["p"], group["s"], context=f", extreme combination {k} of {total}"
        )


def _stateful() -> list[str]:
    return [ir.instance for ir in _export().irs if ir.state_pairs]


@pytest.mark.parametrize("instance", _stateful())
def test_initial_state_is_within_the_state_range(lib: ctypes.CDLL, instance: str) -> None:
    ir = _ir(instance)
    init = CBlock(lib, ir).initial_state()
    assert set(init) == set(ir.state_pairs), f"{instance}: state fields {sorted(init)}"
    for out, s in _state_signals(ir).items():
        lo, hi = raw_range(s)
        assert lo <= init[out] <= hi, (
            f"{instance}: inc_{instance}_init sets {out} = {init[out]}, "
            f"outside the raw range [{lo}, {hi}] of state {s.name}"
        )


@pytest.mark.parametrize("instance", _stateful())
@pytest.mark.parametrize("kind", ["random", "all_hi", "all_lo"])
def test_threaded_sequences_agree_bit_for_bit(lib: ctypes.CDLL, instance: str, kind: str) -> None:
    """From the initial state, each side threading its own state, step by step.

    ``all_hi``/``all_lo`` hold every input at its top/bottom value: accumulators
    and integrators run to the ends of their ranges.
    """
    ir = _ir(instance)
    pair = _Pair(lib, ir)
    rng = random.Random(_seed(instance, f"sequence/{kind}"))
    params = {s.name: draw(rng, s) for s in ir.params}
    t_state = pair.c.initial_state()
    c_state = dict(t_state)
    for k in range(SEQUENCE_STEPS):
        if kind == "random":
            inputs = {s.name: draw(rng, s) for s in ir.inputs}
        else:
            inputs = {s.name: raw_range(s)[1 if kind == "all_hi" else 0] for s in ir.inputs}
        t_state, c_state = pair.step(
            inputs, params, t_state, c_state=c_state, context=f", {kind} sequence step {k}"
        )


@pytest.mark.parametrize("instance", _instances())
def test_outputs_stay_within_their_declared_ranges(lib: ctypes.CDLL, instance: str) -> None:
    """In contract, every output is inside its declared raw range.

    The range analysis derives these ranges and downstream blocks take them as
    their input contracts, so an output outside its range would drive the next
    block out of contract. Stateless instances: random in-contract steps;
    stateful ones: threaded from the initial state (an arbitrary in-range state
    need not be reachable, e.g. an accumulator's sum at its end with n = 0).
    Twin only: the C agrees with it bit for bit (above).
    """
    ir = _ir(instance)
    twin = Twin(ir)
    rng = random.Random(_seed(instance, "ranges"))
    ranges = {s.name: raw_range(s) for s in ir.outputs if not s.modular}
    params = {s.name: draw(rng, s) for s in ir.params}
    state = CBlock(lib, ir).initial_state()
    for k in range(2000):
        inputs = {s.name: draw(rng, s) for s in ir.inputs}
        if not ir.state_pairs:
            params = {s.name: draw(rng, s) for s in ir.params}
        elif k % SEQUENCE_STEPS == 0:  # a new sequence
            state = CBlock(lib, ir).initial_state()
        outs, new_state = twin.step(inputs, params, state)
        for name, (lo, hi) in ranges.items():
            assert lo <= outs[name] <= hi, (
                f"{instance}: output {name} = {outs[name]} outside its raw range [{lo}, {hi}]"
                f"\n  inputs {inputs}\n  params {params}\n  state  {state}"
            )
        state = new_state
