"""Gain synthesis: hand-derived optima, exact certificates, explained infeasibility, every solver path.

White-box test: one test replaces the exact check inside `synthesis._rounding`.
"""

from __future__ import annotations

import json
import math
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from ppc_verify import InputError
from ppc_verify.bounds import AlphaBar
from ppc_verify.design import CertificateRecord, Design, Gains, design_from_data, load_design
from ppc_verify.report import render_certificate
from ppc_verify.synthesis import Certificate, parse_bound, parse_fix, synthesize
from ppc_verify.theorem import evaluate_conditions

F = Fraction
EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "hou-cheng-2024.json"
GP_GAINS = ("h1", "h2", "h3", "h4", "h5", "h6", "a2", "a4", "phi")


AY, AZ = F(147, 100), F(98, 125)          # the exact suprema of the paper's example (docs/paper-example.md)
ALPHA = {"y": AlphaBar.from_rational(AY), "z": AlphaBar.from_rational(AZ)}


def alpha(ay: Fraction, az: Fraction) -> dict[str, AlphaBar]:
    return {"y": AlphaBar.from_rational(ay), "z": AlphaBar.from_rational(az)}


@pytest.fixture(scope="module")
def example() -> Design:
    return load_design(EXAMPLE)


@pytest.fixture(scope="module")
def bare(example: Design) -> Design:
    """The paper's example with every gain removed."""
    return example.model_copy(update={"gains": Gains()})


def with_gains(design: Design, **gains: object) -> Design:
    return design.model_copy(update={"gains": Gains.model_validate({**design.gains.given(), **gains})})


def independent_check(g: dict[str, Fraction], ay: Fraction, az: Fraction) -> bool:
    """C0–C5 straight from docs/theory.md, in exact arithmetic (independent of _conditions.py)."""
    d = g["h3"] - g["h2"]
    return (
        all(g[n] > 0 for n in GP_GAINS)
        and all(g[n] > 0 for n in ("a1", "a3") if n in g)
        and 4 * g["h1"] * g["h4"] > d * d
        and d - 2 * g["h5"] * ay > 0
        and g["h4"] * g["phi"] - g["h6"] * az > 0
        and 2 * g["h6"] * g["phi"] - g["a2"] * g["phi"] * d - 2 * g["h6"] * g["a4"] > 0
        and g["h5"] > g["h4"]
    )


def assert_certified(cert: Certificate, ay: Fraction = AY, az: Fraction = AZ) -> None:
    assert cert.outcome == "certified", (cert.message, cert.conflicts, cert.notes)
    assert cert.feasible
    assert set(GP_GAINS) <= set(cert.gains)
    assert all(isinstance(v, Fraction) for v in cert.gains.values())
    assert independent_check(cert.gains, ay, az)
    again = evaluate_conditions(cert.gains, AlphaBar.from_rational(ay), AlphaBar.from_rational(az))
    assert all(c.holds for c in again)
    assert [c.slack for c in again] == [c.slack for c in cert.conditions]
    assert cert.margin is not None and cert.margin > 1


# --------------------------------------------------------------------------- hand-derived optima


def test_max_margin_with_phi_fixed_matches_the_hand_derived_optimum(bare: Design) -> None:
    # With phi = 1 and default bounds [1e-3, 1e3], C2, C3, C5 chain into C4:
    # a2 d/(2 h6) >= a2 ay az s^3, so C4 reads (a2 ay az s^3 + a4) s <= 1 with a2 = a4 = 1e-3.
    cert = synthesize(bare, fixed={"phi": 1}, alpha=ALPHA, objective="max-margin")
    assert_certified(cert)
    assert cert.gains["phi"] == 1
    c = float(AY * AZ)
    s_star = _bisect(lambda s: 1e-3 * (c * s**4 + s) - 1, 1.0, 100.0)
    assert cert.solver_value == pytest.approx(s_star, rel=1e-6)
    assert s_star * 0.995 <= float(cert.margin) <= s_star * (1 + 1e-9)
    assert cert.objective_value == cert.margin
    assert cert.gains["a2"] == cert.gains["a4"] == F(1, 1000)
    assert cert.solver == "CLARABEL" and cert.status == "optimal" and cert.method == "solver"
    assert any("a2 at its lower bound" in n for n in cert.notes)


def _bisect(f, lo: float, hi: float) -> float:  # type: ignore[no-untyped-def]
    for _ in range(200):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
    return (lo + hi) / 2


def test_min_phi_matches_the_hand_derived_optimum(bare: Design) -> None:
    # C4 >= (a2 ay az m^3 + a4)/phi along the chain C2, C3, C5 at margin m, a2 = a4 = 1e-3
    m = 1.01
    phi_star = m * (1e-3 + 1e-3 * float(AY * AZ) * m**3)
    cert = synthesize(bare, objective="min-phi", alpha=ALPHA)
    assert_certified(cert)
    assert cert.objective_value == cert.gains["phi"]
    assert phi_star <= float(cert.gains["phi"]) <= phi_star * 1.003
    assert cert.margin >= F(101, 100)
    assert any("every phi > 0" in n for n in cert.notes)


def test_min_phi_on_its_own_lower_bound_says_so(bare: Design) -> None:
    cert = synthesize(bare, objective="min-phi", bounds={"phi": (F(1, 10), None)}, alpha=ALPHA)
    assert_certified(cert)
    assert cert.gains["phi"] == F(1, 10)
    assert any("phi sits on its lower bound" in n for n in cert.notes)


