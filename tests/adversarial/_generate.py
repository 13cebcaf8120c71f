"""Generator of the adversarial corpus (the data directories beside it are what the tests read).

Run ``python tests/adversarial/_generate.py`` to rewrite every case directory. Each expected exit
code is derived from docs/ (theory.md: usable ρ, Theorem 1, Assumptions 2-3; design-format.md: the
file format; cli.md: exit codes), not recorded from the tool; the ``note`` of each case says why.
"""

from __future__ import annotations

import copy
import json
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
# the compatible variant of the paper's example (F1 holds), so that each case tests one thing
BASE: dict[str, Any] = json.loads((HERE.parent.parent / "examples" / "hou-cheng-2024-compatible.json").read_text())
NO_SIM = ["--no-simulate", "--format", "json"]
SIM = ["--format", "json"]

Mutation = Callable[[dict[str, Any]], Any]


def _write_case(
    name: str,
    exit_code: int | list[int],
    *,
    note: str,
    contains: list[str] | None = None,
    command: str = "check",
    args: list[str] | None = None,
    design: dict[str, Any] | None = None,
    raw: str | bytes | None = None,
    xfail: str | None = None,
    hang: bool = False,
    subprocess_only: bool = False,
) -> None:
    folder = HERE / name
    folder.mkdir()
    if raw is not None:
        target = folder / ("design.json" if command == "check" else "input.txt")
        if isinstance(raw, bytes):
            target.write_bytes(raw)
        else:
            target.write_text(raw, encoding="utf-8")
    elif design is not None:
        (folder / "design.json").write_text(
            json.dumps(design, indent=1, ensure_ascii=False) + "\n", encoding="utf-8"
        )
    expect: dict[str, Any] = {
        "exit": exit_code,
        "contains": [*(contains or []), *EXTRA_CONTAINS.get(name, [])],
        "command": command,
        "args": list(NO_SIM if args is None and command == "check" else (args or [])),
        "note": note,
    }
    if xfail:
        expect["xfail"] = xfail
    if hang or subprocess_only:
        # run as a user does, in a subprocess with a timeout: a hang must not block the suite, and
        # what Python prints at exit ("Exception ignored in ...") is only seen there
        expect["subprocess"] = True
        expect["slow"] = True  # runs into the default 10 s symbolic budget
    (folder / "expect.json").write_text(
        json.dumps(expect, indent=1, ensure_ascii=False) + "\n", encoding="utf-8"
    )


def base(name: str) -> dict[str, Any]:
    data = copy.deepcopy(BASE)
    data["name"] = name
    return data


def check(name: str, exit_code: int | list[int], *mutations: Mutation, note: str, **kw: Any) -> None:
    data = base(name)
    for mutate in mutations:
        result = mutate(data)
        if result is not None:
            data = result
    _write_case(name, exit_code, design=data, note=note, **kw)


def check_raw(name: str, exit_code: int | list[int], raw: str | bytes, *, note: str, **kw: Any) -> None:
    _write_case(name, exit_code, raw=raw, note=note, **kw)


def alpha(
    name: str, exit_code: int, expr: str, *, note: str, extra: list[str] | None = None, **kw: Any
) -> None:
    """An ``alpha`` case: the expression is stored in input.txt (read verbatim, no newline)."""
    _write_case(name, exit_code, raw=expr, command="alpha", args=extra or [], note=note, **kw)


def setp(path: list[Any], value: Any) -> Mutation:
    def mutate(d: dict[str, Any]) -> None:
        cur = d
        for p in path[:-1]:
            cur = cur[p]
        cur[path[-1]] = value

    return mutate


def delp(path: list[Any]) -> Mutation:
    def mutate(d: dict[str, Any]) -> None:
        cur = d
        for p in path[:-1]:
            cur = cur[p]
        del cur[path[-1]]

    return mutate


def text_of(name: str) -> str:
    return json.dumps(base(name), indent=1)


def replaced(name: str, old: str, new: str) -> str:
    text = text_of(name)
    assert old in text, old
    return text.replace(old, new, 1)


def with_raw(name: str, path: list[Any], value: Any, raw_number: str, *mutations: Mutation) -> str:
    """The design text with ``value`` at ``path``, its "@X2@" placeholder replaced by a raw number."""
    data = base(name)
    for mutate in (*mutations, setp(path, value)):
        mutate(data)
    return json.dumps(data, indent=1).replace('"@X2@"', raw_number)


def z_expr(expr: str) -> Mutation:
    return setp(["performance", "z"], {"expr": expr})


def y_expr(expr: str) -> Mutation:
    return setp(["performance", "y"], {"expr": expr})


