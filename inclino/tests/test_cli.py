from __future__ import annotations

import csv

import pytest
from inclino.models.design import DEFAULT_DESIGN_PATH
from inclino.models.plant.scenario import list_scenarios, scenarios_dir

from inclino.cli import main


def test_help_lists_the_subcommands(capsys):
    with pytest.raises(SystemExit) as ex:
        main(["--help"])
    assert ex.value.code == 0
    out = capsys.readouterr().out
    for cmd in ("simulate", "scenarios", "design", "blocks", "filter"):
        assert cmd in out


@pytest.mark.parametrize("name", list_scenarios())
def test_simulate_runs_every_scenario(name, tmp_path, capsys):
    out = tmp_path / f"{name}.csv"
    assert main(["simulate", name, "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert text.startswith(f"scenario {name}:")
    with out.open() as fh:
        header = next(csv.reader(fh))
    assert "azimuth_filter_deg" in header


def test_simulate_accepts_a_path_and_a_seed(tmp_path, capsys):
    path = scenarios_dir() / "smoke.toml"
    assert main(["simulate", str(path), "--seed", "77", "--quiet"]) == 0
    assert "seed 77" in capsys.readouterr().out


def test_unknown_scenario_is_an_error_naming_it(capsys):
    assert main(["simulate", "no_such_run"]) == 2
    err = capsys.readouterr().err
    assert "no_such_run" in err and "smoke" in err and "Traceback" not in err


def test_unreadable_scenario_file_is_named(tmp_path, capsys):
    assert main(["simulate", str(tmp_path / "missing.toml")]) == 2
    assert "missing.toml" in capsys.readouterr().err


def test_bad_design_file_names_the_key(tmp_path, capsys):
    bad = tmp_path / "design.toml"
    bad.write_text(DEFAULT_DESIGN_PATH.read_text().replace("crossover_hz = 0.05",
                                                           "crossover_hz = -2"))
    assert main(["design", "--design", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "filter.crossover_hz = -2" in err and str(bad) in err


def test_design_blocks_and_filter_commands_print(capsys):
    assert main(["design"]) == 0
    assert "crossover" in capsys.readouterr().out
    assert main(["blocks", "-v"]) == 0
    out = capsys.readouterr().out
    assert "comp_filter" in out and "(2.7)" in out
    assert main(["filter", "--crossover-hz", "0.2"]) == 0
    assert "crossover 0.2 Hz" in capsys.readouterr().out
    assert main(["filter", "--crossover-hz", "80"]) == 2
    assert "Nyquist" in capsys.readouterr().err
