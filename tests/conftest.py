"""Shared fixtures: paths to the example and the data-driven cases."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024.json"
CASES = Path(__file__).resolve().parent / "cases"


@pytest.fixture
def example_path() -> Path:
    return EXAMPLE
