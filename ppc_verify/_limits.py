"""Size limits of every input, in one place (docs/limits.md): design files, designs, numbers,
data files and the expression parser (whose limits can be overridden from the API)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "DEFAULT_LIMITS",
    "MAX_AGENTS",
    "MAX_CONFIG_BYTES",
    "MAX_DATA_FILE_BYTES",
    "MAX_DECIMAL_EXPONENT",
    "MAX_DIMENSION",
    "MAX_EDGES",
    "MAX_EXPRESSION_LENGTH",
    "MAX_FILE_BYTES",
    "MAX_NAME",
    "MAX_NESTING",
    "MAX_NUMBER_CHARS",
    "MAX_PLOT_LINES",
    "MAX_PROBLEMS",
    "MAX_SAMPLES",
    "MAX_SCHEDULE",
    "ExpressionLimits",
]

MAX_FILE_BYTES = 1_000_000
"""Largest design file accepted, in bytes (design files are a few kB)."""
MAX_NESTING = 64
"""Deepest accepted nesting of JSON arrays and objects (and of YAML, TOML and Python data)."""
MAX_EXPRESSION_LENGTH = 2000
"""Longest performance expression, in characters: the design schema's ``maxLength`` and the
expression parser's default limit are this one number."""
MAX_NUMBER_CHARS = 100
"""Longest accepted numeric literal (digits, sign, point, exponent), in characters."""
MAX_DECIMAL_EXPONENT = 400
"""Largest accepted |exponent| written in a decimal literal (``1e401`` is refused)."""
MAX_AGENTS = 1_000_000
"""Agents in one design."""
MAX_EDGES = 5_000_000
"""Edges in all graphs of one design together (generated, listed or read from files)."""
MAX_NAME = 200
"""Characters in a graph or design name."""
MAX_DATA_FILE_BYTES = 200_000_000
"""Largest edge-list or initial-state file a design may refer to (``{"file": ...}``)."""
MAX_DIMENSION = 64
"""Largest ``dimension`` of an agent's state."""
MAX_SCHEDULE = 100_000
"""Entries of a ``schedule`` switching signal."""
MAX_SAMPLES = 1000
"""Largest ``simulation.samples`` (validation runs from seeded initial states)."""
MAX_PROBLEMS = 20
"""Invalid edges listed per graph (the rest are counted)."""
MAX_CONFIG_BYTES = 1_000_000
"""Largest ``pyproject.toml`` read for ``[tool.ppc-verify]``."""
MAX_PLOT_LINES = 60
"""At most this many edges (the worst ones) and agents (evenly spread) are drawn per panel."""


@dataclass(frozen=True)
class ExpressionLimits:
    """Size limits applied while parsing an expression; every field can be overridden.

    Attributes
    ----------
    max_length:
        Characters in the expression string.
    max_depth:
        Nesting depth of the syntax tree (also bracket nesting and runs of operator signs).
    max_nodes:
        Nodes of the syntax tree.
    max_literal_digits:
        Digits in one numeric literal, exponent digits included.
    max_int_power:
        ``|p|`` and ``q`` of a constant exponent ``p/q``.
    max_constant_bits:
        Bit size of the numerator and denominator of every exact rational produced.
    max_magnitude_bits:
        Every constant subexpression must provably lie within ``±2**max_magnitude_bits``.
    max_root_work:
        Budget for sympy's exact root extraction: the sum, over fractional powers, of the bit
        sizes of the numbers in the base times ``max(|p|, q)``.
    max_constant_nesting:
        Nested function applications inside one constant subexpression (``sin(2*sin(3))`` is
        2). Sympy evaluates constants numerically while building them, at a cost that grows
        exponentially with this nesting.
    max_seconds:
        Wall-clock backstop for building the sympy expression (main thread only, see
        :func:`ppc_verify._budget.time_limit`): sympy's automatic simplification can still
        meet a pathological case the rules above do not foresee; it is refused, not waited for.
    """

    max_length: int = MAX_EXPRESSION_LENGTH
    max_depth: int = 40
    max_nodes: int = 400
    max_literal_digits: int = 60
    max_int_power: int = 64
    max_constant_bits: int = 4096
    max_magnitude_bits: int = 1024
    max_root_work: int = 1024
    max_constant_nesting: int = 4
    max_seconds: float = 2.0

    def __post_init__(self) -> None:
        for name, value in vars(self).items():
            if name == "max_seconds":
                if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                    raise ValueError("ExpressionLimits.max_seconds must be a positive number")
            elif not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"ExpressionLimits.{name} must be a positive integer")


DEFAULT_LIMITS = ExpressionLimits()