def test_min_phi_ignores_the_design_phi_and_refuses_a_fixed_phi(example: Design) -> None:
    failing = with_gains(example, h6=F(3))     # C3 fails: 1.5 - 3*0.784 < 0
    cert = synthesize(failing, objective="min-phi", alpha=ALPHA)
    assert_certified(cert)
    assert cert.gains["h6"] == 3 and cert.gains["h1"] == 10
    assert any("phi = 1 is ignored" in n for n in cert.notes)
    with pytest.raises(InputError, match="min-phi"):
        synthesize(example, objective="min-phi", fixed={"phi": 1}, alpha=ALPHA)


def test_repair_of_the_paper_example_with_h5_lowered(example: Design) -> None:
    # h5 = 1.4 < h4 = 1.5 breaks C5. Scaling h5 up and h4 down by t needs t^2 h5/h4 >= m, so
    # t* = sqrt(m h4/h5); the other conditions keep their margin at t* (C3: 1.226, C2: 1.168).
    broken = with_gains(example, h5=F(7, 5))
    t_star = math.sqrt(1.01 * 1.5 / 1.4)
    cert = synthesize(broken, objective="repair", alpha=ALPHA)
    assert_certified(cert)
    assert cert.margin >= F(101, 100)
    assert t_star * (1 - 1e-9) <= float(cert.objective_value) <= t_star * 1.002
    changed = {n for n in GP_GAINS if cert.gains[n] != example.gains.given()[n] and n != "h5"}
    assert changed == {"h4"}                  # nothing else moves
    assert cert.gains["h5"] > F(7, 5) and cert.gains["h4"] < F(3, 2)
    assert cert.gains["a3"] == F(1, 2)


def test_repair_that_shrinks_h3(example: Design) -> None:
    # C1 fails with h1 = 4: 4*4*1.5 = 24 < 25. Raising h1 alone needs the ratio 25*1.01/24;
    # the minimax repair may also lower h3 (so d) and raise h4: it can only do better.
    broken = with_gains(example, h1=F(4))
    cert = synthesize(broken, objective="repair", alpha=ALPHA)
    assert_certified(cert)
    assert float(cert.objective_value) <= 25 * 1.01 / 24 * 1.002
    assert cert.gains["h2"] == 1                       # only d matters: h2 stays


def test_repair_with_h3_fixed_moves_h2(example: Design) -> None:
    broken = with_gains(example, h1=F(4))
    cert = synthesize(broken, objective="repair", fixed={"h3": 6}, alpha=ALPHA)
    assert_certified(cert)
    assert cert.gains["h3"] == 6
    assert float(cert.objective_value) <= 25 * 1.01 / 24 * 1.002


def test_repair_of_a_passing_design_changes_nothing(example: Design) -> None:
    cert = synthesize(example, objective="repair", alpha=ALPHA)
    assert_certified(cert)
    assert cert.method == "unchanged" and cert.objective_value == 1
    assert {n: cert.gains[n] for n in GP_GAINS} == {n: example.gains.given()[n] for n in GP_GAINS}


def test_repair_with_an_explicit_margin_moves_a_passing_design(example: Design) -> None:
    # the paper's gains have margin 625/588 = 1.063 (C2); asking for 1.1 forces a change
    cert = synthesize(example, objective="repair", margin=F(11, 10), alpha=ALPHA)
    assert_certified(cert)
    assert cert.margin >= F(11, 10) and cert.objective_value > 1


def test_design_gains_count_as_fixed(example: Design) -> None:
    partial = with_gains(example.model_copy(update={"gains": Gains()}), h4=F(3, 2), h2=F(1))
    cert = synthesize(partial, alpha=ALPHA)
    assert_certified(cert)
    assert cert.gains["h4"] == F(3, 2) and cert.gains["h2"] == 1
    assert set(cert.fixed) == {"h4", "h2"}


def test_every_gain_fixed_is_a_verification(example: Design) -> None:
    cert = synthesize(example, alpha=ALPHA)
    assert_certified(cert)
    assert cert.method == "unchanged" and cert.status == "not-solved"
    # C2 has the smallest margin: (h3 - h2)/(2 h5 ay) = 5/4.704 (C5: 1.6/1.5 = 1.0667)
    assert cert.margin == F(625, 588)


def test_alpha_zero_and_negative(bare: Design) -> None:
    zero = alpha(F(0), F(0))
    cert = synthesize(bare, fixed={"phi": 1}, alpha=zero)
    assert_certified(cert, F(0), F(0))
    # with alpha_y < 0 C2 holds even for h3 <= h2 (C2 reads 2 h5 |alpha_y| > h2 - h3)
    negative = alpha(F(-1), F(1, 2))
    cert = synthesize(bare, fixed={"h2": 2, "h3": 1, "phi": 1}, alpha=negative)
    assert_certified(cert, F(-1), F(1, 2))
    assert cert.gains["h3"] - cert.gains["h2"] == -1
    # h3 = h2 with alpha_y = 0: C2 reads 0 > 0
    cert = synthesize(bare, fixed={"h2": 1, "h3": 1}, alpha=zero)
    assert cert.outcome == "infeasible" and "C2 cannot hold" in cert.conflicts[0]


# --------------------------------------------------------------------------- infeasibility explained


def test_c5_conflict_names_both_fixed_gains(bare: Design) -> None:
    cert = synthesize(bare, fixed={"h5": 1, "h4": 2}, alpha=ALPHA)
    assert cert.outcome == "infeasible" and not cert.feasible
    assert any("C5 cannot hold: h5 = 1 and h4 = 2 are both fixed" in c for c in cert.conflicts)
    assert cert.gains == {} and cert.margin is None
    with pytest.raises(InputError, match="no certificate"):
        cert.to_record()
    assert "C5 cannot hold" in render_certificate(cert)


