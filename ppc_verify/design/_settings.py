"""The gains, the claimed ᾱ bounds and the validation-simulation settings of a design file.

See docs/design-format.md.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Annotated, Literal

from pydantic import Field, StrictInt, model_validator

from .._limits import MAX_SAMPLES
from ._fields import Exact, StrictModel
from ._gain_names import GAIN_NAMES

__all__ = [
    "DEFAULT_ATOL",
    "DEFAULT_HORIZON",
    "DEFAULT_MAX_STEPS",
    "DEFAULT_RTOL",
    "DEFAULT_SAMPLES",
    "DEFAULT_WALL_TIME",
    "DEFAULT_CONSENSUS_TOLERANCE",
    "AlphaBarClaim",
    "ConsensusSettings",
    "ControlLimits",
    "Gains",
    "Method",
    "SimulationSettings",
]


class Gains(StrictModel):
    """The gains of Theorem 1; any subset may be given (``check`` needs the required ones)."""

    h1: Exact | None = None
    h2: Exact | None = None
    h3: Exact | None = None
    h4: Exact | None = None
    h5: Exact | None = None
    h6: Exact | None = None
    a1: Exact | None = None
    a2: Exact | None = None
    a3: Exact | None = None
    a4: Exact | None = None
    a5: Exact | None = None
    phi: Exact | None = None

    def given(self) -> dict[str, Fraction]:
        """The gains that are set, by name."""
        return {n: v for n in GAIN_NAMES if (v := getattr(self, n)) is not None}


class AlphaBarClaim(StrictModel):
    """The designer's claimed bounds ᾱ_y, ᾱ_z; each must be ≥ the true supremum."""

    y: Exact | None = None
    z: Exact | None = None


DEFAULT_HORIZON = Fraction(5)
DEFAULT_SAMPLES = 8
DEFAULT_RTOL = Fraction(1, 10**8)
DEFAULT_ATOL = Fraction(1, 10**10)
DEFAULT_MAX_STEPS = 200_000
"""Accepted steps over the whole horizon (all segments together)."""
DEFAULT_WALL_TIME = Fraction(120)
"""Seconds for one ``simulate`` call (``validate`` shares it between its runs)."""
Method = Literal["auto", "LSODA", "BDF", "Radau", "RK45", "RK23", "DOP853"]
"""The integration methods: ``auto`` or one of scipy's (docs/design-format.md)."""


DEFAULT_CONSENSUS_TOLERANCE = Fraction(1, 1000)
"""The consensus tolerance when ``simulation.consensus`` gives none (reported, not judged)."""


class ConsensusSettings(StrictModel):
    """``simulation.consensus``: the tolerance of the disagreement over all agents, and whether
    the design requires consensus within the horizon (docs/design-format.md)."""

    tolerance: Exact = DEFAULT_CONSENSUS_TOLERANCE
    require: bool = False

    @model_validator(mode="after")
    def _positive_tolerance(self) -> ConsensusSettings:
        if self.tolerance <= 0:
            raise ValueError("simulation.consensus.tolerance must be > 0")
        return self


class ControlLimits(StrictModel):
    """``limits``: the largest admissible ``|u_i,k(t)|`` of every agent and coordinate."""

    u_max: Exact

    @model_validator(mode="after")
    def _positive_limit(self) -> ControlLimits:
        if self.u_max <= 0:
            raise ValueError("limits.u_max must be > 0")
        return self


class SimulationSettings(StrictModel):
    """Settings of the validation simulation (docs/design-format.md)."""

    horizon: Exact = DEFAULT_HORIZON
    samples: Annotated[StrictInt, Field(ge=1, le=MAX_SAMPLES)] = DEFAULT_SAMPLES
    seed: Annotated[StrictInt, Field(ge=0, le=2**63 - 1)] = 0
    # integrator settings (ppc_verify.simulation._settings): tolerances, scipy method, work budget
    rtol: Exact = DEFAULT_RTOL
    atol: Exact = DEFAULT_ATOL
    method: Method = "auto"
    max_steps: Annotated[StrictInt, Field(ge=1, le=10**9)] = DEFAULT_MAX_STEPS
    wall_time: Exact = DEFAULT_WALL_TIME
    """Seconds for the whole validation (all runs)."""
    consensus: ConsensusSettings | None = None
    """The consensus tolerance and requirement (None: the default tolerance, not required)."""

    @model_validator(mode="after")
    def _positive_settings(self) -> SimulationSettings:
        for name in ("rtol", "atol", "wall_time"):
            if getattr(self, name) <= 0:
                raise ValueError(f"simulation.{name} must be > 0")
        if self.rtol >= 1:
            raise ValueError("simulation.rtol must be < 1")
        return self
