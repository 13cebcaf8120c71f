"""The one door from the prover into the bounds engine (`ppc_verify.bounds`): the arb-ball
evaluator of expression trees, its `Undefined` signal, and exact rationals as balls.

Everything the prover takes from `ppc_verify.bounds` is imported here, so that a rename there is
a one-line change here."""

from ..bounds._arb_eval import ArbFunction as ArbFunction
from ..bounds._balls import fraction_to_arb as fraction_to_arb
from ..bounds._expression_nodes import Undefined as Undefined
from ..bounds._expression_nodes import UnsupportedExpression as UnsupportedExpression

__all__ = ["ArbFunction", "Undefined", "UnsupportedExpression", "fraction_to_arb"]
