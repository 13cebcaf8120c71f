"""The walk over the syntax tree: each allowed node becomes a sympy node, anything else is refused.

The tree comes from :func:`ast.parse` (syntax only, never evaluated). The walker counts nodes
and depth against the limits (a chain of ``+``/``-`` or of ``*``/``/`` is one level), reads
numeric literals exactly from their source text, and refuses every construct outside the
allow-list of `ppc_verify.expressions._grammar` with its position (docs/design-format.md,
"performance").
"""

from __future__ import annotations

import ast
import math
import re
from collections.abc import Callable
from typing import NoReturn

import sympy

from .._limits import ExpressionLimits
from ._construction import Construction
from ._dispatch import NodeDispatch
from ._enclosures import ConstantBounds
from ._grammar import (
    ADDITIVE,
    ALLOWED_FUNCTIONS,
    ALLOWED_LIST,
    CONSTRUCT_NAMES,
    FUNCTION_ORDER,
    MULTIPLICATIVE,
    OPERATOR_TOKENS,
    PIECEWISE_SYNTAX,
    TIME_NAME,
    VARIABLES,
    suggest,
)
from ._piecewise import build_piecewise
from ._source import ExpressionSource

__all__ = ["TreeWalker"]

_LITERAL = re.compile(r"(\d*)(?:\.(\d*))?(?:e([+-]?)(\d+))?")
_LOG2_10 = math.log2(10)