def test_h3_not_above_h2_is_a_c2_conflict(bare: Design) -> None:
    cert = synthesize(bare, fixed={"h2": 2, "h3": 1}, alpha=ALPHA)
    assert cert.outcome == "infeasible"
    assert "C2 cannot hold: h3 - h2 = -1 <= 0" in cert.conflicts[0]
    assert "h3 = 1" in cert.conflicts[0] and "h2 = 2" in cert.conflicts[0]


def test_bounds_that_leave_no_room_for_d(bare: Design) -> None:
    cert = synthesize(bare, fixed={"h2": 5}, bounds={"h3": (None, 4)}, alpha=ALPHA)
    assert cert.outcome == "infeasible"
    assert cert.conflicts[0].startswith("C2 cannot hold") and "h3 <= 4" in cert.conflicts[0]


def test_non_positive_fixed_gain_is_a_c0_conflict(bare: Design) -> None:
    cert = synthesize(bare, fixed={"phi": -1}, alpha=ALPHA)
    assert cert.outcome == "infeasible" and cert.conflicts[0].startswith("C0 cannot hold: phi = -1 is fixed")


def test_conflict_through_bounds_is_located_by_the_elastic_problem(bare: Design) -> None:
    # C3 needs h4 phi > alpha_z h6 but h6 >= 10 and h4 <= 1, phi = 1: h4 phi/(az h6) <= 1/7.84
    cert = synthesize(bare, fixed={"phi": 1}, bounds={"h6": (10, None), "h4": (None, 1)}, alpha=ALPHA,
                      objective="max-margin")
    assert cert.outcome == "infeasible"
    assert "C3" in cert.relaxations and cert.relaxations["C3"] == pytest.approx(7.84, rel=1e-4)
    text = " ".join(cert.conflicts)
    assert "C3 cannot hold" in text and "phi = 1 (fixed)" in text and "h6 at its lower bound 10" in text


def test_margin_on_the_boundary_is_explained(bare: Design) -> None:
    # h5 = 1 fixed and h4 >= 1: C5 can at best hold with equality
    cert = synthesize(bare, fixed={"h5": 1}, bounds={"h4": (1, 2)}, alpha=ALPHA)
    assert cert.outcome == "infeasible"
    assert any("C5 can at best hold with equality" in c and "h5 = 1 (fixed)" in c for c in cert.conflicts)


def test_min_phi_margin_out_of_reach(bare: Design) -> None:
    # h4, h5 in [1, 2] cap C5's margin h5/h4 at 2, whatever the other gains
    bounds = {"h4": (1, 2), "h5": (1, 2)}
    cert = synthesize(bare, objective="min-phi", margin=100, bounds=bounds, alpha=ALPHA)
    assert cert.outcome == "infeasible" and cert.status == "infeasible"
    assert "not with margin 100" in cert.conflicts[0]
    assert "largest margin within the constraints is 2" in cert.conflicts[0]
    assert cert.relaxations["C5"] == pytest.approx(50, rel=1e-4)
    assert any("also infeasible with default bounds [1/1000000000, 1000000000]" in n for n in cert.notes)


def test_large_alpha_widens_the_default_bounds(bare: Design) -> None:
    # with alpha_y = alpha_z = 1e4 the chain C2, C5, C3 forces h6 < 1e3/(2e4 * 1e4) < 1e-3
    big = alpha(F(10**4), F(10**4))
    cert = synthesize(bare, fixed={"phi": 1}, alpha=big, objective="max-margin")
    assert_certified(cert, F(10**4), F(10**4))
    assert "default bounds [1/1000, 1000]" in cert.notes[0]
    assert cert.gains["h6"] < F(1, 1000)


def test_fixed_condition_with_too_little_margin(example: Design) -> None:
    # repair with h4, h5 fixed: C5 holds (1.6 > 1.5) but only with margin 1.0667 < 1.1
    cert = synthesize(example, objective="repair", fixed={"h4": F(3, 2), "h5": F(8, 5)}, margin=F(11, 10),
                      alpha=ALPHA)
    assert cert.outcome == "infeasible"
    assert cert.conflicts[0].startswith("C5 holds but only with margin 1.06667 < 1.1")


def test_unusable_alpha_is_reported(bare: Design) -> None:
    bad = {"y": AlphaBar.invalid("alpha(t) is unbounded above"), "z": AlphaBar.from_rational(AZ)}
    cert = synthesize(bare, alpha=bad)
    assert cert.outcome == "infeasible"
    assert cert.conflicts[0].startswith("C2 cannot be evaluated: rho_y: alpha(t) is unbounded above")


# --------------------------------------------------------------------------- solver outcomes


def test_user_limit_is_verified_or_falls_back(bare: Design) -> None:
    cert = synthesize(bare, fixed={"phi": 1}, solver_options={"max_iter": 1}, alpha=ALPHA)
    assert cert.outcome in ("certified", "failed")
    if cert.feasible:
        assert_certified(cert)
        assert cert.method in ("solver", "witness")
        assert cert.gains["phi"] == 1


