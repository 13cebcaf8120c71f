"""The geometric programs of synthesis, built for cvxpy's DGP mode (see docs/synthesis.md).

Each condition of Theorem 1 is a posynomial ``P_k < 1`` in the free GP variables; every number
is a cvxpy Parameter named by its role (``lo:h1``, ``c:phi``, ``ay`` ...), so the names also fix
the structure of a problem and :class:`~._solver.Run` compiles each structure once. Builders
receive ``cvxpy`` as an argument: this module does not import it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from fractions import Fraction
from typing import Any

from ..theorem import HOLDS, THEOREM_1, Term
from ._posynomials import DIRECT_GAINS, constants
from ._setup import CONDITION_VARIABLES, Setup, all_fixed

__all__ = [
    "Builder",
    "box_constraints",
    "elastic_problem",
    "gp_data",
    "gp_sides",
    "max_margin_problem",
    "min_phi_problem",
    "moving_anchor",
    "repair_data",
    "repair_problem",
]


Builder = Callable[[Any, dict[str, Any], dict[str, Any]], tuple[Any, dict[str, Any]]]


def gp_data(s: Setup) -> dict[str, float]:
    """Every number of the GP, by parameter name (the names also fix the GP's structure)."""
    data: dict[str, float] = {}
    for name in s.free:
        lo, hi = s.box[name]
        data[f"lo:{name}"], data[f"hi:{name}"] = float(lo), float(hi)
    for name, q in s.const.items():
        if name != "d" or not s.d_negative:
            data[f"c:{name}"] = float(q)
    if s.d_negative:
        if s.const["d"] < 0:
            data["negd"] = float(-s.const["d"])
            data["nay"] = float(-s.ay)
    elif s.ay > 0:
        data["ay"] = float(s.ay)
    if s.az > 0:
        data["az"] = float(s.az)
    return data


def gp_sides(x: Mapping[str, Any], p: Mapping[str, Any], s: Setup) -> dict[str, Any]:
    """The left sides ``P_k`` as DGP expressions: free gains are Variables, numbers Parameters.

    Derived from the conditions' definitions with the signs of the setup's constants (C1 and C4
    use ``|d|``; a fixed ``d <= 0`` is possible only with ᾱ_y < 0).
    """
    values = constants(s.const, s.ay, s.az)
    out: dict[str, Any] = {}
    for cond in THEOREM_1.posynomial:
        terms = cond.posynomial(values)
        if terms is None or terms is HOLDS:
            continue
        total: Any = None
        for t in terms:
            expr = _dgp_term(t, x, p, values)
            total = expr if total is None else total + expr
        out[cond.id] = total
    return out


def _parameter(symbol: str, values: Mapping[str, Fraction]) -> str:
    """The name of the Parameter that holds a constant symbol's magnitude (see :func:`gp_data`):
    ``c:NAME`` for a fixed gain, ``negd`` for ``-d`` or ``|d|`` when ``d < 0``, ``ay``/``nay``, ``az``."""
    base = "d" if symbol == "abs_d" else symbol
    if base in ALPHA_PARAMETERS:
        return ALPHA_PARAMETERS[base][values[base] < 0]
    if base == "d" and values["d"] < 0:
        return "negd"
    return f"c:{base}"


ALPHA_PARAMETERS = {"alpha_y": ("ay", "nay"), "alpha_z": ("az", "naz")}
"""Parameter names of ᾱ_y and ᾱ_z (positive, and the magnitude of a negative one)."""


def _dgp_term(t: Term, x: Mapping[str, Any], p: Mapping[str, Any], values: Mapping[str, Fraction]) -> Any:
    """``num / den``: the coefficient's numerator and the positive powers over its denominator and
    the negative ones, each factor a Variable (free) or a Parameter (constant)."""
    num: Any = None if t.coef.numerator == 1 else t.coef.numerator
    den: Any = None if t.coef.denominator == 1 else t.coef.denominator
    for name, e in t.exps:
        factor = p[_parameter(name, values)] if name in values else x["d" if name == "abs_d" else name]
        power = factor if abs(e) == 1 else factor ** abs(e)
        if e > 0:
            num = power if num is None else num * power
        else:
            den = power if den is None else den * power
    if num is None:
        num = 1
    return num if den is None else num / den


def box_constraints(x: Mapping[str, Any], p: Mapping[str, Any]) -> list[Any]:
    cons = []
    for name, var in x.items():
        cons += [p[f"lo:{name}"] / var <= 1, var / p[f"hi:{name}"] <= 1]
    return cons


def _variable_sides(s: Setup) -> set[str]:
    """Conditions with at least one free variable (the others are decided exactly beforehand)."""
    return {cid for cid in CONDITION_VARIABLES if not all_fixed(cid, s)}


def max_margin_problem(s: Setup) -> Builder:
    def build(cp: Any, x: dict[str, Any], p: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
        margin = cp.Variable(pos=True, name="s")
        cons = box_constraints(x, p) + [side * margin <= 1 for side in gp_sides(x, p, s).values()]
        return cp.Problem(cp.Maximize(margin), cons), {"value": margin}
    return build


def min_phi_problem(s: Setup) -> Builder:
    def build(cp: Any, x: dict[str, Any], p: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
        live = _variable_sides(s)
        cons = box_constraints(x, p) + [side * p["m"] <= 1 for cid, side in gp_sides(x, p, s).items() if cid in live]
        return cp.Problem(cp.Minimize(x["phi"]), cons), {"value": x["phi"]}
    return build


_REPAIR_WEIGHT = 1000
"""Repair minimises t^W · Π u_g: the largest ratio t first, then (l1 in log space) the others."""


def repair_problem(s: Setup, w: float) -> Builder:
    """Minimise the largest ratio change t = max_g max(g/g0, g0/g) over the changeable gains.

    Each gain has its own ratio u_g <= t, and the objective ``t^W Π u_g`` also penalises every
    change (an l1 penalty on log-ratios), so gains that need not move stay exactly where they are.
    The moving one of h2, h3 is ``c ± d``; the direction in which its ratio is not a posynomial
    uses the monomial lower bound ``u + v >= (u/w)^w (v/(1-w))^(1-w)`` (exact at ``w = u/(u+v)``,
    a restriction elsewhere, so every point found is feasible); :func:`_solve_target` re-centres w.
    """
    moving = moving_anchor(s)

    def build(cp: Any, x: dict[str, Any], p: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
        t = cp.Variable(pos=True, name="t")
        live = _variable_sides(s)
        cons = box_constraints(x, p) + [side * p["m"] <= 1 for cid, side in gp_sides(x, p, s).items() if cid in live]
        cons += [p["forced"] / t <= 1, 1 / t <= 1]
        ratios, loose = [], []
        for name in DIRECT_GAINS:
            if f"g0:{name}" in p:
                u = cp.Variable(pos=True, name=f"u_{name}")
                ratios.append(u)
                cons += [x[name] / (p[f"g0:{name}"] * u) <= 1, p[f"g0:{name}"] / (x[name] * u) <= 1]
            elif name in x:
                # a gain the design lacks (or has <= 0): no ratio to keep, but stay near 1 rather
                # than wherever the interior-point method leaves it
                u = cp.Variable(pos=True, name=f"v_{name}")
                loose.append(u)
                cons += [x[name] / u <= 1, 1 / (x[name] * u) <= 1]
        if moving is not None:
            d, c, g0, k = x["d"], p["mc"], p["mg0"], p["K"]
            u = cp.Variable(pos=True, name=f"u_{moving}")
            ratios.append(u)
            if moving == "h3":     # h3 = c + d with c = h2
                cons += [(c + d) / (g0 * u) <= 1, g0 / (u * k * d ** (1 - w)) <= 1]
            else:                  # h2 = c - d with c = h3
                cons += [g0 / (u * c) + d / c <= 1, c / (k * u**w * d ** (1 - w)) <= 1]
        objective = t**_REPAIR_WEIGHT
        for u in ratios:
            cons.append(u / t <= 1)
            objective = objective * u
        for u in loose:
            objective = objective * u
        return cp.Problem(cp.Minimize(objective), cons), {"value": t}
    return build


def repair_data(s: Setup, m: Fraction, w: float, forced: Fraction) -> dict[str, float]:
    data = gp_data(s)
    data["m"], data["forced"] = float(m), float(forced)
    for name in DIRECT_GAINS:
        g0 = s.start.get(name)
        if name in s.free and g0 is not None and g0 > 0:
            data[f"g0:{name}"] = float(g0)
    moving = moving_anchor(s)
    if moving == "h3":
        c, start = float(s.h23.h2 or 0), float(s.start["h3"])
        data["mc"], data["mg0"] = c, start
        data["K"] = (c / w) ** w / (1 - w) ** (1 - w)
    elif moving == "h2":
        c, start = float(s.h23.h3 or 0), float(s.start["h2"])
        data["mc"], data["mg0"] = c, start
        data["K"] = (start / w) ** w / (1 - w) ** (1 - w)
    return data


def moving_anchor(s: Setup) -> str | None:
    """Repair: which of h2, h3 changes with d and has a design value to be measured from."""
    if "d" not in s.free:
        return None
    if s.h23.mode == "h2" and s.start.get("h3", 0) > 0 and "h3" not in s.fixed:
        return "h3"
    if s.h23.mode == "h3" and s.start.get("h2", 0) > 0 and "h2" not in s.fixed:
        return "h2"
    return None


def elastic_problem(s: Setup) -> Builder:
    """One elastic factor r_k >= 1 per condition (P_k m <= r_k); minimise their product.

    The product is the sum of the log-relaxations, an l1 penalty: few conditions are relaxed.
    """
    def build(cp: Any, x: dict[str, Any], p: dict[str, Any]) -> tuple[Any, dict[str, Any]]:
        cons = box_constraints(x, p)
        handles: dict[str, Any] = {}
        total: Any = None
        for cid, side in gp_sides(x, p, s).items():
            r = cp.Variable(pos=True, name=f"r_{cid}")
            handles[cid] = r
            cons += [side * p["m"] / r <= 1, 1 / r <= 1]
            total = r if total is None else total * r
        return cp.Problem(cp.Minimize(total), cons), handles
    return build
