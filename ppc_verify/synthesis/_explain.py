"""Why no gains fit: conflicts decided exactly before solving, and the elastic GP that locates the rest.

Messages name the condition, the fixed gains and the bounds that pin it, and by how much it
fails (see docs/synthesis.md, 'Infeasible only with a proof'). A numerical explanation is never a proof:
"infeasible" needs :func:`~._posynomials.prove_infeasible`.
"""

from __future__ import annotations

from collections.abc import Mapping
from fractions import Fraction
from typing import TYPE_CHECKING

from .._numbers import format_exact
from ..design import GAIN_NAMES
from ..theorem import THEOREM_1, evaluate_conditions
from ._posynomials import CONDITIONS, DIRECT_GAINS
from ._posynomials import sides as exact_sides
from ._program import elastic_problem, gp_data
from ._rounding import gains_from, gp_point
from ._setup import CONDITION_VARIABLES, Setup, all_fixed
from ._solver import Run

if TYPE_CHECKING:
    from ..theorem import Bound

__all__ = ["active_bounds", "alpha_conflicts", "exact_conflicts", "explain", "proof_alpha"]


def _join(items: list[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _named(cid: str, s: Setup) -> list[str]:
    """The fixed gains a condition involves, written ``name = value``."""
    out = []
    for var in CONDITION_VARIABLES[cid]:
        if var == "d":
            for n in ("h3", "h2"):
                if n in s.fixed:
                    out.append(f"{n} = {format_exact(s.fixed[n])}")
        elif var in s.const:
            out.append(f"{var} = {format_exact(s.const[var])}")
    return out


def _fixed_phrase(names: list[str]) -> str:
    if len(names) == 1:
        return f"{names[0]} is fixed"
    return f"{_join(names)} are {'both' if len(names) == 2 else 'all'} fixed"


def exact_conflicts(s: Setup, bars: dict[str, Bound]) -> list[str]:
    """Conflicts decidable before solving: non-positive fixed gains, an empty range for d,
    and conditions whose variables are all fixed (decided exactly, as ``check`` does)."""
    conflicts = []
    bad = [n for n in GAIN_NAMES if n in s.fixed and s.fixed[n] <= 0 and n != "a5"]
    if bad:
        items = [f"{n} = {format_exact(s.fixed[n])}" for n in bad]
        conflicts.append(f"C0 cannot hold: {_fixed_phrase(items)} (every gain must be > 0)")
        return conflicts
    if "d" in s.box and s.box["d"][1] <= 0:
        conflicts.append(f"C2 cannot hold: {s.notes[-1]}, so h3 - h2 <= 0")
    if s.d_negative and not s.ay < 0:
        d = s.const["d"]
        named = _join([f"h3 = {format_exact(s.fixed['h3'])}", f"h2 = {format_exact(s.fixed['h2'])}"])
        conflicts.append(
            f"C2 cannot hold: h3 - h2 = {format_exact(d)} <= 0 with {named} both fixed "
            f"(C2 needs h3 - h2 > 2 h5 alpha_y, and alpha_y <= {format_exact(s.ay)} is not < 0)"
        )
    if conflicts:
        return conflicts
    # decide the all-fixed conditions exactly with the code check uses
    probe = {n: s.const.get(n, Fraction(1)) for n in DIRECT_GAINS}
    both = "d" in s.const
    probe["h2"], probe["h3"] = (s.fixed["h2"], s.fixed["h3"]) if both else (Fraction(1), Fraction(2))
    results = {r.id: r for r in evaluate_conditions(probe, bars["y"], bars["z"])}
    sides = exact_sides(gp_point(probe), s.ay, s.az) or {}
    for cid in CONDITIONS:
        if not all_fixed(cid, s):
            continue
        r = results[cid]
        names = _named(cid, s)
        if not r.holds:
            why = f"slack {r.slack}" if r.slack is not None else (r.message or "")
            conflicts.append(f"{cid} cannot hold: {_fixed_phrase(names)} ({THEOREM_1[cid].text}; {why})")
        elif cid in sides and s.margin > 1 and 1 / sides[cid] < s.margin:
            conflicts.append(
                f"{cid} holds but only with margin {float(1 / sides[cid]):.6g} < {float(s.margin):.6g}: "
                f"{_fixed_phrase(names)}"
            )
    return conflicts


def alpha_conflicts(bars: dict[str, Bound]) -> list[str]:
    out = []
    for which, cid in sorted((c.alpha, c.id) for c in THEOREM_1 if c.alpha is not None):
        bar = bars[which]
        if bar.problem is not None or bar.upper_bound is None:
            reason = bar.problem or "no certified bound on alpha"
            out.append(f"{cid} cannot be evaluated: rho_{which}: {reason} (Theorem 1 cannot be applied)")
    return out


def explain(run: Run, m: Fraction) -> tuple[list[str], dict[str, float]]:
    """Elastic GP: which conditions must be relaxed (and by how much) under the constraints.

    When no relaxation is needed at all (the best point sits on the boundary, margin exactly
    ``m``), the conditions binding at that point are reported instead.
    """
    s = run.setup
    m = max(m, Fraction(1))
    result = run.solve("elastic", elastic_problem(s), {**gp_data(s), "m": float(m)})
    if result.values is None:
        return [f"the elastic problem that locates the conflict did not solve (status {result.status})"], {}
    needed = {cid: f for cid, f in result.extra.items() if f > 1 + 1e-6}
    target = "< 1" if m == 1 else f"<= 1/{float(m):.6g}"
    conflicts = []
    for cid, factor in needed.items():
        conflicts.append(
            f"{cid} cannot hold under the fixed gains and bounds (its left side {THEOREM_1[cid].left_side} "
            f"must be {target} but stays {factor:.4g} times too large){_involved(cid, s, result.values)}"
        )
    values = {n: Fraction(v) for n, v in result.values.items()}
    gains = gains_from(values, s)
    sides = (exact_sides(gp_point(gains), s.ay, s.az) if gains is not None else None) or {}
    # binding at the least relaxation: P_k m = r_k
    binding = [cid for cid, side in sides.items()
               if float(side * m) >= result.extra.get(cid, 1.0) * (1 - 1e-5)]
    if not needed:
        for cid in binding:
            conflicts.append(
                f"{cid} can at best hold with equality (its left side {THEOREM_1[cid].left_side} must be {target} "
                f"but is at least {target[2:].strip()}){_involved(cid, s, result.values)}"
            )
    run.default_limited = any(_at_default_bound(cid, s, result.values) for cid in (*needed, *binding))
    if needed and len(binding) > len(needed):
        named = sorted({text for cid in binding for text in _named(cid, s)})
        conflicts.append(
            f"the conflict involves {_join(binding)} (binding at the least relaxation)"
            + (f"; fixed: {_join(named)}" if named else "")
        )
    return conflicts, needed


def _at_default_bound(cid: str, s: Setup, values: Mapping[str, float]) -> bool:
    """Whether a free variable of the condition sits on a bound the caller did not give."""
    for var in CONDITION_VARIABLES[cid]:
        if var not in values:
            continue
        lo, hi = s.box[var]
        if var == "d":
            user = {("h2", "lo"), ("h2", "hi"), ("h3", "lo"), ("h3", "hi")} <= s.user_ends
            ends = {"lo": user, "hi": user}
        else:
            ends = {"lo": (var, "lo") in s.user_ends, "hi": (var, "hi") in s.user_ends}
        if values[var] <= float(lo) * (1 + 1e-4) and not ends["lo"]:
            return True
        if values[var] >= float(hi) * (1 - 1e-4) and not ends["hi"]:
            return True
    return False


def _involved(cid: str, s: Setup, values: Mapping[str, float]) -> str:
    """``: h4 = 2 (fixed) and h5 at its upper bound 10``: what pins a condition."""
    involved = [f"{text} (fixed)" for text in _named(cid, s)]
    for var in CONDITION_VARIABLES[cid]:
        if var in values and (text := _on_bound(var, values[var], s.box[var], 1e-4)) is not None:
            involved.append(text)
    return f": {_join(involved)}" if involved else ""


def proof_alpha(bars: dict[str, Bound], s: Setup) -> tuple[Fraction, Fraction] | None:
    """ᾱ values a proof of infeasibility may use: certified lower bounds of the suprema (a
    condition only gets easier as ᾱ decreases); None when a needed one is unknown."""
    out = []
    for which in ("y", "z"):
        low = getattr(bars[which], "lower_bound", None)
        if low is None:
            if which == "y" and s.d_negative:
                return None
            low = Fraction(0)          # C2 (resp. C3) is then left out of the proof
        out.append(low)
    return out[0], out[1]


def active_bounds(values: Mapping[str, float], s: Setup) -> list[str]:
    """The GP variables a solver's point leaves on a bound, as ``h5 at its upper bound 10``."""
    return [text for name, v in values.items() if (text := _on_bound(name, v, s.box[name], 1e-5)) is not None]


def _on_bound(name: str, value: float, box: tuple[Fraction, Fraction], tolerance: float) -> str | None:
    """``h5 at its upper bound 10`` when ``value`` is within a relative ``tolerance`` of an end."""
    lo, hi = box
    label = "h3 - h2" if name == "d" else name
    if value <= float(lo) * (1 + tolerance):
        return f"{label} at its lower bound {format_exact(lo)}"
    if value >= float(hi) * (1 - tolerance):
        return f"{label} at its upper bound {format_exact(hi)}"
    return None
