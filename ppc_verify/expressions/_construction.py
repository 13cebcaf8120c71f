"""Building sympy nodes under the limits: arithmetic, powers and functions, each verified.

Every node is checked by :class:`~ppc_verify.expressions._enclosures.ConstantBounds` right after
it is built; powers and roots are bounded *before* sympy computes them (docs/limits.md,
"Performance expressions": exponents, integer powers of constants, the root-extraction budget).
"""

from __future__ import annotations

import ast
import math
from typing import NoReturn

import sympy

from .._limits import ExpressionLimits
from ._enclosures import ConstantBounds, Refusal, rational_bits, short
from ._grammar import SYMPY_FUNCTIONS
from ._source import ExpressionSource

__all__ = ["Construction"]


class Construction:
    """The sympy constructors of one parse, with the shared root-extraction budget."""

    def __init__(self, source: ExpressionSource, bounds: ConstantBounds, limits: ExpressionLimits) -> None:
        self.source = source
        self.bounds = bounds
        self.limits = limits
        self.root_work = 0

    def refuse(self, message: str, where: str) -> NoReturn:
        """Raise the ExpressionError of ``message`` at the position ``where``."""
        self.source.fail(f"{message}{where}")

    def checked(self, expr: sympy.Expr, node: ast.AST, where: str | None = None) -> sympy.Expr:
        """Verify a freshly built sympy expression (bounded, real, exact sizes) and return it."""
        try:
            self.bounds.scan(expr)
        except Refusal as exc:
            self.refuse(str(exc), self.source.at(node) if where is None else where)
        return expr

    def arith(
        self, op: type[ast.operator], a: sympy.Expr, b: sympy.Expr, node: ast.AST, where: str
    ) -> sympy.Expr:
        if op is ast.Add:
            return self.checked(a + b, node, where)
        if op is ast.Sub:
            return self.checked(a - b, node, where)
        if op is ast.Mult:
            return self.checked(a * b, node, where)
        if b == 0:
            self.refuse("division by zero", where)
        if not b.free_symbols:
            enc = self.bounds.scan(b)
            if not (enc.a > 0 or enc.b < 0):
                self.refuse(f"division by '{short(b)}', which cannot be shown to be non-zero",
                            where)
        self.charge_roots(b, 1, 1, where)
        return self.checked(a / b, node, where)

    def charge_roots(self, base: sympy.Expr, p: int, q: int, where: str) -> None:
        """Account for sympy's exact root extraction, whose cost grows with the numbers."""
        inner = [
            int(pw.exp.q)
            for pw in base.atoms(sympy.Pow)
            if pw.exp.is_Rational and not pw.exp.is_Integer
        ]
        denominator = max([q, *inner])
        if denominator == 1:
            return
        size = sum(rational_bits(r) for r in base.atoms(sympy.Rational))
        self.root_work += size * max(abs(p), denominator)
        if self.root_work > self.limits.max_root_work:
            self.refuse(
                "too much exact root extraction: fractional powers of large numbers "
                f"(budget {self.limits.max_root_work}: sum of bits x exponent denominator)",
                where,
            )

    def power(
        self, base: sympy.Expr, exponent: sympy.Expr, node: ast.AST, where: str
    ) -> sympy.Expr:
        lim = self.limits
        if exponent.has(sympy.log):
            self.refuse("log is not allowed inside an exponent", where)
        if exponent.free_symbols:
            if not base.free_symbols:
                enc = self.bounds.scan(base)
                if not enc.a > 0:
                    self.refuse(f"the base '{short(base)}' of a power with a non-constant "
                                "exponent must be positive", where)
            return self.checked(base**exponent, node, where)
        if not exponent.is_Rational:
            self.refuse(f"a constant exponent must be a rational number p/q, got "
                        f"'{short(exponent)}'", where)
        p, q = int(exponent.p), int(exponent.q)
        if abs(p) > lim.max_int_power or q > lim.max_int_power:
            self.refuse(f"exponent '{short(exponent)}' is too large: a constant exponent p/q "
                        f"needs |p| <= {lim.max_int_power} and q <= {lim.max_int_power}", where)
        if base == 0 and p < 0:
            self.refuse("division by zero (0 raised to a negative power)", where)
        largest = max((rational_bits(r) for r in base.atoms(sympy.Rational)), default=0)
        estimate = largest * abs(p) / q
        if estimate > lim.max_constant_bits:
            self.refuse(f"power too large: '{short(base)}' ** {exponent} would need about "
                        f"{math.ceil(estimate)} bits (at most {lim.max_constant_bits})", where)
        self.charge_roots(base, p, q, where)
        if not base.free_symbols:
            try:
                self.bounds.bounded(self.bounds.interval_power(self.bounds.scan(base), p, q, base), None)
            except Refusal as exc:
                self.refuse(str(exc), where)
        result = self.checked(base**exponent, node, where)
        factors = result.args if result.is_Mul else (result,)
        for factor in factors:
            if factor.is_Pow and factor.exp.is_Rational:
                fp, fq = int(factor.exp.p), int(factor.exp.q)
                if abs(fp) > lim.max_int_power or fq > lim.max_int_power:
                    self.refuse(f"nested powers combine to the exponent {factor.exp}: at most "
                                f"{lim.max_int_power} in numerator and denominator", where)
        return result

    def function(self, fname: str, arg: sympy.Expr, node: ast.AST, where: str) -> sympy.Expr:
        if fname == "exp" and arg.has(sympy.log):
            self.refuse("log is not allowed inside exp()", where)
        if fname == "log" and arg.free_symbols and arg.is_extended_nonpositive:
            self.refuse(f"log of '{short(arg)}', which is never positive", where)
        if not arg.free_symbols:
            if self.bounds.nesting_of(arg) >= self.limits.max_constant_nesting:
                self.refuse(f"constant functions are nested too deeply in '{fname}({short(arg)})'"
                            f": at most {self.limits.max_constant_nesting} levels", where)
            try:
                self.bounds.bounded(self.bounds.interval_function(fname, self.bounds.scan(arg), arg), None)
            except Refusal as exc:
                self.refuse(str(exc), where)
        result = SYMPY_FUNCTIONS[fname](arg)
        if result.has(sympy.cot, sympy.sec, sympy.csc):
            # sympy turns tan(t + pi/2) into -cot(t): keep to the documented node set
            result = result.replace(sympy.cot, lambda x: sympy.cos(x) / sympy.sin(x))
            result = result.replace(sympy.sec, lambda x: 1 / sympy.cos(x))
            result = result.replace(sympy.csc, lambda x: 1 / sympy.sin(x))
        return self.checked(result, node, where)

