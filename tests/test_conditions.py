"""C0–C5 decided exactly, on hand-derived slacks."""

from __future__ import annotations

from fractions import Fraction

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ppc_verify.bounds import AlphaBar
from ppc_verify.theorem import evaluate_conditions

F = Fraction
REFERENCE = {
    "h1": F(10), "h2": F(1), "h3": F(6), "h4": F(3, 2), "h5": F(8, 5), "h6": F(3, 2),
    "a2": F(1, 10), "a3": F(1, 2), "a4": F(1, 10), "phi": F(1),
}


AY, AZ = AlphaBar.from_rational(F(147, 100)), AlphaBar.from_rational(F(98, 125))


def by_id(gains: dict[str, Fraction], ay: AlphaBar = AY, az: AlphaBar = AZ) -> dict:
    return {c.id: c for c in evaluate_conditions(gains, ay, az)}


def test_reference_slacks_by_hand() -> None:
    c = by_id(REFERENCE)
    assert all(r.holds for r in c.values())
    assert c["C0"].slack == "1/10"            # the smallest gain (a2 = a4 = 1/10)
    assert c["C1"].slack == "35"              # 4·10·1.5 − 5² = 60 − 25
    assert c["C2"].slack == "37/125"          # 5 − 2·1.6·1.47 = 0.296
    assert c["C3"].slack == "81/250"          # 1.5 − 1.5·0.784 = 0.324
    assert c["C4"].slack == "11/5"            # 3 − 0.5 − 0.3 = 2.2
    assert c["C5"].slack == "1/10"            # 1.6 − 1.5


@pytest.mark.parametrize(
    ("change", "cid"),
    [
        ({"h3": F(5704, 1000)}, "C2"),               # d = 2 h5 ᾱ_y exactly
        ({"h4": F(1176, 1000)}, "C3"),               # h4 φ = h6 ᾱ_z exactly
        ({"h5": F(3, 2)}, "C5"),                     # h5 = h4
        ({"h1": F(25, 6)}, "C1"),                    # 4 h1 h4 = 25 = d²
    ],
)
def test_zero_slack_fails(change: dict[str, Fraction], cid: str) -> None:
    c = by_id({**REFERENCE, **change})
    assert c[cid].slack == "0" and not c[cid].holds
    assert c[cid].suggestion


def test_one_part_in_1e17_is_decided() -> None:
    tiny = F(1, 10**17)
    c = by_id({**REFERENCE, "h3": F(5704, 1000) + tiny})
    assert c["C2"].holds and c["C2"].slack == "1/100000000000000000"
    c = by_id({**REFERENCE, "h3": F(5704, 1000) - tiny})
    assert not c["C2"].holds and c["C2"].slack == "-1/100000000000000000"


def test_c4_by_hand() -> None:
    # 2·1.5·1 − a2·1·5 − 2·1.5·0.1 = 2.7 − 5 a2 > 0  ⇔  a2 < 0.54
    assert not by_id({**REFERENCE, "a2": F(54, 100)})["C4"].holds
    assert by_id({**REFERENCE, "a2": F(53, 100)})["C4"].holds


def test_c0_names_the_bad_gain() -> None:
    c = by_id({**REFERENCE, "a4": F(0)})
    assert not c["C0"].holds and "a4 = 0" in (c["C0"].message or "")
    c = by_id({**REFERENCE, "a3": F(-1)})
    assert not c["C0"].holds and "a3 = -1" in (c["C0"].message or "")


def test_invalid_alpha_makes_c2_fail_with_reason() -> None:
    bad = AlphaBar.invalid("inf rho = 0")
    c = by_id(REFERENCE, ay=bad)
    assert not c["C2"].holds and "inf rho = 0" in (c["C2"].message or "")
    assert c["C3"].holds


def test_nonpositive_alpha_is_used_as_it_is() -> None:
    c = by_id(REFERENCE, ay=AlphaBar.from_rational(F(-1)), az=AlphaBar.from_rational(F(0)))
    assert c["C2"].slack == "41/5" and c["C3"].slack == "3/2"