def _patch_solve(monkeypatch: pytest.MonkeyPatch, behaviour: str) -> None:
    import cvxpy as cp

    original = cp.Problem.solve

    def fake(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        if behaviour == "error":
            raise cp.SolverError("Clarabel crashed")
        if behaviour == "none":
            return None
        result = original(self, *args, **kwargs)
        self._status = behaviour
        return result

    monkeypatch.setattr(cp.Problem, "solve", fake)


@pytest.mark.parametrize("behaviour", ["error", "none", "unbounded"])
def test_solver_failure_uses_the_constructive_witness(
    bare: Design, monkeypatch: pytest.MonkeyPatch, behaviour: str
) -> None:
    _patch_solve(monkeypatch, behaviour)
    for objective in ("max-margin", "min-phi"):
        fixed = {"phi": 1} if objective == "max-margin" else {}
        cert = synthesize(bare, fixed=fixed, objective=objective, alpha=ALPHA)
        assert_certified(cert)
        assert cert.method == "witness"
        assert any("constructive witness" in n for n in cert.notes)
        if behaviour == "error":
            assert cert.status == "solver_error"


def test_solver_failure_without_a_fitting_witness_fails_honestly(
    bare: Design, monkeypatch: pytest.MonkeyPatch
) -> None:
    _patch_solve(monkeypatch, "error")
    cert = synthesize(bare, fixed={"phi": 1, "h4": 3}, alpha=ALPHA)
    assert cert.outcome == "failed" and not cert.feasible and cert.gains == {}
    assert "Clarabel crashed" in cert.message


def test_inaccurate_status_is_verified_and_noted(bare: Design, monkeypatch: pytest.MonkeyPatch) -> None:
    _patch_solve(monkeypatch, "optimal_inaccurate")
    cert = synthesize(bare, fixed={"phi": 1}, alpha=ALPHA)
    assert_certified(cert)
    assert cert.status == "optimal_inaccurate"
    assert any("may not be optimal" in n for n in cert.notes)


def test_infeasible_status_from_the_solver_is_explained(
    bare: Design, monkeypatch: pytest.MonkeyPatch
) -> None:
    # a solver that reports "infeasible" for a feasible problem is not believed: infeasibility
    # is said only with an exact proof; here the constructive witness certifies instead
    _patch_solve(monkeypatch, "infeasible")
    cert = synthesize(bare, fixed={"phi": 1}, alpha=ALPHA, objective="max-margin")
    assert_certified(cert)
    assert cert.method == "witness"
    # without a fitting witness: "no certificate found", never "infeasible"
    cert = synthesize(bare, fixed={"phi": 1, "h4": 3}, alpha=ALPHA, objective="max-margin")
    assert cert.outcome == "failed" and cert.status == "infeasible"
    assert "infeasibility is not proven" in cert.message
    assert all(c.startswith("numerically (not a proof)") for c in cert.conflicts[1:])
    assert any(n.startswith("tried: rounding") for n in cert.notes)


@pytest.mark.slow
def test_unverifiable_candidates_are_never_certified(bare: Design, monkeypatch: pytest.MonkeyPatch) -> None:
    # if the exact check rejected every candidate (and the witness), nothing may come out certified
    import ppc_verify.synthesis._rounding as rounding

    def rejecting(gains, alpha_y, alpha_z):  # type: ignore[no-untyped-def]
        results = evaluate_conditions(gains, alpha_y, alpha_z)
        return [r.model_copy(update={"holds": False}) if r.id == "C2" else r for r in results]

    monkeypatch.setattr(rounding, "evaluate_conditions", rejecting)
    for objective in ("max-margin", "min-phi", "repair"):
        cert = synthesize(bare, fixed={"phi": 1} if objective != "min-phi" else {}, objective=objective,
                          alpha=ALPHA)
        assert cert.outcome == "failed" and not cert.feasible and cert.gains == {}
        assert "never verified exactly" in cert.message


def test_rounding_pulls_into_the_interior(bare: Design) -> None:
    # the largest margin is 1/(1 - 1e-7): 3 significant digits would round h4 up to 1
    lo = F(9999999, 10**7)
    cert = synthesize(bare, fixed={"h5": 1}, bounds={"h4": (lo, 2)}, alpha=ALPHA)
    assert_certified(cert)
    assert cert.gains["h4"] == lo


def test_compiled_problems_are_reused(bare: Design) -> None:
    first = synthesize(bare, fixed={"phi": 1}, alpha=ALPHA)
    second = synthesize(bare, fixed={"phi": 2}, alpha=ALPHA)   # same structure, other numbers
    assert_certified(first)
    assert_certified(second)
    assert second.gains["phi"] == 2 and first.gains != second.gains


# --------------------------------------------------------------------------- misuse is an exception


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"objective": "fastest"}, "unknown objective"),
        ({"fixed": {"h7": 1}}, "unknown gain 'h7'"),
        ({"fixed": {"phi": "abc"}}, "not a number"),
        ({"fixed": {"phi": 10**20}}, "beyond what the solver can use"),
        ({"bounds": {"h1": (2, 1)}}, "above upper bound"),
        ({"bounds": {"h1": (0, 1)}}, "must be > 0"),
        ({"bounds": {"a3": (1, 2)}}, "a3 enters no condition"),
        ({"bounds": {"h1": 5}}, "expected a pair"),
        ({"fixed": {"h1": 5}, "bounds": {"h1": (1, 2)}}, "outside its bounds"),
        ({"margin": F(1, 2)}, "margin must be >= 1"),
    ],
)
def test_malformed_calls_raise_input_error(bare: Design, kwargs: dict, message: str) -> None:
    with pytest.raises(InputError, match=message):
        synthesize(bare, alpha=ALPHA, **kwargs)


