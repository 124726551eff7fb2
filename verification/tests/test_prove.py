"""inclino prove: drivers from the manifest, Eva's report read back, and a proof that fails.

The Eva runs need frama-c (Debian frama-c-base, installed by `make`); they use small
blocks written here, in the generated code's shape, so that a seeded overflow and an
output outside its declared range must be found.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from inclino.verification import prove

MANIFEST = prove.GENERATED / "manifest.json"


def _sig(name: str, ctype: str, lo: float, hi: float, scale: float = 1.0) -> dict:
    return {"name": name, "unit": "count", "range": [lo, hi], "binary_angle": False,
            "format": {"ctype": ctype, "scale": scale, "base": 1.0, "exp": 0, "text": ctype}}


def test_raw_range_rounds_inward_and_keeps_exact_bounds() -> None:
    assert prove.raw_range(_sig("a", "int16_t", -4096.0, 4096.0, 0.25)) == (-16384, 16384)
    assert prove.raw_range(_sig("s", "uint16_t", 0.9, 1.1, 2.0**-15)) == (29492, 36044)
    assert prove.raw_range(_sig("w", "int16_t", -1e9, 1e9)) == (-32768, 32767)
    angle = _sig("az", "uint16_t", 0.0, 360.0, 360.0 / 65536) | {"binary_angle": True}
    assert prove.raw_range(angle) == (0, 65535)
    with pytest.raises(prove.ProveError, match="holds no"):
        prove.raw_range(_sig("e", "int16_t", 0.1, 0.2))


def test_parse_value_forms() -> None:
    assert prove.parse_value("{5}") == prove.Interval(5, 5)
    assert prove.parse_value("{-3; 0; 7}") == prove.Interval(-3, 7)
    assert prove.parse_value("[-16384..16384]") == prove.Interval(-16384, 16384)
    assert prove.parse_value("[0..4294967292],0%4") == prove.Interval(0, 4294967292)
    assert prove.parse_value("[--..--]") == prove.Interval(None, None)
    shown = prove.parse_shown("[eva] d.c:3: Frama_C_show_each_out_x: {1}\n"
                              "[eva] d.c:3: Frama_C_show_each_out_x: [-2..0]\n")
    assert shown == {"out_x": prove.Interval(-2, 1)}
    wrapped = "[eva] d.c:9: \n  Frama_C_show_each_out_a_long_name:\n  [-5..7]\n"
    assert prove.parse_shown(wrapped) == {"out_a_long_name": prove.Interval(-5, 7)}


def test_every_manifest_entry_with_a_step_renders_a_driver() -> None:
    manifest = json.loads(MANIFEST.read_text())
    env = prove.environment()
    for entry in manifest["blocks"]:
        d = prove.block_driver(entry)
        text = env.get_template("block_driver.c.j2").render(d=d)
        for o in entry["outputs"]:
            assert f"assert range_out_{o['name']}:" in text
        for s in entry["states"]:
            assert f"state.{prove.state_field(s)}" in text
        if entry.get("max_steps"):
            assert f"loop unroll {entry['max_steps']}" in text


def test_classify_reads_alarms_and_named_assertions() -> None:
    rows = [
        {"directory": ".", "file": "d.c", "line": "9", "function": "main",
         "property kind": "user assertion", "status": "Unknown", "property": "x <= 3"},
        {"directory": ".", "file": "b.c", "line": "4", "function": "f",
         "property kind": "signed_overflow", "status": "Unknown", "property": "a + b <= 32767"},
        {"directory": ".", "file": "d.c", "line": "2", "function": "Frama_C_show_each_out_x",
         "property kind": "assigns clause", "status": "Unknown", "property": "assigns \\nothing;"},
    ]
    alarms, unproved, ranges = prove.classify(rows, {("d.c", 9): "range_out_x"})
    assert [a["kind"] for a in alarms] == ["signed_overflow"]
    assert unproved == []
    assert ranges == {"range_out_x": "Unknown"}


needs_frama_c = pytest.mark.skipif(shutil.which("frama-c") is None,
                                   reason="frama-c not installed (make installs frama-c-base)")

BLOCK_H = """#include <stdint.h>
typedef struct { int16_t a; int16_t b; } inc_t1_in_t;
typedef struct { int16_t y; } inc_t1_out_t;
void inc_t1_step(const inc_t1_in_t *in, inc_t1_out_t *out);
"""


def _block(tmp: Path, body: str, out_range: tuple[float, float]) -> dict:
    (tmp / "inc_t1.h").write_text(BLOCK_H)
    (tmp / "inc_t1.c").write_text('#include "inc_t1.h"\n'
                                  "void inc_t1_step(const inc_t1_in_t *in, inc_t1_out_t *out)\n"
                                  "{\n" + body + "}\n")
    (tmp / "inc_kernels.c").write_text("typedef int inc_kernels_empty;\n")
    entry = {"instance": "t1", "block": "t1", "files": ["inc_t1.h", "inc_t1.c"],
             "functions": {"init": None, "step": "inc_t1_step"},
             "inputs": [_sig("a", "int16_t", -100, 100), _sig("b", "int16_t", -100, 100)],
             "params": [], "states": [], "outputs": [_sig("y", "int16_t", *out_range)]}
    (tmp / "manifest.json").write_text(json.dumps({"blocks": [entry]}))
    return entry


@needs_frama_c
def test_a_safe_block_is_proved_with_its_interval(tmp_path: Path) -> None:
    _block(tmp_path, "    out->y = (int16_t)((int32_t)in->a + (int32_t)in->b);\n", (-200, 200))
    [r] = prove.prove_all(tmp_path / "w", manifest_path=tmp_path / "manifest.json",
                          firmware=False, only=["t1"])
    assert r.ok, prove.table([r])
    assert r.outputs[0].computed == prove.Interval(-200, 200)


@needs_frama_c
def test_an_overflow_is_an_alarm(tmp_path: Path) -> None:
    # a * b * 4 reaches 40000 > 32767 in 16-bit int (x86_16): signed overflow
    _block(tmp_path, "    out->y = (int16_t)(in->a * in->b * 4);\n", (-32768, 32767))
    [r] = prove.prove_all(tmp_path / "w", manifest_path=tmp_path / "manifest.json",
                          firmware=False, only=["t1"])
    assert not r.ok
    assert any(a["kind"] == "signed_overflow" for a in r.alarms), prove.table([r])


@needs_frama_c
def test_an_output_outside_its_declared_range_fails(tmp_path: Path) -> None:
    _block(tmp_path, "    out->y = (int16_t)((int32_t)in->a + (int32_t)in->b);\n", (-150, 150))
    [r] = prove.prove_all(tmp_path / "w", manifest_path=tmp_path / "manifest.json",
                          firmware=False, only=["t1"])
    assert not r.alarms
    assert not r.ok and not r.outputs[0].ok
    assert r.outputs[0].status != "Valid"
