"""YAML and TOML design files, and designs built in Python with numpy numbers and arrays.

The same design written in JSON, YAML and TOML must load to the same exact model; a YAML or
TOML float must mean the decimal written (``0.1`` is exactly 1/10, which no binary float is);
errors carry the same JSON paths as for JSON; the YAML loader refuses what could blow up or
silently change a number (aliases, duplicate keys, ``0x`` and sexagesimal integers).
"""

from __future__ import annotations

import json
import tomllib
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

import ppc_verify as pv
from ppc_verify.cli import main
from ppc_verify.design import BadNumber, design_from_data, parse_exact, parse_toml_text, parse_yaml_text

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024-compatible.json"


def example() -> dict[str, Any]:
    return json.loads(EXAMPLE.read_text(encoding="utf-8"))


def to_yaml(data: Any, indent: int = 0) -> str:
    """Block-style YAML written by hand (so numbers appear exactly as in the JSON source)."""
    pad = " " * indent
    lines = []
    for key, value in data.items():
        if isinstance(value, dict):
            lines.append(f"{pad}{key}:")
            lines.append(to_yaml(value, indent + 2))
        else:
            lines.append(f"{pad}{key}: {json.dumps(value)}")
    return "\n".join(lines)


def to_toml(data: dict[str, Any]) -> str:
    """TOML: scalars and arrays first, then one [table] per nested object (dotted names)."""
    out: list[str] = []

    def emit(table: dict[str, Any], prefix: str) -> None:
        scalars = {k: v for k, v in table.items() if not isinstance(v, dict)}
        if prefix:
            out.append(f"[{prefix}]")
        for key, value in scalars.items():
            out.append(f'"{key}" = {json.dumps(value)}')
        for key, value in table.items():
            if isinstance(value, dict):
                emit(value, f'{prefix}."{key}"' if prefix else f'"{key}"')

    emit(data, "")
    return "\n".join(out) + "\n"


@pytest.fixture
def files(tmp_path: Path) -> dict[str, Path]:
    data = example()
    paths = {"json": EXAMPLE, "yaml": tmp_path / "d.yaml", "yml": tmp_path / "d.yml", "toml": tmp_path / "d.toml"}
    paths["yaml"].write_text(to_yaml(data) + "\n", encoding="utf-8")
    paths["yml"].write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    paths["toml"].write_text(to_toml(data), encoding="utf-8")
    return paths


def test_same_design_in_every_format(files: dict[str, Path]) -> None:
    reference = pv.load_design(files["json"])
    for kind, path in files.items():
        design = pv.load_design(path)
        assert design == reference, kind
    assert reference.switching.dwell_time == Fraction(1, 10)  # type: ignore[union-attr]


def test_yaml_float_is_the_decimal_written() -> None:
    data = parse_yaml_text("a: 0.1\nb: -1.5e-3\nc: 1_000.25\nd: 3\ne: '3/10'\nf: 0.30000000000000004\n")
    assert data["a"] == Fraction(1, 10) and isinstance(data["a"], Fraction)
    assert data["b"] == Fraction(-3, 2000)
    assert data["c"] == Fraction(4001, 4)
    assert data["d"] == 3 and type(data["d"]) is int
    assert parse_exact(data["e"]) == Fraction(3, 10)
    # a float would round this to 0.30000000000000004440892098500626...; the text is kept
    assert data["f"] == Fraction(30000000000000004, 10**17)
    assert data["f"] != Fraction(0.30000000000000004)


def test_toml_float_is_the_decimal_written() -> None:
    data = parse_toml_text("a = 0.1\nb = 1e-3\nc = 1_000.5\nd = inf\n")
    assert data["a"] == Fraction(1, 10) and data["b"] == Fraction(1, 1000) and data["c"] == Fraction(2001, 2)
    assert isinstance(data["d"], BadNumber)


def test_check_passes_on_yaml_and_toml(files: dict[str, Path], capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["check", "--no-simulate", str(files["yaml"]), str(files["toml"])])
    out = capsys.readouterr().out
    assert code == 0, out
    assert out.count("PASS") == 2 and "slack 233/125" in out


def problem_paths(path: Path) -> list[str]:
    with pytest.raises(pv.InputError) as info:
        pv.load_design(path)
    return [p.path for p in info.value.problems]


