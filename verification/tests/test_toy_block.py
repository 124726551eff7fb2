"""A toy block added to a copy of the system reaches every stage with no other edit.

The copy is the device's system plus one instance of a block written here (the
mean of the tilt and the previous tilt), with its display metadata
(``Instance.float_names``, ``Instance.reported``). Every module that took
``models.system.system`` sees the copy; nothing else changes. Then:

* generate: the export has the block's C module and manifest entry;
* verify: L1 (twin) = L2 (C) bit for bit and L0 within the manifest's bound;
* accuracy: the table has the block's output, at L0 and L1, with its label;
* the design report's accuracy table (the page template) lists it.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from inclino.codegen.generate import export
from inclino.models import system as system_mod
from inclino.models.blocks import Block, scalar_function
from inclino.models.design import Design, load_design
from inclino.models.system import Instance, Reported
from inclino.verification import accuracy, harness

TOY = "toy_tilt_mean"
LABEL = "tilt, toy two-sample mean"


def toy_block() -> Block:
    tilt, prev = ca.SX.sym("tilt_deg"), ca.SX.sym("tilt_hold_deg_prev")
    fn = scalar_function("toy_tilt_mean", {"tilt_deg": tilt, "tilt_hold_deg_prev": prev},
                         {"tilt_mean_deg": 0.5 * (tilt + prev), "tilt_hold_deg": tilt})
    return Block(
        name="toy_tilt_mean", function=fn, equations=("(2.7)",),
        summary="toy: the mean of the tilt and the previous tilt",
        units={"tilt_deg": "deg", "tilt_hold_deg_prev": "deg", "tilt_mean_deg": "deg",
               "tilt_hold_deg": "deg"},
        states={"tilt_hold_deg": "tilt_hold_deg_prev"},
        source="verification/tests/test_toy_block.py",
    )


def toy_instance() -> Instance:
    return Instance(
        TOY, toy_block(), {"tilt_deg": "attitude.tilt_deg"},
        initial_from={"tilt_hold_deg": "attitude.tilt_deg"},
        float_names={"tilt_mean_deg": "toy_tilt_mean_deg"},
        reported=(Reported("tilt_mean_deg", "toy", LABEL, "tilt", rank=7),),
    )


@pytest.fixture()
def design(monkeypatch: pytest.MonkeyPatch) -> Design:
    """The default design, with the toy instance appended to every copy of the system."""
    original = system_mod.system

    def with_toy(d: Design) -> list[Instance]:
        insts = [*original(d), toy_instance()]
        system_mod._check(insts, d)
        return insts

    for mod in list(sys.modules.values()):
        if getattr(mod, "system", None) is original:
            monkeypatch.setattr(mod, "system", with_toy)
    return load_design()


def test_generate_verify_accuracy_and_report_take_the_toy_block(design: Design,
                                                                tmp_path: Path) -> None:
    exp = export(design)
    assert f"inc_{TOY}.c" in exp.files and f"inc_{TOY}.h" in exp.files
    assert f"void inc_{TOY}_step(" in exp.files[f"inc_{TOY}.c"]
    blocks = json.loads(exp.files["manifest.json"])["blocks"]
    entry = next(b for b in blocks if b["instance"] == TOY)
    assert entry["inputs"][0]["source"] == "attitude.tilt_deg"

    rows = harness.verify(design, ["smoke"], tmp_path / "verify", exp, l3=False, l5=False)
    toy_rows = [r for r in rows if r.instance == TOY]
    assert toy_rows and all(r.ok and r.l1_l2 for r in toy_rows), toy_rows
    assert toy_rows[0].samples > 0

    runs = accuracy.run_tests(design, ("tilt_edge_turn",))
    rep = accuracy.accuracy_report(design, runs, study=False)
    assert "toy" in rep.test_outputs["tilt_edge_turn"]
    for level in ("L0", "L1"):
        row = rep.row("tilt_edge_turn", "toy", level)
        assert row.stats.samples > 0 and np.isfinite(row.stats.max_deg)
    # the two-sample mean lags the tilt by half a sample: close to the tilt's own error
    tilt = rep.row("tilt_edge_turn", "tilt", "L0").stats.max_deg
    assert rep.row("tilt_edge_turn", "toy", "L0").stats.max_deg <= tilt + 0.5
    assert LABEL in accuracy.format_table(rep)

    html = _accuracy_table(rep)
    assert f"<tr><td>tilt_edge_turn</td><td>{LABEL}</td>" in html


def _accuracy_table(rep: accuracy.Report) -> str:
    """The design report template's accuracy table rendered for ``rep``: its own lines
    (the stats macro and the table loop), with what verification/report.py passes."""
    from inclino.verification.report import TEMPLATE, _environment

    env = _environment()
    src = env.loader.get_source(env, TEMPLATE)[0]  # type: ignore[union-attr]
    macro = next(ln for ln in src.splitlines() if ln.startswith("{% macro stats(s) %}"))
    start = src.index("{% for test in acc.tests %}{% for o in test_outputs[test] %}")
    end = src.index("{% endfor %}{% endfor %}", start) + len("{% endfor %}{% endfor %}")
    return env.from_string(macro + "\n" + src[start:end]).render(
        acc=rep, test_outputs=rep.test_outputs, outputs=rep.outputs)
