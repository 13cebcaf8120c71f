"""No verdict path compares a float with zero (docs/theory.md, "Theorem 1's conditions").

Two halves. (1) Dynamic: the conditions run on values built to break float arithmetic — slacks of
exactly 0, of ±1e-17 and ±1e-30, ``0.1 + 0.2`` against ``0.3``, and irrational ᾱ with a threshold
1e-15 relative above or below the true supremum (computed here independently with mpmath at 50
digits) — both from decimal text in a design file (``load_design`` + ``check``) and from Fractions
through ``evaluate_conditions``; every verdict must flip exactly where exact arithmetic says.
(2) Static: the source of the verdict modules is scanned (ast) for comparisons of a float literal
or a ``float(...)`` value with a number.
"""

from __future__ import annotations

import ast
import copy
import json
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import Any

import mpmath
import pytest

import ppc_verify as pv
from ppc_verify.theorem import ConditionReport, evaluate_conditions

from .conftest import COMPATIBLE, ROOT

# the compatible variant of the paper's example (its funnels pass F1, so verdicts follow C0-C5)
BASE: dict[str, Any] = json.loads(COMPATIBLE.read_text(encoding="utf-8"))
ALPHA_Y = Fraction(49, 50)
ALPHA_Z = Fraction(98, 125)
DELTAS = ["0", "1e-17", "-1e-17", "1e-30", "-1e-30"]
"""Slacks to realize exactly; a condition holds iff its slack is > 0."""


# --------------------------------------------------------------------------------- helpers


def decimal_text(q: Fraction) -> str:
    """The exact decimal spelling of ``q`` (which must have a terminating expansion)."""
    den, twos, fives = q.denominator, 0, 0
    while den % 2 == 0:
        den, twos = den // 2, twos + 1
    while den % 5 == 0:
        den, fives = den // 5, fives + 1
    if den != 1:
        raise ValueError(f"{q} has no finite decimal expansion")
    places = max(twos, fives)
    scaled = abs(q) * 10**places
    digits = str(scaled.numerator).rjust(places + 1, "0")
    text = digits[: len(digits) - places] + ("." + digits[len(digits) - places :] if places else "")
    return ("-" if q < 0 else "") + text


def test_decimal_text() -> None:
    for text in ("0", "1", "-2.5", "6.2500000000000000025", "0.000000000000000000000000000001"):
        assert Fraction(decimal_text(Fraction(text))) == Fraction(text)
    with pytest.raises(ValueError):
        decimal_text(Fraction(1, 3))


def design_text(gains: dict[str, Fraction], base: dict[str, Any] | None = None, **changes: Any) -> str:
    """``base`` (the reference design by default) with ``gains`` written as raw decimal JSON numbers."""
    data = copy.deepcopy(BASE if base is None else base)
    data.update(changes)
    placeholders = {}
    for name, value in gains.items():
        key = f"@{name}@"
        data["gains"][name] = key
        placeholders[f'"{key}"'] = decimal_text(value)
    text = json.dumps(data, indent=1)
    for key, raw in placeholders.items():
        text = text.replace(key, raw)
    return text


def check_text(tmp_path: Path, text: str, name: str = "design.json") -> pv.CheckReport:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    # these designs test ᾱ and the conditions; F1 failing later (fail-closed by default) is a
    # warning here, so that the verdict is the conditions' verdict
    return pv.check(pv.load_design(path), simulate=False, allow_f1_warning=True)


def by_id(results: list[ConditionReport] | list[Any]) -> dict[str, Any]:
    return {c.id: c for c in results}


REFERENCE = {name: Fraction(str(v)) for name, v in BASE["gains"].items()}


def slack_gains(cid: str, delta: Fraction) -> dict[str, Fraction]:
    """Reference-like gains whose condition ``cid`` has exact slack ``delta`` (the others hold)."""
    g = dict(REFERENCE)
    if cid == "C1":  # 4 h1 h4 - (h3 - h2)^2 with h4 = 1, d = 5; C3 needs h6 = 1 then
        g.update(h4=Fraction(1), h6=Fraction(1), h1=Fraction(25, 4) + delta / 4)
    elif cid == "C2":  # h3 - h2 - 2 h5 alpha_y = h3 - 1 - 3.2 * 1.47
        g.update(h3=1 + 2 * g["h5"] * ALPHA_Y + delta)
    elif cid == "C3":  # h4 phi - h6 alpha_z = h4 - 1.5 * 0.784
        g.update(h4=g["h6"] * ALPHA_Z + delta)
    elif cid == "C4":  # 2 h6 phi - a2 phi d - 2 h6 a4 = 3 - 5 a2 - 0.3
        g.update(a2=(Fraction(27, 10) - delta) / 5)
    elif cid == "C5":  # h5 - h4
        g.update(h5=g["h4"] + delta)
    return g


