"""Every block of the device, in one list: what the code generator walks.

Adding a block means writing its CasADi Function in a model module and listing
the module here; nothing downstream has per-block branches.
"""

from __future__ import annotations

from . import attitude, azimuth, calibration, complementary, integrators, units
from .blocks import Block, ModelError
from .design import Design

#: model modules in data-flow order: units, calibration, attitude, azimuth, integrators, filter
MODULES = (units, calibration, attitude, azimuth, integrators, complementary)


def all_blocks(design: Design) -> list[Block]:
    """The device's blocks for a design, in data-flow order; names are unique."""
    out: list[Block] = []
    seen: set[str] = set()
    for module in MODULES:
        for blk in module.blocks(design):
            if blk.name in seen:
                raise ModelError(f"block name {blk.name!r} is defined twice")
            seen.add(blk.name)
            out.append(blk)
    return out


def block_sources(design: Design) -> dict[str, str]:
    """Block name -> the model file that defines it (e.g. ``models/attitude.py``)."""
    out: dict[str, str] = {}
    for module in MODULES:
        stem = module.__name__.rsplit(".", 1)[-1]
        for blk in module.blocks(design):
            out[blk.name] = f"models/{stem}.py"
    return out


def block(design: Design, name: str) -> Block:
    """One block by name; an unknown name lists the known ones."""
    blocks = {b.name: b for b in all_blocks(design)}
    try:
        return blocks[name]
    except KeyError:
        raise ModelError(f"unknown block {name!r}; known: {', '.join(blocks)}") from None