@pytest.mark.parametrize("kind", ["yaml", "toml"])
def test_errors_name_the_same_json_path(kind: str, tmp_path: Path) -> None:
    data = example()
    data["gains"]["h7"] = 1
    data["switching"]["dwell_time"] = "abc"
    del data["agents"]
    path = tmp_path / f"bad.{kind}"
    path.write_text(to_yaml(data) if kind == "yaml" else to_toml(data), encoding="utf-8")
    json_path = tmp_path / "bad.json"
    json_path.write_text(json.dumps(data), encoding="utf-8")
    expected = problem_paths(json_path)
    assert sorted(expected) == ["agents", "gains.h7", "switching.dwell_time"]
    assert problem_paths(path) == expected


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("a: &x [1, 2]\nb: *x\n", "aliases"),
        ("a: 1\na: 2\n", "duplicate key 'a'"),
        ("a: !!python/object/apply:os.system [true]\n", "constructor"),
        ("a: [1\n", "not valid YAML"),
        ("- 1\n---\n- 2\n", "single document"),
        ("a: " + "[" * 100 + "]" * 100 + "\n", "nesting deeper"),
    ],
)
def test_yaml_refusals(text: str, message: str) -> None:
    with pytest.raises(pv.InputError, match=message):
        parse_yaml_text(text)


@pytest.mark.parametrize("literal", ["0x1f", "017", "1:30", "190:20:30.15", ".inf", "-.inf", ".nan", "1e999"])
def test_yaml_numbers_that_are_refused_by_path(literal: str, tmp_path: Path) -> None:
    data = example()
    path = tmp_path / "d.yaml"
    path.write_text(to_yaml(data).replace("h1: 10", f"h1: {literal}"), encoding="utf-8")
    with pytest.raises(pv.InputError) as info:
        pv.load_design(path)
    assert [p.path for p in info.value.problems] == ["gains.h1"]


@pytest.mark.parametrize(
    ("text", "message"),
    [("a = 1\na = 2\n", "not valid TOML"), ("a = [" * 2000 + "]" * 2000, "TOML"), ("a = 1" + "0" * 5000, "TOML")],
)
def test_toml_refusals(text: str, message: str) -> None:
    with pytest.raises(pv.InputError, match=message):
        parse_toml_text(text)


def test_cli_invalid_yaml_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "broken.yml"
    path.write_text("schema_version: 1\nagents: [\n", encoding="utf-8")
    assert main(["check", str(path)]) == 2
    assert "not valid YAML" in capsys.readouterr().out


# ------------------------------------------------------------------ numbers from Python and numpy


@pytest.mark.parametrize(
    ("value", "exact"),
    [
        (np.float64(1.3), Fraction(13, 10)),
        (np.float32(0.1), Fraction(1, 10)),   # the shortest float32 decimal, not 0.100000001490116...
        (np.float16(0.5), Fraction(1, 2)),
        (np.int64(-7), Fraction(-7)),
        (np.uint8(200), Fraction(200)),
        (1.3, Fraction(13, 10)),
        (np.float64(1e-300), Fraction(1, 10**300)),
    ],
)
def test_numpy_numbers_are_read_from_their_shortest_repr(value: Any, exact: Fraction) -> None:
    assert parse_exact(value) == exact
    # the law behind the rule: the decimal read back rounds to the very same binary value
    assert type(value)(float(exact)) == value


@pytest.mark.parametrize("value", [np.float64("nan"), np.float32("inf"), np.bool_(True), np.complex128(1)])
def test_numpy_values_that_are_not_numbers(value: Any) -> None:
    with pytest.raises(ValueError):
        parse_exact(value)


def test_design_from_python_data_with_numpy() -> None:
    data = example()
    data["agents"] = np.int64(5)
    data["gains"] = {k: np.float64(v) for k, v in data["gains"].items()}
    data["initial_state"] = {
        "x": np.array([-0.5, 1, 2.5, 1.5, 2]),
        "v": np.array([1.5, -0.5, -2.5, -3, -2], dtype=np.float32),
    }
    data["switching"]["repeat"] = np.bool_(True)
    design = design_from_data(data)
    assert design == pv.load_design(EXAMPLE)
    assert design.gains.h4 == Fraction(3, 2)
    assert pv.check(design, simulate=False).verdict == "pass"


