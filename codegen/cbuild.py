"""Build C sources for tests and back-to-back runs.

``build_shared`` compiles sources into a host shared library (gcc, C99,
the project's strict warnings as errors) and loads it with ctypes;
``build_executable`` links a host program the same way (e.g. sanitized);
``avr_compile`` compiles them (not links) with avr-gcc for the ATmega1284P,
the 16-bit-int proxy of the PIC24, with the same warnings. Both raise
:class:`CBuildError` carrying the command and the compiler output.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
from collections.abc import Sequence
from pathlib import Path

from .errors import CodegenError

#: the project's warning set (mk/c-tests.mk C_WARN), errors on both compilers
WARNING_FLAGS: tuple[str, ...] = (
    "-Wall",
    "-Wextra",
    "-Wpedantic",
    "-Wconversion",
    "-Wsign-conversion",
    "-Werror",
)
HOST_CC = os.environ.get("HOST_CC", "gcc")
#: extra host compiler flags for every build here, after the others (`make coverage`
#: sets "-O0 --coverage": gcov counts of the L2 library the back-to-back run loads)
HOST_EXTRA_CFLAGS: tuple[str, ...] = tuple(os.environ.get("INCLINO_HOST_CFLAGS", "").split())
AVR_CC = os.environ.get("AVR_CC", "avr-gcc")
AVR_MCU = os.environ.get("AVR_MCU", "atmega1284p")


class CBuildError(CodegenError):
    """A C compilation failed; the message holds the command and the compiler output."""


def have_compiler() -> bool:
    """True when the host C compiler (``$HOST_CC``, default gcc) is on PATH."""
    return shutil.which(HOST_CC) is not None


def have_avr_gcc() -> bool:
    """True when avr-gcc (``$AVR_CC``) is on PATH."""
    return shutil.which(AVR_CC) is not None


def _run(cmd: list[str], what: str) -> None:
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    except OSError as exc:
        raise CBuildError(f"{what}: cannot run {cmd[0]}: {exc}") from exc
    if proc.returncode != 0:
        output = (proc.stdout + proc.stderr).strip()
        raise CBuildError(f"{what} failed (exit {proc.returncode}):\n  {' '.join(cmd)}\n{output}")


def _include_flags(include_dirs: Sequence[Path]) -> list[str]:
    return [f"-I{d}" for d in include_dirs]


def build_shared(
    sources: list[Path],
    include_dirs: list[Path],
    out_dir: Path,
    name: str,
    extra_flags: Sequence[str] = (),
) -> ctypes.CDLL:
    """Compile ``sources`` into ``out_dir/lib<name>.so`` and load it.

    gcc -std=c99 -O2 -fPIC -shared with the strict warnings as errors.
    The library is loaded under its own path: a rebuild into the same path in
    the same process would return the old handle, so give each build its own
    ``out_dir`` or ``name``.
    """
    if not sources:
        raise CBuildError(f"build_shared({name}): no sources")
    out_dir.mkdir(parents=True, exist_ok=True)
    lib = out_dir / f"lib{name}.so"
    cmd = [
        HOST_CC,
        "-std=c99",
        "-O2",
        "-fPIC",
        "-shared",
        *WARNING_FLAGS,
        *_include_flags(include_dirs),
        *extra_flags,
        *HOST_EXTRA_CFLAGS,
        *(str(s) for s in sources),
        "-o",
        str(lib),
    ]
    _run(cmd, f"host build of {name}")
    return ctypes.CDLL(str(lib))


def build_executable(
    sources: list[Path],
    include_dirs: list[Path],
    out_dir: Path,
    name: str,
    extra_flags: Sequence[str] = (),
) -> Path:
    """Compile and link ``sources`` into the host program ``out_dir/<name>``.

    gcc -std=c99 -O1 -g with the strict warnings as errors (add e.g.
    ``-fsanitize=address,undefined`` through ``extra_flags``).
    """
    if not sources:
        raise CBuildError(f"build_executable({name}): no sources")
    out_dir.mkdir(parents=True, exist_ok=True)
    exe = out_dir / name
    cmd = [
        HOST_CC,
        "-std=c99",
        "-O1",
        "-g",
        *WARNING_FLAGS,
        *_include_flags(include_dirs),
        *extra_flags,
        *HOST_EXTRA_CFLAGS,
        *(str(s) for s in sources),
        "-o",
        str(exe),
    ]
    _run(cmd, f"host build of {name}")
    return exe


def avr_compile(
    sources: list[Path],
    include_dirs: list[Path],
    out_dir: Path,
    extra_flags: Sequence[str] = (),
) -> Path:
    """Compile each source with avr-gcc (-mmcu, -std=c99 -Os -c, strict warnings).

    One object per source, ``out_dir/<stem>.o``; returns ``out_dir``.
    """
    if not sources:
        raise CBuildError("avr_compile: no sources")
    out_dir.mkdir(parents=True, exist_ok=True)
    for src in sources:
        obj = out_dir / f"{Path(src).stem}.o"
        cmd = [
            AVR_CC,
            f"-mmcu={AVR_MCU}",
            "-std=c99",
            "-Os",
            *WARNING_FLAGS,
            *_include_flags(include_dirs),
            *extra_flags,
            "-c",
            str(src),
            "-o",
            str(obj),
        ]
        _run(cmd, f"avr-gcc compile of {src}")
    return out_dir
