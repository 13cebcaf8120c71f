"""The expression walkers share one dispatch, and each covers every node type the grammar allows.

White-box test: it reads the dispatch tables of the five walkers (`TreeWalker`, the two
closed-form readers, `ConstantBounds`, the arb compiler, `eval_ext`) and checks them against the
node allow-lists of ``expressions/_grammar.py`` (`SYNTAX_NODES`, `TREE_NODES`, `CONDITION_NODES`)
and ``bounds/_expression_nodes.EVALUATOR_NODES``. A node type added to the grammar fails here
until every walker handles it or declares it unsupported (`NodeDispatch.decline`). The
behaviour half evaluates one sample per node type through every walker and compares with
sympy's 60-digit ``evalf`` (a second implementation).
"""

from __future__ import annotations

import ast
from fractions import Fraction

import pytest
import sympy
from flint import arb
from mpmath.libmp import to_rational

from ppc_verify.bounds import ArbFunction, UnsupportedExpression, eval_ext
from ppc_verify.bounds._arb_eval import _ARB_NODES
from ppc_verify.bounds._closed_forms import _RATIO, _READ, read_exp_poly, read_rational
from ppc_verify.bounds._expression_nodes import EVALUATOR_NODES
from ppc_verify.bounds._ext_interval import _EXT_NODES
from ppc_verify.expressions import DEFAULT_LIMITS
from ppc_verify.expressions._dispatch import NodeDispatch
from ppc_verify.expressions._enclosures import _SCAN, ConstantBounds
from ppc_verify.expressions._grammar import (
    CONDITION_NODES,
    PIECEWISE_SYNTAX,
    SYMPY_FUNCTIONS,
    SYNTAX_NODES,
    TREE_NODES,
    T,
)
from ppc_verify.expressions._parser import parse_expression
from ppc_verify.expressions._walker import _SYNTAX

# --------------------------------------------------------------------------- the dispatch itself


def test_dispatch_resolves_along_the_mro_and_caches() -> None:
    class Base: ...

    class Child(Base): ...

    class Other: ...

    class Refused(Base): ...

    table: NodeDispatch[object] = NodeDispatch("demo", default="default")
    table.on(Base)("base")
    table.decline((Refused,), "demo refusal")
    assert table.handler(Child) == "base" and table.handler(Base) == "base"
    assert table.handler(Refused) == "default" and table.handler(Other) == "default"
    assert table.covers(Refused) and not table.handles(Refused)
    assert not table.covers(Other)  # a new node type is caught by covers()
    table.on(Child)("child")  # registering later invalidates the cache
    assert table.handler(Child) == "child" and table.handler(Base) == "base"
    assert table.declined() == {Refused: "demo refusal"}


# --------------------------------------------------------------------------- coverage, by table

WALKERS_OF_SYNTAX = {"TreeWalker": _SYNTAX, "read_exp_poly": _READ, "read_rational": _RATIO}
WALKERS_OF_TREES = {"ConstantBounds": _SCAN, "ArbFunction": _ARB_NODES, "eval_ext": _EXT_NODES}


@pytest.mark.parametrize("node", SYNTAX_NODES + PIECEWISE_SYNTAX, ids=lambda c: c.__name__)
@pytest.mark.parametrize("walker", sorted(WALKERS_OF_SYNTAX))
def test_every_syntax_walker_covers_every_allowed_syntax_node(walker: str, node: type) -> None:
    assert WALKERS_OF_SYNTAX[walker].covers(node), f"{walker} neither handles nor declines {node}"


@pytest.mark.parametrize("node", SYNTAX_NODES, ids=lambda c: c.__name__)
def test_the_parser_handles_every_syntax_node(node: type) -> None:
    assert _SYNTAX.handles(node)


def test_what_the_fast_readers_decline() -> None:
    assert [c for c in SYNTAX_NODES if not _READ.handles(c)] == []
    assert [c for c in SYNTAX_NODES if not _RATIO.handles(c)] == [ast.Call]
    # their copy of the Piecewise node types (no import of the sympy-loading grammar) is the grammar's
    for table in (_READ, _RATIO):
        assert set(PIECEWISE_SYNTAX) <= set(table.declined())


@pytest.mark.parametrize("node", EVALUATOR_NODES, ids=lambda c: c.__name__)
@pytest.mark.parametrize("walker", sorted(WALKERS_OF_TREES))
def test_every_tree_walker_handles_every_evaluator_node(walker: str, node: type) -> None:
    assert WALKERS_OF_TREES[walker].handles(node), f"{walker} does not handle {node.__name__}"


@pytest.mark.parametrize("node", CONDITION_NODES, ids=lambda c: c.__name__)
def test_constant_bounds_scans_piecewise_conditions(node: type) -> None:
    assert _SCAN.handles(node)