def test_parse_fix_and_bound() -> None:
    assert parse_fix("phi=1") == ("phi", F(1))
    assert parse_fix(" h5 = 0.1 ") == ("h5", F(1, 10))
    assert parse_fix("a3=1/3") == ("a3", F(1, 3))
    assert parse_bound("h1=0.1:100") == ("h1", (F(1, 10), F(100)))
    assert parse_bound("h1=:100") == ("h1", (None, F(100)))
    assert parse_bound("h6=2:") == ("h6", (F(2), None))
    for bad, message in [("phi", "NAME=VALUE"), ("phi=", "NAME=VALUE"), ("x=1", "unknown gain"),
                         ("phi=1e999", r"out of range \(decimal exponent beyond ±400\)"), ("phi=abc", "not a number")]:
        with pytest.raises(InputError, match=message):
            parse_fix(bad)
    for bad, message in [("h1=1", "NAME=LO:HI"), ("h1=3:2", "above upper bound"), ("a1=1:2", "a1 enters"),
                         ("h1=-1:2", "must be > 0"), ("h1=a:2", "lower bound")]:
        with pytest.raises(InputError, match=message):
            parse_bound(bad)


# --------------------------------------------------------------------------- the certificate block


def test_design_with_gains_and_record_round_trip(bare: Design, tmp_path: Path) -> None:
    cert = synthesize(bare, fixed={"phi": 1}, bounds={"h1": (1, 100)}, alpha=ALPHA)
    assert_certified(cert)
    out = cert.design_with_gains(bare)
    assert out.gains.given() == {n: cert.gains[n] for n in cert.gains}
    record = out.certificate
    assert isinstance(record, CertificateRecord)
    assert record.objective == "balanced"
    assert record.margin == f"{cert.margin.numerator}/{cert.margin.denominator}"
    assert record.alpha_bar.y == "147/100" and record.alpha_bar.z == "98/125"
    assert record.conditions["C5"] == cert.conditions[5].slack
    assert record.fixed == ["phi"] and record.bounds == {"h1": ["1", "100"]}
    assert record.validation is None and record.ppc_verify_version
    data = out.model_dump(mode="json", by_alias=True, exclude_none=True)
    path = tmp_path / "out.json"
    path.write_text(json.dumps(data))
    loaded = load_design(path)                 # JSON floats come back as Fractions: still valid
    assert loaded.certificate == record
    assert loaded.gains.given() == out.gains.given()


def test_certificate_block_is_strict(example: Design) -> None:
    data = json.loads(EXAMPLE.read_text())
    good = {"objective": "max-margin", "objective_value": "5", "margin": 5, "margin_value": 5.0,
            "solver": "CLARABEL", "status": "optimal", "solve_time_s": 0.01,
            "alpha_bar": {"y": "147/100", "z": 0.784}, "conditions": {"C1": "35"},
            "ppc_verify_version": "0.1.0"}
    design = design_from_data({**data, "certificate": good})
    assert design.certificate is not None and design.certificate.margin == "5"
    assert design.certificate.alpha_bar.z == "98/125"
    for change in ({"colour": "red"}, {"objective": "fastest"}, {"margin": "abc"}, {"fixed": ["h7"]},
                   {"conditions": {"C9": "1"}}, {"solve_time_s": -1}):
        with pytest.raises(InputError):
            design_from_data({**data, "certificate": {**good, **change}})


def test_the_certificate_block_agrees_with_the_json_output(bare: Design) -> None:
    # one serializer: the design file's block and `synthesize --format json` say the same
    cert = synthesize(bare, fixed={"phi": 1}, bounds={"h1": (1, 100)}, alpha=ALPHA)
    assert_certified(cert)
    data = cert.to_json()
    record = cert.to_record().model_dump(mode="json")
    for key in ("objective", "objective_value", "margin", "margin_value", "solver", "status", "alpha_bar",
                "bounds"):
        assert record[key] == data[key], key
    assert record["conditions"] == {c["id"]: c["slack"] for c in data["conditions"]}
    assert record["fixed"] == list(data["fixed"]) == ["phi"] and record["method"] == data["method"] == "solver"
    assert F(record["margin"]) == cert.margin and F(data["gains"]["h5"]) == cert.gains["h5"]
    assert list(data["gains"]) == [n for n in ("h1", "h2", "h3", "h4", "h5", "h6", "a2", "a3", "a4", "phi")]


def test_render_and_json(bare: Design) -> None:
    cert = synthesize(bare, fixed={"phi": 1}, alpha=ALPHA)
    text = render_certificate(cert)
    assert "margin" in text and "✓ C5" in text and "phi = 1" in text and "CLARABEL" in text
    plain = render_certificate(cert, ascii_only=True)
    assert plain.isascii() and "ok C5" in plain
    data = cert.to_json()
    json.dumps(data)
    assert data["outcome"] == "certified" and data["gains"]["phi"] == "1"
    assert data["margin"] == f"{cert.margin.numerator}/{cert.margin.denominator}"
    assert [c["id"] for c in data["conditions"]] == ["C0", "C1", "C2", "C3", "C4", "C5"]
    infeasible = synthesize(bare, fixed={"h5": 1, "h4": 2}, alpha=ALPHA)
    assert "✗ C5 cannot hold" in render_certificate(infeasible)
    assert render_certificate(infeasible, ascii_only=True).isascii()
    assert infeasible.to_json()["conflicts"]


# --------------------------------------------------------------------------- property tests

