"""The compiled path of `pv.simulate_batch`: the batch handed to the numba kernel
(`ppc_verify.simulation._batch_kernels`) in chunks of step attempts, with the decisions that need Python
between chunks — the Assumption 3 check (exact at t = 0) of a copy whose entry value is not
below 1 − 1e-9,
the breach's location and message, the wall-time budget. See docs/falsify.md, 'Compiled batch
integrator'.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ._events import _assumption3
from ._funnel_program import FunnelProgram, compile_functions
from ._kernels import numba_available
from ._model import _S_MAX, _Model

if TYPE_CHECKING:
    from ._batch import _Batch, _Schedule

__all__ = ["CHUNK", "COMPILE_ESTIMATE", "KernelInputs", "kernel_inputs", "prepare", "run_compiled"]

CHUNK = 20_000
"""Step attempts per kernel call (tens of milliseconds): how often the wall time is checked."""


COMPILE_ESTIMATE = 20.0
"""Seconds the kernel's compilation takes on a loaded 2-core machine (docs/performance.md,
'Compilation'): the estimate the falsifier's "compiling" message gives."""


def _signature() -> tuple[Any, ...]:
    """The numba types of `ppc_verify.simulation._batch_kernels.run`'s arguments: those of every
    call (the types depend on no design; one specialization, compiled once and cached)."""
    import numba

    from . import _batch_kernels as kern

    f1, f2, f3 = np.zeros(1), np.zeros((1, 1)), np.zeros((1, 1, 1))
    i1, i2 = np.zeros(1, np.int64), np.zeros((1, 1), np.int64)
    net = (i1,) * 6
    fun = (np.zeros((1, 3), np.int64), f1, i1, 1)
    st = (f2, f2, f1, f1, f1, i1, i1, i2, f1, f3, f3, f2, f2, np.zeros((1, 1), bool), i1)
    work, scr = kern.scratch(2, 1, 1, fun, i1)
    typeof: Any = numba.typeof
    return tuple(typeof(a) for a in (1, net, fun, st, (f1, f1, i1), f1, i1, work, scr))


def prepare(notify: Callable[[float], None] | None = None) -> float:
    """Make the kernel ready in this process: already there, loaded from numba's disk cache, or
    compiled (``notify(COMPILE_ESTIMATE)`` is called first, so a caller can say so at once).
    Returns the seconds spent compiling: 0.0 when nothing was compiled (or numba is missing).
    The kernel computes the same numbers however it became ready."""
    if not numba_available():
        return 0.0
    from . import _batch_kernels as kern

    run: Any = kern.run  # the numba dispatcher
    sig = _signature()
    if sig in run.overloads:
        return 0.0
    try:  # numba's cache lookup (what `compile` does first), to know whether it will compile
        cached = run._cache.load_overload(sig, run.targetctx) is not None
    except Exception:  # noqa: BLE001 - an unknown numba internals: then say it may compile
        cached = False
    started = time.monotonic()
    if not cached and notify is not None:
        notify(COMPILE_ESTIMATE)
    run.compile(sig)
    return 0.0 if cached else time.monotonic() - started


@dataclass(frozen=True)
class KernelInputs:
    """The design as the kernel reads it: ``net`` (union edges, the graphs' edge lists) and
    ``fun`` (the funnel program, y columns then z)."""

    net: tuple[np.ndarray, ...]
    fun: tuple[np.ndarray, np.ndarray, np.ndarray, int]
    graph_of: dict[str, int]


_INPUTS: dict[int, tuple[_Model, KernelInputs | None]] = {}
_INPUTS_SIZE = 4


def kernel_inputs(model: _Model) -> KernelInputs | None:
    """The kernel's view of ``model``, or None when numba is missing or a funnel has no program
    (an expression the interpreter does not cover): the numpy path then runs. Kept for the last
    few models (by identity)."""
    if not numba_available():
        return None
    hit = _INPUTS.get(id(model))
    if hit is not None and hit[0] is model:
        return hit[1]
    inputs = _build_inputs(model)
    if len(_INPUTS) >= _INPUTS_SIZE:
        _INPUTS.pop(next(iter(_INPUTS)))
    _INPUTS[id(model)] = (model, inputs)
    return inputs


