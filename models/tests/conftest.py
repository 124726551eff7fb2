from __future__ import annotations

import pytest
from inclino.models.design import Design, load_design


@pytest.fixture(scope="session")
def design() -> Design:
    return load_design()
