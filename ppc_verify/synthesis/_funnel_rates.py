"""Funnel repair (``synthesize --funnel-rates``): the exponential-family rates as decision variables.

Gains cannot repair F1 (``ρ_z,l + ρ̇_y,l > 0`` for all t ≥ 0 on every ever-active edge): it
involves only the performance functions. For ``ρ(t) = (ρ0 − ρ∞) e^{−g t} + ρ∞`` the rates ``g``
can be chosen next to the gains in one geometric program (see docs/synthesis.md, 'Funnel
compatibility (F1) and --funnel-rates'):

* ᾱ of the family is the monomial ``g (ρ0 − ρ∞)/ρ0`` when ``ρ0 > ρ∞ > 0`` (and ≤ 0 otherwise);
* F1 follows from ``g_y (ρ_y0 − ρ_y∞) < ρ_z(0)`` together with ``ᾱ_z ≤ g_y`` (proved there),
  both monomial constraints; for an exponential ρ_z the second reads ``g_z (ρ_z0 − ρ_z∞)/ρ_z0 ≤ g_y``
  and is implied by ``g_z ≤ g_y``.

The GP maximizes the slowest rate (ties broken towards faster rates) subject to C1–C5 with
margin 1.01 and both F1 constraints with margin 1.01; the rates are rounded down to short
decimals and the sufficient condition is re-checked exactly for every edge.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from typing import TYPE_CHECKING, Any, Literal

from .._errors import InputError
from .._numbers import format_exact, parse_decimal
from ..design import Design, Exponential

if TYPE_CHECKING:
    from ..design import PerformanceFunction

__all__ = ["DEFAULT_RATE_BOUNDS", "F1_MARGIN", "RATE_NAMES", "RateResult", "choose_rates", "sufficient_f1"]

RATE_NAMES = ("rate_y", "rate_z")
DEFAULT_RATE_BOUNDS = (Fraction(1, 1000), Fraction(1000))
F1_MARGIN = Fraction(101, 100)
"""Margin of both F1 constraints and of C1–C5 in the rate GP."""
_WEIGHT = 1000
"""The GP maximizes ``r^W · Π g``: the slowest rate r first, then (lexicographically) the others."""


@dataclass(frozen=True)
class RateResult:
    """The rates chosen (``outcome == "chosen"``), or why not. ``rates``: JSON path → rate."""

    outcome: Literal["chosen", "failed", "nothing-to-choose"]
    message: str
    design: Design | None = None
    rates: dict[str, Fraction] = field(default_factory=dict)
    slowest: Fraction | None = None
    solver_value: float | None = None
    proofs: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()
    seconds: float = 0.0


@dataclass(frozen=True)
class _Var:
    path: str
    which: Literal["y", "z"]
    parameters: Exponential

    @property
    def rho0(self) -> Fraction:
        return self.parameters[0]

    @property
    def drop(self) -> Fraction:
        return self.parameters[0] - self.parameters[1]


def _variable(func: PerformanceFunction) -> Exponential | None:
    """The parameters of ``func`` when its rate can be chosen (all three positive), else None."""
    params = func.spec.parameters()
    return params if params is not None and all(v > 0 for v in params) else None


# --------------------------------------------------------------------------- the exact sufficient condition


def _alpha_of(func: PerformanceFunction, rate: Fraction | None) -> Any:
    from ..bounds import alpha_bar_exponential

    params = func.spec.parameters()
    if params is not None:
        return alpha_bar_exponential(params[0], params[1], params[2] if rate is None else rate)
    return func.spec.alpha_bar()


def sufficient_f1(fy: PerformanceFunction, fz: PerformanceFunction,
                  rates: Mapping[str, Fraction] | None = None) -> str | None:
    """An exact proof of F1 for one (ρ_y, ρ_z) pair by the sufficient condition, or None.

    ``rates`` overrides the rate at a JSON path. With ``A = ρ_y0 − ρ_y∞``: ``A <= 0`` means
    ``ρ̇_y >= 0``; otherwise ``g_y A < ρ_z(0)`` and ``ᾱ_z <= g_y`` are both decided exactly.
    """
    from ..design import rho_at_zero_exceeds

    rates = rates or {}
    y = fy.spec.parameters()
    if y is None or y[2] <= 0:
        return None
    g = rates.get(fy.path, y[2])
    drop = y[0] - y[1]
    if drop <= 0:
        return f"{fy.path}: rho_y is nondecreasing (rho0 <= rho_inf), so d/dt rho_y >= 0 < rho_z"
    speed = g * drop
    z = fz.spec.parameters()
    if z is not None:
        first = z[0] > speed
        z0 = format_exact(z[0])
    else:
        first = rho_at_zero_exceeds(fz, speed) is True
        z0 = "rho_z(0)"
    bar = _alpha_of(fz, rates.get(fz.path))
    sign = bar.compare(g) if bar.problem is None else None
    if not first or sign is None or sign > 0:
        return None
    return (f"{fy.path} with {fz.path}: g_y (rho_y0 - rho_y_inf) = {format_exact(speed)} < {z0} and "
            f"alpha_z = {bar.sup} <= g_y = {format_exact(g)}, so rho_z + d/dt rho_y > 0 for all t >= 0 (exact)")


# --------------------------------------------------------------------------- the geometric program


@dataclass
class _Plan:
    variables: dict[str, _Var]
    groups: list[tuple[PerformanceFunction, PerformanceFunction]]
    fixed_alpha: dict[str, list[Fraction]]       # "y"/"z" -> certified upper bounds of fixed functions
    notes: list[str]


def _plan(design: Design) -> _Plan:
    from ..design import signal_of
    from ..theorem import active_edge_pairs

    groups = active_edge_pairs(design, signal_of(design))
    variables: dict[str, _Var] = {}
    fixed_alpha: dict[str, list[Fraction]] = {"y": [], "z": []}
    notes: list[str] = []
    seen: set[str] = set()
    for fy, fz, _members in groups.values():
        for which, func in (("y", fy), ("z", fz)):
            if func.path in seen:
                continue
            seen.add(func.path)
            params = _variable(func)
            if params is not None:
                variables[func.path] = _Var(func.path, which, params)  # type: ignore[arg-type]
                continue
            bar = _alpha_of(func, None)
            if bar.problem is not None or bar.upper_bound is None:
                raise InputError(f"rho_{which} cannot be used: {bar.problem or 'no certified bound on alpha'}",
                                 func.path)
            fixed_alpha[which].append(bar.upper_bound)
            kind = "an expression" if func.spec.parameters() is None else "not of a decreasing form"
            notes.append(f"{func.path} is {kind}: its rate is kept (alpha_{which} <= {format_exact(bar.upper_bound)})")
    return _Plan(variables, [(fy, fz) for fy, fz, _ in groups.values()], fixed_alpha, notes)


def _rho0_lower(func: PerformanceFunction) -> Fraction | None:
    """A rational ``<= ρ(0)``, exact for the family, else from a rigorous ball."""
    from ..bounds import arb_to_fraction
    from ..design import rho0_ball as _rho0_ball

    params = func.spec.parameters()
    if params is not None:
        return params[0]
    ball = _rho0_ball(func, 128)
    if ball is None:
        return None
    low = arb_to_fraction(ball.lower())
    return low if low > 0 else None


def _build(cp: Any, plan: _Plan, s: Any, rate_box: dict[str, tuple[Fraction, Fraction]]) -> tuple[Any, dict[str, Any]]:
    from ._program import box_constraints, gp_data, gp_sides

    m = float(F1_MARGIN)
    x = {n: cp.Variable(pos=True, name=n) for n in s.free}
    g = {path: cp.Variable(pos=True, name=f"g{i}") for i, path in enumerate(plan.variables)}
    p: dict[str, Any] = dict(gp_data(s))
    alphas: dict[str, list[Any]] = {"y": [], "z": []}
    for path, var in plan.variables.items():
        if var.drop > 0:
            alphas[var.which].append(g[path] * float(var.drop / var.rho0))
    for which in ("y", "z"):
        alphas[which] += [float(a) for a in plan.fixed_alpha[which] if a > 0]
    cons: list[Any] = box_constraints(x, p)
    bars = {}
    for which in ("y", "z"):
        if alphas[which]:
            bars[which] = cp.Variable(pos=True, name=f"a{which}")
            cons += [a / bars[which] <= 1 for a in alphas[which]]
    p.pop("ay", None)
    p.pop("az", None)
    if "y" in bars:
        p["ay"] = bars["y"]
    if "z" in bars:
        p["az"] = bars["z"]
    # a side of fixed gains only is a number, its comparison a bool: the rates cannot change it,
    # and the synthesis that follows decides it exactly (a bool is no DGP constraint)
    cons += [c for c in (side * m <= 1 for side in gp_sides(x, p, s).values()) if not isinstance(c, bool)]
    cons += _f1_constraints(plan, g, m)
    r = cp.Variable(pos=True, name="r")
    objective = r**_WEIGHT
    for path, var in g.items():
        lo, hi = rate_box[plan.variables[path].which]
        cons += [float(lo) / var <= 1, var / float(hi) <= 1, r / var <= 1]
        objective = objective * var
    return cp.Problem(cp.Maximize(objective), cons), {"g": g, "r": r}


def _f1_constraints(plan: _Plan, g: Mapping[str, Any], m: float) -> list[Any]:
    """``m g_y A / ρ_z(0) <= 1`` and ``m ᾱ_z <= g_y`` for every pair with an exponential ρ_y."""
    cons: list[Any] = []
    for fy, fz in plan.groups:
        y = fy.spec.parameters()
        if y is None or y[2] <= 0 or y[0] <= y[1]:
            continue
        gy: Any = g.get(fy.path, float(y[2]))
        low = _rho0_lower(fz)
        if low is None:
            continue
        cons.append(gy * (m * float(y[0] - y[1]) / float(low)) <= 1)
        if fz.path in g:
            z = plan.variables[fz.path]
            if z.drop > 0:
                cons.append(g[fz.path] * (m * float(z.drop / z.rho0)) / gy <= 1)
        else:
            bar = _alpha_of(fz, None)
            if bar.upper_bound is not None and bar.upper_bound > 0:
                cons.append(m * float(bar.upper_bound) / gy <= 1)
    return [c for c in cons if not isinstance(c, bool)]


def choose_rates(
    design: Design,
    *,
    rate_bounds: Mapping[str, tuple[Fraction | None, Fraction | None]] | None = None,
    fixed: Mapping[str, Any] | None = None,
    bounds: Mapping[str, Any] | None = None,
    box: tuple[Fraction, Fraction] | None = None,
) -> RateResult:
    """The rates of every exponential-family ρ of an ever-active edge, maximizing the slowest.

    ``rate_bounds``: ``{"rate_y": (lo, hi), "rate_z": (lo, hi)}`` (default :data:`DEFAULT_RATE_BOUNDS`);
    ``fixed``, ``bounds``, ``box`` constrain the gains as in :func:`ppc_verify.synthesize`
    (default box: the balanced one). The design returned has the new rates and its gains as given.
    """
    started = time.perf_counter()
    plan = _plan(design)
    if not plan.variables:
        return RateResult("nothing-to-choose", "no exponential-family performance function with a positive "
                          "rate is used by an ever-active edge", notes=tuple(plan.notes))
    rate_box = _rate_box(rate_bounds)
    import cvxpy as cp

    from ._objective import OBJECTIVE_REGISTRY
    from ._options import normalise_box
    from ._synthesis import default_boxes

    # the boxes the gain program tries in turn (balanced: [1/3, 3], then wider while nothing fits)
    ladder = default_boxes(OBJECTIVE_REGISTRY["balanced"], normalise_box(box))
    for gain_box in ladder:
        s = _gain_setup(design, fixed, bounds, gain_box)
        problem, handles = _build(cp, plan, s, rate_box)
        try:
            problem.solve(gp=True, solver=cp.CLARABEL)
        except (cp.SolverError, cp.error.DGPError) as exc:     # an outcome, never a traceback
            return RateResult("failed", f"the solver failed: {exc}", notes=tuple(plan.notes),
                              seconds=time.perf_counter() - started)
        values = {path: v.value for path, v in handles["g"].items()}
        if problem.status in ("optimal", "optimal_inaccurate") and all(v is not None for v in values.values()):
            break
    else:
        low, high = (format_exact(q) for q in ladder[-1])
        what = ("the solver found no rates within their bounds that satisfy the sufficient condition for F1 "
                f"together with C1-C5 (status {problem.status}, also with the free gains in [{low}, {high}]; "
                "not a proof that none exist)" if len(ladder) > 1 else
                "the solver found no rates within their bounds that satisfy the sufficient condition for F1 "
                f"together with C1-C5 (status {problem.status}; not a proof that none exist)")
        return RateResult("failed", what, notes=tuple(plan.notes), seconds=time.perf_counter() - started)
    if gain_box != ladder[0]:
        first = "[" + ", ".join(format_exact(q) for q in ladder[0]) + "]"
        low, high = (format_exact(q) for q in gain_box)
        plan.notes.append(f"no rates fit with the free gains in the default bounds {first}; the rates were "
                          f"chosen with the free gains without bounds of their own allowed [{low}, {high}]")
    return _round(design, plan, {k: float(v) for k, v in values.items()}, rate_box,
                  float(handles["r"].value), started)


def _round(design: Design, plan: _Plan, values: dict[str, float], rate_box: dict[str, tuple[Fraction, Fraction]],
           slowest: float, started: float) -> RateResult:
    """Round every rate down to the fewest digits for which the sufficient condition holds exactly."""
    for digits in (3, 4, 5, 6, 8, 10):
        rates = {}
        for path, v in values.items():
            lo, hi = rate_box[plan.variables[path].which]
            rates[path] = min(max(_round_down(v, digits), lo), hi)
        proofs = [sufficient_f1(fy, fz, rates) for fy, fz in plan.groups]
        needed = [fy.spec.parameters() is not None for fy, _ in plan.groups]
        if all(p is not None for p, need in zip(proofs, needed, strict=True) if need):
            new = _with_valid_claims(design, with_rates(design, rates), plan.notes)
            return RateResult(
                "chosen", f"slowest rate {float(min(rates.values())):.6g} (solver optimum {slowest:.6g})",
                design=new, rates=rates, slowest=min(rates.values()), solver_value=slowest,
                proofs=tuple(p for p in proofs if p is not None), notes=tuple(plan.notes),
                seconds=time.perf_counter() - started,
            )
    return RateResult("failed", "rounding the solver's rates never satisfied the sufficient condition exactly",
                      notes=tuple(plan.notes), seconds=time.perf_counter() - started)


def _with_valid_claims(old: Design, new: Design, notes: list[str]) -> Design:
    """``new`` (``old`` with new rates) with every ``alpha_bar`` claim the new rates exceed replaced.

    A claim must be >= the supremum of ᾱ (``check`` fails it otherwise); one that still holds is
    kept, one that does not becomes the new certified bound (the exact supremum for the family)."""
    from ..theorem import design_alpha_bars

    claims = old.alpha_bar
    if claims is None or (claims.y is None and claims.z is None):
        return new
    bars = design_alpha_bars(new)
    update: dict[str, Fraction] = {}
    for which in ("y", "z"):
        claimed: Fraction | None = getattr(claims, which)
        bound = bars[which].upper_bound if bars[which].problem is None else None
        if claimed is None or bound is None or bound <= claimed:
            continue
        update[which] = bound
        notes.append(f"alpha_bar.{which}: the claim {format_exact(claimed)} does not cover the new rates "
                     f"(alpha_{which} <= {format_exact(bound)}): replaced by {format_exact(bound)}")
    if not update:
        return new
    return new.model_copy(update={"alpha_bar": claims.model_copy(update=update)})


def _round_down(value: float, digits: int) -> Fraction:
    exponent = math.floor(math.log10(value)) - digits + 1
    scaled = math.floor(value / 10.0**exponent)
    q = parse_decimal(f"{scaled}e{exponent}")
    return q if q < Fraction(value) else parse_decimal(f"{scaled - 1}e{exponent}")


def _rate_box(
    bounds: Mapping[str, tuple[Fraction | None, Fraction | None]] | None,
) -> dict[str, tuple[Fraction, Fraction]]:
    out = {}
    for which in ("y", "z"):
        lo, hi = (bounds or {}).get(f"rate_{which}", (None, None))
        out[which] = (DEFAULT_RATE_BOUNDS[0] if lo is None else lo, DEFAULT_RATE_BOUNDS[1] if hi is None else hi)
        if out[which][0] > out[which][1]:
            raise InputError(f"rate_{which}: lower bound above upper bound", "--bound")
    return out


def _gain_setup(design: Design, fixed: Mapping[str, Any] | None, bounds: Mapping[str, Any] | None,
                box: tuple[Fraction, Fraction] | None) -> Any:
    from ._objective import OBJECTIVE_REGISTRY
    from ._options import normalise_bounds, normalise_fixed
    from ._setup import setup
    from ._synthesis import BALANCED_BOX

    # ᾱ is a GP variable here; the placeholders (tiny and positive) only keep C2, C3 in the GP and
    # the floor of h3 - h2 (2 ᾱ_y h5_lo) below every feasible value
    tiny = Fraction(1, 10**6)
    return setup(design, normalise_fixed(fixed), normalise_bounds(bounds), OBJECTIVE_REGISTRY["max-margin"], None,
                 tiny, tiny, box or BALANCED_BOX)


def with_rates(design: Design, rates: Mapping[str, Fraction]) -> Design:
    """``design`` with the rate of the performance function at each JSON path replaced."""
    perf = design.performance
    update: dict[str, Any] = {}
    edges = dict(perf.edges)
    for path, rate in rates.items():
        parts = path.split(".")
        which = parts[-1]
        if len(parts) == 2:
            spec = getattr(perf, which)
            update[which] = spec.model_copy(update={"rate": rate})
        else:
            key = ".".join(parts[2:-1])
            edge = edges[key]
            edges[key] = edge.model_copy(update={which: getattr(edge, which).model_copy(update={"rate": rate})})
    update["edges"] = edges
    return design.model_copy(update={"performance": perf.model_copy(update=update)})