ratios = st.fractions(min_value=F(6, 5), max_value=F(3), max_denominator=20)
unit = st.fractions(min_value=F(1, 10), max_value=F(1), max_denominator=20)
spread = st.fractions(min_value=F(1, 5), max_value=F(5), max_denominator=20)
alphas = st.one_of(st.just(F(0)), st.fractions(min_value=F(1, 100), max_value=F(5), max_denominator=100))


@st.composite
def satisfiable(draw: st.DrawFn) -> tuple[Fraction, Fraction, dict[str, Fraction]]:
    """ᾱ values and a point satisfying C0–C5 with margin >= 1.2 (built along the conditions)."""
    ay, az = draw(alphas), draw(alphas)
    phi = draw(st.fractions(min_value=F(1, 10), max_value=F(10), max_denominator=20))
    h4 = draw(spread)
    h5 = h4 * draw(ratios)
    d = 2 * ay * h5 * draw(ratios) if ay > 0 else draw(spread)
    h1 = d * d / (4 * h4) * draw(ratios)
    h6 = h4 * phi / (az * draw(ratios)) if az > 0 else draw(spread)
    a4 = phi * F(2, 5) * draw(unit)
    a2 = 2 * h6 * F(2, 5) * draw(unit) / d
    h2 = draw(spread)
    point = {"h1": h1, "h2": h2, "h3": h2 + d, "h4": h4, "h5": h5, "h6": h6, "a2": a2, "a4": a4, "phi": phi}
    point = {n: v.limit_denominator(10**4) if v > F(1, 100) else v for n, v in point.items()}
    assume(all(F(1, 100) <= v <= 100 for v in point.values()))
    assume(independent_check(point, ay, az))
    return ay, az, point


SLOW_OK = [HealthCheck.too_slow, HealthCheck.filter_too_much]


@pytest.mark.slow
@settings(max_examples=40, deadline=None, suppress_health_check=SLOW_OK)
@given(case=satisfiable(), names=st.sets(st.sampled_from(GP_GAINS)), min_phi=st.booleans())
def test_certificates_pass_the_exact_check_and_keep_fixed_values(
    bare: Design, case: tuple[Fraction, Fraction, dict[str, Fraction]], names: set[str], min_phi: bool
) -> None:
    ay, az, point = case
    fixed = {n: point[n] for n in names}
    objective = "min-phi" if min_phi and "phi" not in fixed else "max-margin"
    cert = synthesize(bare, fixed=fixed, objective=objective, alpha=alpha(ay, az))
    assert_certified(cert, ay, az)
    for name, value in fixed.items():
        assert cert.gains[name] == value
    for name in set(GP_GAINS) - set(fixed) - {"h2", "h3"}:
        assert F(1, 1000) <= cert.gains[name] <= 1000
    if objective == "min-phi":
        assert cert.margin >= F(101, 100)
        assert cert.gains["phi"] <= point["phi"] * F(1002, 1000)    # the point is feasible for min-phi
    out = cert.design_with_gains(bare)
    assert out.gains.given() == cert.gains


@settings(max_examples=30, deadline=None, suppress_health_check=SLOW_OK)
@given(case=satisfiable(), broken=st.sampled_from(("h1", "h4", "h5", "h6", "a2", "a4", "phi")),
       factor=st.sampled_from((F(1, 4), F(1, 2), F(2), F(4))),
       names=st.sets(st.sampled_from(GP_GAINS), max_size=2))
@pytest.mark.slow
def test_repair_certifies_and_changes_only_free_gains(
    bare: Design, case: tuple[Fraction, Fraction, dict[str, Fraction]], broken: str, factor: Fraction,
    names: set[str],
) -> None:
    ay, az, point = case
    start = {**point, broken: point[broken] * factor}
    fixed = {n: start[n] for n in names if n != broken}
    design = bare.model_copy(update={"gains": Gains.model_validate(start)})
    cert = synthesize(design, objective="repair", fixed=fixed, alpha=alpha(ay, az))
    assert_certified(cert, ay, az)
    for name, value in fixed.items():
        assert cert.gains[name] == value
    # the unbroken point is a repair with ratio 1/factor or factor: the optimum is no worse
    if broken not in fixed and cert.method == "solver":
        assert float(cert.objective_value) <= float(max(factor, 1 / factor)) * 1.002


# --------------------------------------------------------------------------- end to end, with the real ᾱ




COMPATIBLE = EXAMPLE.with_name("hou-cheng-2024-compatible.json")
"""The paper's example with rho_y rate 1: funnel compatibility (F1) holds, so gains can pass check."""


@pytest.fixture(scope="module")
def compatible() -> Design:
    return load_design(COMPATIBLE)


def test_end_to_end_synthesized_design_passes_check(bare: Design, compatible: Design) -> None:
    import ppc_verify

    cert = synthesize(bare, fixed={"phi": 1})
    assert_certified(cert)
    assert cert.alpha_bar == {"y": AY, "z": AZ}
    out = cert.design_with_gains(bare)
    report = ppc_verify.check(out, simulate=False)
    # C0-C5 hold, but the paper's funnels fail F1 at t = 0 and no gains can change that
    assert all(c.holds for c in report.conditions) and report.compatibility is not None
    assert report.verdict == "fail" and [f[:8] for f in report.failures] == ["F1 fails"]
    assert [c.slack for c in report.conditions] == [c.slack for c in cert.conditions]
    blank = compatible.model_copy(update={"gains": Gains()})
    cert = synthesize(blank, fixed={"phi": 1})
    assert_certified(cert, F(49, 50), AZ)
    report = ppc_verify.check(cert.design_with_gains(blank), simulate=False)
    assert report.verdict == "pass", report.failures