# Message fragments of the failing-function cases: the report must name the function and the reason.
EXTRA_CONTAINS: dict[str, list[str]] = {
    "rho-family-negative-rho0": ["rho_y", "<= 0"],
    "rho-family-rho0-zero": ["rho_y", "<= 0"],
    "rho-family-negative-rho-inf": ["rho_z", "<= 0"],
    "rho-always-negative": ["rho_z", "<= 0"],
    "rho-crosses-zero": ["rho_z", "<= 0"],
    "rho-touches-zero": ["rho_y", "<= 0"],
    "rho-dips-below-zero-by-1e-30": ["rho_y", "<= 0"],
    "alpha-unbounded-sin-t-squared": ["rho_z", "C3 fails"],
    "alpha-unbounded-sin-exp": ["rho_y", "C2 fails"],
    "alpha-unbounded-rho-to-zero": ["rho_z", "inf rho"],
    "alpha-unbounded-at-zero": ["rho_y", "C2 fails"],
    "rho-pole": ["rho_y", "t = 1"],
    "rho-tan-poles": ["rho_z", "C3 fails"],
    "rho-not-differentiable-at-zero": ["rho_y", "C^1"],
    "rho-t-to-the-t": ["rho_z", "C3 fails"],
    "rho-piecewise-kink": ["rho_z", "C^1", "t = 1"],
    "rho-piecewise-jump": ["rho_y", "continuous"],
    "dwell-tiny-simulated": ["simulation"],
    "alpha-zero": ["not available"],
    "alpha-t": ["not available", "<= 0"],
    "alpha-negative-constant": ["not available", "<= 0"],
    "alpha-leading-minus-with-space": ["not available", "<= 0"],
    "alpha-exp-decay-to-zero": ["not available", "inf rho"],
    "alpha-sin-t-squared": ["not available"],
    "alpha-pole": ["not available"],
    "alpha-sqrt-not-c1": ["not available", "C^1"],
    "alpha-kink": ["not available", "C^1"],
    "alpha-leading-minus-option-like": ["not available", "<= 0"],
}
REFUSED_FRAGMENT = {
    "semicolon-statement": "syntax error",
    "import-statement": "syntax error",
    "newline-statement": "syntax error",
    "empty": "empty",
    "blank": "empty",
    "double-star-tower": "too large",
    "piecewise-constant-condition": "Piecewise condition",
    "generator": "cannot be called",
    "globals-call": "cannot be called",
}

REFUSED = "docs/design-format.md: nothing off the allow-list is accepted, never evaluated; §4: refused expression -> 2"
UNUSABLE = "docs/theory.md: a usable rho is C1 with inf rho > 0 and alpha bounded above, else the design fails -> 1"


