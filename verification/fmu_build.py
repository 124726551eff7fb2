"""Render, compile and pack an FMU (the part both of inclino's FMUs share).

An FMU is written unpacked first: ``modelDescription.xml`` and the C sources
rendered from ``templates/fmu/`` (plus any copied sources and resources), then
fmpy's own build (:func:`fmpy.build.build_platform_binary`, which drives cmake
with the FMI headers shipped inside the fmpy package, ``fmpy/c-code/``)
compiles the sources listed in the model description into
``binaries/<platform>/``, and the folder is zipped into ``<name>.fmu``. The
result is a *source* FMU that also carries a binary for this platform.

The build runs in a child process so cmake's chatter is captured: a failure
raises :class:`FmuError` with the command's output, silence otherwise.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import zipfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import jinja2
from inclino.codegen.errors import CodegenError

import inclino

#: the project's warning set, errors included (mk/c-tests.mk C_WARN), for the FMU sources;
#: hidden visibility: the binaries export the FMI functions only (FMI2_Export and
#: FMI3_Export mark those "default")
C_FLAGS = ("-std=c99 -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Werror "
           "-fvisibility=hidden")

#: the most samples one doStep runs (a step of n sample periods runs n samples); it
#: bounds the time one call takes: 2**20 samples, 10485.76 s at 100 Hz
MAX_SAMPLES_PER_STEP = 1 << 20

#: a file-scope definition with external linkage in generated/*.c: a line that starts
#: with its type (not static, typedef or a directive) and names an inc_/INC_ identifier
#: followed by "(", "[" or "=" (the layout templates/c/ writes)
_EXTERNAL_DEF = re.compile(
    r"^(?!static\b|typedef\b|extern\b|#|\s)[A-Za-z_][\w \*]*?\b((?:inc|INC)_\w+)\s*[(\[=]",
    re.M)


class FmuError(CodegenError):
    """An FMU could not be rendered, built or run; the message says which and why."""


def environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(inclino.REPO_ROOT / "templates" / "fmu"),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        autoescape=False,
    )
    env.filters["c_double"] = c_double
    env.filters["xml"] = xml_escape
    return env


def xml_escape(text: object) -> str:
    return (str(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            .replace('"', "&quot;"))


def c_double(x: float) -> str:
    """A C double literal that reads back as exactly ``x`` (Python's repr round-trips)."""
    r = repr(float(x))
    if r in ("inf", "-inf", "nan"):
        raise FmuError(f"cannot write {r} as a C constant")
    return r if any(c in r for c in ".e") else r + ".0"


def external_names(gen_dir: Path) -> list[str]:
    """Every name that generated/*.c defines with external linkage (functions, tables)."""
    names: set[str] = set()
    for path in sorted(gen_dir.glob("*.c")):
        names.update(m.group(1) for m in _EXTERNAL_DEF.finditer(path.read_text("utf-8")))
    if not names:
        raise FmuError(f"{gen_dir}: no external definitions found in *.c; run `make generate`")
    return sorted(names)


def names_header(header: str, prefix: str, gen_dir: Path) -> str:
    """``header``: a #define per external name of generated/, to ``prefix`` + the name."""
    guard = re.sub(r"\W", "_", header).upper()
    return render("names.h.j2", {"names_header": header, "prefix": prefix, "guard": guard,
                                 "names": external_names(gen_dir)})


def prefixed_sources(prefix: str, header: str, gen_dir: Path) -> dict[str, str]:
    """Per .c file of generated/, a source ``prefix + name`` that compiles it prefixed."""
    return {f"{prefix}{p.name}": render("prefixed.c.j2", {
        "file": f"{prefix}{p.name}", "source": p.name, "prefix": prefix,
        "names_header": header, "version": inclino.__version__})
        for p in sorted(gen_dir.glob("*.c"))}


def render(template: str, data: Mapping[str, Any]) -> str:
    try:
        return environment().get_template(template).render(**data)
    except jinja2.TemplateError as exc:
        raise FmuError(f"templates/fmu/{template}: {exc}") from exc


def write_unpacked(
    root: Path,
    model_description: str,
    sources: Mapping[str, str],
    copied_sources: Sequence[Path] = (),
    resources: Mapping[str, bytes] | None = None,
) -> Path:
    """A fresh unpacked FMU folder at ``root``."""
    if root.exists():
        shutil.rmtree(root)
    (root / "sources").mkdir(parents=True)
    (root / "modelDescription.xml").write_text(model_description, encoding="utf-8")
    for name, text in sources.items():
        (root / "sources" / name).write_text(text, encoding="utf-8")
    for path in copied_sources:
        shutil.copy2(path, root / "sources" / path.name)
    if resources:
        (root / "resources").mkdir()
        for name, data in resources.items():
            (root / "resources" / name).write_bytes(data)
    return root


def compile_binary(unpacked: Path, build_dir: Path) -> None:
    """fmpy's build of the sources the model description lists, into binaries/."""
    if shutil.which("cmake") is None:
        raise FmuError("cmake not found: fmpy builds source FMUs with cmake "
                       "(Debian: apt-get install cmake)")
    if build_dir.exists():
        shutil.rmtree(build_dir)
    build_dir.mkdir(parents=True)
    code = (
        "import sys\n"
        "from fmpy.build import build_platform_binary\n"
        "build_platform_binary(sys.argv[1], sys.argv[2],\n"
        "    cmake_options={'CMAKE_C_FLAGS:STRING': sys.argv[3]})\n"
    )
    cmd = [sys.executable, "-c", code, str(unpacked.resolve()), str(build_dir.resolve()), C_FLAGS]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        out = (proc.stdout + proc.stderr).strip().splitlines()
        raise FmuError(
            f"building the binary of {unpacked.name} with fmpy.build.build_platform_binary "
            f"failed (exit {proc.returncode}):\n" + "\n".join(out[-40:])
        )


def pack(unpacked: Path, fmu_path: Path) -> Path:
    """Zip the unpacked folder into an .fmu (forward slashes, sorted entries)."""
    fmu_path.parent.mkdir(parents=True, exist_ok=True)
    tmp = fmu_path.with_suffix(".fmu.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zf:
        for p in sorted(unpacked.rglob("*")):
            if p.is_file():
                zf.write(p, p.relative_to(unpacked).as_posix())
    tmp.replace(fmu_path)
    return fmu_path


def validate(fmu_path: Path) -> list[str]:
    """fmpy's validation of the FMU (schema, names, structure, start values, units)."""
    from fmpy.validation import validate_fmu

    return list(validate_fmu(str(fmu_path)))
