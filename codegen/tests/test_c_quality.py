"""C quality gates on the generated code (ARCHITECTURE.md, "Fixed-point rules").

On a fresh export of the current generator (written to a temporary folder):

- every .c and .h compiles on its own with gcc and avr-gcc (16-bit int) under
  the project's strict warnings as errors;
- scans of the comment-stripped sources: no floating point, no dynamic memory,
  fixed-width integer types only in block files, no division in per-sample
  code (per-batch code divides only through inc_div_round32, the one helper
  that divides), no recursion and no function pointers (a call graph of every
  function of the export);
- every step function, called 20000 times from a C driver with in-contract
  inputs and the state threaded, under AddressSanitizer and UBSan;
- clang-format with the repository's .clang-format changes nothing.
"""

from __future__ import annotations

import functools
import math
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from inclino.codegen import cbuild
from inclino.codegen.generate import Export, export, write
from inclino.codegen.ir import BlockIR, Signal
from inclino.models.design import load_design

import inclino

REPO = inclino.REPO_ROOT
RUNTIME_FILES = ("inc_fixmath.h", "inc_kernels.c", "inc_kernels.h")
#: the one function allowed to divide: the stated exception of the fixed-point rules
DIVIDING_HELPERS = frozenset({"inc_div_round32"})
#: steps of every instance in the sanitizer run
SANITIZER_STEPS = 20000

#: runtime files (rendered from templates owned by the helper library) that are
#: known not to be clang-format clean; the lead tracks these, the test reports them
KNOWN_FORMAT_ISSUES: dict[str, str] = {}


@functools.cache
def _export() -> Export:
    return export(load_design())


def _c_files() -> list[str]:
    return [n for n in _export().files if n.endswith((".c", ".h"))]


@pytest.fixture(scope="module")
def gen_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("fresh_export")
    write(_export(), out)
    return out


# ---------------------------------------------------------------------------
# (a) strict compiles
# ---------------------------------------------------------------------------


def _compile(cc: list[str], path: Path, out_dir: Path) -> None:
    if path.suffix == ".h":  # a header must compile on its own (self-contained)
        args = ["-x", "c", "-fsyntax-only", str(path)]
    else:
        args = ["-c", str(path), "-o", str(out_dir / f"{path.stem}.o")]
    cmd = [*cc, "-std=c99", *cbuild.WARNING_FLAGS, f"-I{path.parent}", *args]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    assert proc.returncode == 0, f"{' '.join(cmd)}\n{proc.stdout}{proc.stderr}"


@pytest.mark.parametrize("name", _c_files())
def test_compiles_with_strict_warnings_on_the_host(gen_dir: Path, tmp_path: Path, name: str):
    if not cbuild.have_compiler():
        pytest.skip("no host C compiler")
    _compile([cbuild.HOST_CC, "-O2"], gen_dir / name, tmp_path)


@pytest.mark.parametrize("name", _c_files())
def test_compiles_with_strict_warnings_for_16_bit_int(gen_dir: Path, tmp_path: Path, name: str):
    if not cbuild.have_avr_gcc():
        pytest.skip("avr-gcc not installed")
    _compile([cbuild.AVR_CC, f"-mmcu={cbuild.AVR_MCU}", "-Os"], gen_dir / name, tmp_path)


# ---------------------------------------------------------------------------
# (b) scans
# ---------------------------------------------------------------------------


_COMMENT = re.compile(r"/\*.*?\*/|//[^\n]*", re.S)
_STRING = re.compile(r'"(?:[^"\\\n]|\\.)*"|\'(?:[^\'\\\n]|\\.)*\'')
_INCLUDE = re.compile(r"^\s*#\s*include[^\n]*$", re.M)


def code_of(text: str) -> str:
    """The C text without comments, string and character literals, #include lines."""

    def blank(m: re.Match[str]) -> str:  # keep line numbers
        return re.sub(r"[^\n]", " ", m.group(0))

    return _INCLUDE.sub(blank, _STRING.sub(blank, _COMMENT.sub(blank, text)))


_HEX = re.compile(r"\b0[xX][0-9a-fA-F]+[uUlL]*\b")
_FLOAT_LITERAL = re.compile(r"(?<![\w.])(\d+\.\d*|\.\d+|\d+[eE][+-]?\d+)")
_DIVISION = re.compile(r"/|%")
_CALL = re.compile(r"\b([A-Za-z_]\w*)\s*\(")
_FUNC_HEAD = re.compile(r"\b([A-Za-z_]\w*)\s*\(([^;{}()]*)\)\s*$")
_FUNC_POINTER = re.compile(r"\(\s*\*\s*\w*\s*\)\s*\(")


