"""ᾱ = sup_{t ≥ 0} α(t), α(t) = −ρ'/ρ(t): exact where possible, rigorously enclosed otherwise.

The entry points of the bounds engine. Routes, one contract (`AlphaBar`, in ``_alpha_result``), tried
in this order (see docs/theory.md, "Computing ᾱ"):

* **closed form** — the exponential family, also read from an expression's text, exact rational
  arithmetic, no sympy (``_alpha_result``, ``_closed_forms``);
* **exact rational** — (piecewise) rational ρ: real roots isolated with python-flint, no tail
  (``_exact_routes``, ``_flint_exact``);
* **numeric** — branch-and-bound with arb balls on ``[0, T]`` (``_branch_and_bound``) plus a
  proof for the tail ``t ≥ T`` by sign arguments and half-infinite interval arithmetic
  (``_tail``, ``_tail_sign``, ``_ext_interval``);
* **symbolic** — sympy's critical points and limit, for an exact form of the value; accepted only
  when the numeric route proves it (``_symbolic``; an unproven candidate is never a bound).

Validity of ρ (defined, C¹ at Piecewise breaks, ``ρ > 0``, ``inf ρ > 0``) is always proven
rigorously, whatever the route (``_validity``); a failure is an outcome (``problem``), never a
guess. ``_route_order`` runs the routes over the shared state of ``_pieces``. This module
imports no sympy: the closed forms stay fast.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

from .._budget import SYMBOLIC_BUDGET_SECONDS, Deadline, time_limit
from .._errors import BudgetExceeded, InputError
from ._alpha_result import AlphaBar as AlphaBar
from ._alpha_result import alpha_bar_exponential as alpha_bar_exponential
from ._alpha_result import combine_max as combine_max
from ._alpha_result import invalid_bar

if TYPE_CHECKING:
    import sympy

    from ._route_order import Route

__all__ = [
    "AlphaBar",
    "alpha_bar",
    "alpha_bar_exponential",
    "alpha_bar_expression",
    "combine_max",
]


def alpha_bar_expression(
    expr: sympy.Expr | str, *, budget_seconds: float = SYMBOLIC_BUDGET_SECONDS, route: Route = "auto"
) -> AlphaBar:
    """ᾱ of an arbitrary expression ρ(t) (see docs/theory.md, "Computing ᾱ").

    Parameters
    ----------
    expr
        A sympy expression in the shared symbol ``t``, or a string (parsed safely, never
        evaluated).
    budget_seconds
        Time budget of the whole computation.
    route
        ``"auto"`` (exact routes first, then branch-and-bound, sympy for an exact form),
        ``"symbolic"`` (sympy's candidate, proven by the branch-and-bound; fails rather than fall
        back to an enclosure) or ``"numeric"`` (branch-and-bound only).

    Returns
    -------
    AlphaBar
        Certified bounds, or ``problem`` set. A candidate that is not proven is never returned as
        a bound; a hard or invalid ρ is an outcome in ``problem``, not an exception.

    Raises
    ------
    ValueError
        ``route`` is not one of the three names.
    InputError
        The expression depends on a symbol other than ``t``, or its text does not parse.
    """
    if route not in ("auto", "symbolic", "numeric"):
        raise ValueError(f"route must be 'auto', 'symbolic' or 'numeric', not {route!r}")
    if isinstance(expr, str) and route == "auto":
        from ._closed_forms import read_rational
        from ._exact_routes import rational_from_text, recognized

        fast = recognized(expr)
        if fast is not None:
            return fast
        ratio = read_rational(expr)
        bar = None if ratio is None else rational_from_text(ratio)
        if bar is not None:
            return bar
    if isinstance(expr, str):
        from ..expressions import parse_expression

        expr = parse_expression(expr)
    from ._pieces import prepare_expr
    from ._route_order import run

    e = prepare_expr(expr)
    deadline = Deadline(budget_seconds)
    try:
        with time_limit(budget_seconds + 0.5, "alpha_bar"):
            return run(e, deadline, route, budget_seconds)
    except BudgetExceeded as exc:
        return invalid_bar(
            f"could not be proven within the time budget of {budget_seconds:g} s ({exc})",
            "time budget exhausted",
        )
    except InputError:
        raise
    except (RecursionError, MemoryError, ArithmeticError, ValueError, TypeError, KeyError) as exc:
        # sympy (or flint) failing on odd input: an outcome on the safe side, not a traceback
        return invalid_bar(
            f"could not analyse rho ({type(exc).__name__}: {str(exc)[:200]})", "internal error"
        )


def alpha_bar(spec: Any, *, budget_seconds: float = SYMBOLIC_BUDGET_SECONDS) -> AlphaBar:
    """ᾱ = sup_{t ≥ 0} −ρ'(t)/ρ(t) of a performance specification.

    See docs/api.md, "pv.alpha_bar: ᾱ of a performance function".

    Parameters
    ----------
    spec
        An expression string (parsed safely), a sympy expression, or an object/mapping with
        ``family == "exponential"`` and ``rho0, rho_inf, rate`` (closed form, no sympy), or with
        ``expr`` (a string).
    budget_seconds
        Time budget for an expression.

    Returns
    -------
    AlphaBar
        The certified result (see `alpha_bar_expression`).

    Raises
    ------
    TypeError
        ``spec`` is none of the above.
    """
    get: Callable[[str], Any]
    if isinstance(spec, Mapping):
        get = spec.get
    else:

        def get(name: str) -> Any:
            return getattr(spec, name, None)

    if isinstance(spec, str):
        return alpha_bar_expression(spec, budget_seconds=budget_seconds)
    if get("family") == "exponential":
        return alpha_bar_exponential(get("rho0"), get("rho_inf"), get("rate"))
    text = get("expr")
    if isinstance(text, str):
        return alpha_bar_expression(text, budget_seconds=budget_seconds)
    import sympy

    if isinstance(spec, sympy.Basic):
        return alpha_bar_expression(spec, budget_seconds=budget_seconds)
    raise TypeError(f"cannot compute alpha_bar of {type(spec).__name__}: {spec!r}")
