"""``inclino docs``: the design report, build/docs/index.html and index.pdf.

:func:`collect` gathers every number from live sources (verification/report_data.py),
:func:`render` turns it and the figures (verification/report_figures.py) into one
self-contained HTML page through templates/docs/*.j2 (images embedded as data URIs),
:func:`build` writes the page, prints it to PDF with headless Chromium, checks the
page in Chromium (every image loads, no section is empty) and takes a screenshot.

``quick`` (for the tests) runs the device's tests at L0 only and skips the filter
study; the full report (``make docs``) runs L0 and L1 and the study.
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jinja2
from inclino.codegen.generate import export
from inclino.models.design import Design

import inclino
from inclino.paths import repo_relative

from . import report_figures as figs
from .report_data import (
    ReportData,
    ReportError,
    block_docs,
    calibration_doc,
    device_facts,
    filter_doc,
    git_revision,
    load_manifest,
    load_tune_json,
    load_verify_json,
    raw_channel_summary,
    system_graph,
)

TEMPLATE = "docs/index.html.j2"
#: the turn tests shown as time series (slow and fast: rectangle vs trapezoid)
TURN_TESTS = ("slow_two_turns", "fast_turn")
SET_AZIMUTH_TEST = "set_angles"
SET_TILT_TEST = "set_tilts"
SECTIONS = (
    ("device", "The device and its data flow"),
    ("blocks", "Blocks and equations"),
    ("filter", "The complementary filter"),
    ("calibration", "Calibration"),
    ("tests", "The device's tests"),
    ("fixed-point", "Fixed point and generated code"),
    ("verification", "Verification"),
)

Progress = Callable[[str], None]


def tune_command_available() -> bool:
    """Whether this build of the CLI has an ``inclino tune`` subcommand."""
    import argparse

    from inclino.cli import build_parser

    for act in build_parser()._actions:
        if isinstance(act, argparse._SubParsersAction):
            return "tune" in act.choices
    return False


def _tune_note(tune_json: Path | None) -> str:
    if tune_json is not None:
        return ""
    if tune_command_available():
        return ("The tuning data was not supplied: run `inclino tune --quick --json "
                "build/tune.json` and pass `--tune-json build/tune.json` to `inclino docs` "
                "(`make docs` does both).")
    return ("The tuning data was not supplied: no --tune-json file was given, and this build "
            "has no `inclino tune` command to produce one.")


#: written by `make coverage` and `make prove`; the report shows them when present
COVERAGE_JSON = inclino.REPO_ROOT / "build" / "coverage" / "coverage.json"
PROVE_JSON = inclino.REPO_ROOT / "build" / "prove" / "prove.json"


def _optional_json(path: Path) -> Any:
    import json

    try:
        return json.loads(path.read_text()) if path.exists() else None
    except (OSError, ValueError):
        return None


def collect(
    design: Design,
    tune_json: Path | None = None,
    verify_json: Path | None = None,
    quick: bool = False,
    work_dir: Path | None = None,
    progress: Progress | None = None,
) -> ReportData:
    """Every number of the report, from the models, the manifest and the results."""
    from .accuracy import ALL_TESTS, accuracy_report, run_tests
    from .code_cost import AvrCost, CostError, measure_avr
    from .l3 import L3Error
    from .peers import peer_report

    say = progress or (lambda _m: None)
    tune = load_tune_json(tune_json) if tune_json is not None else None
    fixed = load_manifest(inclino.REPO_ROOT / "generated" / "manifest.json", design)
    with tempfile.TemporaryDirectory(prefix="inclino-docs-") as tmp_s:
        tmp = Path(work_dir or tmp_s)
        ran_verify = verify_json is None
        if verify_json is None:
            from .harness import short_scenarios, verify, write_json

            names = short_scenarios(design)
            say(f"no --verify-json: running verify on the short scenarios ({', '.join(names)})")
            rows = verify(design, names, tmp / "verify", progress=say)
            verify_json = tmp / "verify-short.json"
            write_json(rows, verify_json)
        ver = load_verify_json(verify_json, fixed)
        if ran_verify:
            ver.source = "inclino verify --short, run by inclino docs for this report"
        say("model blocks, data flow and the filter design")
        graph = system_graph(design)
        blocks = block_docs(design)
        flt = filter_doc(design)
        say("calibration on the plant (calibration_turn, set_tilts)")
        cal = calibration_doc(design)
        level = "L0" if quick else "L0 and L1"
        say(f"the device's tests at {level}" + ("" if quick else ", the filter study"))
        runs = run_tests(design, ALL_TESTS, fixed_point=not quick)
        acc = accuracy_report(design, runs, study=not quick)
        say("the peer filters (imufusion, ahrs)")
        peers = peer_report(design, runs, acc)
        say("generated code on the AVR: sizes, cycles in simavr")
        try:
            cost = measure_avr(design, export(design), tmp / "cost")
        except (CostError, L3Error) as exc:
            cost = AvrCost(False, f"not measured: the measurement failed: {exc}")
    notes = []
    if not fixed.design_matches:
        notes.append("generated/manifest.json was generated from another design file than "
                     f"{repo_relative(design.source)}: run `inclino generate`")
    return ReportData(design, git_revision(), quick, device_facts(design), graph,
                      raw_channel_summary(design), blocks, flt, tune, _tune_note(tune_json),
                      cal, acc, peers, dict(runs), fixed, cost, ver, notes,
                      coverage=_optional_json(COVERAGE_JSON), prove=_optional_json(PROVE_JSON))


def _num(x: Any, digits: int = 4) -> str:
    if x is None:
        return "-"
    v = float(x)
    if math.isnan(v):
        return "-"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:.{digits}g}"


def _fixed(x: Any, digits: int = 2) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{float(x):.{digits}f}"


def _environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(inclino.REPO_ROOT / "templates"),
        autoescape=jinja2.select_autoescape(["html", "j2"]),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["num"] = _num
    env.filters["repo_path"] = repo_relative
    env.filters["fixed"] = _fixed
    return env


def figures(data: ReportData) -> dict[str, str]:
    """Every figure of the report as a PNG data URI (absent when its data is)."""
    conv = data.design.output.azimuth_convention
    out = {
        "system": figs.fig_system(data.graph),
        "bode": figs.fig_bode(data.filter),
        "step": figs.fig_step(data.filter),
        "magnetometers": figs.fig_magnetometers(data.calibration),
        "set_angles": figs.fig_set_angles(data.runs, conv, SET_AZIMUTH_TEST, SET_TILT_TEST),
        "turns": figs.fig_turns(data.runs, TURN_TESTS),
    }
    if data.tune is not None:
        out["tune"] = figs.fig_tune(data.tune, data.design.filter.crossover_hz)
    if data.accuracy.filter_study:
        out["filter_study"] = figs.fig_filter_study(data.accuracy)
    return out


def render(data: ReportData, figs: dict[str, str] | None = None) -> str:
    """The report page (HTML, self-contained); ``figs`` reuses :func:`figures` of ``data``."""
    from .peers import PEER_LABELS

    return _environment().get_template(TEMPLATE).render(
        d=data,
        design=data.design,
        figures=figures(data) if figs is None else figs,
        sections=SECTIONS,
        outputs=data.accuracy.outputs,
        test_outputs=data.accuracy.test_outputs,
        targets=data.accuracy.target_defs,
        peer_labels=PEER_LABELS,
        turn_tests=TURN_TESTS,
    )


@dataclass(frozen=True)
class Built:
    html: Path
    pdf: Path | None
    screenshot: Path | None
    pdf_note: str  # why there is no PDF / screenshot, when there is none


def write(data: ReportData, out_dir: Path, pdf: bool = True,
          progress: Progress | None = None, figs: dict[str, str] | None = None) -> Built:
    """Write index.html; with ``pdf`` also index.pdf and screenshot.png (Chromium), after
    checking in Chromium that every image loads and no section is empty."""
    from . import chromium

    say = progress or (lambda _m: None)
    say("rendering templates/docs/index.html.j2")
    out_dir.mkdir(parents=True, exist_ok=True)
    html = out_dir / "index.html"
    html.write_text(render(data, figs), encoding="utf-8")
    if not pdf:
        return Built(html, None, None, "PDF not requested (--no-pdf)")
    if chromium.find_chromium() is None:
        raise ReportError(f"wrote {html}, but no PDF: headless Chromium not found "
                          f"({chromium.INSTALL_HINT}); --no-pdf writes the HTML alone")
    say("checking the page in headless Chromium")
    chk = chromium.check_page(html)
    if chk.broken_images or chk.empty_sections:
        raise ReportError(f"{html}: images that do not load: {chk.broken_images or 'none'}; "
                          f"empty sections: {chk.empty_sections or 'none'}")
    say("printing the PDF and a screenshot")
    pdf_path = chromium.print_pdf(html, out_dir / "index.pdf")
    shot = chromium.screenshot(html, out_dir / "screenshot.png")
    return Built(html, pdf_path, shot, "")


def build(
    design: Design,
    out_dir: Path,
    tune_json: Path | None = None,
    verify_json: Path | None = None,
    quick: bool = False,
    pdf: bool = True,
    progress: Progress | None = None,
) -> Built:
    """:func:`collect`, then :func:`write`."""
    data = collect(design, tune_json, verify_json, quick, progress=progress)
    return write(data, out_dir, pdf, progress)