def exact_slack(cid: str, g: dict[str, Fraction]) -> Fraction:
    d = g["h3"] - g["h2"]
    return {
        "C1": 4 * g["h1"] * g["h4"] - d * d,
        "C2": d - 2 * g["h5"] * ALPHA_Y,
        "C3": g["h4"] * g["phi"] - g["h6"] * ALPHA_Z,
        "C4": 2 * g["h6"] * g["phi"] - g["a2"] * g["phi"] * d - 2 * g["h6"] * g["a4"],
        "C5": g["h5"] - g["h4"],
    }[cid]


@dataclass(frozen=True)
class RationalBound:
    """A ᾱ known exactly as a rational (the :class:`~ppc_verify.theorem.Bound` protocol)."""

    q: Fraction

    @property
    def upper_bound(self) -> Fraction:
        return self.q

    @property
    def problem(self) -> None:
        return None

    @property
    def sup(self) -> str:
        return f"{self.q.numerator}/{self.q.denominator}"

    @property
    def rational(self) -> Fraction:
        return self.q

    def compare(self, q: Fraction) -> int:
        return (self.q > q) - (self.q < q)


# ------------------------------------------------------------------- slacks 0, ±1e-17, ±1e-30


@pytest.mark.parametrize("delta", DELTAS)
@pytest.mark.parametrize("cid", ["C1", "C2", "C3", "C4", "C5"])
def test_slack_fractions(cid: str, delta: str) -> None:
    """evaluate_conditions on Fractions: the slack is exactly δ and holds iff δ > 0."""
    d = Fraction(delta)
    g = slack_gains(cid, d)
    assert exact_slack(cid, g) == d
    for alpha_y, alpha_z in (
        (RationalBound(ALPHA_Y), RationalBound(ALPHA_Z)),
        (pv.alpha_bar("4.9*exp(-t) + 0.1"), pv.alpha_bar("(5 - 0.1)*exp(-0.8*t) + 0.1")),
    ):
        results = by_id(evaluate_conditions(g, alpha_y, alpha_z))
        assert results[cid].holds is (d > 0), (cid, delta)
        assert Fraction(results[cid].slack) == d
        assert all(r.holds for k, r in results.items() if k != cid), results


@pytest.mark.parametrize("delta", DELTAS)
@pytest.mark.parametrize("cid", ["C1", "C2", "C3", "C4", "C5"])
def test_slack_from_decimal_text(cid: str, delta: str, tmp_path: Path) -> None:
    """The same gains written as decimal JSON numbers: the report's verdict flips exactly at 0."""
    d = Fraction(delta)
    g = slack_gains(cid, d)
    changed = {k: v for k, v in g.items() if v != REFERENCE[k]}
    text = design_text(changed)
    for raw in (decimal_text(v) for v in changed.values()):
        assert raw in text
    report = check_text(tmp_path, text)
    conditions = by_id(report.conditions)
    assert conditions[cid].holds is (d > 0)
    assert Fraction(conditions[cid].slack) == d
    assert report.verdict == ("pass" if d > 0 else "fail")


