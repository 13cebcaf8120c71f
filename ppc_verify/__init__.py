"""ppc-verify: exact verification of prescribed-performance consensus designs against
Theorem 1 of Hou & Cheng (2024).

```python
import ppc_verify as pv
design = pv.load_design("design.json")
report = pv.check(design)
bound = pv.alpha_bar("4.9*exp(-1.5*t) + 0.1")
```
"""

from __future__ import annotations

__version__ = "0.1.0"

from ._alpha import AlphaBar as AlphaBar
from ._alpha import alpha_bar as alpha_bar
from ._check import check as check
from ._check import check_file as check_file
from ._design import Design as Design
from ._design import load_design as load_design
from ._errors import BudgetExceeded as BudgetExceeded
from ._errors import ExpressionError as ExpressionError
from ._errors import InputError as InputError
from ._errors import PPCVerifyError as PPCVerifyError
from ._errors import Problem as Problem
from ._report import CheckReport as CheckReport

__all__ = [
    "AlphaBar",
    "BudgetExceeded",
    "CheckReport",
    "Design",
    "ExpressionError",
    "InputError",
    "PPCVerifyError",
    "Problem",
    "alpha_bar",
    "check",
    "check_file",
    "load_design",
]
