"""The start rule (models/system.py ``initial_from``), decided by the bilinear
filter's transient.

At rest the filter's azimuth must stay at the magnetometer's. The bilinear step
holds its previous inputs (mag_hold_deg, gz_hold_dps). Started with those holds at
0, the first step sees the magnetometer input jump from 0 to its value (and, through
the wrap-safe difference, by up to 180 deg): a transient that decays with the
filter's time constant. Started at the first inputs, the filter is in steady state
from the first sample. This test shows both and so fixes the rule the system uses.
"""

import dataclasses

import numpy as np
from inclino.models.angles import angle_error
from inclino.models.complementary import cf_coefficients
from inclino.models.design import load_design
from inclino.models.evaluate import evaluate_block
from inclino.models.system import instance, start_state

DESIGN = dataclasses.replace(
    load_design(), filter=dataclasses.replace(load_design().filter, discretisation="bilinear"))


def _run(state: dict[str, float], mag_deg: float, n: int = 400) -> np.ndarray:
    cf = instance(DESIGN, "comp_filter")
    ins = {"gz_dps": np.zeros(n), "mag_azimuth_deg": np.full(n, mag_deg)}
    return evaluate_block(cf.block, ins, {}, state)["azimuth_deg"]


def test_the_system_starts_the_holds_at_the_first_inputs():
    cf = instance(DESIGN, "comp_filter")
    assert {"mag_hold_deg", "gz_hold_dps", "azimuth_deg"} <= set(cf.initial_from)
    first = {cf.inputs["mag_azimuth_deg"]: 123.0, cf.inputs["gz_dps"]: 4.0}
    st = start_state(cf, first)
    assert st == {"azimuth_deg": 123.0, "mag_hold_deg": 123.0, "gz_hold_dps": 4.0}


def test_holds_at_zero_give_a_transient_holds_at_the_first_inputs_none():
    mag = 123.0
    cf = instance(DESIGN, "comp_filter")
    rule = start_state(cf, {cf.inputs["mag_azimuth_deg"]: mag, cf.inputs["gz_dps"]: 0.0})
    zero_holds = {"azimuth_deg": mag, "mag_hold_deg": 0.0, "gz_hold_dps": 0.0}
    steady = np.abs(angle_error(_run(rule, mag), mag))
    jumped = np.abs(angle_error(_run(zero_holds, mag), mag))
    # at rest the filter must stay at the magnetometer azimuth
    assert steady.max() < 1e-9
    # the held 0 is seen as a -123 deg input for one step: b1 * 123 deg, then it
    # decays with the filter's pole (the step's own coefficients)
    b1 = cf_coefficients(DESIGN.filter.crossover_hz, 1.0 / DESIGN.sampling.sample_rate_hz,
                         "bilinear").b1
    assert jumped[0] > 0.5 * b1 * mag
    assert jumped.max() > 100 * max(steady.max(), 1e-12)
