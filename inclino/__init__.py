"""inclino: model-based design pipeline for a tilt and azimuth sensor board.

Subpackages map onto the top-level folders of the repository:
``inclino.models`` (models/), ``inclino.codegen`` (codegen/) and
``inclino.verification`` (verification/).
"""

from __future__ import annotations

from pathlib import Path

__version__ = "0.1.0"

#: repository root (the package is installed editable from it)
REPO_ROOT = Path(__file__).resolve().parent.parent