@pytest.mark.parametrize("objective", ["max-margin", "min-phi", "repair"])
def test_end_to_end_every_objective(compatible: Design, objective: str) -> None:
    import ppc_verify

    blank = compatible.model_copy(update={"gains": Gains()})
    design = with_gains(compatible, h5=F(7, 5)) if objective == "repair" else blank
    cert = synthesize(design, objective=objective)
    assert_certified(cert, F(49, 50), AZ)
    report = ppc_verify.check(cert.design_with_gains(design), simulate=False)
    assert [f for f in report.failures if not f.startswith("F1")] == []


def test_importing_synthesis_does_not_import_cvxpy() -> None:
    import subprocess
    import sys

    code = ("import sys; from ppc_verify.synthesis import Certificate, synthesize; "
            "from ppc_verify.design import CertificateRecord, Design; print('cvxpy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=Path(__file__).resolve().parent.parent)
    assert out.stdout.strip() == "False"


# --------------------------------------------------------------------------- C4 with |h3 - h2|, honest infeasibility


def independent_check_abs(g: dict[str, Fraction], ay: Fraction, az: Fraction) -> bool:
    """C0–C5 with C4 on |h3 − h2| (docs/theory.md), in exact arithmetic."""
    d = g["h3"] - g["h2"]
    return (
        all(g[n] > 0 for n in GP_GAINS)
        and 4 * g["h1"] * g["h4"] > d * d
        and d - 2 * g["h5"] * ay > 0
        and g["h4"] * g["phi"] - g["h6"] * az > 0
        and 2 * g["h6"] * g["phi"] - g["a2"] * g["phi"] * abs(d) - 2 * g["h6"] * g["a4"] > 0
        and g["h5"] > g["h4"]
    )


def test_negative_h3_minus_h2_uses_its_absolute_value_in_c4(bare: Design) -> None:
    # rho_y = e^t: alpha_y = -1; h3 - h2 = -2 and a2 = 100 fixed. C4 on |d| needs
    # 2 h6 phi - 200 phi - 2 h6 a4 > 0, i.e. h6 > 100 phi/(phi - a4): the GP must choose h6 > 100
    negative = alpha(F(-1), F(1, 2))
    cert = synthesize(bare, fixed={"h2": 3, "h3": 1, "a2": 100, "phi": 1}, alpha=negative)
    assert cert.outcome == "certified", (cert.message, cert.conflicts)
    assert independent_check_abs(cert.gains, F(-1), F(1, 2))
    assert cert.gains["h6"] > 100
    # with h6 = 1 as well, C4 on |d| cannot hold: a2 |d|/(2 h6) = 100 >= 1 whatever a4 is
    cert = synthesize(bare, fixed={"h2": 3, "h3": 1, "a2": 100, "phi": 1, "h6": 1}, alpha=negative)
    assert cert.outcome == "infeasible"
    assert any(c.startswith("proof: C4: its left side is at least 100") for c in cert.conflicts)


def test_alpha_y_zero_floor_of_d_comes_from_the_bounds(bare: Design) -> None:
    # alpha_y = 0: d enters only C1 and C4 (a2 d/(2 h6) + a4/phi), so the margin's supremum is
    # approached as d -> 0. With phi = 1, a4 >= 1/100 it is phi/a4 = 100 (C3, C5 can be made
    # slacker: h5 = 1000, h4 = 10, h6 <= h4/(100 alpha_z)). A floor d >= 1e-3 with a2 >= 1,
    # h6 <= 1 caps it below 1/(5e-4 + 1/100) = 95.24.
    zero = alpha(F(0), AZ)
    cert = synthesize(bare, fixed={"phi": 1}, bounds={"a4": (F(1, 100), None), "a2": (1, None),
                                                      "h6": (None, 1)}, alpha=zero, objective="max-margin")
    assert_certified(cert, F(0), AZ)
    assert F(995, 10) <= cert.margin < 100
    assert cert.solver_value is not None and cert.solver_value == pytest.approx(100, rel=1e-5)


def _thin(k: int) -> dict[str, object]:
    # all gains but h4 fixed: C1 needs h4 > (h3 - h2)^2/(4 h1) = 1, C5 needs h4 < h5 = 1 + 43e-k
    return {"h1": 1, "h2": 1, "h3": 3, "h5": 1 + F(43, 10**k), "h6": 1, "a2": F(1, 10), "a4": F(1, 10), "phi": 1}


@pytest.mark.parametrize("k", [11, 14, 15])
def test_thin_feasible_set_is_certified_not_called_infeasible(bare: Design, k: int) -> None:
    # k = 11: the witness h4 = 1 + 2.15e-10 has C1 slack 8.6e-10 (the audit case); at k = 14
    # rounding the solver's point never verifies and exact coordinate ascent finds the point
    half = alpha(F(1, 2), F(1, 2))
    cert = synthesize(bare, fixed=_thin(k), alpha=half)
    assert_certified(cert, F(1, 2), F(1, 2))
    assert 1 < cert.gains["h4"] < 1 + F(43, 10**k)
    slack = 4 * cert.gains["h4"] - 4
    assert F(0) < slack < F(172, 10**k)


def test_thin_feasible_set_with_two_free_gains(bare: Design) -> None:
    # h4 > 7/12 (C1) and h4 < h5 <= 7/12 + 43e-13: coordinate ascent moves h5 up, then h4
    half = alpha(F(1, 2), F(1, 2))
    fixed = {"h1": F(7, 3), "h2": 1, "h3": F(10, 3), "h6": 1, "a2": F(1, 10), "a4": F(1, 10), "phi": 1}
    cert = synthesize(bare, fixed=fixed, bounds={"h5": (None, F(7, 12) + F(43, 10**13))}, alpha=half)
    assert_certified(cert, F(1, 2), F(1, 2))


def test_infeasibility_is_proven_by_an_exact_farkas_certificate(bare: Design) -> None:
    # C2 * C5 * C3 = 2 ay az h6/(d phi): with h6 >= 10, d <= 1, phi = 1 the product of the left
    # sides is at least 2 * 1.47 * 0.784 * 10 = 14406/625 >= 1, yet each must be < 1
    cert = synthesize(bare, fixed={"phi": 1, "h2": 1}, bounds={"h6": (10, None), "h3": (None, 2)},
                      alpha=ALPHA, objective="max-margin")
    assert cert.outcome == "infeasible"
    proof = cert.conflicts[-1]
    assert proof.startswith("proof: no point satisfies C2 and C3 and C5")
    assert "14406/625 >= 1" in proof


def test_proof_uses_lower_bounds_of_alpha() -> None:
    from ppc_verify.synthesis import prove_infeasible

    box = {"h5": (F(1), F(2)), "h4": (F(1, 2), F(1)), "h6": (F(10), F(20))}
    const = {"phi": F(1), "d": F(1), "h1": F(100), "a2": F(1, 100), "a4": F(1, 100)}
    # C3: az h6/(h4 phi) >= az * 10: infeasible for az = 1/10 (equality), feasible below
    assert prove_infeasible(const, F(0), F(1, 10), box, F(1)) is not None
    assert prove_infeasible(const, F(0), F(1, 11), box, F(1)) is None


# --------------------------------------------------------------------------- balanced (the default)


def test_balanced_is_max_margin_over_a_log_centred_box(bare: Design) -> None:
    cert = synthesize(bare, fixed={"phi": 1}, alpha=ALPHA)
    assert_certified(cert)
    assert cert.objective == "balanced"
    free = [n for n in GP_GAINS if n not in ("phi", "h3")]
    assert all(F(1, 3) <= cert.gains[n] <= 3 for n in free)
    assert F(1, 3) < cert.gains["h3"] - cert.gains["h2"] <= 3 - F(1, 3)
    # the same problem as max-margin with every free gain bounded by the box
    box = {n: (F(1, 10), F(10)) for n in GP_GAINS if n != "phi"}
    wide = synthesize(bare, fixed={"phi": 1}, alpha=ALPHA, box=(F(1, 10), 10))
    same = synthesize(bare, fixed={"phi": 1}, alpha=ALPHA, objective="max-margin", bounds=box)
    assert wide.gains == same.gains and wide.margin == same.margin
    assert cert.margin is not None and wide.margin is not None and 1 < cert.margin < wide.margin


def test_balanced_widens_its_box_for_a_large_alpha(bare: Design) -> None:
    big = alpha(F(100), F(100))
    cert = synthesize(bare, fixed={"phi": 1}, alpha=big)
    assert_certified(cert, F(100), F(100))
    assert "within the default bounds [1/3, 3]" in cert.notes[0]


# --------------------------------------------------------------------------- written designs are reproducible


def test_a_written_design_is_byte_identical_across_runs(tmp_path: Path) -> None:
    # timing is not reproducible: it stays in the printed and JSON result, never in the file
    from ppc_verify.cli import main

    bare = Path(__file__).resolve().parent.parent / "examples" / "hou-cheng-2024-no-gains.json"
    texts = []
    for name in ("a.json", "b.json"):
        out = tmp_path / name
        assert main(["synthesize", "--no-simulate", "--funnel-rates", str(bare), "-o", str(out)]) == 0
        texts.append(out.read_bytes())
    assert texts[0] == texts[1]
    block = json.loads(texts[0])["certificate"]
    assert "solve_time_s" not in block and "total_time_s" not in block
    assert load_design(tmp_path / "a.json").certificate is not None     # still a valid design file


def test_an_old_certificate_block_with_solve_time_still_loads(example: Design) -> None:
    data = json.loads(EXAMPLE.read_text())
    block = {"objective": "max-margin", "objective_value": "5", "margin": 5, "margin_value": 5.0,
             "solver": "CLARABEL", "status": "optimal", "alpha_bar": {"y": "147/100", "z": 0.784},
             "conditions": {"C1": "35"}, "ppc_verify_version": "0.1.0"}
    assert design_from_data({**data, "certificate": block}).certificate is not None
    old = design_from_data({**data, "certificate": {**block, "solve_time_s": 0.01}})
    assert old.certificate is not None and old.certificate.solve_time_s == 0.01


def test_synthesize_and_synthesize_validated_say_how_they_differ_first() -> None:
    import ppc_verify as pv

    first = {name: (getattr(pv, name).__doc__ or "").strip().splitlines()[0]
             for name in ("synthesize", "synthesize_validated")}
    assert "synthesize_validated" in first["synthesize"] and "no simulation" in first["synthesize"]
    assert "pv.synthesize" in first["synthesize_validated"] and "simulation" in first["synthesize_validated"]
    api = (Path(__file__).resolve().parent.parent / "docs" / "api.md").read_text()
    section = api.split("## `pv.synthesize`", 1)[1]
    first = section.split("\n\n")[1]              # the paragraph under the heading
    assert "pv.synthesize_validated" in first and "no simulation" in first
    validated = section[section.index("`pv.synthesize_validated(design"):]
    assert "is `pv.synthesize` plus the\nvalidation simulation" in validated.split("\n\n")[0]
