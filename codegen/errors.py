"""The code generator's one error type."""

from __future__ import annotations


class CodegenError(ValueError):
    """The generator cannot lower a model: the message names the instance, block and op."""