def test_lambertw_is_declined_by_eval_ext_only() -> None:
    w = sympy.LambertW(T + 1)
    assert _ARB_NODES.handles(sympy.LambertW) and not _EXT_NODES.handles(sympy.LambertW)
    ball = ArbFunction(w)(arb(1))
    assert ball.overlaps(arb(str(sympy.LambertW(2).evalf(40))))
    with pytest.raises(UnsupportedExpression, match="LambertW"):
        eval_ext(w, 1, 1)
    # a constant LambertW is no node of t: eval_ext encloses it as a constant
    assert eval_ext(sympy.LambertW(2) + T, 0, 0).lo > Fraction(85, 100)


# --------------------------------------------------------------------------- behaviour, by node

X0 = Fraction(7, 10)
FUNCTION_SAMPLES = [f"{name}(t/3 + 0.2)" for name in SYMPY_FUNCTIONS]
SAMPLES = [
    *FUNCTION_SAMPLES,
    "sqrt(t + 1)",
    "(2*t - 1)**3 / (t + 2)",
    "t**(3/2) - 1/(t + 1)**2",
    "2**t * pi - E",
    "Piecewise((t**2, t < 1/2), (pi*t, t <= 2), (exp(-t), True))",
    "(5 - 0.1)*exp(-0.8*t) + 0.1",
    "t*exp(-t) + 3",
]


def test_the_samples_cover_every_tree_node() -> None:
    seen = {type(n) for text in SAMPLES for n in sympy.preorder_traversal(parse_expression(text))}
    missing = [c.__name__ for c in TREE_NODES if not any(issubclass(s, c) for s in seen)]
    assert missing == []


def _reference(expr: sympy.Expr) -> sympy.Float:
    return sympy.N(expr.xreplace({T: sympy.Rational(X0.numerator, X0.denominator)}), 60)


@pytest.mark.parametrize("text", SAMPLES)
def test_every_walker_agrees_with_evalf(text: str) -> None:
    expr = parse_expression(text)  # TreeWalker
    ref = _reference(expr)
    ref_ball = arb(str(ref))

    ball = ArbFunction(expr)(arb(X0.numerator) / X0.denominator)
    assert ball.overlaps(ref_ball) and ball.rad() < 1e-12

    ext = eval_ext(expr, X0, X0)
    ref_q = Fraction(str(ref))
    slack = Fraction(1, 10**50)
    assert ext.lo - slack <= ref_q <= ext.hi + slack and ext.hi - ext.lo < Fraction(1, 10**12)

    constant = expr.xreplace({T: sympy.Rational(X0.numerator, X0.denominator)})
    enc = ConstantBounds(DEFAULT_LIMITS).scan(constant)
    assert enc is not None
    lo, hi = (Fraction(*to_rational(end)) for end in enc._mpi_)
    assert lo - slack <= ref_q <= hi + slack and hi - lo < Fraction(1, 10**12)


def test_the_time_symbol_is_no_constant() -> None:
    bounds = ConstantBounds(DEFAULT_LIMITS)
    assert bounds.scan(T) is None and bounds.scan(sympy.sin(T) + 1) is None
    assert eval_ext(T, 2, 3).lo == 2 and eval_ext(T, 2, 3).hi == 3


@pytest.mark.parametrize("text", ["(5 - 0.1)*exp(-0.8*t) + 0.1", "t*exp(-t) + 3", "-(t + 2)**2 - 1"])
def test_exp_poly_reader_is_the_parsed_expression(text: str) -> None:
    poly = read_exp_poly(text)
    assert poly is not None
    built = sum(
        (sympy.Rational(c.numerator, c.denominator) * T**k
         * sympy.exp(sympy.Rational(lam.numerator, lam.denominator) * T)
         for (k, lam), c in poly.items()),
        sympy.Integer(0),
    )
    assert sympy.expand(built - parse_expression(text)) == 0


@pytest.mark.parametrize("text", ["(2*t - 1)**3 / (t + 2)", "-t/(t**2 + 1) + 0.5", "+t**-2"])
def test_rational_reader_is_the_parsed_expression(text: str) -> None:
    ratio = read_rational(text)
    assert ratio is not None
    num, den = ratio
    at = sympy.Rational(X0.numerator, X0.denominator)
    value = sum(c * X0**i for i, c in enumerate(num)) / sum(c * X0**i for i, c in enumerate(den))
    exact = parse_expression(text).xreplace({T: at})
    assert sympy.Rational(value.numerator, value.denominator) == exact


def test_the_fast_readers_leave_what_they_decline_to_the_parser() -> None:
    assert read_rational("exp(t)") is None and read_exp_poly("sin(t)") is None
    assert read_exp_poly("Piecewise((1, t < 1), (2, True))") is None
    assert read_exp_poly("t if t else 1") is None and read_rational("[t]") is None