def functions_of(code: str) -> dict[str, str]:
    """name -> body of every function defined at file scope (comment-free ``code``)."""
    funcs: dict[str, str] = {}
    depth = 0
    start = 0  # start of the current file-scope declaration
    body_start = -1
    name = ""
    for i, ch in enumerate(code):
        if ch == "{":
            if depth == 0:
                m = _FUNC_HEAD.search(code[start:i])
                name = m.group(1) if m else ""
                body_start = i + 1
            depth += 1
        elif ch == "}":
            depth -= 1
            assert depth >= 0, "unbalanced braces"
            if depth == 0:
                if name:
                    assert name not in funcs, f"{name} defined twice"
                    funcs[name] = code[body_start:i]
                name = ""
                start = i + 1
        elif ch == ";" and depth == 0:
            start = i + 1
    assert depth == 0, "unbalanced braces"
    return funcs


@functools.cache
def _sources() -> dict[str, str]:
    """File name -> comment-free C of the export."""
    return {n: code_of(t) for n, t in _export().files.items() if n.endswith((".c", ".h"))}


@functools.cache
def _functions() -> dict[str, tuple[str, str]]:
    """Function name -> (file, body), over every file of the export."""
    out: dict[str, tuple[str, str]] = {}
    for fname, code in _sources().items():
        for name, body in functions_of(code).items():
            assert name not in out, f"{name} defined in {out[name][0]} and {fname}"
            out[name] = (fname, body)
    return out


@functools.cache
def _call_graph() -> dict[str, frozenset[str]]:
    funcs = _functions()
    return {
        name: frozenset(c for c in _CALL.findall(body) if c in funcs)
        for name, (_, body) in funcs.items()
    }


def _reachable(start: str) -> set[str]:
    """Every function ``start`` calls, directly or not (``start`` itself only if recursive)."""
    graph = _call_graph()
    seen: set[str] = set()
    todo = list(graph[start])
    while todo:
        f = todo.pop()
        if f not in seen:
            seen.add(f)
            todo.extend(graph[f])
    return seen


def _dividing_functions() -> set[str]:
    return {n for n, (_, body) in _functions().items() if _DIVISION.search(body)}


def test_the_scanner_finds_every_function():
    """Guards the scans below against a parser that silently finds nothing."""
    funcs = _functions()
    for ir in _export().irs:
        assert f"inc_{ir.instance}_step" in funcs
        assert (f"inc_{ir.instance}_init" in funcs) == bool(ir.state_pairs)
    for helper in ("inc_div_round32", "inc_mul32x16_rshift_round", "inc_atan2_bam32"):
        assert helper in funcs
    assert "inc_lsl32" in _call_graph()["inc_shift_round32"]


@pytest.mark.parametrize("name", _c_files())
def test_no_floating_point(name: str):
    code = _sources()[name]
    words = re.findall(r"\b(float|double|long\s+double)\b", code)
    assert not words, f"{name}: floating-point types {sorted(set(words))}"
    literals = _FLOAT_LITERAL.findall(_HEX.sub(" ", code))
    assert not literals, f"{name}: floating-point literals {literals[:5]}"
    assert "math.h" not in _export().files[name].replace("inc_fixmath.h", "")


@pytest.mark.parametrize("name", _c_files())
def test_no_dynamic_memory(name: str):
    code = _sources()[name]
    calls = re.findall(r"\b(malloc|calloc|realloc|free|alloca)\b", code)
    assert not calls, f"{name}: dynamic memory {sorted(set(calls))}"
    assert "stdlib.h" not in _export().files[name], f"{name} includes <stdlib.h>"


def _block_files() -> list[str]:
    return [n for n in _c_files() if n not in RUNTIME_FILES]


@pytest.mark.parametrize("name", _block_files())
def test_block_code_uses_fixed_width_integer_types_only(name: str):
    """int may be 16 bits on the targets: a plain int, short or long has no fixed width.
    Text (the names in the chain descriptors) is `const char *`, not an integer."""
    code = re.sub(r"\bconst char \*(const )?", "", _sources()[name])
    found = re.findall(r"\b(int|short|long|unsigned|signed|char)\b", code)
    assert not found, f"{name}: {sorted(set(found))}"


def test_only_the_stated_helper_divides():
    """In the runtime (inc_fixmath.h, inc_kernels.c) and the blocks, `/` and `%` appear
    only in inc_div_round32, the stated exception; constants are divided at generation
    time, not in C."""
    dividing = _dividing_functions()
    assert dividing <= DIVIDING_HELPERS, (
        f"functions dividing (`/` or `%`): {sorted(dividing - DIVIDING_HELPERS)}"
    )
    # nothing outside function bodies divides either (macros, initialisers)
    for fname, code in _sources().items():
        outside = code
        for _, (f, body) in _functions().items():
            if f == fname:
                outside = outside.replace(body, "")
        assert not _DIVISION.search(outside), f"{fname}: `/` or `%` outside a function"


