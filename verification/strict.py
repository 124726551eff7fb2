"""Strict mode: in CI every skip is a failure.

``INCLINO_STRICT=1`` (set by ``.ci/run``) turns each place where a test, a
check or a verification level would be left out because a tool is missing
into a failure naming what is missing: a skipped pytest test (conftest.py),
``make c-avr-check`` without avr-gcc, ``make setup`` unable to install a
Debian tool, L3 dropping out of ``inclino verify``. Outside strict mode a
skip stays a skip, and it is said loudly (``skipped``).
"""

from __future__ import annotations

import os
import sys

ENV = "INCLINO_STRICT"


def strict() -> bool:
    """True when INCLINO_STRICT is set to anything but "" or "0"."""
    return os.environ.get(ENV, "") not in ("", "0")


class StrictSkipError(RuntimeError):
    """Something would be skipped while strict mode is on."""


def skipped(what: str, why: str) -> None:
    """Report that ``what`` is left out because ``why``.

    Strict mode: raise StrictSkipError. Otherwise: a loud line on stderr."""
    msg = f"{what} SKIPPED: {why}"
    if strict():
        raise StrictSkipError(f"{msg} ({ENV}=1: a skip is a failure)")
    print(f"WARNING: {msg} (with {ENV}=1 this fails)", file=sys.stderr)
