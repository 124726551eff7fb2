from __future__ import annotations

import dataclasses
import json

import pytest
from inclino.codegen.generate import DEFAULT_OUT, GENERATOR_VERSION, export
from inclino.models.design import DesignError, load_design

REQUIRED = {
    # (instance, what the issue asks for)
    "accel_offset_apply": "accel offset apply (1.5)",
    "gyro_offset_apply": "gyro offset apply (1.9)",
    "mmc_calibrate": "hard + per-axis soft iron apply (1.12)(1.22)",
    "mmc_calibrate_matrix": "3x3 matrix variant",
    "attitude": "roll/pitch/tilt (2.5)..(2.7)",
    "mmc_azimuth": "magnetometer azimuth (2.12)",
    "tilt_heading": "tilt-compensated heading",
    "gyro_rect": "rectangle integration (2.9)",
    "gyro_trap": "trapezoid integration (2.10)",
    "comp_filter": "complementary filter",
    "accel_offset_accumulate": "mean over N samples, 32-bit sums (1.4)",
    "mmc_minmax": "running min/max",
    "mmc_hard_iron": "offsets (1.11)",
    "mmc_soft_iron": "per-axis scales (1.19)..(1.22)",
}


@pytest.fixture(scope="module")
def design():
    return load_design()


@pytest.fixture(scope="module")
def exp(design):
    return export(design)


def test_generated_folder_is_what_the_models_give(exp):
    """generated/ is committed; this regenerates and compares. Update: `make generate`."""
    stale = [name for name, text in exp.files.items()
             if not (DEFAULT_OUT / name).exists()
             or (DEFAULT_OUT / name).read_text(encoding="utf-8") != text]
    extra = sorted(p.name for p in DEFAULT_OUT.glob("inc_*") if p.name not in exp.files)
    assert not stale and not extra, (
        f"generated/ is stale ({stale + extra}); run `make generate` and commit")


def test_regeneration_is_byte_identical(design, exp):
    again = export(design)
    assert again.files == exp.files


def test_every_required_block_is_generated_with_init_and_step(exp):
    names = {ir.instance for ir in exp.irs}
    for inst, what in REQUIRED.items():
        assert inst in names, what
        c = exp.files[f"inc_{inst}.c"]
        h = exp.files[f"inc_{inst}.h"]
        assert f"void inc_{inst}_step(" in c and f"void inc_{inst}_step(" in h
        ir = next(i for i in exp.irs if i.instance == inst)
        if ir.states:
            assert f"void inc_{inst}_init(" in c
        # traceability: the function names its model block and equations
        assert f"Model block `{ir.block}`" in c
        for eq in ir.equations:
            assert eq in h


def test_calibration_values_are_parameters_not_literals(exp):
    h = exp.files["inc_mmc_calibrate.h"]
    assert "inc_mmc_calibrate_params_t" in h
    for p in ("offset_x_cnt", "scale_x"):
        assert p in h
    c = exp.files["inc_mmc_calibrate.c"]
    assert "params->offset_x_cnt" in c and "params->scale_x" in c


def test_manifest_states_formats_ranges_and_bounds(design, exp):
    m = json.loads(exp.files["manifest.json"])
    assert m["generator_version"] == GENERATOR_VERSION
    assert m["design_sha256"] == design.sha256 and len(m["inputs_sha256"]) == 64
    assert {b["instance"] for b in m["blocks"]} == {ir.instance for ir in exp.irs}
    for b in m["blocks"]:
        for s in b["inputs"] + b["outputs"] + b["params"]:
            assert s["format"]["ctype"] in ("int16_t", "uint16_t", "int32_t", "uint32_t")
            assert s["format"]["scale"] > 0 and len(s["range"]) == 2
        for s in b["outputs"]:
            assert "error_bound" in s


def test_bounds_meet_the_design_targets(design, exp):
    """Angles (tilt, azimuth, filter) at or under 0.05 deg, calibrated values 1 count."""
    for ir in exp.irs:
        for s in ir.outputs:
            if s.unit == "deg":
                assert s.error <= design.codegen.angle_error_deg, (ir.instance, s.name)
            if s.unit == "count":
                assert s.error <= design.codegen.count_error, (ir.instance, s.name)
    angle = {(ir.instance, s.name): s.error for ir in exp.irs for s in ir.outputs}
    assert angle[("comp_filter", "azimuth_deg")] <= 0.05
    assert angle[("attitude", "tilt_deg")] <= 0.05


def test_retuning_the_crossover_changes_only_the_filter(design, exp):
    retuned = dataclasses.replace(design, filter=dataclasses.replace(design.filter,
                                                                     crossover_hz=0.2))
    other = export(retuned)
    changed = {n for n in exp.files if exp.files[n] != other.files[n]}
    assert {"inc_comp_filter.c", "inc_comp_filter.h"} <= changed
    assert "inc_attitude.c" not in changed and "inc_mmc_azimuth.c" not in changed


def test_a_design_range_that_matches_nothing_is_named(design):
    bad = dataclasses.replace(design, ranges=(*design.ranges, ("nosuch.thing", 0.0, 1.0)))
    with pytest.raises(DesignError, match=r"ranges\.nosuch\.thing: matches no signal"):
        export(bad)
