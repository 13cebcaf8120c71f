"""ppc-verify: exact verification of prescribed-performance consensus designs against
Theorem 1 of Hou & Cheng (2024).

```python
import ppc_verify as pv
design = pv.load_design("design.json")
report = pv.check(design)
bound = pv.alpha_bar("4.9*exp(-1.5*t) + 0.1")
cert = pv.synthesize(design, fixed={"phi": 1}, objective="max-margin")
result = pv.simulate(design)
```
"""

from __future__ import annotations

__version__ = "0.1.0"

from ._alpha import AlphaBar as AlphaBar
from ._alpha import alpha_bar as alpha_bar
from ._check import check as check
from ._check import check_file as check_file
from ._compatibility import compatibility as compatibility
from ._design import Design as Design
from ._design import load_design as load_design
from ._errors import BudgetExceeded as BudgetExceeded
from ._errors import ExpressionError as ExpressionError
from ._errors import InputError as InputError
from ._errors import PPCVerifyError as PPCVerifyError
from ._errors import Problem as Problem
from ._extremum import Extremum as Extremum
from ._extremum import extremum as extremum
from ._extremum import f1_infimum as f1_infimum
from ._report import CheckReport as CheckReport
from ._report import CompatibilityReport as CompatibilityReport
from ._synthesis import Certificate as Certificate
from ._synthesis import synthesize as synthesize

_LAZY = {
    # numpy/scipy load only when the simulation is used
    "simulate": ("._simulation", "simulate"),
    "validate": ("._simulation", "validate"),
    "SimulationResult": ("._simulation", "SimulationResult"),
    "ValidationOutcome": ("._simulation", "ValidationOutcome"),
}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        from importlib import import_module

        module, attribute = _LAZY[name]
        value = getattr(import_module(module, __name__), attribute)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'ppc_verify' has no attribute {name!r}")

__all__ = [
    "AlphaBar",
    "BudgetExceeded",
    "Certificate",
    "CheckReport",
    "CompatibilityReport",
    "Design",
    "ExpressionError",
    "Extremum",
    "InputError",
    "PPCVerifyError",
    "Problem",
    "SimulationResult",
    "ValidationOutcome",
    "alpha_bar",
    "check",
    "check_file",
    "compatibility",
    "extremum",
    "f1_infimum",
    "load_design",
    "simulate",
    "synthesize",
    "validate",
]
