"""Theorem 1 defined once: every condition's exact slack and posynomial on the paper's example by
hand, a condition added to a ConditionSet reaching the report without editing ``check``, the
SARIF rules and the objectives' registry generated from their definitions, failure records."""

from __future__ import annotations

import json
import pickle
from fractions import Fraction
from pathlib import Path
from typing import Any, get_args

import pytest

from ppc_verify import CheckReport
from ppc_verify.bounds import AlphaBar
from ppc_verify.design import OBJECTIVES, Objective, load_design
from ppc_verify.report import RULES, sarif_log
from ppc_verify.synthesis import OBJECTIVE_REGISTRY, cli_help, constants, objective, posynomials, sides
from ppc_verify.theorem import HOLDS, THEOREM_1, Condition, term
from ppc_verify.verdict import CheckOptions, check_design, failure_records, failures_of

F = Fraction
ROOT = Path(__file__).resolve().parent.parent
# docs/paper-example.md: h1 = 10, h2 = 1, h3 = 6, h4 = 1.5, h5 = 1.6, h6 = 1.5, a2 = 0.1,
# a3 = 0.5, a4 = 0.1, phi = 1; alpha_y = 1.47, alpha_z = 0.784 (1.5·4.9/5 and 0.8·4.9/5)
PAPER = {
    "h1": F(10), "h2": F(1), "h3": F(6), "h4": F(3, 2), "h5": F(8, 5), "h6": F(3, 2),
    "a2": F(1, 10), "a3": F(1, 2), "a4": F(1, 10), "phi": F(1),
}
AY, AZ = F(147, 100), F(98, 125)
BARS = {"y": AlphaBar.from_rational(AY), "z": AlphaBar.from_rational(AZ)}
SLACK = {                       # left side minus right side, by hand
    "C0": F(1, 10),             # the smallest gain: a2 = a4 = 1/10
    "C1": F(35),                # 4·10·1.5 − 5² = 60 − 25
    "C2": F(37, 125),           # 5 − 2·1.6·1.47 = 0.296
    "C3": F(81, 250),           # 1.5·1 − 1.5·0.784 = 0.324
    "C4": F(11, 5),             # 2·1.5·1 − 0.1·1·5 − 2·1.5·0.1 = 3 − 0.5 − 0.3
    "C5": F(1, 10),             # 1.6 − 1.5
}
LEFT = {                        # the posynomial P = Σ negative / positive, by hand
    "C1": F(25, 60), "C2": F(2 * 147 * 16, 100 * 10 * 5), "C3": F(98, 125),
    "C4": F(5, 30) + F(1, 10), "C5": F(15, 16),
}


def test_every_registered_condition_has_its_hand_derived_slack() -> None:
    assert THEOREM_1.ids == tuple(SLACK)          # a new condition needs its hand value here
    for cond in THEOREM_1:
        report = cond.evaluate(PAPER, BARS)
        assert report.id == cond.id and report.text == cond.text
        assert report.holds and report.exact and report.slack == str(SLACK[cond.id])


def test_every_posynomial_condition_has_its_hand_derived_left_side() -> None:
    assert tuple(c.id for c in THEOREM_1.posynomial) == tuple(LEFT)
    point = {"d": PAPER["h3"] - PAPER["h2"], **{n: PAPER[n] for n in ("h1", "h4", "h5", "h6", "a2", "a4", "phi")}}
    assert sides(point, AY, AZ) == LEFT
    # the law behind the posynomial: slack = positive side · (1 − P) for every condition
    for cond in THEOREM_1.posynomial:
        assert cond.positive is not None
        values = {**PAPER, "d": point["d"], "abs_d": abs(point["d"]), "alpha_y": AY, "alpha_z": AZ}
        assert SLACK[cond.id] == cond.positive.value(values) * (1 - LEFT[cond.id])


@pytest.mark.parametrize(("d", "ay", "expect"), [
    (F(-3), F(-1, 2), {"C1": F(9, 4), "C2": F(3)}),  # C2: 2 h5 |alpha_y| > h2 - h3, i.e. 3/h5 < 1
    (F(-3), F(0), None),                  # no positive side is left: C2 cannot hold
    (F(0), F(-1, 2), {}),                 # holds identically (C1 and C2 drop out)
    (F(0), F(0), None),                   # 0 > 0
])
def test_the_signs_of_constants_move_terms_across(
    d: Fraction, ay: Fraction, expect: dict[str, Fraction] | None
) -> None:
    posy = posynomials({"d": d, "h5": F(1)}, ay, F(1))
    if expect is None:
        assert posy is None
        return
    assert posy is not None
    got = {cid: terms[0].coef for cid, terms in posy.items() if cid in ("C1", "C2")}
    assert got == expect
    assert (THEOREM_1["C2"].posynomial(constants({"d": d}, ay, F(1))) is HOLDS) == (d == 0)


