"""The CLI says each thing once and the same way: shared options, one length limit for
expressions, expressions with a leading minus, messages without stutter or numpy reprs."""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path
from typing import Any

import jsonschema
import numpy as np
import pytest

from ppc_verify import InputError
from ppc_verify.cli import ALPHA_VALUE_OPTIONS, build_parser, main

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024.json"
NO_GAINS = ROOT / "examples" / "hou-cheng-2024-no-gains.json"
CASES = ROOT / "tests" / "cases"


def run(args: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def example() -> dict[str, Any]:
    data: dict[str, Any] = json.loads(EXAMPLE.read_text(encoding="utf-8"))
    return data


@pytest.mark.parametrize("command", [["check", "--no-simulate"], ["simulate"], ["synthesize"]])
def test_every_command_reading_a_design_bounds_its_size(
    command: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    path = NO_GAINS if command == ["synthesize"] else EXAMPLE
    size = path.stat().st_size
    code, out, err = run([*command, "--max-file-bytes", str(size - 1), str(path)], capsys)
    assert code == 2
    assert f"file is {size} bytes, over the limit of {size - 1} bytes" in out + err
    code, _, err = run([*command, "--max-file-bytes", "0", str(EXAMPLE)], capsys)
    assert code == 2 and err == f"ppc-verify {command[0]}: --max-file-bytes must be positive\n"


def test_the_schema_and_the_parser_share_one_expression_length(capsys: pytest.CaptureFixture[str]) -> None:
    from ppc_verify.expressions import DEFAULT_LIMITS, parse_expression
    from ppc_verify.report import schema_of

    limit = DEFAULT_LIMITS.max_length
    schema = schema_of("design")
    assert schema["$defs"]["ExpressionPerformance"]["properties"]["expr"]["maxLength"] == limit
    core = "4.9*exp(-3/2*t) + 1/10"
    for length in (limit, limit + 1):
        data = example()
        data["performance"]["y"] = {"expr": " " * (length - len(core)) + core}
        accepted_by_schema = jsonschema.Draft202012Validator(schema).is_valid(json.loads(json.dumps(data)))
        try:
            parse_expression(data["performance"]["y"]["expr"])
            accepted_by_parser = True
        except InputError:
            accepted_by_parser = False
        assert accepted_by_schema is accepted_by_parser is (length == limit)


@pytest.mark.parametrize("argv", [
    ["alpha", "-exp(-t)+2"],          # no space: argparse alone would take it for options -e -x -p
    ["alpha", "-exp(-t) + 2"],
    ["alpha", "-exp(-t)+2", "--format", "json"],
    ["alpha", "--format", "json", "-exp(-t)+2"],
    ["alpha", "--budget", "5", "-exp(-t)+2", "--format=json"],
    ["alpha", "--form", "json", "-exp(-t)+2"],
    ["alpha", "--", "-exp(-t)+2"],
])
def test_alpha_accepts_an_expression_with_a_leading_minus(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    # rho = 2 - exp(-t) increases: alpha = -exp(-t)/(2 - exp(-t)) < 0, sup 0 (as t -> infinity)
    code, out, err = run(argv, capsys)
    assert code == 0, err
    if "json" in " ".join(argv):
        assert json.loads(out)["sup"] == "0" and json.loads(out)["expr"] == "-exp(-t)+2"
    else:
        assert out.startswith("sup         0\n")


def test_alpha_options_still_work_around_the_minus_rule(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["alpha", "-h"])
    assert info.value.code == 0 and capsys.readouterr().out.startswith("usage: ppc-verify alpha")
    code, _, err = run(["alpha", "--budget", "-5", "exp(-t) + 1"], capsys)
    assert code == 2 and "--budget must be a positive number" in err
    code, out, _ = run(["alpha", "-t+3"], capsys)     # rho(3) = 0: not usable, a result (exit 1)
    assert code == 1 and "not available" in out


def test_the_minus_rule_knows_every_option_of_alpha_that_takes_a_value() -> None:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    alpha = sub.choices["alpha"]
    taking = {
        option for action in alpha._actions if action.option_strings and action.nargs != 0
        for option in action.option_strings
    }
    assert taking == set(ALPHA_VALUE_OPTIONS)
    assert "minus sign" in alpha.format_help()


def test_synthesize_does_not_say_certified_twice(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["synthesize", str(NO_GAINS), "--fix", "phi=1", "--funnel-rates", "--no-simulate"], capsys)
    assert code == 0
    head = out.splitlines()[0]
    assert head.startswith("synthesis (balanced): certified") and head.count("certified") == 1


def test_simulate_prints_the_maxima_once(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(["simulate", str(EXAMPLE), "--horizon", "1"], capsys)
    assert code == 0
    assert out.count("max |ŷ|") == 1 and out.count("max |ẑ|") == 1
    assert "every active edge stayed inside both funnels on [0, 1]" in out


def test_json_errors_do_not_stutter(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "control.json"
    bad.write_text('{"name": "a\tb"}')
    code, out, _ = run(["check", str(bad)], capsys)
    assert code == 2
    assert "not valid JSON (Invalid control character at line 1 column 12)" in out
    assert not re.search(r"\bat at\b", out)


def test_numbers_in_messages_are_plain(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from ppc_verify.design import load_design
    from ppc_verify.simulation import simulate

    design = load_design(EXAMPLE)
    assert simulate(design, horizon=np.float64(0.5)).ok          # a numpy float is a number
    with pytest.raises(InputError) as info:
        simulate(design, horizon=np.float64("inf"))
    assert str(info.value) == "horizon must be a finite number, got inf"
    data = example()
    data["performance"]["y"] = {"expr": "5*exp(800*t)"}          # overflows to inf near t = 0.89
    path = tmp_path / "overflow.json"
    path.write_text(json.dumps(data))
    code, out, _ = run(["simulate", str(path), "--horizon", "2"], capsys)
    assert code == 1 and "(value inf)" in out and "np." not in out


def test_an_invalid_design_is_called_by_its_name_or_its_file_name(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    typo = CASES / "invalid-gain-typo" / "design.json"
    code, out, _ = run(["check", str(typo)], capsys)
    assert code == 2 and out.startswith(f"invalid-gain-typo  [{typo}]\n")
    broken = tmp_path / "broken.json"
    broken.write_text("{")
    nameless = tmp_path / "nameless.json"
    nameless.write_text(json.dumps({"name": 7}))
    surrogate = tmp_path / "surrogate.json"
    surrogate.write_text('{"name": "x\\udcff"}')     # JSON can spell a lone surrogate; it is no name
    for path in (broken, nameless, surrogate):
        code, out, _ = run(["check", str(path)], capsys)
        assert code == 2 and out.startswith(f"{path.name}  [{path}]\n")
    code, out, _ = run(["check", "--format", "json", str(typo)], capsys)
    assert json.loads(out)["name"] == "invalid-gain-typo"


def test_the_first_quickstart_command_installs_what_the_readme_uses() -> None:
    import tomllib

    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    quickstart = readme.split("## Quickstart", 1)[1]
    first = re.search(r"```sh\n(.*?)\n```", quickstart, re.S)
    assert first is not None
    installed = re.search(r"pip install (?:-e )?'?\.(?:\[([^\]]*)\])?'?", first.group(1))
    assert installed is not None
    extras = set((installed.group(1) or "").split(",")) - {""}
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert extras <= set(project["optional-dependencies"])
    if "--plot" in readme:
        assert "plot" in extras
