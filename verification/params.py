"""The board's parameters on the host: formats from generated/manifest.json, the write
block of the terminal's ``w`` command and the bit-for-bit read-back with ``s``.

Every parameter the firmware stores is a key ``instance.param`` of the manifest's
``chains.params`` (its C type and fraction bits) with the real range of that
instance's parameter (``blocks[].params[].range``). A real value goes to the
device as its raw integer: nearest, ties to even (Python's ``round``, as
verification/levels.py ``to_raw``); a value outside the range is refused here,
naming the key, before anything is sent.

The write (firmware/app/README.md, command ``w``):

    w
    key=<raw integer>        one line per parameter
    crc=XXXX                 CRC-16/CCITT-FALSE, 4 hex digits, over the bytes of
                             every key=value line, each ending in "\\n"

The device checks every key, value and range and the CRC, stores the block
through the two-slot calibration store, and answers with the new generation,
or ``ERR`` naming the key; a refused write leaves the stored calibration.
``s`` prints every parameter as ``key=<raw integer>``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from inclino import REPO_ROOT

from .terminal_client import Reply, TerminalClient, crc16_ccitt_false

MANIFEST = REPO_ROOT / "generated" / "manifest.json"
_CTYPE_BITS = {"int16_t": (16, True), "uint16_t": (16, False), "int32_t": (32, True),
               "uint32_t": (32, False)}


class ParamError(ValueError):
    """A parameter that cannot be written: unknown key, value out of range."""


@dataclass(frozen=True)
class ParamFormat:
    key: str
    ctype: str
    frac: int
    lo: int  # raw range, inclusive
    hi: int

    @property
    def scale(self) -> float:
        return 2.0 ** -self.frac

    def to_raw(self, value: float) -> int:
        if not math.isfinite(value):
            raise ParamError(f"{self.key}: {value} is not a number")
        r = round(value / self.scale)  # nearest, ties to even
        if not self.lo <= r <= self.hi:
            raise ParamError(
                f"{self.key}: {value:.6g} is outside its range "
                f"[{self.lo * self.scale:.6g}, {self.hi * self.scale:.6g}] ({self.ctype}, "
                f"{self.frac} fraction bits)"
            )
        return r

    def to_real(self, raw: int) -> float:
        return raw * self.scale


def param_formats(manifest: Path = MANIFEST) -> dict[str, ParamFormat]:
    m = json.loads(Path(manifest).read_text())
    ranges: dict[str, tuple[float, float, float]] = {}
    for b in m["blocks"]:
        for p in b["params"]:
            ranges[f"{b['instance']}.{p['name']}"] = (p["range"][0], p["range"][1],
                                                      p["format"]["scale"])
    out: dict[str, ParamFormat] = {}
    for p in m["chains"]["params"]:
        key, ctype, frac = p["key"], p["ctype"], int(p["frac"])
        bits, signed = _CTYPE_BITS[ctype]
        tlo, thi = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if signed else (0, (1 << bits) - 1)
        lo_r, hi_r, scale = ranges[key]
        if abs(scale - 2.0 ** -frac) > 1e-15:
            raise ParamError(f"{key}: manifest scale {scale} is not 2^-{frac}")
        lo = max(tlo, math.ceil(lo_r / scale - 1e-9))
        hi = min(thi, math.floor(hi_r / scale + 1e-9))
        out[key] = ParamFormat(key, ctype, frac, lo, hi)
    return out


def to_raw_params(values: Mapping[str, float],
                  formats: Mapping[str, ParamFormat] | None = None) -> dict[str, int]:
    fm = dict(formats) if formats is not None else param_formats()
    out: dict[str, int] = {}
    for k, v in values.items():
        if k not in fm:
            raise ParamError(f"{k}: no such parameter in generated/manifest.json")
        out[k] = fm[k].to_raw(v)
    return out


def write_lines(params: Mapping[str, int]) -> list[str]:
    """The lines after ``w``: key=value in the given order, then crc=XXXX."""
    lines = [f"{k}={int(v)}" for k, v in params.items()]
    crc = crc16_ccitt_false(b"".join(ln.encode("ascii") + b"\n" for ln in lines))
    return [*lines, f"crc={crc:04X}"]


def write_params(client: TerminalClient, params: Mapping[str, int],
                 timeout: float | None = None) -> Reply:
    """Send ``w`` and the block; DeviceError (ERR naming the key) when refused."""
    return client.command("w", extra_lines=write_lines(params), timeout=timeout)


@dataclass
class ReadBack:
    sent: dict[str, int]
    read: dict[str, str]

    @property
    def mismatches(self) -> list[tuple[str, int, str | None]]:
        return [(k, v, self.read.get(k)) for k, v in self.sent.items()
                if self.read.get(k) != str(v)]

    @property
    def equal(self) -> bool:
        return not self.mismatches


def read_back(client: TerminalClient, sent: Mapping[str, int]) -> ReadBack:
    """``s`` in exact output (``x``: every parameter as its raw integer) and a
    bit-for-bit comparison of every sent parameter; the output mode is restored."""
    before = client.set_exact(True)
    try:
        values = client.command("s").values
    finally:
        if before is False:
            client.set_exact(False)
    return ReadBack(dict(sent), values)