@given(
    st.fractions(min_value=F(1, 100), max_value=100, max_denominator=1000),
    st.fractions(min_value=F(1, 100), max_value=100, max_denominator=1000),
    st.fractions(min_value=0, max_value=10, max_denominator=1000),
)
def test_c2_matches_its_definition(d: Fraction, h5: Fraction, alpha: Fraction) -> None:
    gains = {**REFERENCE, "h2": F(1), "h3": 1 + d, "h5": h5}
    c = by_id(gains, ay=AlphaBar.from_rational(alpha))
    assert c["C2"].holds == (d - 2 * h5 * alpha > 0)
    assert F(c["C2"].slack) == d - 2 * h5 * alpha


# rho_y = e^t gives alpha_y = -1, so C2 holds with h3 < h2: d = h3 - h2 = -2
NEGATIVE_D = {**REFERENCE, "h2": F(6), "h3": F(4), "a2": F(100)}


def test_c4_takes_the_absolute_value_of_h3_minus_h2() -> None:
    c = by_id(NEGATIVE_D, ay=AlphaBar.from_rational(F(-1)))
    assert c["C1"].holds and c["C2"].holds and c["C2"].slack == "6/5"   # -2 + 2·1.6
    # 2·1.5·1 − 100·1·|−2| − 2·1.5·0.1 = 3 − 200 − 0.3 (the signed d would give +202.7)
    assert not c["C4"].holds and c["C4"].slack == "-1973/10"
    assert "|h3 - h2|" in c["C4"].text
    # each fix, applied, makes C4 hold: a2 below 2 h6 (phi - a4)/(phi |d|) = 27/20
    assert "= 27/20" in (c["C4"].suggestion or "")
    assert by_id({**NEGATIVE_D, "a2": F(27, 20) - F(1, 10**9)}, ay=AlphaBar.from_rational(F(-1)))["C4"].holds
    assert not by_id({**NEGATIVE_D, "a2": F(27, 20)}, ay=AlphaBar.from_rational(F(-1)))["C4"].holds


@given(
    st.fractions(min_value=-20, max_value=20, max_denominator=100),
    st.fractions(min_value=F(1, 100), max_value=10, max_denominator=100),
)
def test_c4_matches_its_definition_for_either_sign(d: Fraction, a2: Fraction) -> None:
    g = {**REFERENCE, "h2": F(30), "h3": 30 + d, "a2": a2}
    c4 = by_id(g)["C4"]
    expected = 2 * g["h6"] * g["phi"] - a2 * g["phi"] * abs(d) - 2 * g["h6"] * g["a4"]
    assert F(c4.slack) == expected and c4.holds == (expected > 0)


def test_phi_enters_c3_and_c4() -> None:
    # phi = 2: C3 = 1.5·2 − 1.5·0.784 = 228/125; C4 = 2·1.5·2 − 0.1·2·5 − 2·1.5·0.1 = 47/10
    c = by_id({**REFERENCE, "phi": F(2)})
    assert c["C3"].slack == "228/125" and c["C4"].slack == "47/10"
    # phi = 1/2: C3 = 0.75 − 1.176 < 0
    c = by_id({**REFERENCE, "phi": F(1, 2)})
    assert not c["C3"].holds and c["C3"].slack == "-213/500"


def test_an_undecidable_c2_fails_and_says_so() -> None:
    from ppc_verify.bounds import alpha_bar

    from .test_verdict_paths import _atan_sup

    ay = alpha_bar("3 - atan(t)")
    sup = _atan_sup()
    for offset, holds in ((F(1, 10**6), True), (-F(1, 10**6), False)):
        d = 2 * REFERENCE["h5"] * (sup + offset)
        assert by_id({**REFERENCE, "h3": 1 + d}, ay=ay)["C2"].holds is holds
    # (h3 − h2)/(2 h5) = sup + 1e-28: true, but closer than the enclosure resolves
    c2 = by_id({**REFERENCE, "h3": 1 + 2 * REFERENCE["h5"] * (sup + F(1, 10**28))}, ay=ay)["C2"]
    assert not c2.holds and "could not be decided" in (c2.message or "")