@pytest.mark.parametrize("delta", ["1e-17", "-1e-17", "0"])
def test_slack_by_cli(delta: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Through the command line, the exit code follows the exact sign of the C2 slack."""
    from ppc_verify.cli import main

    d = Fraction(delta)
    path = tmp_path / "d.json"
    path.write_text(design_text({"h3": slack_gains("C2", d)["h3"]}), encoding="utf-8")
    code = main(["check", "--no-simulate", "--format", "json", str(path)])
    report = json.loads(capsys.readouterr().out)
    assert code == (0 if d > 0 else 1)
    assert Fraction(by_id_json(report["conditions"])["C2"]["slack"]) == d


def by_id_json(items: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    return {c["id"]: c for c in items}


def test_c0_tiny_positive_gain_is_positive() -> None:
    """1e-330 rounds to 0.0 as a float; exactly it is > 0, so C0 holds."""
    g = dict(REFERENCE, a4=Fraction(1, 10**330))
    assert float(g["a4"]) == 0.0
    results = by_id(evaluate_conditions(g, RationalBound(ALPHA_Y), RationalBound(ALPHA_Z)))
    assert results["C0"].holds


# ----------------------------------------------------------------------- 0.1 + 0.2 against 0.3

POINT_ONE_DESIGN = {
    "performance": {
        "y": {"family": "exponential", "rho0": 2, "rho_inf": 1, "rate": 2},  # alpha_y = 1 exactly
        "z": BASE["performance"]["z"],
    },
    "alpha_bar": {"y": 1, "z": 0.8},
}


@pytest.mark.parametrize(
    ("h3", "holds"),
    [("1.3", False), ("1.30000000000000000001", True), ("1.29999999999999999999", False)],
)
def test_point_one_plus_point_two(h3: str, holds: bool, tmp_path: Path) -> None:
    """C2 with d = 1.3 - 1 = 0.3 and 2 h5 ᾱ_y = 2 * 0.15 * 1 = 0.3: exactly zero slack.

    In floats 1.3 - 1 = 0.30000000000000004 > 0.3 = 2 * 0.15, so a float verdict would pass.
    """
    assert 1.3 - 1.0 > 2 * 0.15 * 1.0  # the float trap is real
    gains = {
        "h1": Fraction(1),
        "h2": Fraction(1),
        "h3": Fraction(h3),
        "h4": Fraction(1, 10),
        "h5": Fraction(15, 100),
        "h6": Fraction(1, 10),
        "a2": Fraction(1, 10),
        "a4": Fraction(1, 10),
        "phi": Fraction(1),
    }
    text = design_text(gains, **copy.deepcopy(POINT_ONE_DESIGN))
    report = check_text(tmp_path, text)
    c2 = by_id(report.conditions)["C2"]
    assert c2.holds is holds
    assert Fraction(c2.slack) == Fraction(h3) - 1 - Fraction(3, 10)
    assert all(c.holds for c in report.conditions if c.id != "C2")
    assert report.verdict == ("pass" if holds else "fail")
    # and straight from Fractions
    g = {**REFERENCE, **gains}
    direct = by_id(evaluate_conditions(g, RationalBound(Fraction(1)), RationalBound(ALPHA_Z)))
    assert direct["C2"].holds is holds


@pytest.mark.parametrize(("x2", "inside"), [("0.3", False), ("0.29999999999999999999", True)])
def test_funnel_point_one_plus_point_two(x2: str, inside: bool, tmp_path: Path) -> None:
    """A3 at t = 0 with ρ_y(0) = 0.1 + 0.2 written as an expression and |x1 - x2| = 0.3.

    In floats 0.1*exp(0) + 0.2 = 0.30000000000000004 > 0.3 (inside); exactly ρ_y(0) = 0.3 and the
    error sits on the boundary, where |ŷ| < 1 fails (Assumption 3).
    """
    assert 0.1 * 1.0 + 0.2 > 0.3
    data = copy.deepcopy(BASE)
    data["performance"]["y"] = {"expr": "0.1*exp(-t) + 0.2"}
    data["initial_state"]["x"] = [0, "@X2@", 0, 0.1, 0]
    text = json.dumps(data, indent=1).replace('"@X2@"', x2)
    report = check_text(tmp_path, text)
    assert report.assumptions.A3_initial.holds is inside
    assert report.verdict == ("pass" if inside else "fail")


# ------------------------------------------------------------------------------ irrational ᾱ

mpmath.mp.dps = 50


def true_sup_sin() -> mpmath.mpf:
    """sup of -cos t/(2 + sin t): at sin t = -1/2, cos t = -sqrt(3)/2, i.e. sqrt(3)/3."""
    t = mpmath.mpf(7) * mpmath.pi / 6
    value = -mpmath.cos(t) / (2 + mpmath.sin(t))
    assert abs(value - mpmath.sqrt(3) / 3) < mpmath.mpf(10) ** -45
    return value


def true_sup_gauss() -> mpmath.mpf:
    """sup of α(t) = 9.8 t/(4.9 + 0.1 e^{t²}) for ρ = 4.9 e^{-t²} + 0.1.

    α' = 0 iff g(t) = 4.9 + 0.1 e^{t²}(1 - 2t²) = 0; g decreases on t > 0 (g' = -0.2 t e^{t²}(1 + 2t²)),
    g(0) = 5 and g → -∞, so the root is unique and, with α(0) = 0 and α → 0, the global maximum.
    """
    g = lambda t: mpmath.mpf("4.9") + mpmath.mpf("0.1") * mpmath.exp(t**2) * (1 - 2 * t**2)  # noqa: E731
    root = mpmath.findroot(g, mpmath.mpf("1.58"))
    assert abs(g(root)) < mpmath.mpf(10) ** -40
    return mpmath.mpf("9.8") * root / (mpmath.mpf("4.9") + mpmath.mpf("0.1") * mpmath.exp(root**2))


def fraction_of(x: mpmath.mpf, digits: int = 45) -> Fraction:
    """A decimal fraction within 1e-45 relative of ``x`` (far below the 1e-15 offsets tested)."""
    return Fraction(mpmath.nstr(x, digits, strip_zeros=False, min_fixed=-1, max_fixed=1))


IRRATIONAL = {
    "2 + sin(t)": true_sup_sin,
    "4.9*exp(-t**2) + 0.1": true_sup_gauss,
}


def test_independent_sups_match_the_tool() -> None:
    """The tool's ᾱ encloses the 50-digit sup computed here (a generous budget: about a second of
    CPU each, which a loaded machine can stretch past the default 10 s of wall time)."""
    for expr, true_sup in IRRATIONAL.items():
        bar = pv.alpha_bar(expr, budget_seconds=600)
        assert bar.problem is None, bar.problem
        sup = fraction_of(true_sup())
        assert bar.upper_bound is not None and bar.upper_bound >= sup * (1 - Fraction(1, 10**40))
        assert bar.upper_bound <= sup * (1 + Fraction(1, 10**9))
        assert bar.lower_bound is None or bar.lower_bound <= sup * (1 + Fraction(1, 10**40))


def irrational_gains(threshold: Fraction, which: str) -> dict[str, Fraction]:
    """Gains whose C2 (``which == "y"``) or C3 threshold sits exactly at ``threshold``."""
    g = {
        "h1": Fraction(10),
        "h2": Fraction(1),
        "h4": Fraction(9, 10),
        "h5": Fraction(1),
        "h6": Fraction(1),
        "a2": Fraction(1, 10),
        "a4": Fraction(1, 10),
        "phi": Fraction(1),
    }
    if which == "y":
        g["h3"] = g["h2"] + 2 * g["h5"] * threshold  # C2: d/(2 h5) = threshold
    else:
        g.update(h3=Fraction(6), h4=Fraction(1), h5=Fraction(16, 10))
        g["phi"] = threshold  # C3: h4 phi / h6 = threshold
    return g


def _threshold_params() -> list[Any]:
    params = []
    for expr in IRRATIONAL:
        for which in ("y", "z"):
            for offset in (1, -1):
                params.append(
                    pytest.param(
                        expr,
                        which,
                        offset,
                        id=f"{expr}-{which}-{'above' if offset > 0 else 'below'}",
                    )
                )
    return params


@pytest.mark.parametrize(("expr", "which", "offset"), _threshold_params())
def test_irrational_alpha_threshold(expr: str, which: str, offset: int, tmp_path: Path) -> None:
    """C2 (or C3) threshold 1e-15 relative above (holds) or below (fails) an irrational sup."""
    sup = fraction_of(IRRATIONAL[expr]())
    threshold = sup * (1 + offset * Fraction(1, 10**15))
    g = irrational_gains(threshold, which)
    cid = "C2" if which == "y" else "C3"
    holds = offset > 0

    bar = pv.alpha_bar(expr)
    other = RationalBound(ALPHA_Z if which == "y" else ALPHA_Y)
    ay, az = (bar, other) if which == "y" else (other, bar)
    results = by_id(evaluate_conditions(g, ay, az))
    assert results[cid].holds is holds, results[cid]
    assert all(r.holds for k, r in results.items() if k != cid), results

    data = copy.deepcopy(BASE)
    data["performance"][which] = {"expr": expr}
    if which == "z":  # a position funnel slow enough for rho_z >= 1 (F1): -d/dt rho_y = 0.98 e^{-t/5}
        data["performance"]["y"] = {"expr": "4.9*exp(-0.2*t) + 0.1"}
    data.pop("alpha_bar")
    data["initial_state"]["v"] = [0.5, -0.5, -2.5, -3, -2]  # inside rho_z(0) = 2 of 2 + sin(t)
    text = design_text(g, data)
    report = check_text(tmp_path, text)
    assert by_id(report.conditions)[cid].holds is holds
    assert report.verdict == ("pass" if holds else "fail"), report.failures


def test_irrational_claim_just_below_sup(tmp_path: Path) -> None:
    """A claimed ᾱ_y 1e-15 relative below the irrational sup is refused; just above, accepted."""
    sup = fraction_of(true_sup_sin())
    for offset, ok in ((-1, False), (1, True)):
        claim = sup * (1 + offset * Fraction(1, 10**15))
        data = copy.deepcopy(BASE)
        data["performance"]["y"] = {"expr": "2 + sin(t)"}
        data["alpha_bar"] = {"y": "@X2@", "z": 0.8}
        text = json.dumps(data).replace('"@X2@"', decimal_text(claim))
        report = check_text(tmp_path, text, f"claim{offset}.json")
        assert report.alpha_bar["y"].claim_ok is ok
        assert report.verdict == ("pass" if ok else "fail")


# ---------------------------------------------------------------------------------- static audit

VERDICT_MODULES = [
    "ppc_verify/theorem/_conditions.py",
    "ppc_verify/verdict/_check.py",
    # the other modules a verdict passes through (ᾱ, ρ(0), topology, exact numbers)
    "ppc_verify/bounds/_entry_points.py",
    "ppc_verify/bounds/_alpha_result.py",
    "ppc_verify/bounds/_exact_routes.py",
    "ppc_verify/bounds/_flint_exact.py",
    "ppc_verify/bounds/_tail_sign.py",
    "ppc_verify/bounds/_closed_forms.py",
    "ppc_verify/design/_performance_models.py",
    "ppc_verify/bounds/_route_order.py",
    "ppc_verify/bounds/_pieces.py",
    "ppc_verify/bounds/_validity.py",
    "ppc_verify/bounds/_tail.py",
    "ppc_verify/bounds/_branch_and_bound.py",
    "ppc_verify/bounds/_symbolic.py",
    "ppc_verify/design/_performance.py",
    "ppc_verify/theorem/_topology.py",
    "ppc_verify/theorem/_assumption3.py",
    "ppc_verify/_numbers.py",
    "ppc_verify/bounds/_expression_nodes.py",
    "ppc_verify/bounds/_arb_eval.py",
    "ppc_verify/bounds/_ext_interval.py",
]
FLOAT_FIELDS = {"slack_value", "value", "max_abs_yhat", "max_abs_zhat"}
"""Report fields that hold floats; comparing one with a number in a verdict module is a float verdict."""


def _is_float_literal(node: ast.expr) -> bool:
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        node = node.operand
    return isinstance(node, ast.Constant) and isinstance(node.value, float)


def _is_float_value(node: ast.expr) -> bool:
    """A ``float(...)`` call or a read of a float-valued report field."""
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "float":
        return True
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "__float__":
        return True
    return isinstance(node, ast.Attribute) and node.attr in FLOAT_FIELDS


def _is_number(node: ast.expr) -> bool:
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        node = node.operand
    return isinstance(node, ast.Constant) and type(node.value) in (int, float)


def float_comparisons(source: str) -> list[tuple[int, str]]:
    """Ordering/equality comparisons with a float literal on either side, or between a float value
    (``float(...)``, a float report field) and a number or another float value."""
    found = []
    ordering = (ast.Lt, ast.LtE, ast.Gt, ast.GtE, ast.Eq, ast.NotEq)
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.Compare):
            continue
        operands = [node.left, *node.comparators]
        for op, left, right in zip(node.ops, operands[:-1], operands[1:], strict=True):
            if not isinstance(op, ordering):
                continue
            literal = _is_float_literal(left) or _is_float_literal(right)
            valued = (_is_float_value(left) and (_is_number(right) or _is_float_value(right))) or (
                _is_float_value(right) and _is_number(left)
            )
            if literal or valued:
                found.append((node.lineno, ast.unparse(node)))
    return found


def test_audit_finds_what_it_should() -> None:
    """The scanner flags float verdicts and leaves formatting alone."""
    bad = [
        "ok = float(slack) > 0",
        "ok = 0 < float(slack)",
        "ok = c.slack_value >= 0",
        "ok = x > 0.0",
        "ok = -1e-12 <= float(x) < 1",
        "ok = bar.value == 0",
    ]
    for line in bad:
        assert float_comparisons(line), line
    fine = [
        "text = f'{float(x):.3g}'",
        "data = {'value': float(x)}",
        "ok = slack > 0",
        "worst = max(worst, float(m) / r)",
        "ok = x in (0.5, 1.0)",
    ]
    for line in fine:
        assert not float_comparisons(line), line


@pytest.mark.parametrize("module", VERDICT_MODULES)
def test_no_float_compared_with_a_number(module: str) -> None:
    """No verdict in the condition and check modules is decided by a float comparison."""
    source = (ROOT / module).read_text(encoding="utf-8")
    assert float_comparisons(source) == []
