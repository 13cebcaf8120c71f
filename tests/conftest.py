"""Shared fixtures: paths to the example and the data-driven cases."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024.json"
CASES = Path(__file__).resolve().parent / "cases"


COMPATIBLE = ROOT / "examples" / "hou-cheng-2024-compatible.json"
"""The paper's example with ρ_y rate 1 (F1 holds): the passing reference design. The paper's own
example (``EXAMPLE``) fails F1 with a counterexample."""


@pytest.fixture
def example_path() -> Path:
    return EXAMPLE
