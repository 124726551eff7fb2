"""Monte Carlo tuning (verification/tuning_mc.py): the float model's filter, the
CasADi optimum against the sweep, and the Dask executor against the local pool."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from inclino.models.angles import angle_error
from inclino.models.complementary import cf_coefficients
from inclino.models.design import DISCRETISATIONS, load_design
from inclino.models.evaluate import evaluate_block
from inclino.models.pipeline import run_float_model
from inclino.models.plant.disturbance import HeadingDisturbance, disturbed_mask
from inclino.models.plant.scenario import (
    ScenarioError,
    list_scenarios,
    load_scenario,
    run_plant,
)
from inclino.models.system import instance, start_state
from inclino.models.tuning import crossover_grid
from inclino.verification import tuning_mc as mc

DESIGN = load_design()
GRID = crossover_grid(0.003, 0.3, 7, 50.0)


@pytest.fixture(scope="module")
def local_result():
    with mc.LocalExecutor(1) as ex:
        return mc.monte_carlo(DESIGN, ["slow_two_turns", "still"], [0, 1], GRID, ex,
                              casadi_start_hz=0.05, quiet=True)


def test_filter_grid_is_the_float_models_block():
    fr = run_float_model(DESIGN, run_plant(load_scenario("slow_two_turns"), DESIGN))
    gz, mag = fr.signals["gyro_z_dps"], fr.signals["azimuth_mmc_deg"]
    for method in DISCRETISATIONS:
        fcs = (0.01, 0.3)
        coeffs = [cf_coefficients(f, 0.01, method) for f in fcs]
        grid = mc.filter_grid(gz, mag, coeffs)
        for j, f in enumerate(fcs):
            d = dataclasses.replace(DESIGN, filter=dataclasses.replace(
                DESIGN.filter, crossover_hz=f, discretisation=method))
            cf = instance(d, "comp_filter")
            ins = {"gz_dps": gz, "mag_azimuth_deg": mag}
            st = start_state(cf, {cf.inputs[k]: float(v[0]) for k, v in ins.items()})
            ref = evaluate_block(cf.block, ins, {}, st)
            assert np.max(np.abs(angle_error(grid[:, j], ref["azimuth_deg"]))) < 1e-9


@pytest.mark.parametrize("method", DISCRETISATIONS)
def test_unrolled_casadi_objective_equals_the_sweep(method):
    d = dataclasses.replace(DESIGN, filter=dataclasses.replace(DESIGN.filter,
                                                               discretisation=method))
    run = mc.simulate_task(mc.McTask(d, "gyro_1p5_turns", 3, tuple(GRID)))
    mse = mc.unrolled_mse([run], 0.01, method)
    for f, sse in zip(GRID, run.sse, strict=True):
        assert float(mse(math.log10(f))) == pytest.approx(sse / run.n_test, rel=1e-9)


def test_casadi_optimum_agrees_with_the_sweep(local_result):
    res, _ = local_result
    assert res.casadi is not None and res.casadi.status == "Solve_Succeeded"
    assert res.agree
    # a minimum: the pooled error rises on both sides (CasADi's own objective)
    assert res.casadi.rms_deg <= min(res.rms_deg) + 1e-12


def test_dask_cluster_gives_the_same_optimum_as_the_local_pool(local_result):
    distributed = pytest.importorskip("distributed")
    res, _ = local_result
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        with mc.make_executor(cluster.scheduler_address) as ex:
            assert isinstance(ex, mc.DaskExecutor)
            dres, _ = mc.monte_carlo(DESIGN, ["slow_two_turns", "still"], [0, 1], GRID, ex,
                                     casadi_start_hz=0.05, quiet=True)
    assert dres.rms_deg == res.rms_deg  # bit-identical sums in task order
    assert dres.sweep_hz == res.sweep_hz
    assert dres.casadi.crossover_hz == pytest.approx(res.casadi.crossover_hz, rel=1e-9)


def test_local_pool_matches_in_process_run(local_result):
    res, _ = local_result
    with mc.LocalExecutor(2) as ex:
        pres, _ = mc.monte_carlo(DESIGN, ["slow_two_turns", "still"], [0, 1], GRID, ex,
                                 quiet=True)
    assert pres.rms_deg == res.rms_deg


def test_disturbance_turns_the_heading_on_test_segments_only():
    sc = load_scenario("still")
    dist = HeadingDisturbance(2.0, 0.05)
    calm = run_plant(sc, DESIGN, 5)
    noisy = run_plant(sc, DESIGN, 5, disturbance=dist)
    np.testing.assert_array_equal(calm.gyro_raw, noisy.gyro_raw)
    mask = disturbed_mask(calm.trace.phase)
    np.testing.assert_array_equal(calm.mmc_raw[~mask], noisy.mmc_raw[~mask])
    a = run_float_model(DESIGN, calm).signals["azimuth_mmc_deg"]
    b = run_float_model(DESIGN, noisy).signals["azimuth_mmc_deg"]
    diff = angle_error(b[mask], a[mask])
    # the flat compass reads the turned field: |diff| has the process's rms
    assert np.sqrt(np.mean(diff**2)) == pytest.approx(2.0, rel=0.35)
    assert np.std(np.diff(diff)) < 0.2 * np.std(diff)  # slow, not white


def test_disturbed_samples_are_the_float_models_test_samples():
    for name in list_scenarios():
        plant = run_plant(load_scenario(name), DESIGN)
        fr = run_float_model(DESIGN, plant)
        np.testing.assert_array_equal(disturbed_mask(plant.trace.phase), fr.test_mask())


def test_bad_scenarios_are_named(tmp_path):
    with pytest.raises(ScenarioError, match="no scenario"):
        mc.check_scenarios([])
    with pytest.raises(ScenarioError, match="'nowhere'"):
        mc.check_scenarios(["still", "nowhere"])
    cal_only = tmp_path / "cal_only.toml"
    cal_only.write_text('name = "cal_only"\nseed = 1\n[[segment]]\nkind = "still"\n'
                        'duration_s = 2\nlabel = "still"\n', encoding="utf-8")
    with mc.LocalExecutor(1) as ex, pytest.raises(ScenarioError, match="no test samples"):
        mc.monte_carlo(DESIGN, [str(cal_only)], [0], GRID, ex, quiet=True)