def test_numpy_state_rows_for_dimension_two() -> None:
    data = example()
    data["dimension"] = 2
    xs = np.arange(10, dtype=np.float64).reshape(5, 2) / 10
    data["initial_state"] = {"x": xs, "v": np.zeros((5, 2), dtype=np.int32)}
    design = design_from_data(data)
    assert design.initial_state is not None
    assert design.initial_state.x[1] == (Fraction(1, 5), Fraction(3, 10))
    assert design.initial_state.v[0] == (Fraction(0), Fraction(0))


def test_model_validate_takes_numpy_arrays_too() -> None:
    data = example()
    data["dimension"] = 2
    data["initial_state"] = {"x": np.full((5, 2), 0.25, dtype=np.float32), "v": np.zeros((5, 2))}
    data["gains"]["h4"] = np.float64(1.5)
    design = pv.Design.model_validate(data)
    assert design.initial_state is not None and design.initial_state.x[4] == (Fraction(1, 4), Fraction(1, 4))
    assert design.gains.h4 == Fraction(3, 2)


def test_numpy_nan_in_a_state_is_refused_by_path() -> None:
    data = example()
    data["initial_state"]["x"] = np.array([0.0, np.nan, 0, 0, 0])
    with pytest.raises(pv.InputError) as info:
        design_from_data(data)
    assert [p.path for p in info.value.problems] == ["initial_state.x[1]"]


def test_toml_round_trip_of_the_generator_is_real() -> None:
    # the helper above must produce TOML that tomllib reads back as the same structure
    data = example()
    assert tomllib.loads(to_toml(data))["gains"]["h4"] == 1.5


def test_model_validate_takes_numpy_integers_in_integer_fields() -> None:
    # agents, graph edges and the seed are integers: numpy integers (and an integer array of
    # edges) must be read exactly by the public pv.Design.model_validate, as by design_from_data
    data = example()
    data["agents"] = np.int64(5)
    data["graphs"]["G1"] = np.array([[1, 2], [3, 4]], dtype=np.int32)
    data["simulation"]["seed"] = np.uint8(3)
    design = pv.Design.model_validate(data)
    assert design.agents == 5 and type(design.agents) is int
    assert design.graphs["G1"] == [[1, 2], [3, 4]]
    assert design.simulation.seed == 3
    data["graphs"]["G1"] = np.array([[1.0, 2.0], [3.0, 4.0]])   # float edges stay refused
    with pytest.raises(ValueError, match="G1"):
        pv.Design.model_validate(data)


# ------------------------------------------------------------- CSV with a byte-order mark


def test_csv_edge_list_with_a_utf8_byte_order_mark(tmp_path: Path) -> None:
    from ppc_verify.design import load_design

    from .test_graph_forms import data, write_design

    (tmp_path / "a.csv").write_bytes(b"\xef\xbb\xbf1,2\n2,3\n3,4\n4,1\n")   # as spreadsheet programs save it
    design = load_design(write_design(tmp_path, data(4, {"A": {"file": "a.csv"}})))
    assert design.graph_edges("A").tolist() == [[1, 2], [2, 3], [3, 4], [4, 1]]
    (tmp_path / "b.csv").write_bytes(b"1,2\n\xef\xbb\xbf2,3\n")     # only at the start
    with pytest.raises(pv.InputError, match="unexpected character"):
        load_design(write_design(tmp_path, data(4, {"A": {"file": "b.csv"}})))


# ------------------------------------------- workflow commands: user data never starts a command

HOSTILE_NAMES = ["::stop-commands::x", "  ::error file=a.json::forged", "%0A::error::x", "a\r\n::warning::b"]


def _commands_in(out: str) -> list[str]:
    """The lines a GitHub runner reads as workflow commands (it trims leading blanks)."""
    return [line.strip() for line in out.replace("\r", "\n").split("\n") if line.strip().startswith("::")]


