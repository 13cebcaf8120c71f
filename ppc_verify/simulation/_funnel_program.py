"""Performance functions as small stack programs, for the compiled batch integrator.

The compiled kernel (`ppc_verify.simulation._batch_kernels`) cannot call sympy's numpy code, and generated
source is never executed. Instead the package's own parsed expression tree (the allow-listed
parser of `ppc_verify.expressions`) is translated here into a flat postfix program of a few
opcodes — constants, ``t``, ``+ * / **``, the allowed functions and ``Piecewise`` as conditional
jumps — that the kernel interprets. The exponential family is one opcode in closed form. A tree
with anything else (or a constant beyond the float range) has no program: the design keeps the
numpy path. See docs/falsify.md, 'Compiled batch integrator'.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..design import Exponential, PerformanceFunction

__all__ = ["FunnelProgram", "OPCODES", "compile_functions"]

OPCODES: dict[str, int] = {
    "const": 0, "t": 1, "add": 2, "mul": 3, "pow": 4, "inv": 5, "sqrt": 6, "exp": 7, "log": 8,
    "sin": 9, "cos": 10, "tan": 11, "sinh": 12, "cosh": 13, "tanh": 14, "atan": 15, "abs": 16,
    "exponential": 17, "jump_unless_lt": 18, "jump_unless_le": 19, "jump": 20, "nan": 21,
}
"""Opcode numbers (the kernel's ``if`` chain uses the same numbers). ``exponential`` pushes
``(a − b)·e^(−g t) + b`` for the constants a, b, g at its argument; ``jump_unless_lt c, k``
jumps to instruction k unless ``t < const[c]``."""

_UNARY = {"sqrt", "exp", "log", "sin", "cos", "tan", "sinh", "cosh", "tanh", "atan"}

MAX_INSTRUCTIONS = 4096
"""Longest program compiled (the parser's node limit keeps real designs far below)."""


class _Unsupported(Exception):
    """A node the kernel cannot interpret: the design keeps the numpy path."""


@dataclass(frozen=True)
class FunnelProgram:
    """The columns of a funnel table as one program: column k is instructions
    ``start[k]:start[k + 1]`` of ``code`` (rows ``(opcode, a, b)``), constants in ``consts``."""

    code: np.ndarray  # (L, 3) int64
    consts: np.ndarray  # (C,) float64
    start: np.ndarray  # (K + 1,) int64


class _Emitter:
    def __init__(self) -> None:
        self.code: list[list[int]] = []
        self.consts: list[float] = []

    def op(self, name: str, a: int = 0, b: int = 0) -> int:
        if len(self.code) >= MAX_INSTRUCTIONS:
            raise _Unsupported("program too long")
        self.code.append([OPCODES[name], a, b])
        return len(self.code) - 1

    def const(self, value: float) -> int:
        if not np.isfinite(value):
            raise _Unsupported("constant beyond the float range")
        self.consts.append(value)
        return len(self.consts) - 1

    def exponential(self, parameters: Exponential) -> None:
        rho0, rho_inf, rate = parameters
        at = self.const(float(rho0))
        self.const(float(rho_inf))
        self.const(float(rate))
        self.op("exponential", at)

    def expr(self, node: object) -> None:
        import sympy

        from ..expressions import T

        if node == T:
            self.op("t")
        elif isinstance(node, sympy.Number) or node in (sympy.pi, sympy.E):
            try:
                value = float(node)  # type: ignore[arg-type]
            except (OverflowError, TypeError, ValueError):
                raise _Unsupported("constant") from None
            self.op("const", self.const(value))
        elif isinstance(node, (sympy.Add, sympy.Mul)):
            self.chain("add" if isinstance(node, sympy.Add) else "mul", node.args)
        elif isinstance(node, sympy.Pow):
            self.power(*node.args)
        elif isinstance(node, sympy.Piecewise):
            self.piecewise(node.args)
        elif isinstance(node, sympy.Abs):
            self.expr(node.args[0])
            self.op("abs")
        elif isinstance(node, sympy.Function) and type(node).__name__ in _UNARY and len(node.args) == 1:
            self.expr(node.args[0])
            self.op(type(node).__name__)
        else:
            raise _Unsupported(type(node).__name__)

    def chain(self, name: str, args: Sequence[object]) -> None:
        self.expr(args[0])
        for arg in args[1:]:
            self.expr(arg)
            self.op(name)

    def power(self, base: object, exponent: object) -> None:
        import sympy

        self.expr(base)
        if exponent == sympy.Rational(1, 2):
            self.op("sqrt")
        elif exponent == -1:
            self.op("inv")
        elif exponent == sympy.Rational(-1, 2):
            self.op("sqrt")
            self.op("inv")
        else:
            self.expr(exponent)
            self.op("pow")

    def piecewise(self, pairs: Sequence[Any]) -> None:
        """``(e_1, t < c_1), …, (e_n, True)`` as: unless t < c_1 jump to the next test; e_1;
        jump to the end; …; e_n (no other condition is interpreted)."""
        import sympy

        from ..expressions import T

        ends: list[int] = []
        for pair in pairs:
            expr, cond = pair.args
            if cond is sympy.true:
                self.expr(expr)
                break
            if not (isinstance(cond, (sympy.StrictLessThan, sympy.LessThan)) and cond.lhs == T
                    and cond.rhs.is_number):
                raise _Unsupported("condition")
            kind = "jump_unless_lt" if isinstance(cond, sympy.StrictLessThan) else "jump_unless_le"
            try:
                bound = float(cond.rhs)
            except (OverflowError, TypeError, ValueError):
                raise _Unsupported("condition") from None
            test = self.op(kind, self.const(bound))
            self.expr(expr)
            ends.append(self.op("jump"))
            self.code[test][2] = len(self.code)
        else:
            self.op("nan")  # no branch applies (sympy's Piecewise is undefined there)
        for at in ends:
            self.code[at][2] = len(self.code)


def compile_functions(funcs: Sequence[PerformanceFunction]) -> FunnelProgram | None:
    """The program of ``funcs`` (one column each, in order), or None when one of them uses a
    node the kernel does not interpret."""
    emit = _Emitter()
    start = [0]
    try:
        for func in funcs:
            parameters = func.spec.parameters()
            if parameters is not None:
                emit.exponential(parameters)
            else:
                emit.expr(func.sympy_expr())
            start.append(len(emit.code))
    except (_Unsupported, OverflowError):
        return None
    code = np.array(emit.code, dtype=np.int64).reshape(-1, 3)
    return FunnelProgram(code, np.array(emit.consts, dtype=np.float64), np.array(start, dtype=np.int64))
