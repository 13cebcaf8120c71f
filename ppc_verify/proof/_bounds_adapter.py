"""The one door from the prover into the bounds engine (`ppc_verify.bounds`): the arb-ball
evaluator of expression trees, its `Undefined` signal, and exact rationals as balls.

Everything the prover takes from `ppc_verify.bounds` is imported here, through its face, so that a
change there is a one-line change here."""

from ..bounds import ArbFunction as ArbFunction
from ..bounds import Undefined as Undefined
from ..bounds import UnsupportedExpression as UnsupportedExpression
from ..bounds import fraction_to_arb as fraction_to_arb

__all__ = ["ArbFunction", "Undefined", "UnsupportedExpression", "fraction_to_arb"]
