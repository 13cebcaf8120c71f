"""``Piecewise((expr, t < c), ..., (expr, True))``: pairs, conditions and break points.

See docs/design-format.md, "performance": positional pairs, a constant break point per condition,
break points positive and strictly increasing (decided exactly), the last condition ``True``,
no nesting; equal neighbouring branches are merged.
"""

from __future__ import annotations

import ast
from typing import TYPE_CHECKING, Any

import sympy

from ._enclosures import short
from ._grammar import TIME_NAME, T

if TYPE_CHECKING:
    from ._walker import TreeWalker

__all__ = ["build_piecewise"]


def build_piecewise(walker: TreeWalker, node: ast.Call, depth: int) -> sympy.Expr:
    """The sympy ``Piecewise`` of a ``Piecewise(...)`` call, its pairs built by ``walker``."""
    if not node.args:
        walker.source.fail(f"Piecewise() needs at least one pair (expression, condition){walker.source.at(node)}")
    pairs: list[tuple[sympy.Expr, Any]] = []
    previous: sympy.Expr | None = None
    last = len(node.args) - 1
    for index, arg in enumerate(node.args):
        number = index + 1
        if not (isinstance(arg, ast.Tuple) and len(arg.elts) == 2):
            walker.source.fail(f"Piecewise argument {number} must be a pair (expression, condition)"
                               f"{walker.source.at(arg)}")
        walker.count(arg, depth + 1)
        expr_node, cond_node = arg.elts
        value = walker.build(expr_node, depth + 2, True)
        is_true = isinstance(cond_node, ast.Constant) and cond_node.value is True
        if index == last:
            if not is_true:
                walker.source.fail(f"the last Piecewise condition must be True, got "
                                   f"'{walker.source.excerpt(cond_node)}'{walker.source.at(cond_node)}")
            walker.count(cond_node, depth + 2)
            pairs.append((value, sympy.true))
            break
        if is_true:
            walker.source.fail(f"only the last Piecewise condition may be True{walker.source.at(cond_node)}")
        brk, strict = _condition(walker, cond_node, depth + 2)
        where = walker.source.at(cond_node)
        _require_positive(walker, brk, previous, where)
        previous = brk
        pairs.append((value, sympy.Lt(T, brk) if strict else sympy.Le(T, brk)))
    # Equal neighbouring branches are one branch: merge them here, or sympy would join
    # their conditions with Or instead of keeping one break point per branch.
    merged: list[tuple[sympy.Expr, Any]] = []
    for value, cond in pairs:
        if merged and merged[-1][0] == value:
            merged[-1] = (value, cond)
        else:
            merged.append((value, cond))
    return walker.construct.checked(sympy.Piecewise(*merged), node)


def _condition(walker: TreeWalker, node: ast.expr, depth: int) -> tuple[sympy.Expr, bool]:
    """The break point ``c`` of ``t < c`` / ``t <= c``, and whether the comparison is strict."""
    walker.count(node, depth)
    shape = (
        isinstance(node, ast.Compare)
        and len(node.ops) == 1
        and isinstance(node.ops[0], (ast.Lt, ast.LtE))
        and isinstance(node.left, ast.Name)
        and node.left.id == TIME_NAME
    )
    if not shape:
        walker.source.fail(f"a Piecewise condition must be 't < c' or 't <= c' with a constant c, "
                           f"got '{walker.source.excerpt(node)}'{walker.source.at(node)}")
    assert isinstance(node, ast.Compare)
    walker.count(node.left, depth + 1)
    brk = walker.build(node.comparators[0], depth + 1, True)
    if brk.free_symbols:
        walker.source.fail(f"a Piecewise break point must be a constant, got '{short(brk)}'"
                           f"{walker.source.at(node.comparators[0])}")
    return brk, isinstance(node.ops[0], ast.Lt)


def _require_positive(walker: TreeWalker, brk: sympy.Expr, previous: sympy.Expr | None, where: str) -> None:
    """Break points are > 0 and strictly increasing, decided exactly (or refused)."""
    if previous is None:
        gap = brk
        claim = f"the break point {short(brk)} is positive"
        problem = f"Piecewise break points must be positive, got {short(brk)}"
    else:
        gap = brk - previous
        claim = f"the break point {short(brk)} is greater than {short(previous)}"
        problem = (f"Piecewise break points must be strictly increasing: {short(brk)} "
                   f"does not come after {short(previous)}")
    verdict = walker.bounds.is_positive(gap)
    if verdict is None:
        walker.construct.refuse(f"cannot decide exactly whether {claim}", where)
    if not verdict:
        walker.construct.refuse(problem, where)

