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

from ._display import install_loader as _install_loader
from ._errors import BudgetExceeded as BudgetExceeded
from ._errors import ExpressionError as ExpressionError
from ._errors import InputError as InputError
from ._errors import OutputError as OutputError
from ._errors import PPCVerifyError as PPCVerifyError
from ._errors import Problem as Problem
from ._lazy import lazy_getattr
from ._version import __version__ as __version__
from .design import Design as Design
from .design import load_design as load_design

if TYPE_CHECKING:  # the lazily loaded names below, for type checkers
    from ._check_report import CheckReport as CheckReport
    from ._check_report import CompatibilityReport as CompatibilityReport
    from .bounds import AlphaBar as AlphaBar
    from .bounds import Extremum as Extremum
    from .bounds import alpha_bar as alpha_bar
    from .bounds import extremum as extremum
    from .bounds import f1_infimum as f1_infimum
    from .bounds import nonpositive_set as nonpositive_set
    from .falsification import FalsifyResult as FalsifyResult
    from .falsification import Found as Found
    from .falsification import Progress as Progress
    from .falsification import RegionResult as RegionResult
    from .falsification import falsify as falsify
    from .falsification import find_region as find_region
    from .proof import ProofResult as ProofResult
    from .proof import prove as prove
    from .report import plot_simulation as plot_simulation
    from .simulation import SimulationResult as SimulationResult
    from .simulation import ValidationOutcome as ValidationOutcome
    from .simulation import simulate as simulate
    from .simulation import simulate_batch as simulate_batch
    from .simulation import validate as validate
    from .synthesis import Certificate as Certificate
    from .synthesis import Synthesis as Synthesis
    from .synthesis import search as synthesize_validated
    from .synthesis import synthesize as synthesize
    from .theorem import compatibility as compatibility
    from .verdict import check as check
    from .verdict import check_file as check_file



def _load_renderers() -> None:
    """The notebook renderers of results, registered by report/ (see `ppc_verify._display`)."""
    from .report import _notebook  # noqa: F401 - importing it registers them


_install_loader(_load_renderers)

_LAZY = {
    # loaded on first use, so that `simulate` does not pay for the ᾱ engine and synthesis
    "AlphaBar": (".bounds", "AlphaBar"),
    "alpha_bar": (".bounds", "alpha_bar"),
    "check": (".verdict", "check"),
    "check_file": (".verdict", "check_file"),
    "compatibility": (".theorem", "compatibility"),
    "CheckReport": ("._check_report", "CheckReport"),
    "CompatibilityReport": ("._check_report", "CompatibilityReport"),
    "Extremum": (".bounds", "Extremum"),
    "extremum": (".bounds", "extremum"),
    "f1_infimum": (".bounds", "f1_infimum"),
    "nonpositive_set": (".bounds", "nonpositive_set"),
    # matplotlib loads only when a plot is drawn
    "plot_simulation": (".report", "plot_simulation"),
    "Certificate": (".synthesis", "Certificate"),
    "synthesize": (".synthesis", "synthesize"),
    "Synthesis": (".synthesis", "Synthesis"),
    "synthesize_validated": (".synthesis", "search"),
    # numpy/scipy load only when the simulation is used
    "simulate": (".simulation", "simulate"),
    "validate": (".simulation", "validate"),
    "SimulationResult": (".simulation", "SimulationResult"),
    "ValidationOutcome": (".simulation", "ValidationOutcome"),
    "simulate_batch": (".simulation", "simulate_batch"),
    "falsify": (".falsification", "falsify"),
    "find_region": (".falsification", "find_region"),
    "FalsifyResult": (".falsification", "FalsifyResult"),
    "Found": (".falsification", "Found"),
    "Progress": (".falsification", "Progress"),
    "RegionResult": (".falsification", "RegionResult"),
    # the prover (python-flint's arb) loads only when a proof is asked for
    "prove": (".proof", "prove"),
    "ProofResult": (".proof", "ProofResult"),
}


__getattr__ = lazy_getattr(__name__, _LAZY, globals())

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
