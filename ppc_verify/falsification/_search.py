"""``falsify``: a robustness-guided search for initial states that break a design's funnels.

A seeded space-filling start (a scrambled Halton sequence, `scipy.stats.qmc`) over the search
space of `ppc_verify.falsification._search_space`, then CMA-ES (the ``cma`` package) minimizing the score of
`ppc_verify.falsification._robustness`, restarted when it converges. Each generation of P states is simulated
as batches (`ppc_verify.simulation._batch`) through an executor (`ppc_verify.falsification._executors`). Every violation
a batch reports is re-simulated alone by `simulate` before it is reported. Never prints: progress
goes to an optional callback. See docs/falsify.md.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._errors import InputError
from ..design import Design
from ._defaults import DEFAULT_BATCH, DEFAULT_BUDGET, DEFAULT_POPULATION, DEFAULT_REGION
from ._executors import design_payload, evaluate_population, open_executor
from ._objectives import FUNNELS, OBJECTIVES, Objective
from ._robustness import Evaluation, FalsifyStatus, RunKind, StopReason
from ._search_space import SearchSpace

__all__ = ["DEFAULT_BATCH", "DEFAULT_BUDGET", "DEFAULT_POPULATION", "FalsifyResult", "FalsifyStatus", "Found",
           "Progress", "RegionInterrupted", "RunKind", "SearchInterrupted", "StopReason", "falsify", "find_region",
           "search_budget"]

MAX_KEPT = 20
"""Violations of each kind kept (and re-simulated alone) in a result; the rest are counted."""
CONFIRM_SECONDS = 5.0
"""Wall time a violation's re-simulation gets at least, even when the search's budget is spent."""
COMPILING = "compiling the batch integrator (first run after install, about {estimate:.0f} s) …"
EVIDENCE = ("no counterexample was found within the budget: this is evidence, not a proof — "
            "the search tried {sims} admissible initial states")


@dataclass(frozen=True)
class Found:
    """A violation, re-simulated alone by `simulate`: its kind, the initial state and where."""

    kind: RunKind
    robustness: float
    x: list[list[float]]
    v: list[list[float]]
    t_event: float | None
    edge: list[int] | None
    which: str | None
    graph: str | None
    message: str
    simulation: int

    def initial_state(self, dimension: int) -> dict[str, list[Any]]:
        """``{"x": …, "v": …}`` as in a design file (plain numbers when the dimension is 1)."""
        def rows(a: list[list[float]]) -> list[Any]:
            return [r[0] for r in a] if dimension == 1 else a
        return {"x": rows(self.x), "v": rows(self.v)}

    def to_json(self, dimension: int) -> dict[str, Any]:
        return {"kind": self.kind, "robustness": self.robustness, "initial_state": self.initial_state(dimension),
                "t_event": self.t_event, "edge": self.edge, "which": self.which, "graph": self.graph,
                "simulation": self.simulation, "message": self.message}


@dataclass(frozen=True)
class Progress:
    """What the callback gets after every generation."""

    generation: int
    phase: str
    simulations: int
    best_robustness: float
    seconds: float
    note: str | None = None
    """Said before the search starts (``phase`` "compiling": the batch integrator is compiled)."""

    @property
    def rate(self) -> float:
        return self.simulations / self.seconds if self.seconds > 0 else 0.0


@dataclass
class FalsifyResult:
    """The outcome of a search (outcomes are data)."""

    status: FalsifyStatus
    min_robustness: float | None
    simulations: int
    seconds: float
    stopped: StopReason
    dimension: int
    region: float
    seed: int
    population: int
    workers: int
    engine: str
    search_space: str
    coordinates: int = 0
    """D, the number of normalized coordinates searched."""
    worst: Found | None = None
    counterexamples: list[Found] = field(default_factory=list)
    assumption3_violations: list[Found] = field(default_factory=list)
    counts: dict[RunKind, int] = field(default_factory=dict)
    history: list[dict[str, Any]] = field(default_factory=list)
    compile_seconds: float = 0.0
    """Seconds spent compiling the batch integrator before the search (not in ``seconds``)."""
    objective: str = FUNNELS.name
    """The name of the `Objective` searched (`OBJECTIVES`)."""

    @property
    def reported(self) -> Found | None:
        """The counterexample, else the first assumption-3 violation, else the least robust run."""
        if self.counterexamples:
            return self.counterexamples[0]
        return self.assumption3_violations[0] if self.assumption3_violations else self.worst

    def message(self) -> str:
        unfinished = self.counts.get(RunKind.ERROR, 0)
        note = (f"; {unfinished} of the runs could not be completed (work or time budget, integrator "
                "failure: see simulation.max_steps, simulation.wall_time)") if unfinished else ""
        return self._verdict() + note

    def _verdict(self) -> str:
        if self.status is FalsifyStatus.COUNTEREXAMPLE:
            first = self.counterexamples[0].message if self.counterexamples else ""
            return OBJECTIVES[self.objective].verdict.format(message=first)
        if self.status is FalsifyStatus.ASSUMPTION3_VIOLATION:
            return ("no counterexample; assumption-3 violations only: from some admissible initial "
                    "states an edge switches in outside its funnel, so the theorem's hypothesis "
                    "fails there (this does not refute the theorem). "
                    + EVIDENCE.format(sims=self.simulations))
        return EVIDENCE.format(sims=self.simulations)

    def to_json(self) -> dict[str, Any]:
        found = self.reported
        return {
            "status": self.status, "min_robustness": self.min_robustness,
            "simulations": self.simulations, "seconds": round(self.seconds, 3),
            **({"compile_seconds": round(self.compile_seconds, 3)} if self.compile_seconds else {}),
            **({} if OBJECTIVES[self.objective] is FUNNELS else {"objective": self.objective}),
            "initial_state": None if found is None else found.initial_state(self.dimension),
            "t_event": None if found is None or found.kind is RunKind.OK else found.t_event,
            "edge": None if found is None or found.kind is RunKind.OK else found.edge,
            "which": None if found is None or found.kind is RunKind.OK else found.which,
            "message": self.message(), "stopped": self.stopped, "counts": self.counts,
            "counterexamples": [f.to_json(self.dimension) for f in self.counterexamples],
            "assumption3_violations": [f.to_json(self.dimension) for f in self.assumption3_violations],
            "search": {"coordinates": self.coordinates, "region": self.region, "seed": self.seed,
                       "population": self.population, "workers": self.workers, "engine": self.engine,
                       "space": self.search_space},
            "history": self.history,
        }


class SearchInterrupted(KeyboardInterrupt):
    """Ctrl-C during `falsify`: a `KeyboardInterrupt` (a loop over designs still stops) that
    carries the search's ``result`` so far (``stopped`` is ``interrupted``; the generation being
    simulated when it came is left out)."""

    def __init__(self, result: FalsifyResult) -> None:
        super().__init__("the search was interrupted")
        self.result = result


def search_budget(budget: float | None, max_sims: int | None) -> float:
    """The seconds a search may take: ``budget`` when given, else unbounded with ``max_sims``
    (the search runs to the count, on any machine), else `DEFAULT_BUDGET`."""
    if budget is not None:
        return budget
    return math.inf if max_sims is not None else DEFAULT_BUDGET


class _Search:
    """The state of one search: counters, best point, violations found."""

    def __init__(self, design: Design, space: SearchSpace, all_violations: bool, stop_on: str,
                 max_sims: int | None, deadline: float, objective: Objective = FUNNELS) -> None:
        self.design, self.space, self.objective = design, space, objective
        self.all, self.stop_on, self.max_sims, self.deadline = all_violations, stop_on, max_sims, deadline
        self.sims = 0
        self.counts = {kind: 0 for kind in RunKind}
        self.min_r = math.inf
        self.worst: tuple[float, np.ndarray] | None = None
        self.found: dict[RunKind, list[Found]] = {RunKind.COUNTEREXAMPLE: [], RunKind.ASSUMPTION3_VIOLATION: []}

    def wall_time(self, least: float) -> float | None:
        """Seconds a simulation gets: what is left of the budget (at least ``least``), or None
        (the design's own ``simulation.wall_time`` per run) when the search has no time bound."""
        if math.isinf(self.deadline):
            return None
        return max(self.deadline - time.monotonic(), least)

    def remaining(self) -> int | None:
        return None if self.max_sims is None else self.max_sims - self.sims

    def done(self) -> StopReason | None:
        """Why the search stops now (None: go on)."""
        if self.found[RunKind.COUNTEREXAMPLE] and not self.all:
            return StopReason.COUNTEREXAMPLE
        if self.stop_on == "any" and self.found[RunKind.ASSUMPTION3_VIOLATION] and not self.all:
            return StopReason.ASSUMPTION3_VIOLATION
        if self.max_sims is not None and self.sims >= self.max_sims:
            return StopReason.MAX_SIMS
        if time.monotonic() >= self.deadline:
            return StopReason.BUDGET
        return None

    def take(self, points: np.ndarray, evaluations: list[Evaluation]) -> np.ndarray:
        """Record a generation's evaluations; returns the scores. Violations are confirmed alone,
        counterexamples first (assumption-3 violations are not, once a counterexample ends the
        search)."""
        evaluations = list(evaluations)
        new: dict[RunKind, list[Found]] = {kind: [] for kind in self.found}
        for kind in (RunKind.COUNTEREXAMPLE, RunKind.ASSUMPTION3_VIOLATION):
            if (kind is RunKind.ASSUMPTION3_VIOLATION and not self.all
                    and (self.found[RunKind.COUNTEREXAMPLE] or new[RunKind.COUNTEREXAMPLE])):
                break
            for k, ev in enumerate(evaluations):
                if ev.kind is kind and len(self.found[kind]) + len(new[kind]) < MAX_KEPT:
                    evaluations[k] = self._confirm(points[k], self.sims + k, new)
        for kind, confirmed in new.items():  # a generation counts whole or not at all (Ctrl-C)
            self.found[kind].extend(confirmed)
        scores = np.empty(len(points))
        for k, (u, ev) in enumerate(zip(points, evaluations, strict=True)):
            self.sims += 1
            self.counts[ev.kind] += 1
            scores[k] = ev.score
            if not math.isnan(ev.robustness):
                self.min_r = min(self.min_r, ev.robustness)
                if ev.kind is RunKind.OK and (self.worst is None or ev.robustness < self.worst[0]):
                    self.worst = (ev.robustness, np.array(u, copy=True))
        return scores

    def _confirm(self, u: np.ndarray, index: int, new: dict[RunKind, list[Found]]) -> Evaluation:
        """Re-simulate a violation alone (into ``new``); its own verdict is the one kept."""
        from ..simulation import simulate

        x, v = self.space.state(u)
        wall = self.wall_time(CONFIRM_SECONDS)
        alone = self.objective.judge(self.design, simulate(self.design, initial_state=(x, v), wall_time=wall))
        if alone.kind in new and len(self.found[alone.kind]) + len(new[alone.kind]) < MAX_KEPT:
            new[alone.kind].append(Found(
                alone.kind, alone.robustness, x.tolist(), v.tolist(), alone.t_event, alone.edge,
                alone.which, alone.graph, alone.message, index,
            ))
        return alone

    def worst_found(self) -> Found | None:
        if self.worst is None:
            return None
        x, v = self.space.state(self.worst[1])
        return Found(RunKind.OK, self.worst[0], x.tolist(), v.tolist(), None, None, None, None,
                     "the least robust run found", -1)


def _cma(dimension: int, x0: np.ndarray, sigma: float, population: int, seed: int) -> Any:
    try:
        import cma
    except ImportError:
        raise InputError("falsify needs the cma package (a dependency of ppc-verify): pip install cma") from None
    options = {"seed": seed, "popsize": population, "bounds": [-1.0, 1.0], "verbose": -9,
               "verb_log": 0, "verb_disp": 0, "verb_filenameprefix": "", "tolfun": 1e-6}
    return cma.CMAEvolutionStrategy(np.clip(x0, -0.99, 0.99).tolist(), sigma, options)


def _check_options(budget: float, max_sims: int | None, population: int, seed: int, stop_on: str) -> None:
    if not (math.isinf(budget) or 0 < budget <= 1e7):
        raise InputError(f"--budget must be a positive number of seconds, got {budget!r}")
    if max_sims is not None and max_sims < 1:
        raise InputError("--max-sims must be at least 1")
    if not 2 <= population <= 4096:
        raise InputError("--population must be between 2 and 4096")
    if not 0 <= seed < 2**32:
        raise InputError("--seed must be in [0, 2**32)")
    if stop_on not in ("counterexample", "any"):
        raise InputError("stop_on must be 'counterexample' or 'any'")


def falsify(
    design: Design, *, budget: float | None = None, max_sims: int | None = None,
    region: float = DEFAULT_REGION, seed: int = 0, population: int = DEFAULT_POPULATION,
    all_violations: bool = False, stop_on: str = "counterexample", workers: int = 1,
    dask_scheduler: str | None = None, batch: int = DEFAULT_BATCH,
    progress: Callable[[Progress], None] | None = None, objective: str = FUNNELS.name,
) -> FalsifyResult:
    """Search admissible initial states of a design for a counterexample (docs/falsify.md).

    Parameters
    ----------
    design
        The design (its gains complete).
    budget, max_sims
        Stop after ``budget`` seconds or ``max_sims`` simulations, whichever comes first. With
        ``max_sims`` and no ``budget`` the search has no time bound: it runs to the count, so its
        result is the same on every machine (each run is still bounded by the design's
        ``simulation.wall_time`` and ``max_steps``). With neither, ``budget`` is 10 s.
    region
        Search initial states with ``|ŷ|, |ẑ| ≤ region`` on the first graph at t = 0.
    seed, population, batch
        The search's seed, states per generation, and states integrated together (one work
        unit). The result is deterministic for given values on any engine, worker count and
        machine with ``max_sims`` and no ``budget`` (a time budget cuts the same sequence at a
        machine-dependent point).
    all_violations, stop_on
        Stop at the first counterexample (default), go on (``all_violations``), or stop also at
        the first Assumption 3 violation (``stop_on="any"``).
    workers, dask_scheduler
        A local process pool of ``workers``, or the Dask scheduler at that address.
    progress
        Called with a ``Progress`` after every generation.
    objective
        What is searched for, a name of `OBJECTIVES`: ``funnels`` (robustness
        ``1 − max(|ŷ|, |ẑ|)``, the default) or ``control`` (robustness ``u_max − peak |u|``; the
        design must declare ``limits.u_max``). See docs/falsify.md, "Objectives".

    Returns
    -------
    FalsifyResult
        ``status`` ``counterexample``, ``assumption3-violation`` or ``none-found`` (evidence
        within the budget, not a proof), with every violation found and the search history.

    Raises
    ------
    InputError
        On invalid options or a design that cannot be simulated.
    SearchInterrupted
        On Ctrl-C (a `KeyboardInterrupt`), with the result of the generations finished.
    """
    if budget is not None and not math.isfinite(budget):
        raise InputError(f"--budget must be a positive number of seconds, got {budget!r}")
    budget = search_budget(budget, max_sims)
    _check_options(budget, max_sims, population, seed, stop_on)
    if not 1 <= batch <= 4096:
        raise InputError("--batch must be between 1 and 4096")
    chosen = OBJECTIVES.get(objective)
    if chosen is None:
        raise InputError(f"--objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    if design.gains.phi is None:
        raise InputError("gains.phi is required to simulate protocol (u1)", path="gains.phi")
    chosen.refuse(design)
    from ..simulation import prepare_batch_kernel

    compile_seconds = 0.0 if not chosen.batched else prepare_batch_kernel(
        design, None if progress is None else lambda estimate: progress(
            Progress(0, "compiling", 0, math.inf, 0.0, COMPILING.format(estimate=estimate))))
    started = time.monotonic()
    space = SearchSpace(design, region)
    search = _Search(design, space, all_violations, stop_on, max_sims, started + budget, chosen)
    history: list[dict[str, Any]] = []
    with open_executor(workers, dask_scheduler) as (executor, engine):
        payload = design_payload(design)

        def generation(points: np.ndarray, phase: str) -> np.ndarray:
            left = search.remaining()
            points = points if left is None else points[:left]
            wall = search.wall_time(0.5)
            scores = search.take(points, evaluate_population(
                executor, payload, space.states(points), batch, wall, chosen.name))
            history.append({"generation": len(history), "phase": phase, "simulations": search.sims,
                            "best_robustness": _finite(search.min_r),
                            "seconds": round(time.monotonic() - started, 3)})
            if progress is not None:
                progress(Progress(len(history) - 1, phase, search.sims, search.min_r,
                                  time.monotonic() - started))
            return scores

        try:
            stopped = _optimize(space.dimension, population, seed, search, generation)
        except KeyboardInterrupt:
            partial = _result(search, space, StopReason.INTERRUPTED, started, seed, population, workers, engine,
                              history)
            partial.compile_seconds, partial.objective = compile_seconds, chosen.name
            raise SearchInterrupted(partial) from None
    result = _result(search, space, stopped, started, seed, population, workers, engine, history)
    result.compile_seconds, result.objective = compile_seconds, chosen.name
    return result


def _optimize(dimension: int, population: int, seed: int, search: _Search,
              generation: Callable[[np.ndarray, str], np.ndarray]) -> StopReason:
    """Halton start, then CMA-ES with restarts, until `_Search.done` says stop."""
    from scipy.stats import qmc

    cube = max(dimension, 2)  # CMA-ES needs two coordinates; a padding one is ignored
    halton = qmc.Halton(d=cube, scramble=True, rng=seed)
    start = 2.0 * halton.random(population) - 1.0
    scores = generation(start[:, :dimension], "start")
    best = start[int(np.argmin(scores))] if len(scores) else start[0]
    restart = 0
    while (why := search.done()) is None:
        if dimension == 0:
            return StopReason.EXHAUSTED  # one admissible state up to translation: nothing else to try
        # CMA-ES's seed must lie in [1, 2³² − 1] (0 means the clock): seed + 1 + restart, wrapped
        es = _cma(cube, best, 0.5, population, 1 + (seed + restart) % (2**32 - 1))
        while (why := search.done()) is None and not es.stop():
            asked = np.asarray(es.ask())
            scores = generation(asked[:, :dimension], f"cma-{restart}")
            if len(scores) < len(asked):
                break
            es.tell(list(asked), scores.tolist())
        if why is not None or (why := search.done()) is not None:  # also after a generation cut to the count
            return why
        restart += 1
        fresh = 2.0 * halton.random(population) - 1.0
        scores = generation(fresh[:, :dimension], f"restart-{restart}")
        best = fresh[int(np.argmin(scores))] if len(scores) else fresh[0]
    return why


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def _result(search: _Search, space: SearchSpace, stopped: StopReason, started: float, seed: int,
            population: int, workers: int, engine: str, history: list[dict[str, Any]]) -> FalsifyResult:
    ce, a3 = search.found[RunKind.COUNTEREXAMPLE], search.found[RunKind.ASSUMPTION3_VIOLATION]
    status = (FalsifyStatus.COUNTEREXAMPLE if ce else FalsifyStatus.ASSUMPTION3_VIOLATION if a3
              else FalsifyStatus.NONE_FOUND)
    return FalsifyResult(
        status=status, min_robustness=_finite(search.min_r), simulations=search.sims,
        seconds=time.monotonic() - started, stopped=stopped, dimension=space.d,
        region=space.region, seed=seed, population=population, workers=workers, engine=engine,
        search_space=space.describe(), coordinates=space.dimension, worst=search.worst_found(), counterexamples=ce,
        assumption3_violations=a3, counts=dict(search.counts), history=history,
    )


@dataclass(frozen=True)
class RegionResult:
    """``--find-region``: the largest region ``c`` probed without a violation."""

    safe_region: float | None
    probes: list[dict[str, Any]]
    simulations: int
    seconds: float
    violation: FalsifyResult | None

    def to_json(self) -> dict[str, Any]:
        return {"status": "region", "safe_region": self.safe_region, "probes": self.probes,
                "simulations": self.simulations, "seconds": round(self.seconds, 3),
                "message": ("the largest region |ŷ|, |ẑ| ≤ c (first graph, t = 0) in which no violation "
                            "was found within each probe's budget: evidence, not a proof"),
                "violation_above": None if self.violation is None else self.violation.to_json()}


class RegionInterrupted(KeyboardInterrupt):
    """Ctrl-C during `find_region`: a `KeyboardInterrupt` carrying the probes that finished
    (and a violation the interrupted probe had found) as ``result``."""

    def __init__(self, result: RegionResult) -> None:
        super().__init__("the search was interrupted")
        self.result = result


def find_region(design: Design, *, budget: float | None = None, region: float = DEFAULT_REGION,
                steps: int = 6, **options: Any) -> RegionResult:
    """The empirical safe region: the largest ``c ≤ region`` for which `falsify` finds no violation.

    Parameters
    ----------
    design
        The design.
    budget
        Seconds in all; each of the ``steps + 1`` probes gets ``budget / (steps + 1)``. None:
        no time bound when ``max_sims`` is among the options (each probe runs to the count),
        else 10 s.
    region
        The largest region tried (the first probe).
    steps
        Bisection steps after the first probe.
    **options
        Passed to :func:`falsify` (``seed``, ``population``, ``workers`` …).

    Returns
    -------
    RegionResult
        ``safe_region`` (None when a violation was found at every probe), the probes, and the
        violation found just above the safe region.

    Raises
    ------
    RegionInterrupted
        On Ctrl-C (a `KeyboardInterrupt`), with the probes that finished.
    """
    started = time.monotonic()
    total = search_budget(budget, options.get("max_sims"))
    share = None if math.isinf(total) else total / (steps + 1)
    probes: list[dict[str, Any]] = []
    lo, hi, c = 0.0, region, region
    above: FalsifyResult | None = None
    sims = 0
    for _ in range(steps + 1):
        try:
            outcome = falsify(design, budget=share, region=c, stop_on="any", **options)
        except SearchInterrupted as stop:  # a violation it found is one; "none found" so far is not evidence
            part = stop.result
            if part.status is not FalsifyStatus.NONE_FOUND:
                probes.append({"region": c, "status": part.status, "simulations": part.simulations})
                hi, above = c, part
            raise RegionInterrupted(RegionResult(lo if lo > 0 else None, probes, sims + part.simulations,
                                                 time.monotonic() - started, above)) from None
        sims += outcome.simulations
        probes.append({"region": c, "status": outcome.status, "simulations": outcome.simulations})
        if outcome.status is FalsifyStatus.NONE_FOUND:
            lo = c
            if c == region:
                break
        else:
            hi, above = c, outcome
        c = 0.5 * (lo + hi)
    return RegionResult(lo if lo > 0 else None, probes, sims, time.monotonic() - started, above)
