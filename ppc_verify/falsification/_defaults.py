"""The falsifier's default settings, kept apart so that the command line can show them without
loading numpy and scipy (see docs/falsify.md)."""

from __future__ import annotations

__all__ = ["DEFAULT_BATCH", "DEFAULT_BUDGET", "DEFAULT_POPULATION", "DEFAULT_REGION"]

DEFAULT_BUDGET = 10.0
"""Seconds of search."""
DEFAULT_POPULATION = 32
"""Initial states per generation."""
DEFAULT_BATCH = 16
"""States per work unit (one batched integration): a default population makes two units, one
for each worker of a 2-core machine; with the compiled batch integrator larger units gain little
(docs/performance.md, 'Falsification throughput')."""
DEFAULT_REGION = 0.999
"""Default bound ``c`` on ``|ŷ|``, ``|ẑ|`` at ``t = 0``: just below the funnel boundary."""