@pytest.mark.parametrize("name", HOSTILE_NAMES)
@pytest.mark.parametrize("fmt", ["text", "github"])
def test_a_design_name_cannot_start_a_workflow_command(
    name: str, fmt: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = example()
    data["name"], data["gains"]["h5"] = name, 1.0        # fails C5: the github format annotates it
    path = tmp_path / "d.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    code = main(["check", "--no-config", "--no-simulate", "--format", fmt, str(path)])
    out = capsys.readouterr().out
    assert code == 1 and "FAIL" in out
    commands = _commands_in(out)
    if fmt == "text":
        assert commands == []
    else:
        assert commands == [f"::error file={path},title=ppc-verify C5::C5 fails: h5 > h4 (slack -1/2)"]


def test_annotation_properties_and_messages_are_escaped_as_the_toolkit_does(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = example()
    data["gains"]["h5"] = 1.0
    path = tmp_path / "a%0A,b:c.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    assert main(["check", "--no-config", "--no-simulate", "--format", "github", str(path)]) == 1
    (command,) = _commands_in(capsys.readouterr().out)
    folder = str(tmp_path).replace("%", "%25").replace(":", "%3A").replace(",", "%2C")
    assert command.startswith(f"::error file={folder}/a%250A%2Cb%3Ac.json,title=ppc-verify C5::")


@pytest.mark.parametrize("command", [
    ["simulate", "--no-config", "--horizon", "0.05"],
    ["synthesize", "--no-config", "--no-simulate"],
    ["check", "--no-config", "-q"],
    ["falsify", "--max-sims", "4"],
])
def test_no_command_prints_a_name_at_the_start_of_a_line(
    command: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = example()
    data["name"] = "::stop-commands::x"
    path = tmp_path / "d\n::stop-commands::y.json"       # a file name may hold a newline
    path.write_text(json.dumps(data), encoding="utf-8")
    main([*command, str(path)])
    out, err = capsys.readouterr()
    assert out and _commands_in(out) == [] and _commands_in(err) == []


def test_quiet_github_format_prints_annotations_and_verdict_lines(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = example()
    data["gains"]["h5"] = 1.0
    path = tmp_path / "d.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    assert main(["check", "--no-config", "--no-simulate", "-q", "--format", "github", str(path), str(EXAMPLE)]) == 1
    out = capsys.readouterr().out
    assert out == (f"::error file={path},title=ppc-verify C5::C5 fails: h5 > h4 (slack -1/2)\n"
                   f"FAIL    {path}  (C5)\nPASS    {EXAMPLE}\n2 designs: 1 pass, 1 fail, 0 invalid\n")


# ------------------------------------------------------------------- long numbers in text


def test_a_300_digit_slack_is_shortened_in_text_and_exact_in_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    data = example()
    data["gains"]["h1"], data["gains"]["h4"] = "H1", "H4"
    h1, h4 = "10." + "0" * 95 + "1", "1.5" + "0" * 95 + "3"      # 98 digits each, exact decimals
    text = json.dumps(data).replace('"H1"', h1).replace('"H4"', h4)
    path = tmp_path / "big.json"
    path.write_text(text, encoding="utf-8")
    assert main(["check", "--no-config", "--no-simulate", "--format", "json", str(path)]) == 0
    slack = json.loads(capsys.readouterr().out)["conditions"][1]["slack"]
    exact = 4 * Fraction(h1) * Fraction(h4) - 25         # C1: 4 h1 h4 - (h3 - h2)^2
    assert Fraction(slack) == exact and len(slack) > 300
    main(["check", "--no-config", "--no-simulate", str(path)])
    (line,) = [x for x in capsys.readouterr().out.splitlines() if " C1 " in x]
    assert line.endswith(" slack ≈ 35"), line               # 35 + 1.2e-95, to 10 digits
    main(["check", "--no-config", "--no-simulate", "--ascii", str(path)])
    (line,) = [x for x in capsys.readouterr().out.splitlines() if " C1 " in x]
    assert line.endswith(" slack ~ 35"), line
    main(["check", "--no-config", "--no-simulate", str(EXAMPLE)])
    short = capsys.readouterr().out
    assert "slack 35\n" in short and "slack 233/125\n" in short      # short exact slacks stay exact


def test_shortened_numbers_keep_ten_significant_digits() -> None:
    from ppc_verify.report import short_exact

    assert short_exact("1/3", ascii_only=False) == "1/3"
    long = str(Fraction(2, 3) + Fraction(1, 10**50))      # 0.666…67, rounded to 10 digits
    assert short_exact(long, ascii_only=False) == "≈ 0.6666666667"
    assert short_exact("-" + long, ascii_only=True) == "~ -0.6666666667"
    huge = str(Fraction(7 * 10**400 + 1, 3))
    assert short_exact(huge, ascii_only=False) == "≈ 2.333333333e+400"
    tiny = str(Fraction(1, 3 * 10**400))
    assert short_exact(tiny, ascii_only=False) == "≈ 3.333333333e-401"
    assert short_exact("x" * 50, ascii_only=False) == "x" * 50       # not a number: as given
