"""The rigorous bounds engine: ᾱ = sup α(t) and the sup / inf of any expression in t, by closed forms,
exact rational routes, the symbolic route and interval branch-and-bound (docs/theory.md, "ᾱ").

This is the engine's face: the rest of the package and the tests import these names from
``ppc_verify.bounds``, never from its private modules. Every name loads on first use (sympy and
flint stay unloaded until a route needs them).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_getattr

if TYPE_CHECKING:  # the lazily loaded names below, for type checkers
    from .._budget import Deadline as Deadline
    from .._budget import time_limit as time_limit
    from ._alpha_result import AlphaBar as AlphaBar
    from ._alpha_result import alpha_bar_exponential as alpha_bar_exponential
    from ._alpha_result import combine_max as combine_max
    from ._arb_eval import ArbFunction as ArbFunction
    from ._arb_eval import const_arb as const_arb
    from ._arb_eval import sign_of_constant as sign_of_constant
    from ._branch_and_bound import SignSearch as SignSearch
    from ._branch_and_bound import sign_search as sign_search
    from ._closed_forms import recognized_exponential as recognized_exponential
    from ._closed_forms import value_at_zero as value_at_zero
    from ._entry_points import alpha_bar as alpha_bar
    from ._entry_points import alpha_bar_expression as alpha_bar_expression
    from ._expression_nodes import T as T
    from ._expression_nodes import Undefined as Undefined
    from ._expression_nodes import UnsupportedExpression as UnsupportedExpression
    from ._ext_interval import ExtInterval as ExtInterval
    from ._ext_interval import eval_ext as eval_ext
    from ._extremum import Extremum as Extremum
    from ._extremum import extremum as extremum
    from ._extremum import f1_infimum as f1_infimum
    from ._extremum import nonpositive_set as nonpositive_set
    from ._flint_exact import arb_to_fraction as arb_to_fraction
    from ._flint_exact import fraction_to_arb as fraction_to_arb
    from ._flint_exact import working_precision as working_precision
    from ._outcomes import Failure as Failure
    from ._outcomes import Outcome as Outcome
    from ._outcomes import failure as failure

_LAZY = {
    "AlphaBar": "._alpha_result",
    "alpha_bar_exponential": "._alpha_result",
    "combine_max": "._alpha_result",
    "ArbFunction": "._arb_eval",
    "const_arb": "._arb_eval",
    "sign_of_constant": "._arb_eval",
    "SignSearch": "._branch_and_bound",
    "sign_search": "._branch_and_bound",
    "recognized_exponential": "._closed_forms",
    "value_at_zero": "._closed_forms",
    "alpha_bar": "._entry_points",
    "alpha_bar_expression": "._entry_points",
    "T": "._expression_nodes",
    "Undefined": "._expression_nodes",
    "UnsupportedExpression": "._expression_nodes",
    "ExtInterval": "._ext_interval",
    "eval_ext": "._ext_interval",
    "Extremum": "._extremum",
    "extremum": "._extremum",
    "f1_infimum": "._extremum",
    "nonpositive_set": "._extremum",
    "arb_to_fraction": "._flint_exact",
    "fraction_to_arb": "._flint_exact",
    "working_precision": "._flint_exact",
    "Failure": "._outcomes",
    "Outcome": "._outcomes",
    "failure": "._outcomes",
    "Deadline": ".._budget",
    "time_limit": ".._budget",
}

__all__ = sorted(_LAZY)


__getattr__ = lazy_getattr(__name__, _LAZY, globals())
