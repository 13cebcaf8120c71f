"""Size limits of design input, in one place (see docs/limits.md)."""

from __future__ import annotations

__all__ = ["MAX_AGENTS", "MAX_DATA_FILE_BYTES", "MAX_EDGES", "MAX_NAME"]

MAX_AGENTS = 1_000_000
"""Agents in one design."""
MAX_EDGES = 5_000_000
"""Edges in all graphs of one design together (generated, listed or read from files)."""
MAX_NAME = 200
"""Characters in a graph or design name."""
MAX_DATA_FILE_BYTES = 200_000_000
"""Largest edge-list or initial-state file a design may refer to (``{"file": ...}``)."""
