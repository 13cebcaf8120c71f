"""ppc-verify: exact verification of prescribed-performance consensus designs against
Theorem 1 of Hou & Cheng (2024).

```python
import ppc_verify as pv
design = pv.load_design("design.json")
report = pv.check(design)
bound = pv.alpha_bar("4.9*exp(-1.5*t) + 0.1")
cert = pv.synthesize(design, fixed={"phi": 1}, objective="max-margin")
result = pv.simulate(design)
results = pv.simulate_batch(design, [(x1, v1), (x2, v2)])
found = pv.falsify(design, budget=10)
```
"""

from __future__ import annotations

from typing import TYPE_CHECKING

__version__ = "0.1.0"

from ._design import Design as Design
from ._design import load_design as load_design
from ._errors import BudgetExceeded as BudgetExceeded
from ._errors import ExpressionError as ExpressionError
from ._errors import InputError as InputError
from ._errors import OutputError as OutputError
from ._errors import PPCVerifyError as PPCVerifyError
from ._errors import Problem as Problem

if TYPE_CHECKING:  # the lazily loaded names below, for type checkers
    from ._alpha import AlphaBar as AlphaBar
    from ._alpha import alpha_bar as alpha_bar
    from ._check import check as check
    from ._check import check_file as check_file
    from ._compatibility import compatibility as compatibility
    from ._extremum import Extremum as Extremum
    from ._extremum import extremum as extremum
    from ._extremum import f1_infimum as f1_infimum
    from ._extremum import nonpositive_set as nonpositive_set
    from ._falsify import FalsifyResult as FalsifyResult
    from ._falsify import falsify as falsify
    from ._falsify import find_region as find_region
    from ._plot import plot_simulation as plot_simulation
    from ._report import CheckReport as CheckReport
    from ._report import CompatibilityReport as CompatibilityReport
    from ._simulation import SimulationResult as SimulationResult
    from ._simulation import ValidationOutcome as ValidationOutcome
    from ._simulation import simulate as simulate
    from ._simulation import validate as validate
    from ._simulation_batch import simulate_batch as simulate_batch
    from ._synthesis import Certificate as Certificate
    from ._synthesis import synthesize as synthesize
    from ._synthesis_search import Synthesis as Synthesis
    from ._synthesis_search import search as synthesize_validated

_LAZY = {
    # loaded on first use, so that `simulate` does not pay for the ᾱ engine and synthesis
    "AlphaBar": ("._alpha", "AlphaBar"),
    "alpha_bar": ("._alpha", "alpha_bar"),
    "check": ("._check", "check"),
    "check_file": ("._check", "check_file"),
    "compatibility": ("._compatibility", "compatibility"),
    "CheckReport": ("._report", "CheckReport"),
    "CompatibilityReport": ("._report", "CompatibilityReport"),
    "Extremum": ("._extremum", "Extremum"),
    "extremum": ("._extremum", "extremum"),
    "f1_infimum": ("._extremum", "f1_infimum"),
    "nonpositive_set": ("._extremum", "nonpositive_set"),
    # matplotlib loads only when a plot is drawn
    "plot_simulation": ("._plot", "plot_simulation"),
    "Certificate": ("._synthesis", "Certificate"),
    "synthesize": ("._synthesis", "synthesize"),
    "Synthesis": ("._synthesis_search", "Synthesis"),
    "synthesize_validated": ("._synthesis_search", "search"),
    # numpy/scipy load only when the simulation is used
    "simulate": ("._simulation", "simulate"),
    "validate": ("._simulation", "validate"),
    "SimulationResult": ("._simulation", "SimulationResult"),
    "ValidationOutcome": ("._simulation", "ValidationOutcome"),
    "simulate_batch": ("._simulation_batch", "simulate_batch"),
    "falsify": ("._falsify", "falsify"),
    "find_region": ("._falsify", "find_region"),
    "FalsifyResult": ("._falsify", "FalsifyResult"),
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
    "FalsifyResult",
    "ExpressionError",
    "Extremum",
    "InputError",
    "OutputError",
    "PPCVerifyError",
    "Problem",
    "SimulationResult",
    "Synthesis",
    "ValidationOutcome",
    "alpha_bar",
    "check",
    "check_file",
    "compatibility",
    "falsify",
    "find_region",
    "extremum",
    "f1_infimum",
    "load_design",
    "nonpositive_set",
    "plot_simulation",
    "simulate",
    "simulate_batch",
    "synthesize",
    "synthesize_validated",
    "validate",
]
