"""Where the falsifier's populations are simulated: a ``concurrent.futures``-style executor.

- ``workers = 1``: in this process (`SerialExecutor`, no pickling);
- ``workers = N``: a local process pool;
- ``dask_scheduler = ADDRESS``: an existing Dask cluster (``dask.distributed``, the optional extra
  ``ppc-verify[dask]``) through its ``concurrent.futures`` executor.

A population is split into work units of ``batch`` consecutive states (the same units whatever
the engine and the number of workers), submitted in order and gathered in submission order; each
unit is one `ppc_verify.simulation._batch.simulate_batch` call. So the same seed gives the same result on
every engine and worker count (see docs/falsify.md, 'Running on a cluster').
"""

from __future__ import annotations

import contextlib
import functools
import json
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from typing import Any

import numpy as np

from .._errors import InputError
from ..design import Design, design_from_data
from ._robustness import Evaluation

__all__ = ["SerialExecutor", "design_payload", "evaluate_population", "evaluate_unit", "open_executor"]


class SerialExecutor(Executor):
    """Runs each submitted call at once, in the calling process."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        future: Future[Any] = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - delivered through the future, as an executor does
            future.set_exception(exc)
        return future


def design_payload(design: Design) -> str:
    """The design as JSON text: what a work unit carries to a worker (exact numbers as written).

    A worker may run on another machine, without the design's directory: graphs given as
    generators or files travel as edge lists, and an initial state that is not written inline
    (the falsifier supplies its own states) is left out."""
    data = design.model_dump(mode="json", by_alias=True, exclude_unset=True)
    for name, spec in design.graphs.items():
        if not isinstance(spec, list):
            data["graphs"][name] = design.graph_edges(name).tolist()
    state = design.initial_state
    if state is not None and not (isinstance(getattr(state, "x", None), list)
                                  and isinstance(getattr(state, "v", None), list)):
        data.pop("initial_state", None)
    return json.dumps(data, sort_keys=True)


@functools.lru_cache(maxsize=8)
def _design_of(payload: str) -> Design:
    return design_from_data(json.loads(payload))


def evaluate_unit(payload: str, states: list[tuple[list[list[float]], list[list[float]]]],
                  wall_time: float | None, objective: str = "funnels") -> list[Evaluation]:
    """One work unit: simulate ``states`` (one batch for the funnels) and judge every run by
    ``objective`` (a name of `OBJECTIVES`). ``wall_time`` is the unit's; None (a search without
    a time bound) gives it the design's ``simulation.wall_time`` for each of its runs."""
    from ._objectives import OBJECTIVES

    judge = OBJECTIVES[objective]
    design = _design_of(payload)
    starts = [(np.asarray(x, dtype=float), np.asarray(v, dtype=float)) for x, v in states]
    if wall_time is None:
        wall_time = float(design.simulation.wall_time) * max(len(starts), 1)
    return [judge.judge(design, r) for r in judge.simulate(design, starts, wall_time)]


def work_units(count: int, batch: int) -> list[range]:
    """Consecutive index ranges of at most ``batch`` items covering ``range(count)``."""
    return [range(a, min(a + batch, count)) for a in range(0, count, batch)]


def evaluate_population(executor: Executor, payload: str,
                        states: Sequence[tuple[np.ndarray, np.ndarray]], batch: int,
                        wall_time: float | None, objective: str = "funnels") -> list[Evaluation]:
    """Judge every state by ``objective``; the work units (``batch`` states each, ``wall_time``
    seconds each, see `evaluate_unit`) are submitted and gathered in order."""
    plain = [(np.asarray(x).tolist(), np.asarray(v).tolist()) for x, v in states]
    futures = [executor.submit(evaluate_unit, payload, [plain[i] for i in unit], wall_time, objective)
               for unit in work_units(len(plain), batch)]
    out: list[Evaluation] = []
    for future in futures:
        out.extend(future.result())
    return out


def _ignore_sigint() -> None:
    """A pool worker leaves Ctrl-C (sent to the whole process group) to the search, which stops
    and reports what finished; the worker would only print a traceback."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def open_executor(workers: int = 1, dask_scheduler: str | None = None) -> Iterator[tuple[Executor, str]]:
    """The executor for ``workers`` and ``dask_scheduler``, and a one-line description of it."""
    if workers < 1:
        raise InputError("--workers must be at least 1")
    if dask_scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise InputError("--dask-scheduler needs dask.distributed: pip install 'ppc-verify[dask]'") from None
        try:
            client = Client(dask_scheduler, timeout=30, set_as_default=False)  # type: ignore[no-untyped-call]
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"cannot connect to the Dask scheduler at {dask_scheduler}: {exc}") from None
        try:
            yield client.get_executor(pure=False), f"dask scheduler {dask_scheduler}"  # type: ignore[no-untyped-call]
        finally:
            client.close()  # type: ignore[no-untyped-call]
    elif workers == 1:
        yield SerialExecutor(), "this process"
    else:
        with ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint) as pool:
            yield pool, f"local process pool of {workers}"
