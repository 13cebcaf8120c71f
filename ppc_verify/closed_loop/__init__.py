"""The closed loop of protocol (u1), defined once (docs/theory.md, "The system and the protocol").

The normalized errors, the transformation ε with its Jacobian J, the per-edge force ``J(ŝ)ε(ŝ)``
and its slope, and the right-hand side ``ẋ = v, v̇ = u`` are written here once, over an
`Arithmetic`: plain floats (`FLOAT`), numpy arrays (`NUMPY`) and outward-rounded arb balls
(`ARB`, python-flint) evaluate the same formulas. The simulator's vectorized paths and the
compiled kernels call `log_force` and `log_force_slope` (plain functions numba compiles) or
`log_force_inplace` (numpy, in place), or are copies that tests/test_closed_loop_copies.py pins to
this definition. `log_force_inplace` is loaded on first use (it imports numpy).
"""

from typing import TYPE_CHECKING

from .._lazy import lazy_getattr
from ._arithmetic import ARB as ARB
from ._arithmetic import FLOAT as FLOAT
from ._arithmetic import NUMPY as NUMPY
from ._arithmetic import Arithmetic as Arithmetic
from ._formulas import SATURATION as SATURATION
from ._formulas import SLOPE_SATURATION as SLOPE_SATURATION
from ._formulas import log_force as log_force
from ._formulas import log_force_slope as log_force_slope
from ._formulas import saturate as saturate
from ._protocol import ClosedLoop as ClosedLoop
from ._protocol import edge_force as edge_force
from ._protocol import edge_force_slope as edge_force_slope
from ._transformation import LOG as LOG
from ._transformation import RATIONAL as RATIONAL
from ._transformation import TAN as TAN
from ._transformation import TRANSFORMATIONS as TRANSFORMATIONS
from ._transformation import ExpressionTransformation as ExpressionTransformation
from ._transformation import Transformation as Transformation
from ._transformation import transformation_of as transformation_of

if TYPE_CHECKING:
    from ._inplace import log_force_inplace as log_force_inplace

__all__ = [
    "transformation_of",
    "ARB",
    "FLOAT",
    "LOG",
    "NUMPY",
    "RATIONAL",
    "SATURATION",
    "SLOPE_SATURATION",
    "TAN",
    "TRANSFORMATIONS",
    "Arithmetic",
    "ClosedLoop",
    "ExpressionTransformation",
    "Transformation",
    "edge_force",
    "edge_force_slope",
    "log_force",
    "log_force_inplace",
    "log_force_slope",
    "saturate",
]


# numpy is imported with `log_force_inplace`, not with the package
_LAZY = {"log_force_inplace": "._inplace"}
__getattr__ = lazy_getattr(__name__, _LAZY, globals())