def test_variables_and_alphas_come_from_the_definitions() -> None:
    assert {c.id: c.variables for c in THEOREM_1.posynomial} == {
        "C1": ("h1", "h4", "d"), "C2": ("d", "h5"), "C3": ("h4", "phi", "h6"),
        "C4": ("h6", "phi", "a2", "d", "a4"), "C5": ("h5", "h4"),
    }
    assert {c.id: c.alpha for c in THEOREM_1} == {"C0": None, "C1": None, "C2": "y", "C3": "z", "C4": None, "C5": None}


C6 = Condition(
    "C6", "h5 > 2 h4 (a fake condition)", help="Make h5 twice h4.",
    positive=term(1, "h5"), negative=(term(2, "h4"),), left_side="2 h4/h5",
    suggest=lambda g, _: "increase h5",
)


def test_a_condition_added_to_a_set_reaches_the_report_without_editing_check() -> None:
    design = load_design(ROOT / "examples" / "hou-cheng-2024-compatible.json")
    options = CheckOptions(simulate=False)
    plain = check_design(design, options)
    extended = check_design(design, options, theorem=THEOREM_1.with_condition(C6, "Theorem 1 + C6"))
    assert [c.id for c in extended.conditions] == [*THEOREM_1.ids, "C6"]
    c6 = extended.conditions[-1]
    g = design.gains.given()
    assert c6.slack == str(g["h5"] - 2 * g["h4"]) and c6.holds is (g["h5"] > 2 * g["h4"])
    assert not c6.holds and c6.suggestion == "increase h5"
    assert plain.verdict == "pass" and extended.verdict == "fail"
    assert [f.id for f in extended.failure_records] == ["C6"]
    assert extended.failures == [f"C6 fails: h5 > 2 h4 (a fake condition) (slack {c6.slack})"]
    results = sarif_log([extended])["runs"][0]["results"]
    assert [r["ruleId"] for r in results] == ["C6"]


def test_sarif_rules_are_the_conditions() -> None:
    ids = [cid for cid in RULES if cid in THEOREM_1]
    assert ids == list(THEOREM_1.ids) == list(RULES)[: len(ids)]
    for cond in THEOREM_1:
        name, full, help_text = RULES[cond.id]
        assert (name, full, help_text) == (f"Theorem 1 condition {cond.id}", f"{cond.id}: {cond.text}", cond.help)


def test_failure_records_are_computed_once_and_survive_pickling_and_json() -> None:
    design = load_design(ROOT / "examples" / "hou-cheng-2024.json")
    report = check_design(design, CheckOptions(simulate=False))
    records = report.failure_records
    assert records and [f.text for f in records] == report.failures
    assert [(f.id, f.rule) for f in records] == [("F1", "F1")]
    assert pickle.loads(pickle.dumps(report)).failure_records == records
    again = CheckReport.model_validate(json.loads(report.model_dump_json()))
    assert again.failure_records == () and failure_records(again) == records
    assert again == report                 # the records are derived, not part of the report's value
    assert failures_of(again) == report.failures
    assert "_failure_records" not in report.model_dump(mode="json")


def test_objective_registry_is_the_design_vocabulary_and_the_cli() -> None:
    from ppc_verify.cli import build_parser

    assert tuple(OBJECTIVE_REGISTRY) == OBJECTIVES == get_args(Objective)
    schema = json.loads((ROOT / "ppc_verify" / "schemas" / "design.schema.json").read_text())
    enums = [node["enum"] for node in _walk(schema) if isinstance(node, dict) and "max-margin" in node.get("enum", [])]
    assert enums and all(e == list(OBJECTIVES) for e in enums)
    parser = build_parser()
    sub = next(a for a in parser._subparsers._group_actions[0].choices["synthesize"]._actions  # type: ignore[union-attr]
               if "--objective" in a.option_strings)
    assert list(sub.choices) == list(OBJECTIVE_REGISTRY) and sub.help == cli_help()
    for obj in OBJECTIVE_REGISTRY.values():
        assert f"{obj.name} ({obj.help})" in cli_help()
        assert objective(obj.name) is obj
    assert objective("balanced").runs_as is objective("max-margin")
    assert [o.name for o in OBJECTIVE_REGISTRY.values() if o.needs_margin] == ["min-phi", "repair"]


def test_an_unknown_objective_names_the_choices() -> None:
    from ppc_verify import InputError

    with pytest.raises(InputError, match="expected one of balanced, max-margin, min-phi, repair"):
        objective("fastest")


def _walk(node: Any) -> list[Any]:
    out = [node]
    if isinstance(node, dict):
        for v in node.values():
            out += _walk(v)
    elif isinstance(node, list):
        for v in node:
            out += _walk(v)
    return out
