"""Hand-written mutation run over the verdict modules of ppc-verify.

    python benchmarks/mutation.py [--only NAME ...] [--list] [--timeout SECONDS] [--keep]

Each mutant is a bug a developer could plausibly write: one exact snippet of a verdict module
replaced by another. The script copies the repository into a temporary directory (the working
tree is never touched), checks that the selected tests pass on the unmutated copy, then applies
each mutant in turn, runs the tests selected for it (``pytest -x``) and restores the file. A
mutant is *killed* when a test fails (or the run exceeds ``--timeout``: a hang is a detected
change), *survived* when every selected test passes, *stale* when its snippet is no longer found
exactly once (the code changed: update the mutant), *error* when pytest could not run the
selection. The table ends with the kill rate, killed / (killed + survived).
See benchmarks/README.md.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
_IGNORE = shutil.ignore_patterns(".git", "__pycache__", ".mypy_cache", ".ruff_cache", ".hypothesis",
                                 "*.egg-info", "build", "dist", ".venv*")


@dataclass(frozen=True)
class Mutant:
    """``original`` (found exactly once in ``file``) becomes ``replacement``; ``tests`` should
    kill it. ``owner`` names the area whose own tests are expected to kill it (the ᾱ bounds
    engine: interval arithmetic and branch and bound), shown beside a survivor."""

    name: str
    file: str
    original: str
    replacement: str
    tests: tuple[str, ...]
    owner: str = ""


VP = "tests/test_verdict_paths.py"
TOPO = "tests/test_topology.py"
COND = "tests/test_conditions.py"
CASES = "tests/test_cli_cases.py"
FAIL_CLOSED = "tests/test_fail_closed.py"
INTERVAL = "tests/test_interval.py"
ALPHA = "tests/test_alpha.py"
C, CK, TP = "ppc_verify/theorem/_conditions.py", "ppc_verify/verdict/_check.py", "ppc_verify/theorem/_topology.py"
DA, SG = "ppc_verify/theorem/_alpha_bars.py", "ppc_verify/design/_signal.py"
T1 = "ppc_verify/theorem/_theorem1.py"
PF = "ppc_verify/design/_performance.py"
A3 = "ppc_verify/theorem/_assumption3.py"
BB, SIM = "ppc_verify/bounds/_branch_and_bound.py", "ppc_verify/simulation/_settings.py"
AE, IV = "ppc_verify/bounds/_arb_eval.py", "ppc_verify/bounds/_ext_interval.py"
AB = "ppc_verify/bounds/_alpha_result.py"
BOUNDS = "bounds-engine"
CONTROL = "tests/test_control_consensus.py"
LH, FN, DC = "ppc_verify/proof/_lohner.py", "ppc_verify/proof/_funnels.py", "ppc_verify/proof/_decide.py"
RN, PC = "ppc_verify/proof/_run.py", "ppc_verify/proof/_control.py"
PIN_POINT = "tests/test_prove_pins.py::test_point_enclosures_contain_the_independent_solution"
PIN_BOX = "tests/test_prove_pins.py::test_box_enclosures_contain_the_solutions_from_its_corners"
ZONO = "tests/test_prove_zonotope.py"
ZONO_SOUND = "tests/test_prove_zonotope_soundness.py"
SET_AFTER_STEP = (ZONO, ZONO_SOUND, PIN_POINT, PIN_BOX)
"""The tests of the set a step leaves (the zonotope, its reduction, the hull): laws, then the pins."""
PIN_A3 = "tests/test_prove_pins.py::test_assumption3_is_decided_at_the_switching_instant"
SAFE = "tests/test_prove.py::test_known_safe_start_is_proven_with_margins"
BREACH = "tests/test_prove.py::test_known_breach_is_refuted_with_its_time_enclosed"
STRADDLE = "tests/test_prove.py::test_a_box_straddling_the_funnel_is_split_into_pieces"
PEAK = "tests/test_prove_control.py::test_certified_peak_is_above_and_close_to_the_simulated_peak"

MUTANTS: tuple[Mutant, ...] = (
    # --- the audit's list ------------------------------------------------------------------------
    Mutant("alpha-default-function-only", PF,
           "codes[hit] = np.asarray(positions, dtype=np.intp)[order][at[hit]]", "codes[hit] = 0", (VP, CASES)),
    Mutant("alpha-first-function-only", DA,
           "result[which] = combine_max(bars) if len(bars) > 1 else bars[0]", "result[which] = bars[0]",
           (VP, CASES)),
    Mutant("alpha-over-unused-graphs", DA,
           "for func in distinct_functions(design, which, active):",
           "for func in distinct_functions(design, which):", (VP,)),
    Mutant("sign-ball-containing-0-is-0", AE,
           "            if v.is_zero():\n                return 0",
           "            if v.contains(0):\n                return 0", (ALPHA, INTERVAL, VP), BOUNDS),
    Mutant("bnb-monotone-box-wrong-end", BB,
           "end = lo if d is not None and d <= 0 else hi if d is not None and d >= 0 else None",
           "end = hi if d is not None and d <= 0 else lo if d is not None and d >= 0 else None",
           (ALPHA,), BOUNDS),
    Mutant("interval-add-upper-rounded-down", IV,
           "        return ExtInterval(_round_down(lo), _round_up(hi))\n\n    def __sub__",
           "        return ExtInterval(_round_down(lo), _round_down(hi))\n\n    def __sub__",
           (ALPHA, INTERVAL), BOUNDS),
    Mutant("real-power-upper-rounded-down", AE,
           "        return finite_ball(interval_ball(low, _arb_point_pow(hi, r, q).upper()))",
           "        return finite_ball(interval_ball(low, _arb_point_pow(hi, r, q).lower()))",
           (ALPHA, INTERVAL), BOUNDS),
    Mutant("breach-threshold-1e-4", SIM,
           "DEFAULT_BREACH_MARGIN = 1e-6", "DEFAULT_BREACH_MARGIN = 1e-4",
           ("tests/test_simulation_near_miss.py",)),
    Mutant("a2-over-all-declared-graphs", TP,
           "period_graphs = list(dict.fromkeys(s.graph for s in cycle))",
           "period_graphs = list(edges)", (TOPO, VP)),
    Mutant("a3-skips-zhat-at-t0", A3,
           'for which in ("y", "z"):\n        funcs, codes = edge_function_codes(design, which, edges)',
           'for which in ("y",):\n        funcs, codes = edge_function_codes(design, which, edges)', (VP,)),
    Mutant("claim-compared-as-float", CK,
           "elif bar.upper_bound <= claimed:", "elif float(bar.upper_bound) <= float(claimed):",
           (VP,)),
    # --- soundness fixes of this branch ------------------------------------------------------------
    Mutant("c4-signed-h3-minus-h2", T1,
           'negative=(term(1, "a2", "phi", "abs_d"), ', 'negative=(term(1, "a2", "phi", "d"), ', (COND, VP)),
    Mutant("claim-undecided-reported-as-below", CK,
           "undecided = sign is None", "undecided = False", (VP,)),
    Mutant("claim-undecided-passes", CK,
           "claim_ok = sign is not None and sign <= 0", "claim_ok = sign is None or sign <= 0", (VP,)),
    Mutant("greedy-run-one-segment-short", TP,
           "for j in range(k, k + m):", "for j in range(k, k + m - 1):", (TOPO,)),
    # --- conditions: comparisons, signs, dropped terms -----------------------------------------
    Mutant("c1-non-strict", C,
           "holds = constant > 0\n", 'holds = constant > 0 or (constant == 0 and self.id == "C1")\n', (COND,)),
    Mutant("c1-plus-d-squared", T1,
           'negative=(term(1, ("abs_d", 2)),)', 'negative=(term(-1, ("abs_d", 2)),)', (COND,)),
    Mutant("c2-threshold-non-strict", C,
           "if ub is not None and ub < threshold:", "if ub is not None and ub <= threshold:", (COND,)),
    Mutant("c2-equal-sign-holds", C, "    return sign < 0", "    return sign <= 0", (COND,)),
    Mutant("c2-coefficient-h5", T1,
           'negative=(term(2, "alpha_y", "h5"),)', 'negative=(term(1, "alpha_y", "h5"),)', (COND,)),
    Mutant("c3-drops-phi", T1,
           'positive=term(1, "h4", "phi"), negative', 'positive=term(1, "h4"), negative', (COND,)),
    Mutant("c3-uses-alpha-y", T1,
           'negative=(term(1, "alpha_z", "h6"),)', 'negative=(term(1, "alpha_y", "h6"),)', (COND,)),
    Mutant("c4-non-strict", C,
           "holds = constant > 0\n", 'holds = constant > 0 or (constant == 0 and self.id == "C4")\n', (COND,)),
    Mutant("c4-drops-a4-term", T1,
           'term(1, "a2", "phi", "abs_d"), term(2, "h6", "a4"))', 'term(1, "a2", "phi", "abs_d"),)', (COND,)),
    Mutant("c5-non-strict", C,
           "holds = constant > 0\n", 'holds = constant > 0 or (constant == 0 and self.id == "C5")\n', (COND,)),
    Mutant("c0-zero-gain-allowed", T1,
           "bad = [n for n in names if g[n] <= 0]", "bad = [n for n in names if g[n] < 0]", (COND,)),
    Mutant("c0-ignores-a1-a3", T1,
           "names = list(POSITIVE_GAINS) + [n for n in OPTIONAL_POSITIVE if n in g]",
           "names = list(POSITIVE_GAINS)", (COND,)),
    Mutant("undecided-condition-holds", C,
           "            False, slack_text, value, exact,\n            message=\"the sign",
           "            True, slack_text, value, exact,\n            message=\"the sign",
           (COND, VP)),
    Mutant("exact-slack-wrong-sign", C,
           "slack = constant - coefficient * q", "slack = constant + coefficient * q", (COND,)),
    # --- check: failure list and verdict -------------------------------------------------------
    Mutant("a2-failure-not-listed", CK,
           "if not report.assumptions.A2.holds:", "if report.assumptions.A2.holds is None:", (VP, CASES)),
    Mutant("a3-failure-not-listed", CK,
           "if report.assumptions.A3_initial.holds is False:",
           "if report.assumptions.A3_initial.holds is None:", (VP, CASES)),
    Mutant("breach-not-a-failure", CK,
           'if sim.status not in (SimulationStatus.OK.value, "skipped"):',
           'if sim.status not in (SimulationStatus.OK.value, "skipped", SimulationStatus.FUNNEL_BREACH.value):',
           ("tests/test_simulation_near_miss.py", "tests/test_check_simulation.py")),
    Mutant("a3-checks-the-last-graph", A3,
           "first = (signal or signal_of(design)).cycle[0].graph",
           "first = (signal or signal_of(design)).cycle[-1].graph", (VP, CASES)),
    Mutant("a3-on-boundary-inside", PF,
           "        return exact > magnitude", "        return exact >= magnitude", (CASES, VP)),
    Mutant("unprovable-claim-passes", CK,
           "        if bar.problem is not None or bar.upper_bound is None:\n            claim_ok = False",
           "        if bar.problem is not None or bar.upper_bound is None:\n            claim_ok = True",
           (VP, CASES)),
    # --- topology ------------------------------------------------------------------------------
    Mutant("connected-strictly-fewer-than-one", TP,
           "    return _component_count(agents, [edges]) <= 1\n", "    return _component_count(agents, [edges]) < 1\n",
           (TOPO,)),
    Mutant("union-find-counts-cycle-edges", TP,
           "                if ri != rj:\n                    self.parent[ri] = rj\n"
           "                    self.components -= 1",
           "                self.parent[ri] = rj\n                self.components -= 1", (TOPO,)),
    Mutant("tail-checks-the-first-graph", TP,
           "if not is_connected(n, edges[tail.graph]):", "if not is_connected(n, edges[cycle[0].graph]):",
           (TOPO,)),
    Mutant("tail-run-drops-the-prefix", TP,
           "lengths.append(piece if leftover is None else tail.start - leftover + piece)",
           "lengths.append(piece)", (TOPO,)),
    Mutant("dwell-wraparound-not-joined", SG,
           "lengths = [first + last, *lengths[1:-1]]", "lengths = [first, *lengths[1:-1]]", (TOPO,)),
    Mutant("segments-not-merged", SG,
           "return SwitchingSignal(_merge(raw), sw.repeat)", "return SwitchingSignal(tuple(raw), sw.repeat)",
           (TOPO,)),
    Mutant("graph-at-not-periodic", SG,
           "            t = t - period * (t // period)\n", "", (TOPO,)),
    Mutant("instant-at-every-period-start", SG,
           "                if previous != seg.graph:\n                    instants.append(t)",
           "                instants.append(t)", (TOPO,)),
    # --- ᾱ ---------------------------------------------------------------------------------------
    Mutant("closed-form-divides-by-rho-inf", AB,
           "at_zero = g * a / r0", "at_zero = g * a / ri", (ALPHA, COND)),
    Mutant("combine-max-takes-min-upper", AB,
           "upper = max(u for u in uppers if u is not None)",
           "upper = min(u for u in uppers if u is not None)", (ALPHA, VP)),
    Mutant("compare-parts-any-below", AB,
           "            if 1 in signs:\n                return 1",
           "            if -1 in signs:\n                return -1", (ALPHA, VP)),
    # --- control effort and consensus --------------------------------------------------------
    Mutant("u-max-equal-exceeds", "ppc_verify/simulation/_results.py",
           'out["within"] = Fraction(worst.peak) <= self.u_max',
           'out["within"] = Fraction(worst.peak) < self.u_max', (CONTROL,)),
    Mutant("u-max-failure-not-listed", CK,
           "if control is not None and control.within is False:",
           "if control is not None and control.within is None:", (CONTROL,)),
    Mutant("required-consensus-ignored", CK,
           "if consensus is not None and consensus.required and not consensus.reached",
           "if consensus is not None and consensus.required and consensus.reached", (CONTROL,)),
    # --- fail-closed verdicts ---------------------------------------------------------------
    Mutant("f1-late-passes-without-proof", CK,
           "    elif not _f1_is_a_warning(report):", "    elif False:", (FAIL_CLOSED, CASES)),
    Mutant("short-proof-covers-the-window", "ppc_verify/verdict/_proof.py",
           "    for _, end in window:\n        if end is None or",
           "    for end, _ in window:\n        if end is None or", (FAIL_CLOSED,)),
    Mutant("undecided-proof-passes", CK,
           'if report.proof is not None and report.proof.get("status") != PROVEN:',
           'if report.proof is not None and report.proof.get("status") not in (PROVEN, "undecided"):',
           (FAIL_CLOSED,)),
    Mutant("transformation-decreasing-accepted", "ppc_verify/theorem/_transformation.py",
           "    if slope0 < 0:", "    if slope0 < -1:", ("tests/test_transformations.py",)),
    Mutant("transformation-zeta-from-one-half", "ppc_verify/theorem/_transformation.py",
           "                                for side in (1, -1)]", "                                for side in (1,)]",
           ("tests/test_transformations.py",)),
    # --- the prover (proof/): enclosures, remainders, roundings, switches, certificates ---------------
    Mutant("prove-lagrange-remainder-dropped", LH,
           "y_end = [horner(row + [e], hb) for row, e in zip(coeffs, rem, strict=True)]",
           "y_end = [horner(row + [arb(0)], hb) for row, e in zip(coeffs, rem, strict=True)]", (PIN_POINT,)),
    Mutant("prove-picard-vector-field-sign", LH,
           "xs = [x + fi.integral() for x, fi in zip(x0, f, strict=True)]",
           "xs = [x - fi.integral() for x, fi in zip(x0, f, strict=True)]", (PIN_POINT,)),
    Mutant("prove-variational-jacobian-sign", LH,
           "        v.append(acc / (k + 1))", "        v.append(-acc / (k + 1))", (PIN_BOX,)),
    Mutant("prove-mean-value-form-without-v", LH, "        mc = v_mid * s.C\n", "        mc = s.C\n", (PIN_BOX,)),
    Mutant("prove-taylor-polynomial-one-term-short", LH,
           "xs, ys, zs = _picard(system, g, fraction_to_arb(t0), c, order + 1)",
           "xs, ys, zs = _picard(system, g, fraction_to_arb(t0), c, order)", (PIN_POINT,)),
    Mutant("prove-zonotope-fresh-without-v-spread-on-r", LH,
           "    fresh = fresh + (mq - q_mid) * s.r + (v_spread * q_on) * s.r\n",
           "    fresh = fresh + (mq - q_mid) * s.r\n",
           SET_AFTER_STEP),
    Mutant("prove-zonotope-fresh-without-v-spread-on-r0", LH,
           "        fresh = fresh + (mc - c_mat) * s.r0 + (v_spread * c_on) * s.r0\n",
           "        fresh = fresh + (mc - c_mat) * s.r0\n",
           SET_AFTER_STEP),
    Mutant("prove-zonotope-without-the-fresh-columns", LH,
           "_reduce_rows(generators, _entries(s.r) + _entries(fresh), most)",
           "_reduce_rows(q_mid.tolist(), _entries(s.r), most)", SET_AFTER_STEP),
    Mutant("prove-entries-spread-without-the-error-part", LH, "    out = (rows * q_on) * s.r\n",
           "    out = (rows * q_on) * (s.r * 0)\n", (PIN_POINT, PIN_BOX, SAFE)),
    Mutant("prove-entries-spread-without-the-box-part", LH, "        out = out + (rows * c_on) * s.r0\n",
           "        pass  # the r₀ part dropped\n",
           (PIN_POINT, PIN_BOX, SAFE)),
    Mutant("prove-reduction-forgets-the-box", LH, "[b.union(arb(0)) for b in box]", "[arb(0) for b in box]",
           SET_AFTER_STEP),
    Mutant("prove-hull-without-the-centres-offset", LH,
           "return [v + off.union(arb(0)) for v, off in zip(self.linear(self.project), offset, strict=True)]",
           "return [v for v, off in zip(self.linear(self.project), offset, strict=True)]",
           SET_AFTER_STEP),
    Mutant("prove-hull-offset-without-its-segment", LH,
           "return [v + off.union(arb(0)) for v, off in zip(self.linear(self.project), offset, strict=True)]",
           "return [v + off for v, off in zip(self.linear(self.project), offset, strict=True)]",
           SET_AFTER_STEP),
    Mutant("prove-funnel-series-rate-sign", FN,
           "arb_series([-rate * t, -rate], prec=EXACT)", "arb_series([-rate * t, rate], prec=EXACT)", (PIN_POINT,)),
    Mutant("prove-margin-bound-lower-end", DC,
           "    return (abs(value) + spread).upper()", "    return (abs(value) + spread).lower()", (SAFE,)),
    Mutant("prove-switching-instants-missed", RN,
           "bounds = [Fraction(0), *system.instants(horizon), horizon]", "bounds = [Fraction(0), horizon]",
           (PIN_A3, SAFE)),
    Mutant("prove-a3-only-at-t0", RN,
           "        verdict, info = _decide_a3(system, g, t0q, s)\n",
           "        verdict, info = _decide_a3(system, g, t0q, s) if t0q == 0 else (\"holds\", None)\n", (PIN_A3,)),
    Mutant("prove-a3-decided-on-the-midpoint", RN,
           "            if mag >= 1:\n", "            if float(mag.mid()) >= 1:\n", (STRADDLE,)),
    Mutant("prove-escape-inequality-reversed", RN,
           "if values_y[k + 1][edge].upper() - abs(y).lower() + integral.upper() < 0:",
           "if values_y[k + 1][edge].upper() - abs(y).lower() + integral.upper() > 0:", (BREACH,)),
    Mutant("prove-breach-threshold-1e-4", RN,
           "BREACH_THRESHOLD = Fraction(1) - Fraction(1, 10**6)", "BREACH_THRESHOLD = Fraction(1) - Fraction(1, 10**4)",
           ("tests/test_prove_pins.py::test_breach_threshold_is_the_simulators", BREACH)),
    Mutant("prove-control-bound-lower-end", PC, "top = abs(value).upper()", "top = abs(value).lower()", (PEAK,)),
    # Not listed: the Grönwall factor W dropped from the variational remainder (`v_rem = m_rem * w` as
    # `v_rem = m_rem`) survives every test, the pins included. It is unsound but not observable: W = I ± δ
    # with δ ≈ h‖A‖ widens the remainder M_{p+1} h^{p+1} (≲ the tolerance, 1e-12) by a relative δ, and
    # M_{p+1} is itself taken over the inflated a priori box, so [V] changes by ~δ·1e-12 relative, far
    # below the slack of the new set (the center's own remainder y − c' in r'). No finite check of a
    # solution against the enclosure can see it; it is argued in docs/proof.md ("One step", 3), not tested.
    # Not listed: the term (I − Π) c of the offsets on the solutions' subspace (`Doubleton.on_solutions`) dropped
    # or with its sign flipped, in the new set's boxes or in the entries' spread. c is off L by a rounding of
    # its float entries (~1e-16 relative), so the term is a rounding times the spread of [V]: unsound to drop,
    # but below every slack a finite check can see (docs/proof.md, "One step", 4 argues it).
    # Not listed either (a gap, not equivalent): the entries' spread taken with V at the step's end instead
    # of V over [0, h] (`g.rows_y * v_end` for `* v_range`) survives the box pin, also with φ = 10: the sum
    # of |rows V C| grows over each step there, so the end's spread covers the interior. Killing it needs a
    # set that contracts within a step in that norm.
)


@dataclass(frozen=True)
class Outcome:
    mutant: Mutant
    result: str  # killed, killed (timeout), survived, stale, error
    seconds: float
    detail: str = ""


def copy_repository(target: Path) -> Path:
    """A copy of the working tree (without caches or .git) under ``target``."""
    copy = target / "repo"
    shutil.copytree(ROOT, copy, ignore=_IGNORE)
    return copy


def run_tests(repo: Path, tests: tuple[str, ...], timeout: float) -> tuple[str, float, str]:
    """``(status, seconds, last line)``: pytest -x on ``tests`` inside ``repo``."""
    env = {**os.environ, "PYTHONPATH": str(repo), "PYTHONDONTWRITEBYTECODE": "1",
           "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *tests]
    start = time.perf_counter()
    try:
        proc = subprocess.run(cmd, cwd=repo, env=env, capture_output=True, text=True, timeout=timeout,
                              check=False)
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - start, ""
    seconds = time.perf_counter() - start
    lines = [line for line in (proc.stdout + proc.stderr).splitlines() if line.strip()]
    last = lines[-1] if lines else ""
    status = {0: "passed", 1: "failed"}.get(proc.returncode, f"pytest exit {proc.returncode}")
    return status, seconds, last


def apply_and_run(repo: Path, mutant: Mutant, timeout: float) -> Outcome:
    """Apply one mutant in ``repo``, run its tests, restore the file."""
    path = repo / mutant.file
    try:
        text = path.read_text()
    except OSError as exc:
        return Outcome(mutant, "stale", 0.0, f"cannot read {mutant.file}: {exc.strerror}")
    count = text.count(mutant.original)
    if count != 1:
        return Outcome(mutant, "stale", 0.0, f"snippet found {count} times in {mutant.file}")
    path.write_text(text.replace(mutant.original, mutant.replacement))
    try:
        status, seconds, last = run_tests(repo, mutant.tests, timeout)
    finally:
        path.write_text(text)
    result = {"failed": "killed", "timeout": "killed (timeout)", "passed": "survived"}.get(status, "error")
    return Outcome(mutant, result, seconds, last if result == "error" else "")


def table(outcomes: list[Outcome]) -> str:
    """The result table and the kill rate."""
    width = max(len(o.mutant.name) for o in outcomes)
    rows = [f"{'mutant':<{width}}  {'module':<18} {'result':<17} {'seconds':>7}"]
    for o in outcomes:
        module = Path(o.mutant.file).name
        note = f"  ({o.detail})" if o.detail else ""
        owner = f"  [left to the {o.mutant.owner} tests]" if o.result == "survived" and o.mutant.owner else ""
        rows.append(f"{o.mutant.name:<{width}}  {module:<18} {o.result:<17} {o.seconds:7.1f}{note}{owner}")
    killed = sum(o.result.startswith("killed") for o in outcomes)
    survived = sum(o.result == "survived" for o in outcomes)
    stale = sum(o.result == "stale" for o in outcomes)
    errors = sum(o.result == "error" for o in outcomes)
    decided = killed + survived
    rate = f"{killed}/{decided} = {100 * killed / decided:.1f}%" if decided else "n/a"
    rows.append("")
    rows.append(f"kill rate {rate}  (stale {stale}, error {errors}, {len(outcomes)} mutants)")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", nargs="+", metavar="NAME", help="run only these mutants")
    parser.add_argument("--list", action="store_true", help="list the mutants and exit")
    parser.add_argument("--timeout", type=float, default=300.0, help="seconds per mutant (default 300)")
    parser.add_argument("--keep", action="store_true", help="keep the temporary copy")
    args = parser.parse_args(argv)
    mutants = [m for m in MUTANTS if not args.only or m.name in args.only]
    if args.list:
        for m in MUTANTS:
            print(f"{m.name:<36} {m.file:<28} {' '.join(m.tests)}")
        return 0
    unknown = set(args.only or ()) - {m.name for m in MUTANTS}
    if unknown:
        print(f"unknown mutant(s): {', '.join(sorted(unknown))}", file=sys.stderr)
        return 2
    workdir = Path(tempfile.mkdtemp(prefix="ppc-mutation-"))
    try:
        repo = copy_repository(workdir)
        selection = tuple(dict.fromkeys(t for m in mutants for t in m.tests))
        status, seconds, last = run_tests(repo, selection, 4 * args.timeout)
        print(f"baseline: {' '.join(selection)}: {status} in {seconds:.1f} s", flush=True)
        if status != "passed":
            print(f"the selected tests must pass on the unmutated copy first: {last}", file=sys.stderr)
            return 2
        outcomes = []
        for mutant in mutants:
            outcome = apply_and_run(repo, mutant, args.timeout)
            print(f"  {mutant.name}: {outcome.result} ({outcome.seconds:.1f} s)", flush=True)
            outcomes.append(outcome)
        print()
        print(table(outcomes))
    finally:
        if args.keep:
            print(f"copy kept in {workdir}")
        else:
            shutil.rmtree(workdir, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
