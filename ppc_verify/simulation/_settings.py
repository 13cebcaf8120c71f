"""The simulation's settings: integration methods, ``method="auto"``, and the options of
`ppc_verify.simulation._simulation.simulate` resolved against ``design.simulation``.

The defaults (tolerances, step and time budgets) are the design model's
(`ppc_verify.design._settings`, docs/design-format.md); here they become floats.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import TYPE_CHECKING, Any, get_args

from .._errors import InputError
from ..design import Design
from ..design import SimulationMethod as Method
from ._dopri import DOP853, DormandPrince

if TYPE_CHECKING:
    from scipy.integrate import OdeSolver

__all__ = ["DEFAULT_BREACH_MARGIN", "resolve_settings"]

DEFAULT_BREACH_MARGIN = 1e-6
"""``|ŝ| ≥ 1 − breach_margin`` inside a segment counts as leaving the funnel. It must stay well
above what the tolerances resolve (``(rtol |x| + atol)/ρ``): closer to the boundary an integrator
cannot tell a trajectory that touches it from one that does not, and stalls."""
_AUTO_LSODA_MAX_STATES = 200
"""``method="auto"``: LSODA (dense analytic Jacobian) up to this many states (2 · agents ·
dimension); above, an explicit method (RK45, or DOP853 from `_AUTO_DOP853_MIN_STATES`),
switching to BDF with the sparse analytic Jacobian in a segment that turns out stiff."""
_AUTO_DOP853_MIN_STATES = 2_000
"""``method="auto"``: DOP853 instead of RK45 from this many states: at rtol 1e-8 it needs ≈ 30 %
fewer evaluations and a third of the steps (docs/performance.md, 'Large designs'); the designs
below keep RK45, and their results."""
_SWITCH = "+"
"""Joins the primary and the fallback method of ``auto`` (``"RK45+BDF"``)."""

_METHODS = tuple(m for m in get_args(Method) if m != "auto")
_IMPLICIT = {"BDF", "Radau", "LSODA"}
_OWN_STEPPERS: dict[str, type[DormandPrince] | type[DOP853]] = {"RK45": DormandPrince, "DOP853": DOP853}
_OWN_STEPPER_OPTIONS = {"first_step", "max_step"}
"""``RK45`` and ``DOP853`` are `ppc_verify.simulation._dopri`'s (the same steps as scipy's) unless other
solver options are given; the other methods are scipy's, imported when first used."""


def _solver_class(method: str) -> type[OdeSolver]:
    """scipy's ``OdeSolver`` class for ``method`` (``scipy.integrate`` costs ≈ 0.2 s to import)."""
    import scipy.integrate

    solver: type[OdeSolver] = getattr(scipy.integrate, method)
    return solver


def _float_of(value: Any, path: str) -> float:
    """``float(value)``, or an :class:`InputError` at ``path`` when it is beyond the float range."""
    try:
        return float(value)
    except OverflowError:
        raise InputError("too large for a float (the simulation computes in floats)", path=path) from None


def _as_fraction(value: Any, what: str) -> Fraction:
    if isinstance(value, Fraction):
        return value
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise InputError(f"{what} must be a number, got {value!r}")
    if isinstance(value, float):
        value = float(value)  # a numpy float's repr is "np.float64(...)", not a number
    try:
        return Fraction(repr(value)) if isinstance(value, float) else Fraction(value)
    except (ValueError, ZeroDivisionError, OverflowError):
        raise InputError(f"{what} must be a finite number, got {value!r}") from None


def _auto_method(states: int) -> str:
    """What ``method="auto"`` integrates a system of ``states`` states with."""
    if states <= _AUTO_LSODA_MAX_STATES:
        return "LSODA"
    explicit = "DOP853" if states >= _AUTO_DOP853_MIN_STATES else "RK45"
    return f"{explicit}{_SWITCH}BDF"


def resolve_settings(
    design: Design, *, horizon: Any, rtol: float | None, atol: float | None, method: str | None,
    max_steps: int | None, wall_time: float | None, breach_margin: float,
) -> tuple[Fraction, float, float, str, int, float]:
    """Options left at None from ``design.simulation``, checked: ``(horizon, rtol, atol, method,
    max_steps, wall_time)``; raises `InputError` on a bad value."""
    settings = design.simulation
    horizon_q = _as_fraction(settings.horizon if horizon is None else horizon, "horizon")
    if horizon_q <= 0:
        raise InputError("horizon must be > 0")
    rtol = float(settings.rtol if rtol is None else rtol)
    atol = float(settings.atol if atol is None else atol)
    method = str(settings.method if method is None else method)
    max_steps = int(settings.max_steps if max_steps is None else max_steps)
    wall_time = _float_of(settings.wall_time if wall_time is None else wall_time, "simulation.wall_time")
    if not (0 < rtol < 1 and 0 < atol and math.isfinite(atol)):
        raise InputError("rtol must be in (0, 1) and atol a positive number")
    if max_steps < 1:
        raise InputError("max_steps must be ≥ 1")
    if not wall_time > 0:
        raise InputError("wall_time must be > 0 seconds")
    if not 0 < breach_margin < 0.5:
        raise InputError("breach_margin must be in (0, 0.5)")
    if method != "auto" and method not in _METHODS:
        raise InputError(f"unknown method {method!r}; use 'auto' or one of {', '.join(_METHODS)}")
    return horizon_q, rtol, atol, method, max_steps, wall_time
