from __future__ import annotations

import re
from pathlib import Path

import pytest
from inclino.models.design import DEFAULT_DESIGN_PATH, DesignError, load_design, parse_design

TEXT = DEFAULT_DESIGN_PATH.read_text()


def test_default_design_loads_with_the_device_defaults():
    d = load_design()
    assert d.sampling.sample_rate_hz == 100.0
    assert d.sampling.dt_s == pytest.approx(0.01)
    assert d.accel.lsb_per_g == 16384.0
    assert d.mmc5633.zero_field_count == 32768 and d.mmc5633.counts_per_gauss == 1024.0
    assert d.bm1422.lsb_per_ut == 24.0
    assert d.output.azimuth_convention == "device"
    assert len(d.sha256) == 64


def _with(old: str, new: str) -> str:
    assert re.search(old, TEXT, flags=re.M), old
    return re.sub(old, new, TEXT, count=1, flags=re.M)


@pytest.mark.parametrize(
    ("old", "new", "needle"),
    [
        (r"^crossover_hz = .*$", "crossover_hz = -0.1", "filter.crossover_hz = -0.1"),
        (r"^crossover_hz = .*$", "crossover_hz = 60.0", "Nyquist"),
        (r"^crossover_hz = .*$", 'crossover_hz = "fast"', "filter.crossover_hz = 'fast'"),
        (r"^full_scale_g = .*$", "full_scale_g = 3", "accel.full_scale_g = 3"),
        (r"^resolution_bits = 16 .*$", "resolution_bits = 17", "mmc5633.resolution_bits = 17"),
        (r'^azimuth_convention = .*$', 'azimuth_convention = "math"', "'device', 'compass'"),
        (r"^sample_rate_hz = .*$", "sample_rate_hz = 100.0\nsample_rate = 5",
         "sampling.sample_rate"),
        (r"^discretisation = .*$", "", "missing key filter.discretisation"),
        (r"^\[earth_field\]$", "[earth]", "unknown section [earth]"),
    ],
)
def test_bad_values_name_the_key_the_value_and_what_was_expected(old, new, needle):
    with pytest.raises(DesignError) as err:
        parse_design(_with(old, new), "my.toml")
    msg = str(err.value)
    assert msg.startswith("my.toml: ")
    assert needle in msg


def test_toml_syntax_error_names_the_line():
    with pytest.raises(DesignError, match=r"not valid TOML.*line 3"):
        parse_design("[sampling]\nsample_rate_hz = 100\n= oops\n", "bad.toml")


def test_unreadable_file_is_named(tmp_path: Path):
    with pytest.raises(DesignError, match=r"nope\.toml"):
        load_design(tmp_path / "nope.toml")