@pytest.mark.parametrize("ir", _export().irs, ids=lambda ir: ir.instance)
def test_division_only_where_the_rules_allow_it(ir: BlockIR):
    step = f"inc_{ir.instance}_step"
    reach = _reachable(step) | {step}
    if ir.runs == "per_sample":
        divides = reach & _dividing_functions()
        assert not divides, (
            f"per-sample block {ir.instance}: {step} divides through {sorted(divides)}"
        )
    else:
        assert ir.runs == "per_batch", ir.runs
        assert not _DIVISION.search(_functions()[step][1]), f"{step} divides directly"
        assert reach & _dividing_functions() <= DIVIDING_HELPERS


def test_no_recursion():
    graph = _call_graph()
    recursive = sorted(f for f in graph if f in _reachable(f))
    assert not recursive, f"functions that reach themselves: {recursive}"


@pytest.mark.parametrize("name", _c_files())
def test_no_function_pointers(name: str):
    """The call graph above sees direct calls only; there must be no other kind."""
    assert not _FUNC_POINTER.search(_sources()[name]), f"{name}: a function pointer"


# ---------------------------------------------------------------------------
# (c) sanitizers
# ---------------------------------------------------------------------------

ANGLE_EXTREMES = {
    16: (0, 1, 32767, 32768, 65535),
    32: (0, 1, (1 << 31) - 1, 1 << 31, (1 << 32) - 1),
}


def raw_range(s: Signal) -> tuple[int, int]:
    """The raw values a signal may take: its declared range, within its container."""
    if s.modular:
        return s.fmt.raw_min, s.fmt.raw_max
    lo = max(s.fmt.raw_min, math.ceil(s.lo / s.fmt.scale))
    hi = min(s.fmt.raw_max, math.floor(s.hi / s.fmt.scale))
    return lo, hi


def extremes(s: Signal) -> tuple[int, ...]:
    if s.modular:
        return ANGLE_EXTREMES[s.fmt.bits]
    lo, hi = raw_range(s)
    return tuple(sorted({lo, hi} | ({0} if lo < 0 < hi else set())))


def _i64(v: int) -> str:
    return f"INT64_C({v})" if v >= 0 else f"(INT64_C({v + 1}) - 1)"


DRIVER_HEAD = """\
/* Sanitizer driver (codegen/tests/test_c_quality.py): every step function
 * with in-contract inputs drawn by a xorshift32 PRNG, the state threaded. */
#include <stdint.h>
#include <stdio.h>

#include "inc_blocks.h"

static uint32_t rng = UINT32_C(0x2545F491);

static uint32_t next_u32(void)
{
    uint32_t x = rng;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    rng = x;
    return x;
}

/* a value in [lo, hi]; one of the extremes in a quarter of the draws */
static int64_t draw(int64_t lo, int64_t hi, const int64_t *ext, uint32_t n_ext)
{
    const uint32_t r = next_u32();
    uint64_t u;
    if ((r & 3u) == 0u) {
        return ext[(r >> 2) % n_ext];
    }
    u = ((uint64_t)next_u32() << 32) | (uint64_t)next_u32();
    return lo + (int64_t)(u % ((uint64_t)(hi - lo) + 1u));
}

/* a checksum of the outputs (so that every output is read) */
static uint32_t mix(uint32_t h, int64_t v)
{
    const uint32_t u = (uint32_t)v; /* modulo 2^32: defined */
    return ((h << 1) | (h >> 31)) ^ u;
}
"""


