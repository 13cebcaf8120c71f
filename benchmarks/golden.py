"""Golden captures of every CLI command on the bundled examples, timings normalized.

    python benchmarks/golden.py capture DIR     # run every command, write DIR/NN.out
    python benchmarks/golden.py compare A B     # byte-compare two capture folders

A restructure that promises "behaviour unchanged" captures before and after and compares:
every stdout, stderr and exit code must be byte-identical once wall times, solve times and
temporary paths are replaced by placeholders.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EX = "examples/hou-cheng-2024.json"
COMPAT = "examples/hou-cheng-2024-compatible.json"
NOGAINS = "examples/hou-cheng-2024-no-gains.json"
F1LATE = "tests/cases/pass-f1-fails-later-warning/design.json"

COMMANDS: list[list[str]] = [
    ["check", EX],
    ["check", COMPAT],
    ["check", NOGAINS],
    ["check", "--no-simulate", EX, COMPAT],
    ["check", "--format", "json", EX, COMPAT],
    ["check", "--format", "junit", EX, COMPAT],
    ["check", "--format", "github", EX, COMPAT],
    ["check", "--format", "sarif", EX, COMPAT],
    ["check", "-q", EX, COMPAT],
    ["check", "--strict", F1LATE],
    ["check", F1LATE],
    ["check", "--format", "json", F1LATE],
    ["check", "--counterexample", "{tmp}/ce.json", EX],
    ["check", "--ascii", EX],
    ["alpha", "2*exp(-t)+0.1"],
    ["alpha", "(1+t)**-1"],
    ["synthesize", NOGAINS],
    ["synthesize", "--format", "json", NOGAINS],
    ["synthesize", "--funnel-rates", EX],
    ["synthesize", "--objective", "min-phi", NOGAINS],
    ["simulate", "--format", "json", COMPAT],
    ["simulate", COMPAT],
    ["simulate", "--format", "json", EX],
    ["falsify", "--max-sims", "32", "--budget", "600", "--format", "json", EX],
    ["falsify", "--max-sims", "32", "--budget", "600", COMPAT],
    ["schema", "design"],
    ["schema", "report"],
    ["schema", "certificate"],
    ["completion", "bash"],
    ["--help"],
    ["check", "--help"],
    ["synthesize", "--help"],
    ["simulate", "--help"],
    ["falsify", "--help"],
    ["report", "--help"],
    ["report", "-o", "{tmp}/r.html", EX, COMPAT],
]

_TIMES = [
    (re.compile(r'"(wall_time_s|wall_time|total_time_s|solve_time_s|elapsed_s|seconds|time_s|wall_s|cpu_s'
                r'|duration_s)": [0-9.eE+-]+'), r'"\1": T'),
    (re.compile(r'time="[0-9.]+"'), 'time="T"'),
    (re.compile(r"\b[0-9]+(\.[0-9]+)? ?(s|ms)\b"), "T s"),
    (re.compile(r"[0-9.]+ (sims?|simulations?)/s"), r"N \1/s"),
    (re.compile(r'"(startTimeUtc|endTimeUtc|timestamp)": "[^"]*"'), r'"\1": "T"'),
    (re.compile(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d(\.\d+)?(Z|[+-]\d\d:\d\d)?"), "DATE"),
]


def normalize(text: str, tmp: str) -> str:
    text = text.replace(tmp, "{tmp}")
    for pattern, repl in _TIMES:
        text = pattern.sub(repl, text)
    return text


def capture(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, COLUMNS="100", NO_COLOR="1")
    for number, args in enumerate(COMMANDS):
        with tempfile.TemporaryDirectory() as tmp:
            argv = [a.replace("{tmp}", tmp) for a in args]
            run = subprocess.run([sys.executable, "-m", "ppc_verify", *argv], cwd=ROOT, env=env,
                                 capture_output=True, text=True, timeout=900, stdin=subprocess.DEVNULL)
            files = ""
            for name in sorted(os.listdir(tmp)):
                body = Path(tmp, name).read_text(errors="replace")
                if name.endswith(".html"):
                    body = re.sub(r"data:image/png;base64,[A-Za-z0-9+/=]+", "PNG", body)
                files += f"--- file {name}\n{normalize(body, tmp)}\n"
            text = (f"$ ppc-verify {' '.join(args)}\nexit {run.returncode}\n--- stdout\n"
                    f"{normalize(run.stdout, tmp)}\n--- stderr\n{normalize(run.stderr, tmp)}\n{files}")
        (out / f"{number:02d}.out").write_text(text)
        print(f"{number:02d} exit {run.returncode} {' '.join(args)}", flush=True)


def compare(a: Path, b: Path) -> int:
    differ = 0
    for left in sorted(a.glob("*.out")):
        right = b / left.name
        # normalized again here, so that captures taken before a pattern was added still compare
        if not right.exists() or normalize(right.read_text(), "{tmp}") != normalize(left.read_text(), "{tmp}"):
            differ += 1
            print(f"DIFFERS {left.name}: {left.read_text().splitlines()[0]}")
    print(f"{differ} of {len(list(a.glob('*.out')))} differ")
    return 1 if differ else 0


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "capture":
        capture(Path(sys.argv[2]))
    elif len(sys.argv) == 4 and sys.argv[1] == "compare":
        sys.exit(compare(Path(sys.argv[2]), Path(sys.argv[3])))
    else:
        sys.exit(__doc__)
