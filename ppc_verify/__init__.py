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

from ._errors import BudgetExceeded as BudgetExceeded
from ._errors import ExpressionError as ExpressionError
from ._errors import InputError as InputError
from ._errors import OutputError as OutputError
from ._errors import PPCVerifyError as PPCVerifyError
from ._errors import Problem as Problem
from ._version import __version__ as __version__
from .design._model import Design as Design
from .design._model import load_design as load_design

if TYPE_CHECKING:  # the lazily loaded names below, for type checkers
    from .bounds._alpha import AlphaBar as AlphaBar
    from .bounds._alpha import alpha_bar as alpha_bar
    from .bounds._extremum import Extremum as Extremum
    from .bounds._extremum import extremum as extremum
    from .bounds._extremum import f1_infimum as f1_infimum
    from .bounds._extremum import nonpositive_set as nonpositive_set
    from .falsification._search import FalsifyResult as FalsifyResult
    from .falsification._search import Found as Found
    from .falsification._search import Progress as Progress
    from .falsification._search import RegionResult as RegionResult
    from .falsification._search import falsify as falsify
    from .falsification._search import find_region as find_region
    from .proof._prove import prove as prove
    from .proof._result import ProofResult as ProofResult
    from .report._check_report import CheckReport as CheckReport
    from .report._check_report import CompatibilityReport as CompatibilityReport
    from .report._plot import plot_simulation as plot_simulation
    from .simulation._batch import simulate_batch as simulate_batch
    from .simulation._results import SimulationResult as SimulationResult
    from .simulation._results import ValidationOutcome as ValidationOutcome
    from .simulation._simulation import simulate as simulate
    from .simulation._simulation import validate as validate
    from .synthesis._result import Certificate as Certificate
    from .synthesis._search import Synthesis as Synthesis
    from .synthesis._search import search as synthesize_validated
    from .synthesis._synthesis import synthesize as synthesize
    from .theorem._compatibility import compatibility as compatibility
    from .verdict._check import check as check
    from .verdict._check import check_file as check_file

_LAZY = {
    # loaded on first use, so that `simulate` does not pay for the ᾱ engine and synthesis
    "AlphaBar": (".bounds._alpha", "AlphaBar"),
    "alpha_bar": (".bounds._alpha", "alpha_bar"),
    "check": (".verdict._check", "check"),
    "check_file": (".verdict._check", "check_file"),
    "compatibility": (".theorem._compatibility", "compatibility"),
    "CheckReport": (".report._check_report", "CheckReport"),
    "CompatibilityReport": (".report._check_report", "CompatibilityReport"),
    "Extremum": (".bounds._extremum", "Extremum"),
    "extremum": (".bounds._extremum", "extremum"),
    "f1_infimum": (".bounds._extremum", "f1_infimum"),
    "nonpositive_set": (".bounds._extremum", "nonpositive_set"),
    # matplotlib loads only when a plot is drawn
    "plot_simulation": (".report._plot", "plot_simulation"),
    "Certificate": (".synthesis._result", "Certificate"),
    "synthesize": (".synthesis._synthesis", "synthesize"),
    "Synthesis": (".synthesis._search", "Synthesis"),
    "synthesize_validated": (".synthesis._search", "search"),
    # numpy/scipy load only when the simulation is used
    "simulate": (".simulation._simulation", "simulate"),
    "validate": (".simulation._simulation", "validate"),
    "SimulationResult": (".simulation._results", "SimulationResult"),
    "ValidationOutcome": (".simulation._results", "ValidationOutcome"),
    "simulate_batch": (".simulation._batch", "simulate_batch"),
    "falsify": (".falsification._search", "falsify"),
    "find_region": (".falsification._search", "find_region"),
    "FalsifyResult": (".falsification._search", "FalsifyResult"),
    "Found": (".falsification._search", "Found"),
    "Progress": (".falsification._search", "Progress"),
    "RegionResult": (".falsification._search", "RegionResult"),
    # the prover (python-flint's arb) loads only when a proof is asked for
    "prove": (".proof._prove", "prove"),
    "ProofResult": (".proof._result", "ProofResult"),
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
    "Found",
    "ExpressionError",
    "Extremum",
    "InputError",
    "OutputError",
    "PPCVerifyError",
    "Problem",
    "Progress",
    "ProofResult",
    "RegionResult",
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
    "prove",
    "simulate",
    "simulate_batch",
    "synthesize",
    "synthesize_validated",
    "validate",
]