def _build_inputs(model: _Model) -> KernelInputs | None:
    program: FunnelProgram | None = compile_functions([*model.funcs_y, *model.funcs_z])
    if program is None:
        return None
    edges = model.edges.astype(np.int64)
    graphs = list(model.graphs.values())
    gptr = np.cumsum([0, *(len(g.index) for g in graphs)]).astype(np.int64)
    gedge = np.concatenate([g.index for g in graphs] + [np.zeros(0)]).astype(np.int64)
    net = (edges[:, 0] - 1, edges[:, 1] - 1, model.codes_y.astype(np.int64), model.codes_z.astype(np.int64),
           gptr, gedge)
    fun = (program.code, program.consts, program.start, len(model.funcs_y))
    return KernelInputs(net, fun, {g.name: k for k, g in enumerate(graphs)})


def run_compiled(b: _Batch, sched: _Schedule, exact: list[Any], inputs: KernelInputs) -> None:
    """Every copy of ``b`` over the whole horizon by the kernel; results into ``b`` as the numpy
    path leaves them (retired copies, copies handed to `simulate`, maxima, states)."""
    from . import _batch_kernels as kern
    from ._batch import _STIFF_REJECTIONS, _STIFF_STEPS

    b.deadline += prepare()  # a first compilation is not the batch's wall time
    p = b.p
    phase = np.zeros(p, dtype=np.int64)
    segment = sched.segment.astype(np.int64)
    st = (b.y, np.zeros_like(b.y), np.zeros(p), np.zeros(p), np.zeros(p), segment, phase,
          np.zeros((p, 5), dtype=np.int64), b.limits, b.last_y, b.last_z, b.max_y, b.max_z, b.active,
          b.segments)
    schedule = (sched.starts, sched.ends, np.array([inputs.graph_of[n] for n in sched.names], dtype=np.int64))
    par = np.array([b.rtol, b.atol, b.limit0, b.single.phi, _S_MAX, float(b.single.chain)])
    ipar = np.array([b.single.d, b.max_steps, _STIFF_REJECTIONS, _STIFF_STEPS], dtype=np.int64)
    count = np.zeros(1, dtype=np.int64)
    work, scr = kern.scratch(b.y.shape[1], b.last_y.shape[1], b.last_y.shape[2], inputs.fun, count)
    try:
        while (phase <= kern.RUNNING).any():
            if time.monotonic() > b.deadline:
                _out_of_time(b, phase <= kern.RUNNING, st[2])
                return
            b.steps += int(kern.run(CHUNK, inputs.net, inputs.fun, st, schedule, par, ipar, work, scr))
            for c in map(int, np.flatnonzero(phase == kern.CANDIDATE)):
                phase[c] = _entry_check(b, sched, c, int(segment[c]), exact, kern)
    finally:
        b.nfev = int(count[0])
        _collect(b, sched, st, kern)


def _entry_check(b: _Batch, sched: _Schedule, c: int, k: int, exact: list[Any], kern: Any) -> int:
    """Assumption 3 for a copy stopped at an entry value not below 1 − 1e-9 (exact at t = 0)."""
    g1 = b.single.graphs[sched.names[k]]
    violation = _assumption3(b.single, g1, sched.bounds[k], b.y[c], exact[c] if k == 0 else None)
    if violation is None:
        return int(kern.CHECKED)
    b.retire(c, "assumption3-violated", violation.pop("message"), float(sched.bounds[k]), b.y[c], violation)
    return int(kern.RETIRED)


def _out_of_time(b: _Batch, pending: np.ndarray, t: np.ndarray) -> None:
    from ._batch import _out_of_budget

    b.alive[:] = pending
    _out_of_budget(b, float(t[pending].min(initial=0.0)))


def _collect(b: _Batch, sched: _Schedule, st: tuple[Any, ...], kern: Any) -> None:
    """The finished copies into ``b``: breaches located and retired, hand-overs marked."""
    from ._batch import retire_breach

    phase, segment, t = st[6], st[5], st[2]
    for c in map(int, np.flatnonzero(phase == kern.BREACH)):
        g1 = b.single.graphs[sched.names[int(segment[c])]]
        retire_breach(b, g1, c, float(t[c]), b.y[c], float(b.limits[c]))
    handed = np.flatnonzero(phase == kern.HANDOVER)
    b.hand_over(handed)
    b.alive[phase == kern.DONE] = False
