"""The design report: its inputs are checked, its equations are the model's, and the page
renders in headless Chromium with every image loaded and no section empty.

The page is built once (module fixture) with reduced data (``quick``: the device's tests
at L0, no filter study; verification of the ``smoke`` scenario only). The tuning data
is a TEST FIXTURE written here from a small computation of our own (the white-noise
heading error of models/filter_lti.py and a Monte Carlo of the numeric filter on white
noise), standing in for ``inclino tune --json`` output; it is never shipped.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import re
import struct
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from inclino.models.catalog import all_blocks
from inclino.models.complementary import cf_coefficients, run_filter
from inclino.models.design import load_design
from inclino.models.filter_lti import heading_noise, mag_azimuth_noise_deg
from inclino.models.plant.sensors import IIM42652_GYRO_NOISE_DPS_RTHZ, MMC5633_NOISE_G_RMS
from inclino.verification import chromium
from inclino.verification.harness import verify, write_json
from inclino.verification.report import SECTIONS, _tune_note, collect, figures, render, write
from inclino.verification.report_data import (
    ReportError,
    block_docs,
    load_tune_json,
    load_verify_json,
)

import inclino
from inclino.cli import main
from inclino.paths import absolute_paths_in

HAVE_CHROMIUM = chromium.find_chromium() is not None
NEEDS_CHROMIUM = pytest.mark.skipif(
    not HAVE_CHROMIUM, reason=f"headless Chromium not installed ({chromium.INSTALL_HINT})")


# --- the tuning-data fixture ------------------------------------------------------------


def _fixture_tune(path: Path) -> dict[str, object]:
    """TEST FIXTURE: an error-versus-crossover file in the `inclino tune --json` layout."""
    data = dict(_fixture_tune_data())
    path.write_text(json.dumps(data), encoding="utf-8")
    return data


@functools.cache
def _fixture_tune_data() -> dict[str, object]:
    d = load_design()
    dt, method = d.sampling.dt_s, d.filter.discretisation
    mag_deg = mag_azimuth_noise_deg(MMC5633_NOISE_G_RMS, d.earth_field.horizontal_ut / 100.0)
    fcs = np.geomspace(0.005, 2.0, 15)
    analytic = [heading_noise(f, dt, method, IIM42652_GYRO_NOISE_DPS_RTHZ, mag_deg).total_deg
                for f in fcs]
    seeds = [1, 2]
    n = 2000
    simulated = []
    for f in fcs:
        c = cf_coefficients(float(f), dt, method)
        rms = []
        for seed in seeds:
            rng = np.random.default_rng(seed)
            gz = rng.normal(0.0, IIM42652_GYRO_NOISE_DPS_RTHZ / math.sqrt(2 * dt), n)
            mag = np.mod(180.0 + rng.normal(0.0, mag_deg, n), 360.0)
            err = run_filter(gz, mag, c, initial_deg=180.0) - 180.0
            rms.append(float(np.sqrt(np.mean(err[n // 2:] ** 2))))
        simulated.append(float(np.mean(rms)))
    ia, isim = int(np.argmin(analytic)), int(np.argmin(simulated))
    data: dict[str, object] = {
        "fixture": "test fixture (verification/tests/test_report.py), not tuning results",
        "crossovers_hz": fcs.tolist(),
        "analytic_rms_deg": analytic,
        "simulated_rms_deg": simulated,
        "analytic_optimum_hz": float(fcs[ia]),
        "analytic_optimum_rms_deg": analytic[ia],
        "simulated_optimum_hz": float(fcs[isim]),
        "simulated_optimum_rms_deg": simulated[isim],
        "casadi_optimum_hz": float(fcs[isim]),
        "casadi_optimum_rms_deg": simulated[isim],
        "chosen_hz": float(fcs[ia]),
        "scenarios": ["white noise (fixture)"],
        "seeds": seeds,
        "disturbance": {"kind": "none (fixture)"},
    }
    return data


# --- input checks -----------------------------------------------------------------------


def test_tune_json_fixture_is_accepted(tmp_path):
    data = _fixture_tune(tmp_path / "tune.json")
    t = load_tune_json(tmp_path / "tune.json")
    assert t.crossovers_hz.size == len(data["crossovers_hz"])  # type: ignore[arg-type]
    assert t.numbers["chosen_hz"] == data["chosen_hz"]


@pytest.mark.parametrize(
    ("change", "expect"),
    [
        (lambda d: d.pop("chosen_hz"), "lacks key(s) chosen_hz"),
        (lambda d: d.update(simulated_rms_deg=d["simulated_rms_deg"][:-1]),
         "'simulated_rms_deg': 14 values, but crossovers_hz has 15"),
        (lambda d: d.update(analytic_optimum_hz="0.1"), "'analytic_optimum_hz': expected a finite"),
        (lambda d: d.update(crossovers_hz=[-1.0, *d["crossovers_hz"][1:]]),
         "every crossover must be > 0"),
        (lambda d: d.update(disturbance=[]), "'disturbance': expected an object"),
    ],
)
def test_bad_tune_json_names_the_key(tmp_path, change, expect):
    p = tmp_path / "tune.json"
    data = _fixture_tune(p)
    change(data)
    p.write_text(json.dumps(data), encoding="utf-8")
    with pytest.raises(ReportError, match=re.escape(expect)) as exc:
        load_tune_json(p)
    assert str(p) in str(exc.value)


def test_tune_json_that_is_not_json_names_the_line(tmp_path):
    p = tmp_path / "tune.json"
    p.write_text('{\n"crossovers_hz": [0.1,\n}', encoding="utf-8")
    with pytest.raises(ReportError, match=r"line 3: not JSON"):
        load_tune_json(p)


# One passing verify.json row (as verification/harness.py writes it); tests vary copies.
_VERIFY_ROW = {"scenario": "smoke", "instance": "attitude", "block": "attitude", "samples": 3,
               "l1_l2": True, "l2_l3": True, "max_error": 0.5, "worst_output": "tilt_deg",
               "failures": [], "ok": True}


def test_verify_json_row_without_a_key_is_named(tmp_path):
    p = tmp_path / "verify.json"
    row = dict(_VERIFY_ROW, l2_l3=None)
    bad = dict(row)
    del bad["l1_l2"]
    p.write_text(json.dumps([row, bad]), encoding="utf-8")
    with pytest.raises(ReportError, match=r"row 1: lacks key\(s\) l1_l2"):
        load_verify_json(p)


def test_verify_summary_counts_disagreeing_levels(tmp_path):
    p = tmp_path / "verify.json"
    base = dict(_VERIFY_ROW)
    rows = [base, dict(base, scenario="fast_turn", l2_l3=False, ok=False, max_error=0.7,
                       failures=["fast_turn: attitude.tilt_deg: L2 != L3"]),
            dict(base, scenario="still", l2_l3=None)]
    p.write_text(json.dumps(rows), encoding="utf-8")
    v = load_verify_json(p)
    assert (v.rows, v.failing, v.l1_l2_agree, v.l3_rows, v.l2_l3_agree) == (3, 1, 3, 2, 1)
    (inst,) = v.instances
    assert (inst.l1_l2, inst.l2_l3, inst.ok) == ("yes", "NO", False)
    assert (inst.worst_ratio, inst.worst_scenario) == (0.7, "fast_turn")
    assert v.failures == ["fast_turn: attitude.tilt_deg: L2 != L3"]


def test_cli_reports_a_bad_tune_file_without_traceback(tmp_path, capsys):
    p = tmp_path / "tune.json"
    p.write_text("[]", encoding="utf-8")
    rc = main(["docs", "--tune-json", str(p), "--no-pdf", "--out", str(tmp_path / "docs")])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.startswith("inclino: error: ") and str(p) in err and "Traceback" not in err


# --- the equations are the model's ------------------------------------------------------


def _eval_printed(shared: tuple[str, ...], value: str, env: dict[str, float]) -> float:
    """Evaluate the printed expression text (CasADi's syntax) with Python's math."""
    ns: dict[str, object] = {
        "sq": lambda x: x * x, "sqrt": math.sqrt, "atan2": math.atan2, "floor": math.floor,
        "fmin": min, "fmax": max, "fabs": abs, "__builtins__": {},
    }
    ns.update(env)

    def py(text: str) -> str:
        return re.sub(r"@(\d+)", r"_s\1", text)

    for line in shared:
        name, expr = line.split(" = ", 1)
        ns[py(name)] = eval(py(expr), ns)  # the report's own text, from our model
    return float(eval(py(value), ns))  # type: ignore[arg-type]


def test_printed_expressions_evaluate_to_the_casadi_functions():
    design = load_design()
    docs = {b.name: b for b in block_docs(design)}
    rng = np.random.default_rng(3)
    for blk in all_blocks(design):
        doc = docs[blk.name]
        assert doc.equations == blk.equations
        for _ in range(5):
            # positive, well-separated values: no division by zero, no floor edge cases
            env = {n: float(rng.uniform(50.0, 400.0)) for n in blk.inputs}
            want = blk(**env)
            for e in doc.expressions:
                got = _eval_printed(e.shared, e.value, env)
                assert got == pytest.approx(want[e.output], rel=1e-7, abs=1e-6), (
                    f"{blk.name}.{e.output}: printed {e.shared} {e.value}")


# --- the page ---------------------------------------------------------------------------


class _Page(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.images: list[dict[str, str | None]] = []
        self.sections: list[str] = []
        self.external: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if tag == "img":
            self.images.append(a)
        if tag == "section" and "report-section" in (a.get("class") or ""):
            self.sections.append(str(a.get("id")))
        for key in ("src", "href"):
            v = a.get(key) or ""
            if v and not v.startswith(("data:", "#")):
                self.external.append(f"<{tag} {key}={v[:60]}>")


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("report")
    design = load_design()
    tune = _fixture_tune(tmp / "tune.json")
    rows = verify(design, ["smoke"], tmp / "verify", l3=None)
    write_json(rows, tmp / "verify.json")
    data = collect(design, tmp / "tune.json", tmp / "verify.json", quick=True)
    figs = figures(data)
    out = write(data, tmp / "docs", pdf=HAVE_CHROMIUM, figs=figs)
    return {"data": data, "out": out, "tune": tune, "design": design, "figs": figs}


def test_page_is_self_contained_and_holds_every_section(built):
    html = built["out"].html.read_text(encoding="utf-8")
    page = _Page()
    page.feed(html)
    assert page.sections == [sid for sid, _ in SECTIONS]
    assert not page.external, page.external
    assert len(page.images) >= 7
    for img in page.images:
        assert (img.get("src") or "").startswith("data:image/png;base64,"), img.get("alt")
    # tuning figure and numbers from the supplied file
    assert 'alt="tune"' in html
    assert f"{built['tune']['chosen_hz']:.5g}" in html
    assert "not supplied" not in html


def test_page_and_verify_json_name_files_relative_to_the_repository(built):
    # built under a temporary folder from the repository's design: the page names the
    # design and the manifest from the repository root, the fixture files by their names
    html = built["out"].html.read_text(encoding="utf-8")
    assert absolute_paths_in(html) == []
    assert "<code>models/design.toml</code>" in html
    assert "<code>generated/manifest.json</code>" in html
    assert "tune.json (outside the repository)" in html
    verify_json = built["out"].html.parent.parent / "verify.json"
    assert absolute_paths_in(verify_json.read_bytes()) == []


def test_page_shows_every_block_and_every_manifest_signal(built):
    html = built["out"].html.read_text(encoding="utf-8")
    for blk in all_blocks(built["design"]):
        m = re.search(rf'id="block-{blk.name}">\s*<h3><code>{blk.name}</code> '
                      rf'<span class="eq">([^<]*)</span>', html)
        assert m, blk.name
        assert m.group(1) == (" ".join(blk.equations) or "(no device equation)")
    manifest = json.loads((inclino.REPO_ROOT / "generated" / "manifest.json").read_text())
    n_signals = sum(len(b[k]) for b in manifest["blocks"]
                    for k in ("inputs", "params", "states", "outputs"))
    assert len(built["data"].fixed.rows) == n_signals
    for b in manifest["blocks"]:
        for s in b["outputs"]:
            assert f"<code>{s['format']['text']}</code>" in html


def test_without_tuning_data_the_section_says_so(built):
    data = dataclasses.replace(built["data"], tune=None, tune_note=_tune_note(None))
    html = render(data, built["figs"])
    assert "tuning data was not supplied" in html
    assert 'alt="tune"' not in html


@NEEDS_CHROMIUM
def test_page_loads_every_image_in_chromium_and_no_section_is_empty(built):
    html_path = built["out"].html
    page = _Page()
    page.feed(html_path.read_text(encoding="utf-8"))
    chk = chromium.check_page(html_path)
    assert len(chk.images) == len(page.images)
    for img in chk.images:
        assert img["complete"] and img["width"] > 0 and img["height"] > 0, img  # type: ignore[operator]
    assert [s["id"] for s in chk.sections] == page.sections
    assert chk.empty_sections == []
    for s in chk.sections:
        assert s["text"] > 200, s  # type: ignore[operator]


@NEEDS_CHROMIUM
def test_pdf_and_screenshot_are_written(built):
    out = built["out"]
    assert out.pdf is not None and out.screenshot is not None
    pdf = out.pdf.read_bytes()
    assert pdf.startswith(b"%PDF-")
    assert len(re.findall(rb"/Type\s*/Page[^s]", pdf)) >= 5
    png = out.screenshot.read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", png[16:24])
    assert (width, height) == (1280, 2400)
    assert out.screenshot.parent == out.html.parent


def test_without_the_avr_tools_code_cost_says_not_measured_and_why(built, monkeypatch):
    from inclino.codegen.generate import export
    from inclino.verification import code_cost

    monkeypatch.setattr(code_cost, "missing_avr_tools", lambda: ["simavr (Debian: simavr)"])
    cost = code_cost.measure_avr(built["design"], export(built["design"]), Path("unused"))
    assert not cost.measured and cost.instances == []
    assert cost.reason == "not measured: missing simavr (Debian: simavr)"
    html = render(dataclasses.replace(built["data"], cost=cost), built["figs"])
    assert "Code size and cycles: not measured: missing simavr (Debian: simavr)." in html


def test_measured_cycles_cover_every_instance_when_the_tools_are_there(built):
    cost = built["data"].cost
    if not cost.measured:
        pytest.skip(f"AVR cost {cost.reason}")
    names = [i.instance for i in cost.instances]
    assert names == [b["instance"] for b in json.loads(
        (inclino.REPO_ROOT / "generated" / "manifest.json").read_text())["blocks"]]
    for i in cost.instances:
        assert i.calls > 0 and 0 < i.cycles_min <= i.cycles_median <= i.cycles_max
        assert i.sizes.text > 0


def test_the_clock_of_the_cycle_figures_is_the_simulators():
    from inclino.verification.code_cost import AVR_CLOCK_HZ

    src = (inclino.REPO_ROOT / "verification" / "sim" / "avr_host.c").read_text()
    m = re.search(r"#define FREQUENCY (\d+)u", src)
    assert m and int(m.group(1)) == AVR_CLOCK_HZ
