"""The closed loop of protocol (u1), defined once (docs/theory.md, "The system and the protocol").

The normalized errors, the transformation ε with its Jacobian J, the per-edge force ``J(ŝ)ε(ŝ)``
and its slope, and the right-hand side ``ẋ = v, v̇ = u`` are written here once, over an
`Arithmetic`: plain floats (`FLOAT`), numpy arrays (`NUMPY`) and outward-rounded arb balls
(`ARB`, python-flint) evaluate the same formulas. The simulator's vectorized paths and the
compiled kernels are copies that the tests pin to this definition.
"""

from ._arithmetic import ARB as ARB
from ._arithmetic import FLOAT as FLOAT
from ._arithmetic import NUMPY as NUMPY
from ._arithmetic import Arithmetic as Arithmetic
from ._protocol import ClosedLoop as ClosedLoop
from ._protocol import edge_force as edge_force
from ._protocol import edge_force_slope as edge_force_slope
from ._transformation import LOG as LOG
from ._transformation import TRANSFORMATIONS as TRANSFORMATIONS
from ._transformation import Transformation as Transformation

__all__ = [
    "ARB",
    "FLOAT",
    "LOG",
    "NUMPY",
    "TRANSFORMATIONS",
    "Arithmetic",
    "ClosedLoop",
    "Transformation",
    "edge_force",
    "edge_force_slope",
]
