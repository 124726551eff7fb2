"""The back-to-back harness: its table and what a failure says."""

from __future__ import annotations

import json

import pytest
from inclino.codegen import cbuild
from inclino.codegen.generate import export
from inclino.models.design import load_design
from inclino.models.plant.scenario import load_scenario, run_plant
from inclino.verification import harness
from inclino.verification.levels import run_chain

pytestmark = pytest.mark.skipif(not cbuild.have_compiler(), reason="no host C compiler")


@pytest.fixture(scope="module")
def design():
    return load_design()


@pytest.fixture(scope="module")
def exp(design):
    return export(design)


def test_smoke_passes_every_row_and_writes_json(design, exp, tmp_path):
    rows = harness.verify(design, ["smoke"], tmp_path / "b", exp=exp, l3=False, l5=False)
    assert {r.instance for r in rows} == {ir.instance for ir in exp.irs}
    assert all(r.ok and r.l1_l2 for r in rows)
    assert all(r.max_error <= 1.0 + 1e-9 for r in rows)
    table = harness.format_table(rows)
    assert "comp_filter" in table and f"{len(rows)} rows, 0 failing" in table
    harness.write_json(rows, tmp_path / "v.json")
    data = json.loads((tmp_path / "v.json").read_text())
    assert len(data) == len(rows) and all(d["ok"] for d in data)


def test_a_mismatch_names_scenario_block_output_sample_inputs_and_values(design, exp):
    from inclino.codegen.twin import Twin

    plant = run_plant(load_scenario("smoke"), design)
    twins = {ir.instance: Twin(ir) for ir in exp.irs}
    r1 = run_chain(design, exp.irs, plant, step_for=lambda ir: twins[ir.instance].step)

    def broken(ir):
        step = twins[ir.instance].step
        if ir.instance != "mmc_azimuth":
            return step
        calls = {"n": 0}

        def wrong(inputs, params, state):
            out, st = step(inputs, params, state)
            calls["n"] += 1
            if calls["n"] == 42:  # one sample off by one LSB
                out = {k: (v + 1) % 65536 for k, v in out.items()}
            return out, st

        return wrong

    r2 = run_chain(design, exp.irs, plant, step_for=broken)
    msgs = harness._first_mismatch("smoke", r1, r2, "L1", "L2", "mmc_azimuth")
    assert len(msgs) == 1
    msg = msgs[0]
    for needle in ("smoke", "mmc_azimuth (block mag_azimuth).azimuth_deg", "L1 != L2",
                   "sample 41 of", "inputs {'mx_cnt':", "L1 ", "L2 "):
        assert needle in msg, (needle, msg)