def _driver_block(ir: BlockIR, steps: int) -> str:
    inst = ir.instance
    lines: list[str] = []
    state_sigs = {o: ir.signal(p) for o, p in ir.state_pairs.items()}

    def draws(var: str, sigs: list[tuple[str, Signal]]) -> None:
        for field, s in sigs:
            lo, hi = raw_range(s)
            ext = extremes(s)
            arr = f"ext_{var}_{field}"
            lines.insert(
                0,
                f"    static const int64_t {arr}[{len(ext)}] = "
                f"{{{', '.join(_i64(v) for v in ext)}}};",
            )
            lines.append(
                f"        {var}.{field} = ({s.ctype})draw({_i64(lo)}, {_i64(hi)}, "
                f"{arr}, {len(ext)}u);"
            )

    lines.append(f"    inc_{inst}_in_t in;")
    lines.append(f"    inc_{inst}_out_t out;")
    if ir.params:
        lines.append(f"    inc_{inst}_params_t params;")
    if state_sigs:
        lines.append(f"    inc_{inst}_state_t state;")
    lines.append("    uint32_t k;")
    lines.append("    uint32_t check = 0u;")
    lines.append("    uint32_t resets = 0u;")
    if state_sigs:
        lines.append(f"    inc_{inst}_init(&state);")
    lines.append(f"    for (k = 0u; k < {steps}u; k++) {{")
    draws("in", [(s.name, s) for s in ir.inputs])
    draws("params", [(s.name, s) for s in ir.params])
    args = (["&state"] if state_sigs else []) + (["&params"] if ir.params else []) + ["&in", "&out"]
    lines.append(f"        inc_{inst}_step({', '.join(args)});")
    for s in ir.outputs:
        lines.append(f"        check = mix(check, out.{s.name});")
    # keep the state in contract: leaving its range (an accumulator past its
    # batch length) starts a new run from the initial state
    leave = []
    for field, s in state_sigs.items():
        lo, hi = raw_range(s)
        if lo > s.fmt.raw_min:
            leave.append(f"(int64_t)state.{field} < {_i64(lo)}")
        if hi < s.fmt.raw_max:
            leave.append(f"(int64_t)state.{field} > {_i64(hi)}")
    if leave:
        lines.append(f"        if ({' || '.join(leave)}) {{")
        lines.append(f"            inc_{inst}_init(&state);")
        lines.append("            resets++;")
        lines.append("        }")
    lines.append("    }")
    lines.append(
        f'    printf("{inst}: %lu steps, %lu state resets, checksum %08lx\\n", '
        f"(unsigned long){steps}u, (unsigned long)resets, (unsigned long)check);"
    )
    body = "\n".join(lines)
    return f"static void run_{inst}(void)\n{{\n{body}\n}}\n"


def sanitizer_driver(irs: list[BlockIR], steps: int) -> str:
    blocks = "\n".join(_driver_block(ir, steps) for ir in irs)
    calls = "\n".join(f"    run_{ir.instance}();" for ir in irs)
    return f"{DRIVER_HEAD}\n{blocks}\nint main(void)\n{{\n{calls}\n    return 0;\n}}\n"


def test_every_step_is_clean_under_asan_and_ubsan(gen_dir: Path, tmp_path: Path):
    if not cbuild.have_compiler():
        pytest.skip("no host C compiler")
    irs = _export().irs
    driver = tmp_path / "sanitizer_driver.c"
    driver.write_text(sanitizer_driver(irs, SANITIZER_STEPS), encoding="utf-8")
    exe = cbuild.build_executable(
        [driver, *sorted(gen_dir.glob("*.c"))],
        [gen_dir],
        tmp_path,
        "sanitizer_driver",
        ("-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer"),
    )
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=0", UBSAN_OPTIONS="print_stacktrace=1")
    proc = subprocess.run([str(exe)], capture_output=True, text=True, env=env, check=False)
    assert proc.returncode == 0, f"sanitizer run failed (exit {proc.returncode}):\n" + (
        proc.stdout[-3000:] + proc.stderr[-6000:]
    )
    ran = [ln for ln in proc.stdout.splitlines() if f"{SANITIZER_STEPS} steps" in ln]
    assert len(ran) == len(irs), proc.stdout
    assert "runtime error" not in proc.stderr, proc.stderr[-6000:]


# ---------------------------------------------------------------------------
# (d) clang-format
# ---------------------------------------------------------------------------


def _format_params() -> list[object]:
    return [
        pytest.param(
            n,
            marks=pytest.mark.xfail(reason=f"known, runtime file: {KNOWN_FORMAT_ISSUES[n]}"),
        )
        if n in KNOWN_FORMAT_ISSUES
        else n
        for n in _c_files()
    ]


@pytest.mark.parametrize("name", _format_params())
def test_clang_format_clean(gen_dir: Path, name: str):
    exe = shutil.which("clang-format")
    if exe is None:
        pytest.skip("clang-format not installed")
    style = REPO / ".clang-format"
    assert style.is_file(), "the repository's .clang-format is missing"
    shutil.copyfile(style, gen_dir / ".clang-format")  # style=file finds it beside the file
    path = gen_dir / name
    proc = subprocess.run(
        [exe, "--dry-run", "--Werror", "--style=file", str(path)],
        capture_output=True,
        text=True,
        check=False,
    )
    if proc.returncode != 0:
        fixed = subprocess.run(
            [exe, "--style=file", str(path)], capture_output=True, text=True, check=False
        ).stdout
        diff = subprocess.run(
            ["diff", "-u", str(path), "-"], input=fixed, capture_output=True, text=True
        ).stdout
        pytest.fail(f"{name} is not clang-format clean (fix the template):\n{diff[:4000]}")