class TreeWalker:
    """Builds the sympy expression of one syntax tree; the counters of the tree limits."""

    def __init__(self, source: ExpressionSource, limits: ExpressionLimits, variable: str = TIME_NAME) -> None:
        self.source = source
        self.limits = limits
        self.variable = variable
        """The name of the expression's one variable (`VARIABLES`)."""
        self.symbol = VARIABLES[variable]
        self.nodes = 0
        self.bounds = ConstantBounds(limits)
        self.construct = Construction(source, self.bounds, limits)

    def count(self, node: ast.AST, depth: int) -> None:
        """Count one node at ``depth`` against ``max_nodes`` and ``max_depth``."""
        self.nodes += 1
        if self.nodes > self.limits.max_nodes:
            self.source.fail(f"expression has too many parts{self.source.at(node)}: "
                             f"at most {self.limits.max_nodes} syntax-tree nodes")
        if depth > self.limits.max_depth:
            self.source.fail(f"expression is nested too deeply{self.source.at(node)}: "
                             f"at most {self.limits.max_depth} levels")

    def build(self, node: ast.expr, depth: int, in_piecewise: bool) -> sympy.Expr:
        """The sympy expression of ``node``, or an ExpressionError naming what is not allowed."""
        self.count(node, depth)
        result: sympy.Expr = _SYNTAX.handler(type(node))(self, node, depth, in_piecewise)
        return result

    def refuse(self, node: ast.expr, depth: int, in_piecewise: bool) -> NoReturn:
        """The default of the dispatch: refuse a construct outside `SYNTAX_NODES`."""
        self.refuse_construct(node)

    def refuse_construct(self, node: ast.AST) -> NoReturn:
        """Refuse a Python construct outside the grammar, naming it and its position."""
        if isinstance(node, ast.Attribute):
            where = self.source.at_token(node.value, None, ".", node)
            self.source.fail(f"attribute access '.{node.attr}' is not allowed{where}")
        if isinstance(node, ast.Compare):
            token = OPERATOR_TOKENS.get(type(node.ops[0]), "?")
            where = self.source.at_token(node.left, node.comparators[0], token.split()[0], node)
            self.source.fail(f"comparison '{token}' is not allowed{where}; comparisons may only "
                             "appear as Piecewise conditions 't < c' or 't <= c'")
        what = CONSTRUCT_NAMES.get(type(node), f"Python syntax '{type(node).__name__}'")
        hint = "; use Piecewise((expr, t < c), (expr, True))" if isinstance(node, ast.IfExp) else ""
        self.source.fail(f"{what} is not allowed{self.source.at(node)}{hint}")

    def constant(self, node: ast.Constant, depth: int = 0, in_piecewise: bool = False) -> sympy.Expr:
        value = node.value
        if isinstance(value, bool):
            self.source.fail(f"boolean '{value}' is not allowed{self.source.at(node)}; "
                             "True may only be the last Piecewise condition")
        if isinstance(value, complex):
            self.source.fail(f"complex literal '{self.source.excerpt(node)}' is not allowed{self.source.at(node)}")
        if isinstance(value, (str, bytes)):
            self.source.fail(f"string literal is not allowed{self.source.at(node)}")
        if not isinstance(value, (int, float)):
            self.source.fail(f"'{self.source.excerpt(node)}' is not allowed{self.source.at(node)}")
        return self.literal(self.source.excerpt(node, limit=10**6), node)

    def literal(self, src: str, node: ast.AST) -> sympy.Expr:
        """The exact value of a decimal literal, from its source text (never the float)."""
        lim = self.limits
        where = self.source.at(node)
        shown = src if len(src) <= 30 else src[:27] + "..."
        if "_" in src:
            self.source.fail(f"digit separators are not allowed in numbers: '{shown}'{where}")
        low = src.lower()
        if low.startswith(("0x", "0o", "0b")):
            self.source.fail(f"hexadecimal, octal and binary literals are not allowed: '{shown}'{where}; "
                             "write decimal numbers")
        match = _LITERAL.fullmatch(low)
        if match is None:
            self.source.fail(f"malformed number '{shown}'{where}")
        whole, frac, sign, exp_digits = match.group(1), match.group(2) or "", *match.group(3, 4)
        exp_digits = exp_digits or ""
        if len(whole) + len(frac) + len(exp_digits) > lim.max_literal_digits:
            self.source.fail(f"numeric literal '{shown}' has more than {lim.max_literal_digits} "
                             f"digits{where}")
        mantissa = int(whole + frac or "0")
        if mantissa == 0:
            return sympy.Integer(0)
        exponent = (-1 if sign == "-" else 1) * int(exp_digits or "0") - len(frac)
        while mantissa % 10 == 0:
            mantissa //= 10
            exponent += 1
        size = abs(exponent) * _LOG2_10 + (mantissa.bit_length() if exponent >= 0 else 0)
        if size > lim.max_constant_bits:
            self.source.fail(f"numeric literal '{shown}' is too large or too precise{where}: "
                             f"its exact value needs more than {lim.max_constant_bits} bits")
        if exponent >= 0:
            value = sympy.Integer(mantissa * 10**exponent)
        else:
            value = sympy.Rational(mantissa, 10**-exponent)
        return self.construct.checked(value, node)

    def name(self, node: ast.Name, depth: int = 0, in_piecewise: bool = False) -> sympy.Expr:
        ident = node.id
        if ident == self.variable:
            return self.symbol
        if ident == "pi":
            return sympy.pi
        if ident == "E":
            return sympy.E
        if ident in ALLOWED_FUNCTIONS:
            self.source.fail(f"function '{ident}' must be called{self.source.at(node)}, e.g. {ident}(t)")
        self.source.fail(f"name '{ident}' is not allowed{self.source.at(node)}{suggest(ident)}; "
                         f"allowed: {ALLOWED_LIST.replace(TIME_NAME, self.variable, 1)}")

    def binop(self, node: ast.BinOp, depth: int, in_piecewise: bool) -> sympy.Expr:
        op = type(node.op)
        if op is ast.Pow:
            base = self.build(node.left, depth + 1, in_piecewise)
            exponent = self.build(node.right, depth + 1, in_piecewise)
            where = self.source.at_token(node.left, node.right, "**", node)
            return self.construct.power(base, exponent, node, where)
        if issubclass(op, ADDITIVE) or issubclass(op, MULTIPLICATIVE):
            group = ADDITIVE if issubclass(op, ADDITIVE) else MULTIPLICATIVE
            # A left-leaning chain a - b + c ... is one level: walk its spine iteratively.
            spine = [node]
            current: ast.expr = node.left
            while isinstance(current, ast.BinOp) and isinstance(current.op, group):
                self.count(current, depth)
                spine.append(current)
                current = current.left
            acc = self.build(current, depth + 1, in_piecewise)
            for link in reversed(spine):
                rhs = self.build(link.right, depth + 1, in_piecewise)
                token = OPERATOR_TOKENS[type(link.op)]
                where = self.source.at_token(link.left, link.right, token, link)
                acc = self.construct.arith(type(link.op), acc, rhs, link, where)
            return acc
        token = OPERATOR_TOKENS.get(op, op.__name__)
        hint = " (use '**' for powers)" if op is ast.BitXor else ""
        where = self.source.at_token(node.left, node.right, token, node)
        self.source.fail(f"operator '{token}' is not allowed{where}{hint}; "
                         "allowed operators: + - * / **")

    def unary(self, node: ast.UnaryOp, depth: int, in_piecewise: bool) -> sympy.Expr:
        if isinstance(node.op, ast.UAdd):
            return self.build(node.operand, depth + 1, in_piecewise)
        if isinstance(node.op, ast.USub):
            value = self.build(node.operand, depth + 1, in_piecewise)
            return self.construct.checked(-value, node)
        token = OPERATOR_TOKENS.get(type(node.op), type(node.op).__name__)
        self.source.fail(f"operator '{token}' is not allowed{self.source.at(node)}; "
                         "allowed operators: + - * / **")

    def call(self, node: ast.Call, depth: int, in_piecewise: bool) -> sympy.Expr:
        func = node.func
        if not isinstance(func, ast.Name):
            if isinstance(func, ast.Attribute):
                self.refuse_construct(func)
            self.source.fail(f"call of '{self.source.excerpt(func)}' is not allowed{self.source.at(node)}; "
                             f"allowed functions: {', '.join(FUNCTION_ORDER)}, Piecewise")
        self.count(func, depth + 1)
        fname = func.id
        if fname not in ALLOWED_FUNCTIONS:
            kind = "name" if fname in (TIME_NAME, "pi", "E") else "function"
            self.source.fail(f"{kind} '{fname}' cannot be called{self.source.at(node)}{suggest(fname)}; "
                             f"allowed functions: {', '.join(FUNCTION_ORDER)}, Piecewise")
        for keyword in node.keywords:
            if keyword.arg is None:
                self.source.fail(f"'**' argument unpacking is not allowed{self.source.at(keyword)}")
            self.source.fail(f"keyword argument '{keyword.arg}' is not allowed{self.source.at(keyword)}; "
                             f"{fname}() takes positional arguments only")
        for arg in node.args:
            if isinstance(arg, ast.Starred):
                self.source.fail(f"'*' argument unpacking is not allowed{self.source.at(arg)}")
        if fname == "Piecewise":
            if self.variable != TIME_NAME:
                self.source.fail(f"Piecewise is not allowed in an expression in {self.variable}"
                                 f"{self.source.at(node)}")
            if in_piecewise:
                self.source.fail(f"nested Piecewise is not allowed{self.source.at(node)}")
            return build_piecewise(self, node, depth)
        if len(node.args) != 1:
            hint = "; for a base-b logarithm write log(x)/log(b)" if fname == "log" else ""
            self.source.fail(f"{fname}() takes exactly one argument ({len(node.args)} given)"
                             f"{self.source.at(node)}{hint}")
        arg = self.build(node.args[0], depth + 1, in_piecewise)
        where = self.source.at(node)
        if fname == "sqrt":
            return self.construct.power(arg, sympy.Rational(1, 2), node, where)
        return self.construct.function(fname, arg, node, where)



_SYNTAX: NodeDispatch[Callable[..., sympy.Expr]] = NodeDispatch("TreeWalker", TreeWalker.refuse)
"""The node handlers of `TreeWalker.build`: one per type of `SYNTAX_NODES`."""
_SYNTAX.on(ast.Constant)(TreeWalker.constant)
_SYNTAX.on(ast.Name)(TreeWalker.name)
_SYNTAX.on(ast.BinOp)(TreeWalker.binop)
_SYNTAX.on(ast.UnaryOp)(TreeWalker.unary)
_SYNTAX.on(ast.Call)(TreeWalker.call)
_SYNTAX.decline(
    (*CONSTRUCT_NAMES, *PIECEWISE_SYNTAX), "refused with its name and position (refuse_construct)"
)