def generate() -> None:
    for entry in HERE.iterdir():
        if entry.is_dir():
            shutil.rmtree(entry)

    # ---------------------------------------------------------------- code injection (alpha)
    injections = {
        "import-os-system": "__import__('os').system('id')",
        "subclasses-walk": "().__class__.__bases__[0].__subclasses__()",
        "exec-call": "exec('1')",
        "eval-call": "eval('t')",
        "lambda-call": "(lambda: t)()",
        "fstring": "f'{t}'",
        "walrus": "(x := 1) + t",
        "dunder-dict": "t.__dict__",
        "builtins-name": "__builtins__",
        "getattr-call": "getattr(t, 'real')",
        "open-call": "open('/etc/passwd')",
        "globals-call": "globals()",
        "subscript": "exp(-t)[0]",
        "list-display": "[t, 1]",
        "double-star-tower": "10**10**10",
        "keyword-argument": "exp(x=t)",
        "starred-argument": "exp(*(t,))",
        "semicolon-statement": "t; import os",
        "import-statement": "import os",
        "newline-statement": "t\nimport os",
        "conditional-expr": "1 if t < 1 else 2",
        "comparison-outside-piecewise": "t < 1",
        "boolean-value": "True + t",
        "complex-literal": "1j*t + 2",
        "sympy-infinity": "oo + t",
        "sympy-imaginary": "I*t + 2",
        "sympy-constructor": "Symbol('t') + 1",
        "sympy-attribute": "S.Exp1 + t",
        "unicode-fullwidth-exp": "\uff45\uff58\uff50(-t) + 1",
        "unicode-cyrillic-e": "\u0435xp(-t) + 1",
        "unicode-math-bold-t": "exp(-\U0001d42d) + 1",
        "unicode-greek-pi": "\u03c0 + exp(-t)",
        "nul-byte": "exp(-t)\x00 + 1",
        "empty": "",
        "blank": "   ",
        "bitwise-xor": "t ^ 2 + 1",
        "floor-division": "t // 2 + 1",
        "nested-piecewise": "Piecewise((Piecewise((2, t < 1), (1, True)), t < 2), (1, True))",
        "piecewise-constant-condition": "Piecewise((2, 1 < 2), (1, True))",
        "generator": "sum(t for t in range(10**9))",
    }
    for key, expr in injections.items():
        alpha(
            f"alpha-refused-{key}",
            2,
            expr,
            note=REFUSED,
            contains=["expr:", REFUSED_FRAGMENT.get(key, "not allowed")],
        )

    # ---------------------------------------------------------------- code injection (check)
    check("expr-exec-in-y", 2, y_expr("exec('import os')"), contains=["performance.y.expr"], note=REFUSED)
    check("expr-eval-in-z", 2, z_expr("eval('1') + t"), contains=["performance.z.expr"], note=REFUSED)
    check(
        "expr-subclasses-in-z",
        2,
        z_expr("().__class__.__bases__[0].__subclasses__()"),
        contains=["performance.z.expr"],
        note=REFUSED,
    )
    check(
        "expr-lambda-in-edge-y",
        2,
        setp(["performance", "edges"], {"3-4": {"y": {"expr": "(lambda: 5)()"}}}),
        contains=["performance.edges.3-4.y.expr"],
        note=REFUSED,
    )
    check(
        "expr-fstring-in-z",
        2,
        z_expr("f'{__import__(\"os\").getcwd()}'"),
        contains=["performance.z.expr"],
        note=REFUSED,
    )
    check("expr-walrus-in-z", 2, z_expr("(t := 5) + exp(-t)"), contains=["performance.z.expr"], note=REFUSED)
    check("expr-dunder-dict-in-y", 2, y_expr("t.__dict__"), contains=["performance.y.expr"], note=REFUSED)
    check(
        "expr-unicode-lookalike-in-z",
        2,
        z_expr("4.9*\uff45\uff58\uff50(-0.8*t) + 0.1"),
        contains=["performance.z.expr"],
        note=REFUSED + " (NFKC would turn fullwidth exp into exp)",
    )
    check(
        "expr-nul-byte-in-z",
        2,
        z_expr("4.9*exp(-0.8*t)\x00 + 0.1"),
        contains=["performance.z.expr"],
        note=REFUSED,
    )
    check(
        "expr-not-a-string",
        2,
        setp(["performance", "z"], {"expr": 5}),
        contains=["performance.z"],
        note="docs/design-format.md: expr is a string; schema violation -> 2",
    )
    check(
        "expr-huge-power-in-y",
        2,
        y_expr("(1 + exp(-t))**(10**8)"),
        contains=["performance.y.expr"],
        note="docs/design-format.md: huge integer powers are refused with a clear error -> 2",
    )

    # ---------------------------------------------------------------- non-finite numbers
    check_raw(
        "nan-in-initial-state",
        2,
        replaced("n", '"x": [\n   -0.5,', '"x": [\n   NaN,'),
        contains=["initial_state.x"],
        note="NaN is no JSON number; docs/design-format.md numbers are exact decimals -> 2",
    )
    check_raw(
        "minus-infinity-dwell",
        2,
        replaced("n", '"dwell_time": 0.1', '"dwell_time": -Infinity'),
        contains=["switching.dwell_time"],
        note="non-finite number -> schema violation -> 2",
    )
    check_raw(
        "infinity-claim",
        2,
        replaced("n", '"y": 1.5', '"y": Infinity'),
        contains=["alpha_bar.y"],
        note="an infinite claim is no exact number -> 2 (it must not pass as 'claim >= sup')",
    )
    check_raw(
        "nan-rate",
        2,
        replaced("n", '"rate": 1\n', '"rate": NaN\n'),
        contains=["performance.y.rate"],
        note="non-finite number -> 2",
    )
    check(
        "nan-string-gain",
        2,
        setp(["gains", "h4"], "NaN"),
        contains=["gains.h4"],
        note='a string must be "p/q" or a decimal; "NaN" is neither -> 2',
    )
    check(
        "inf-string-gain",
        2,
        setp(["gains", "h1"], "inf"),
        contains=["gains.h1"],
        note='"inf" is not a decimal or rational -> 2',
    )
    check(
        "rational-zero-denominator",
        2,
        setp(["switching", "dwell_time"], "1/0"),
        contains=["switching.dwell_time"],
        note='"1/0" is not a number -> 2',
    )

    # ---------------------------------------------------------------- huge numbers
    check_raw(
        "huge-decimal-fraction-digits",
        2,
        replaced("n", '"x": [\n   -0.5,', '"x": [\n   0.' + "1" * 100_000 + ","),
        contains=["initial_state.x"],
        note="a 10^5-digit number is oversized input, refused by path -> 2",
    )
    check_raw(
        "huge-exponent-gain",
        2,
        replaced("n", '"h6": 1.5', '"h6": 1.5e-99999999999'),
        contains=["gains.h6"],
        note="exponent too large to build exactly -> refused -> 2",
    )
    check(
        "huge-integer-string-gain",
        2,
        setp(["gains", "h1"], "1" + "0" * 100_000),
        contains=["gains.h1"],
        note="a 10^5-digit string number is refused -> 2",
    )
    # exact arithmetic where floats under- or overflow
    check_raw(
        "tiny-gain-not-zero",
        0,
        replaced("n", '"a4": 0.1', '"a4": 1e-330'),
        note="1e-330 is 0.0 as a float but exactly > 0: C0 and C4 hold -> 0",
    )
    check_raw(
        "big-gain-not-inf",
        0,
        replaced("n", '"h1": 10', '"h1": 1e330'),
        note="1e330 is inf as a float but exactly finite: C1 holds -> 0",
    )
    check_raw(
        "big-rho0-family",
        1,
        replaced("n", '"rho0": 5', '"rho0": 1e330'),
        contains=["F1 fails: the conditions of Theorem 1 hold"],
        note="rho_y = (1e330 - 0.1)e^{-t} + 0.1: alpha_y = 1 - 1e-331 < 1.5 = claim, "
        "C2 holds; A3 holds (huge funnel); but -rho_y'(0) ~ 1e330 > rho_z(0) = 5: F1 fails at t = 0 "
        "and the counterexample is proven -> 1",
    )
    check_raw(
        "huge-initial-error",
        1,
        replaced("n", '"x": [\n   -0.5,', '"x": [\n   -1e330,'),
        contains=["A3"],
        note="|x1 - x2| = 1e330 + 1 > 5 = rho_y(0): A3 at t = 0 fails -> 1",
    )
    check_raw(
        "tiny-rho0-family",
        1,
        replaced("n", '"rho0": 5', '"rho0": 1e-330'),
        contains=["A3"],
        note="rho_y(0) = 1e-330 > 0 (0.0 as a float) < |x1 - x2| = 1.5: A3 at t = 0 fails -> 1 "
        "(rho grows to 0.1: alpha_y sup is 0, fine)",
    )
    check_raw(
        "c5-holds-though-equal-in-floats",
        0,
        replaced("n", '"h4": 1.5', '"h4": 1.59999999999999999999'),
        note="h4 = 1.6 - 1e-20 < h5 = 1.6 exactly (floats call them equal): C5 holds; C1, C3 still hold -> 0",
    )
    check_raw(
        "c5-fails-though-equal-in-floats",
        1,
        replaced("n", '"h4": 1.5', '"h4": 1.60000000000000000001'),
        contains=["C5"],
        note="h4 = 1.6 + 1e-20 > h5 = 1.6 exactly: C5 fails -> 1",
    )

    certificate = {
        "objective": "max-margin",
        "objective_value": "2",
        "margin": "2",
        "margin_value": "@X2@",
        "solver": "hand-written",
        "status": "optimal",
        "solve_time_s": 0.5,
        "alpha_bar": {"y": "3/2", "z": "4/5"},
        "conditions": {},
        "ppc_verify_version": "0.1.0",
    }
    check_raw(
        "certificate-margin-value-out-of-float-range",
        [0, 2],
        with_raw("cert", ["certificate"], certificate, "1e400"),
        note="margin_value is an informative float of the certificate block; the format leaves 1e400 open: "
        "ignoring it (0) or refusing it by path (2, what the tool does) are both fine, a traceback is not",
    )

    # ---------------------------------------------------------------- file-level oddities
    check_raw(
        "utf8-bom-accepted",
        0,
        "\ufeff" + text_of("utf8-bom-accepted"),
        note="a UTF-8 BOM is accepted (the reference then passes) -> 0",
    )
    check_raw(
        "utf16-file",
        2,
        ("\ufeff" + text_of("utf16")).encode("utf-16-le"),
        contains=["UTF-8"],
        note="JSON text must be UTF-8 -> unreadable -> 2",
    )
    check_raw(
        "latin1-byte-in-name",
        2,
        text_of("x").replace('"name": "x"', '"name": "caf\xe9"').encode("latin-1"),
        contains=["UTF-8"],
        note="non-UTF-8 bytes -> 2",
    )
    check_raw("trailing-garbage", 2, text_of("t") + " x", contains=["not valid JSON"], note="not JSON -> 2")
    check_raw(
        "two-objects", 2, text_of("t") + text_of("t"), contains=["not valid JSON"], note="not JSON -> 2"
    )
    check_raw(
        "json-comment",
        2,
        "// design\n" + text_of("c"),
        contains=["not valid JSON"],
        note="JSON has no comments -> 2",
    )
    check_raw("top-level-null", 2, "null", contains=["JSON object"], note="a design is an object -> 2")
    check_raw("empty-object", 2, "{}", contains=["schema_version"], note="required keys missing -> 2")
    check_raw(
        "escaped-duplicate-key",
        2,
        replaced("n", '"h1": 10,', '"h1": 10, "h\\u0031": 11,'),
        contains=["duplicate key"],
        note='"h\\u0031" is "h1": a duplicate key -> 2',
    )
    check_raw(
        "deep-nesting-inside-design",
        2,
        replaced("n", '"name": "n"', '"name": "n", "extra": ' + "[" * 5000 + "]" * 5000),
        contains=["nesting"],
        note="deep nesting is refused before parsing -> 2",
    )
    check_raw(
        "deep-object-nesting",
        2,
        replaced("n", '"name": "n"', '"name": "n", "extra": ' + '{"a":' * 3000 + "1" + "}" * 3000),
        contains=["nesting"],
        note="deep nesting -> 2",
    )
    check_raw(
        "brackets-inside-string-are-not-nesting",
        0,
        replaced("n", '"name": "n"', '"name": "' + "[{" * 99 + '"'),
        note="brackets in a string are not nesting; the name is free text -> reference passes -> 0",
    )
    check_raw(
        "lone-surrogate-in-name",
        2,
        replaced("n", '"name": "n"', '"name": "\\ud800"'),
        args=["--no-simulate", "--format", "junit"],
        contains=["name"],
        note="a lone surrogate is no Unicode text (RFC 8259 8.2): invalid input by path -> 2",
    )
    check_raw(
        "xml-specials-in-name-junit",
        0,
        replaced("n", '"name": "n"', '"name": "<x a=\\"1\\">&amp;]]>\\u0000\\u001b"'),
        args=["--no-simulate", "--format", "junit"],
        note="free-text name with XML specials and control characters; the JUnit report must stay "
        "well-formed XML -> 0",
    )
    check(
        "control-char-in-unknown-key-junit",
        2,
        setp(["gains", "h\u00071"], 1),
        args=["--no-simulate", "--format", "junit"],
        contains=["unknown key"],
        note="an unknown key is a schema violation -> 2; the JUnit report must stay well-formed XML",
    )
    check(
        "control-chars-in-name-github",
        0,
        setp(["name"], "a\n::error::injected\r%0A"),
        args=["--no-simulate", "--format", "github"],
        note="free-text name; a newline in it must not break out of the GitHub command -> 0",
    )

    # ---------------------------------------------------------------- agents
    check(
        "zero-agents-empty-graph",
        2,
        setp(["agents"], 0),
        setp(["graphs"], {"G": []}),
        setp(["switching"], {"sequence": ["G"], "dwell_time": 1}),
        delp(["initial_state"]),
        contains=["agents"],
        note="N agents with nodes 1..N: N = 0 is no system -> 2 (schema minimum 1)",
    )
    check("negative-agents", 2, setp(["agents"], -3), contains=["agents"], note="-> 2")
    check("agents-as-string", 2, setp(["agents"], "5"), contains=["agents"], note="agents is an integer -> 2")
    check(
        "agents-as-bool",
        2,
        setp(["agents"], True),
        contains=["agents"],
        note="a boolean is not an integer -> 2",
    )
    check(
        "one-agent-with-state",
        0,
        setp(["agents"], 1),
        setp(["graphs"], {"G": []}),
        setp(["switching"], {"sequence": ["G"], "dwell_time": 0.5}),
        setp(["initial_state"], {"x": [3], "v": [-1]}),
        args=SIM,
        note="one agent has no edges: A2 holds trivially (one node is connected), A3 vacuous, "
        "conditions hold; the simulation has nothing to breach -> 0",
    )
    check(
        "million-agents-no-edges",
        1,
        setp(["agents"], 1_000_000),
        setp(["graphs"], {"G": []}),
        setp(["switching"], {"sequence": ["G"], "dwell_time": 1}),
        delp(["initial_state"]),
        contains=["A2"],
        note="10^6 isolated nodes are never jointly connected -> A2 fails -> 1 (fast)",
    )
    check(
        "agents-over-limit-no-edges",
        2,
        setp(["agents"], 10**7),
        setp(["graphs"], {"G": []}),
        setp(["switching"], {"sequence": ["G"], "dwell_time": 1}),
        delp(["initial_state"]),
        contains=["agents"],
        note="over the documented agent limit -> 2",
    )

    # ---------------------------------------------------------------- graphs
    check(
        "all-graphs-empty",
        1,
        setp(["agents"], 3),
        setp(["graphs"], {"G1": [], "G2": []}),
        setp(["switching"], {"sequence": ["G1", "G2"], "dwell_time": 0.1}),
        delp(["initial_state"]),
        contains=["A2"],
        note="docs/theory.md, Assumption 2: union of empty graphs on N = 3 nodes is disconnected -> 1",
    )
    check(
        "all-graphs-empty-schedule",
        1,
        setp(["graphs"], {"E": []}),
        setp(["switching"], {"schedule": [{"at": 0, "graph": "E"}], "period": 1}),
        contains=["A2"],
        note="A2 fails for N = 5 with only an empty graph -> 1",
    )
    check(
        "no-graphs-at-all",
        2,
        setp(["graphs"], {}),
        contains=["switching.sequence[0]"],
        note="the switching names graphs that do not exist -> 2",
    )
    check(
        "edge-with-float-node",
        2,
        setp(["graphs", "G1"], [[1.0, 2], [3, 4]]),
        contains=["graphs.G1"],
        note="nodes are integers -> 2",
    )
    check(
        "edge-with-three-nodes",
        2,
        setp(["graphs", "G1"], [[1, 2, 3]]),
        contains=["graphs.G1"],
        note="an edge is a pair -> 2",
    )
    check(
        "edge-with-bool-node",
        2,
        setp(["graphs", "G1"], [[True, 2]]),
        contains=["graphs.G1"],
        note="a boolean is not a node -> 2",
    )
    check(
        "edge-node-zero",
        2,
        setp(["graphs", "G1"], [[0, 1]]),
        contains=["graphs.G1[0]"],
        note="nodes are 1..N -> 2",
    )
    check(
        "graph-name-too-long",
        2,
        setp(["graphs"], {"G" * 5000: [[1, 2]]}),
        setp(["switching"], {"sequence": ["G" * 5000], "dwell_time": 0.1}),
        contains=["graphs"],
        note="graph names are bounded (documented limit) -> 2",
    )

    # ---------------------------------------------------------------- switching
    check(
        "dwell-negative-rational-string",
        2,
        setp(["switching", "dwell_time"], "-1/10"),
        contains=["switching.dwell_time"],
        note="docs/theory.md: dwell time > 0 -> 2",
    )
    check(
        "dwell-zero-rational-string",
        2,
        setp(["switching", "dwell_time"], "0/7"),
        contains=["switching.dwell_time"],
        note="dwell time > 0 -> 2",
    )
    check(
        "dwell-minus-zero",
        2,
        setp(["switching", "dwell_time"], -0.0),
        contains=["switching.dwell_time"],
        note="-0.0 is zero -> 2",
    )
    check(
        "dwell-tiny-no-sim",
        0,
        setp(["switching", "dwell_time"], "1e-300"),
        note="tau = 1e-300 > 0 is legal; nu = 3e-300 and the union is connected: A2 holds -> 0",
    )
    check(
        "dwell-tiny-simulated",
        1,
        setp(["switching", "dwell_time"], "1e-300"),
        args=SIM,
        note="5e300 switches cannot be simulated: the validation simulation cannot succeed; docs/report-format.md a "
        "failing validation -> 1, and it must stop quickly",
    )
    check(
        "schedule-decreasing",
        2,
        setp(
            ["switching"],
            {
                "schedule": [
                    {"at": 0, "graph": "G1"},
                    {"at": 0.3, "graph": "G2"},
                    {"at": 0.2, "graph": "G3"},
                ],
                "period": 1,
            },
        ),
        contains=["switching.schedule[2].at"],
        note="docs/design-format.md: at strictly increasing -> 2",
    )
    check(
        "schedule-negative-start",
        2,
        setp(["switching"], {"schedule": [{"at": -1, "graph": "G1"}, {"at": 0, "graph": "G2"}]}),
        contains=["switching.schedule[0].at"],
        note="the schedule starts at 0 -> 2",
    )
    check(
        "schedule-empty",
        2,
        setp(["switching"], {"schedule": []}),
        contains=["switching"],
        note="no graph at t = 0 -> 2",
    )
    check(
        "schedule-period-zero",
        2,
        setp(["switching"], {"schedule": [{"at": 0, "graph": "G1"}], "period": 0}),
        contains=["switching.period"],
        note="period must exceed the last instant -> 2",
    )
    check(
        "schedule-period-negative",
        2,
        setp(["switching"], {"schedule": [{"at": 0, "graph": "G1"}], "period": -1}),
        contains=["switching.period"],
        note="-> 2",
    )
    check(
        "sequence-empty",
        2,
        setp(["switching", "sequence"], []),
        contains=["switching.sequence"],
        note="no graph to switch to -> 2",
    )
    check(
        "switching-both-forms",
        2,
        setp(["switching"], {"sequence": ["G1"], "dwell_time": 1, "schedule": [{"at": 0, "graph": "G1"}]}),
        contains=["switching"],
        note="unknown key in the sequence form -> 2",
    )

    # ---------------------------------------------------------------- funnels vs initial errors
    check(
        "z-funnel-below-initial-error",
        1,
        setp(["initial_state", "v"], [1.5, -3.6, -2.5, -3, -2]),
        contains=["A3"],
        note="|v1 - v2| = 5.1 > rho_z(0) = 5 on G1's edge [1, 2]: A3 at t = 0 fails -> 1",
    )
    check(
        "edge-override-below-initial-error",
        1,
        setp(
            ["performance", "edges"],
            {"1-2": {"y": {"family": "exponential", "rho0": 1, "rho_inf": 0.1, "rate": 1}}},
        ),
        contains=["A3"],
        note="|x1 - x2| = 1.5 > 1 = rho_12(0): A3 at t = 0 fails -> 1",
    )
    irrational_y = y_expr("(sqrt(2) - 0.1)*exp(-t) + 0.1")
    check_raw(
        "irrational-funnel-just-outside",
        1,
        with_raw(
            "irr-out", ["initial_state", "x"], [0, "@X2@", 2.5, 1.5, 2], "1.4142135623730951", irrational_y
        ),
        contains=["A3"],
        note="|x1 - x2| = 1.4142135623730951 > sqrt(2) = rho_y(0) (the float of sqrt(2) "
        "is above it): A3 fails -> 1",
    )
    check_raw(
        "irrational-funnel-just-inside",
        0,
        with_raw(
            "irr-in", ["initial_state", "x"], [0, "@X2@", 2.5, 1.5, 2], "1.41421356237309504", irrational_y
        ),
        note="|x1 - x2| = 1.41421356237309504 < sqrt(2) = 1.414213562373095048...: A3 holds; "
        "alpha_y = 1 - 0.1/sqrt(2) < 1.5 -> 0",
    )

    # ---------------------------------------------------------------- unusable performance functions
    check(
        "rho-family-negative-rho0",
        1,
        setp(["performance", "y"], {"family": "exponential", "rho0": -5, "rho_inf": 0.1, "rate": 1.5}),
        note=UNUSABLE + " (rho(0) < 0)",
    )
    check(
        "rho-family-rho0-zero",
        1,
        setp(["performance", "y"], {"family": "exponential", "rho0": 0, "rho_inf": 0.1, "rate": 1.5}),
        note=UNUSABLE + " (rho(0) = 0)",
    )
    check(
        "rho-family-negative-rho-inf",
        1,
        setp(["performance", "z"], {"family": "exponential", "rho0": 5, "rho_inf": -0.1, "rate": 0.8}),
        note=UNUSABLE + " (rho crosses 0)",
    )
    check("rho-always-negative", 1, z_expr("-1 - exp(-t)"), note=UNUSABLE)
    check("rho-crosses-zero", 1, z_expr("1 - t"), note=UNUSABLE)
    check("rho-touches-zero", 1, y_expr("(t - 1)**2"), note=UNUSABLE + " (rho(1) = 0)")
    check("rho-dips-below-zero-by-1e-30", 1, y_expr("(t - 1)**2 - 1e-30"), note=UNUSABLE + " (rho(1) < 0)")
    check(
        "rho-bounded-but-huge-alpha",
        1,
        y_expr("(t - 1)**2 + 1e-30"),
        contains=["C2"],
        note="rho > 0 and C1, alpha_y = sup 2(1-t)/((t-1)^2 + 1e-30) = 10^15: C2 fails -> 1",
    )
    check(
        "alpha-unbounded-sin-t-squared",
        1,
        z_expr("2 + sin(t**2)"),
        note="alpha = -2t cos(t^2)/(2 + sin(t^2)) is unbounded above: Theorem 1 cannot be applied -> 1",
    )
    check("alpha-unbounded-sin-exp", 1, y_expr("2 + sin(exp(t))"), note=UNUSABLE + " (alpha unbounded)")
    check("alpha-unbounded-rho-to-zero", 1, z_expr("exp(-t**2)"), note=UNUSABLE + " (inf rho = 0)")
    check(
        "alpha-unbounded-at-zero",
        1,
        y_expr("1 + 1/(1 + sqrt(t))"),
        note=UNUSABLE + " (rho'(0) = -inf, so alpha -> +inf as t -> 0)",
    )
    check("rho-pole", 1, y_expr("2 + 1/(t - 1)**2"), note=UNUSABLE + " (pole at t = 1)")
    check("rho-tan-poles", 1, z_expr("2 + tan(t)"), note=UNUSABLE + " (poles at pi/2 + k pi)")
    check(
        "rho-not-differentiable-at-zero",
        1,
        y_expr("1 + sqrt(t)"),
        note=UNUSABLE + " (rho'(0) does not exist: not C1 on t >= 0)",
    )
    check(
        "rho-log-undefined-at-zero",
        1,
        z_expr("log(t) + 5"),
        contains=["rho_z"],
        note=UNUSABLE + " (rho(0) = log 0 is not defined)",
    )
    check(
        "rho-pole-at-zero",
        1,
        z_expr("1/t"),
        contains=["rho_z"],
        note=UNUSABLE + " (rho(0) is not defined)",
    )
    check(
        "rho-complex-at-zero",
        1,
        y_expr("sqrt(t - 1) + 2"),
        contains=["rho_y"],
        note=UNUSABLE + " (rho is not real on [0, 1))",
    )
    check(
        "rho-pole-at-zero-no-initial-state",
        1,
        z_expr("1/t"),
        delp(["initial_state"]),
        contains=["rho_z"],
        note=UNUSABLE + " (without initial_state the A3 check at t = 0 is skipped)",
    )
    hang = "found by the long fuzz run: rho(0) was evaluated exactly, (10^300)^(10^300), with no time limit"
    check(
        "hang-huge-power-at-zero-edge",
        1,
        setp(["performance", "edges"], {"1-2": {"z": {"expr": "-((t + 1e300) ** -(t + 1e300))"}}}),
        contains=["rho_z"],
        note=UNUSABLE + " (rho < 0); " + hang,
        hang=True,
    )
    check(
        "hang-huge-power-at-zero",
        [0, 1],
        z_expr("2 + (t + 1e300) ** -(t + 1e300)"),
        note="rho = 2 + a positive term below 10^-(3e302): C1, inf rho = 2, alpha bounded (tiny): passes "
        "if the tool proves it (0), else 'no bound proven' (1); never a hang; " + hang,
        hang=True,
    )
    check("rho-t-to-the-t", 1, z_expr("t**t + 1"), note=UNUSABLE + " (rho'(t) -> -inf as t -> 0)")
    check(
        "rho-piecewise-kink",
        1,
        z_expr("Piecewise((4.9*exp(-t) + 0.1, t < 1), (4.9*exp(-1) + 0.1, True))"),
        note=UNUSABLE + " (continuous, but rho' jumps from -4.9/e to 0 at t = 1)",
    )
    check(
        "rho-piecewise-jump",
        1,
        y_expr("Piecewise((5, t < 1), (1, True))"),
        note=UNUSABLE + " (not even continuous)",
    )
    check(
        "rho-piecewise-smooth-join",
        0,
        y_expr("Piecewise((0.25*(t - 4)**2 + 1, t < 4), (1, True))"),
        contains=["1/2"],
        note="C1 at t = 4 (value 1, slope 0); alpha = 0.5u/(0.25u^2 + 1), u = 4 - t, "
        "sup 1/2 at u = 2 < 1.5625: passes -> 0",
    )
    check(
        "rho-piecewise-irrational-break",
        0,
        y_expr("Piecewise((0.25*(t - pi)**2 + 1, t < pi), (1, True))"),
        contains=["1/2"],
        note="C1 at t = pi; sup alpha = 1/2 at u = pi - t = 2 -> 0",
    )

    # exact numbers outside the float range inside the closed form of the exponential family
    def family(name: str, which: str, r0: str, ri: str, g: str) -> str:
        data = base(name)
        data["performance"][which] = {"family": "exponential", "rho0": "@A@", "rho_inf": "@B@", "rate": "@C@"}
        text = json.dumps(data, indent=1)
        return text.replace('"@A@"', r0).replace('"@B@"', ri).replace('"@C@"', g)

    check_raw(
        "family-tiny-rate-crossing",
        1,
        family("f1", "y", "1", "-1", "1e-330"),
        contains=["rho_y"],
        note=UNUSABLE + " (rho = 2 e^{-1e-330 t} - 1 crosses 0 at t = ln 2 * 1e330)",
    )
    check_raw(
        "family-huge-ratio-crossing",
        1,
        family("f2", "y", "1e300", "-1e-300", "1"),
        contains=["rho_y"],
        note=UNUSABLE + " (rho_inf < 0: rho crosses 0 at t = ln(1e600))",
    )
    check_raw(
        "family-tiny-negative-rate-crossing",
        1,
        family("f3", "z", "1", "2", "-1e-330"),
        contains=["rho_z"],
        note=UNUSABLE + " (rate < 0, rho0 < rho_inf: rho -> -inf, crossing 0)",
    )
    check_raw(
        "family-huge-negative-rate",
        0,
        family("f4", "y", "5", "-1", "-1e400"),
        args=[*NO_SIM, "--allow-f1-warning"],
        note="rho = 6 e^{1e400 t} - 1 >= 5 grows, alpha < 0 increases to -1e400: sup -1e400 (used as "
        "is), C2 holds -> 0 (F1 is undecided there, which fails closed without --allow-f1-warning)",
    )
    check_raw(
        "family-huge-rate",
        1,
        family("f5", "y", "5", "0.1", "1e400"),
        contains=["C2"],
        note="alpha_y = 1e400 * 4.9/5 exactly: C2 fails -> 1",
    )
    check(
        "rho-growing-family",
        0,
        setp(["performance", "y"], {"family": "exponential", "rho0": 5, "rho_inf": 0.1, "rate": -1}),
        note="rate < 0: rho grows, alpha < 0 with sup alpha(0) = -49/50 (non-positive sup used as is) -> 0",
    )

    # ---------------------------------------------------------------- alpha command: usable or not
    alpha(
        "alpha-constant-one",
        0,
        "1",
        contains=['"sup": "0"'],
        extra=["--format", "json"],
        note="rho = 1: alpha = 0, sup 0 -> 0",
    )
    alpha("alpha-zero", 1, "0", note=UNUSABLE)
    alpha("alpha-t", 1, "t", note=UNUSABLE + " (rho(0) = 0)")
    alpha("alpha-negative-constant", 1, "-1", note=UNUSABLE)
    alpha("alpha-exp-decay-to-zero", 1, "exp(-t)", note=UNUSABLE + " (inf rho = 0)")
    alpha("alpha-sin-t-squared", 1, "2 + sin(t**2)", note="alpha unbounded above -> 1 (never a bound)")
    alpha("alpha-pole", 1, "1/(t - 1)", note=UNUSABLE + " (rho(0) = -1)")
    alpha("alpha-sqrt-not-c1", 1, "1 + sqrt(t)", note=UNUSABLE + " (not C1 at t = 0)")
    alpha("alpha-kink", 1, "Piecewise((2 - t, t < 1), (1, True))", note=UNUSABLE + " (kink at t = 1)")
    alpha(
        "alpha-budget-exhausted-no-traceback",
        1,
        "(t + 2) ** (1e300 - t)",
        contains=["not available"],
        note="alpha = ln(t + 2) - (1e300 - t)/(t + 2) grows without bound: -> 1 (the tool gives up at its "
        "10 s budget, which is also exit 1); stderr must not show a traceback",
        subprocess_only=True,
    )
    alpha(
        "alpha-irrational-sup",
        0,
        "2 + sin(t)",
        contains=["sqrt(3)/3"],
        extra=["--format", "json"],
        note="alpha = -cos t/(2 + sin t), sup sqrt(3)/3 at sin t = -1/2 -> 0",
    )
    alpha(
        "alpha-leading-minus-with-space",
        1,
        "-t - 1",
        note="an argument with a space is positional for argparse: rho = -t - 1 < 0 -> 1",
    )
    alpha(
        "alpha-leading-minus-option-like",
        1,
        "-t",
        note="an expression may start with a minus sign, with or without a space (not taken for an "
        "option): rho = -t is 0 at t = 0 -> not usable, 1",
    )


if __name__ == "__main__":
    generate()
    print(sum(1 for p in HERE.iterdir() if p.is_dir()), "cases")
