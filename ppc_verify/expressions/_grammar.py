"""The allow-list of the expression language and the tokens named in messages.

See docs/design-format.md, "performance": the names, functions and operators an expression may
use. Everything else in the grammar is refused by `ppc_verify.expressions._walker`.
"""

from __future__ import annotations

import ast
from typing import Any

import sympy

__all__ = [
    "ADDITIVE",
    "ALLOWED_CONSTANTS",
    "ALLOWED_FUNCTIONS",
    "ALLOWED_LIST",
    "CONDITION_NODES",
    "CONSTRUCT_NAMES",
    "FUNCTION_ORDER",
    "MULTIPLICATIVE",
    "OPERATOR_TOKENS",
    "PIECEWISE_SYNTAX",
    "SYMPY_FUNCTIONS",
    "SYNTAX_NODES",
    "TIME_NAME",
    "S",
    "T",
    "VARIABLES",
    "TREE_NODES",
    "suggest",
]

T: sympy.Symbol = sympy.Symbol("t", real=True, nonnegative=True)
"""The time symbol; every parsed expression is a function of this symbol only."""

TIME_NAME = "t"
"""The name of the time variable in expression strings."""

S: sympy.Symbol = sympy.Symbol("s", real=True)
"""The normalized error ``ŝ ∈ (−1, 1)`` of a transformation ε(s) (no sign assumption: sympy
must not simplify ``sqrt(s**2)`` to ``s``)."""

VARIABLES: dict[str, sympy.Symbol] = {TIME_NAME: T, "s": S}
"""The variable an expression may be written in, by its name: ``t`` (performance functions,
the default) or ``s`` (transformations)."""

ALLOWED_FUNCTIONS: frozenset[str] = frozenset(
    {"exp", "log", "sqrt", "sin", "cos", "tan", "sinh", "cosh", "tanh", "atan", "Piecewise"}
)
ALLOWED_CONSTANTS: frozenset[str] = frozenset({"pi", "E"})

FUNCTION_ORDER = ("exp", "log", "sqrt", "sin", "cos", "tan", "sinh", "cosh", "tanh", "atan")
ALLOWED_LIST = ", ".join((TIME_NAME, "pi", "E", *FUNCTION_ORDER, "Piecewise"))

SYMPY_FUNCTIONS: dict[str, Any] = {
    "exp": sympy.exp,
    "log": sympy.log,
    "sin": sympy.sin,
    "cos": sympy.cos,
    "tan": sympy.tan,
    "sinh": sympy.sinh,
    "cosh": sympy.cosh,
    "tanh": sympy.tanh,
    "atan": sympy.atan,
}

# ----------------------------------------------------------------- node types, for the walkers

SYNTAX_NODES: tuple[type[ast.expr], ...] = (ast.Constant, ast.Name, ast.BinOp, ast.UnaryOp, ast.Call)
"""The syntax-tree node types an expression is built from (everything else is refused)."""

PIECEWISE_SYNTAX: tuple[type[ast.expr], ...] = (ast.Tuple, ast.Compare)
"""Allowed only as ``Piecewise`` arguments: the pairs and their conditions ``t < c``."""

TREE_NODES: tuple[type[sympy.Basic], ...] = (
    sympy.Rational,
    type(sympy.pi),
    type(sympy.E),
    sympy.Symbol,
    sympy.Add,
    sympy.Mul,
    sympy.Pow,
    sympy.Piecewise,
    *SYMPY_FUNCTIONS.values(),
)
"""The sympy node types of a parsed expression: exact numbers, pi, E, t, + * ** (sqrt and /
are powers), the functions, Piecewise (whose conditions are `CONDITION_NODES`)."""

CONDITION_NODES: tuple[type[sympy.Basic], ...] = (
    sympy.functions.elementary.piecewise.ExprCondPair,
    sympy.StrictLessThan,
    sympy.LessThan,
    type(sympy.true),
)
"""The sympy node types inside a Piecewise: its pairs and conditions ``t < c``, ``t <= c``, True."""

_SUGGESTIONS = {
    "e": "E",
    "ln": "log",
    "arctan": "atan",
    "x": "t",
    "s": "t",
    "time": "t",
}


ADDITIVE = (ast.Add, ast.Sub)
MULTIPLICATIVE = (ast.Mult, ast.Div)
OPERATOR_TOKENS: dict[type[ast.AST], str] = {
    ast.Add: "+",
    ast.Sub: "-",
    ast.Mult: "*",
    ast.Div: "/",
    ast.Pow: "**",
    ast.FloorDiv: "//",
    ast.Mod: "%",
    ast.MatMult: "@",
    ast.LShift: "<<",
    ast.RShift: ">>",
    ast.BitOr: "|",
    ast.BitXor: "^",
    ast.BitAnd: "&",
    ast.Lt: "<",
    ast.LtE: "<=",
    ast.Gt: ">",
    ast.GtE: ">=",
    ast.Eq: "==",
    ast.NotEq: "!=",
    ast.Is: "is",
    ast.IsNot: "is not",
    ast.In: "in",
    ast.NotIn: "not in",
    ast.Invert: "~",
    ast.Not: "not",
}
CONSTRUCT_NAMES: dict[type[ast.AST], str] = {
    ast.Attribute: "attribute access",
    ast.Subscript: "subscript '[...]'",
    ast.Lambda: "lambda",
    ast.IfExp: "conditional expression '... if ... else ...'",
    ast.NamedExpr: "assignment expression ':='",
    ast.List: "list display '[...]'",
    ast.Tuple: "tuple outside a Piecewise argument list",
    ast.Set: "set display '{...}'",
    ast.Dict: "dict display '{...}'",
    ast.ListComp: "list comprehension",
    ast.SetComp: "set comprehension",
    ast.DictComp: "dict comprehension",
    ast.GeneratorExp: "generator expression",
    ast.JoinedStr: "f-string",
    ast.FormattedValue: "f-string",
    ast.Starred: "'*' unpacking",
    ast.Await: "'await'",
    ast.Yield: "'yield'",
    ast.YieldFrom: "'yield from'",
    ast.Slice: "slice",
    ast.BoolOp: "boolean operator ('and'/'or')",
}


def suggest(ident: str) -> str:
    """`` (did you mean 'log'?)`` for a near miss of an allowed name, else empty."""
    allowed = (TIME_NAME, *sorted(ALLOWED_CONSTANTS), *sorted(ALLOWED_FUNCTIONS))
    lowered = ident.lower()
    close = _SUGGESTIONS.get(ident) or next((a for a in allowed if a.lower() == lowered), None)
    return f" (did you mean '{close}'?)" if close is not None and close != ident else ""

