"""Benchmark of streamed output: how soon ``check`` shows its first result on a large batch.

Run: ``python benchmarks/bench_stream.py [--designs 300] [--jobs 2]``.

It writes ``--designs`` distinct design files (the mix of ``bench_batch.py``) and runs
``python -m ppc_verify check --no-simulate DIR`` as a whole process, with one job and with
``--jobs N``, recording when the first design's block is complete on standard output and when
the run ends. A streamed run shows its first result after start-up plus one design; a run that
prints at the end shows it only then, so the ratio first/total is the figure to watch (it falls
with the number of designs).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_batch import _env, write_designs  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def first_and_total(argv: list[str]) -> tuple[float, float]:
    """Seconds until the first ``PASS``/``FAIL`` line, and until the process ends."""
    start = time.perf_counter()
    first = float("nan")
    with subprocess.Popen(argv, stdout=subprocess.PIPE, text=True, cwd=ROOT, env=_env()) as process:
        assert process.stdout is not None
        for line in process.stdout:
            if first != first and line.strip() in ("PASS", "FAIL"):
                first = time.perf_counter() - start
        process.wait()
    return first, time.perf_counter() - start


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=300)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        write_designs(Path(tmp), args.designs)
        command = [sys.executable, "-m", "ppc_verify", "check", "--no-simulate", tmp]
        print(f"{'check --no-simulate, ' + str(args.designs) + ' designs':<42} {'first result':>12} "
              f"{'all':>8} {'first/all':>9}")
        for label, extra in (("one job", []), (f"--jobs {args.jobs}", ["--jobs", str(args.jobs)])):
            first, total = first_and_total(command + extra)
            print(f"{label:<42} {first:>11.2f}s {total:>7.2f}s {first / total:>9.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
