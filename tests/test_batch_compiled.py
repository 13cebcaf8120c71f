"""The compiled batch integrator: its results equal `simulate` one by one (as the numpy path's
do), stiff copies stay in the kernel, the funnel programs equal sympy's numpy code, the kernel's
Jacobian equals the model's.

White-box test: it pins the compiled batch kernels (`simulation._batch_compiled`,
`_batch_kernel_core`, `_batch_rosenbrock`) and switches numba off in them.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.stats import qmc

import ppc_verify as pv
from ppc_verify.design import ExpressionPerformance, design_from_data, sample_initial_states
from ppc_verify.expressions import T, parse_expression
from ppc_verify.falsification import SearchSpace
from ppc_verify.simulation import Model as _Model
from ppc_verify.simulation import _batch as _simulation_batch
from ppc_verify.simulation import _batch_compiled, _batch_kernel_core, _batch_rosenbrock, compile_functions

from .test_simulation_batch import Y_BREACH, Z_BREACH, assert_same

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "hou-cheng-2024.json"


def _data() -> dict[str, object]:
    data: dict[str, object] = json.loads(EXAMPLE.read_text(encoding="utf-8"))
    return data


def _search_states(design: pv.Design, count: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """The falsifier's start population: mostly breaches that turn stiff near the boundary."""
    space = SearchSpace(design)
    points = 2.0 * qmc.Halton(d=space.dimension, scramble=True, rng=0).random(count) - 1.0
    return space.states(points)


@pytest.mark.parametrize("compiled", [None, False])
def test_both_paths_equal_one_by_one_with_stiff_breaches(compiled: bool | None) -> None:
    design = pv.load_design(EXAMPLE)
    starts = [Y_BREACH, Z_BREACH, *_search_states(design, 16), *sample_initial_states(design, 4, 3)]
    batch = pv.simulate_batch(design, starts, compiled=compiled)
    alone = [pv.simulate(design, initial_state=s) for s in starts]
    assert sum(a.status == "funnel-breach" for a in alone) >= 6
    for b, a in zip(batch, alone, strict=True):
        assert_same(b, a)
    methods = {b.stats.method for b in batch}
    engine = "compiled" if compiled is None else "numpy"
    assert any(engine in m for m in methods)
    # the numpy path hands the stiff breaches to simulate (LSODA); the kernel finishes them with
    # RODAS4, none alone
    alone_runs = sum(b.stats.method == "LSODA" for b in batch)
    assert alone_runs == 0 if compiled is None else alone_runs >= 4


def test_chain_rule_two_dimensions_and_per_edge_funnels() -> None:
    data = _data()
    data["dimension"] = 2
    data["jacobian"] = "chain-rule"
    data["performance"]["edges"] = {  # type: ignore[index]
        "2-3": {"y": {"family": "exponential", "rho0": 6, "rho_inf": "1/5", "rate": 1}},
        "1-5": {"z": {"expr": "Piecewise((5, t < 0.35), (4 + exp(-t), True))"}}}
    data.pop("initial_state")
    design = design_from_data(data)
    starts = [*sample_initial_states(design, 6, 5), *_search_states(design, 6)]
    batch = pv.simulate_batch(design, starts)
    assert all("compiled" in b.stats.method for b in batch if b.stats.method.startswith("DOP5"))
    for b, s in zip(batch, starts, strict=True):
        assert_same(b, pv.simulate(design, initial_state=s))


def test_without_numba_the_numpy_path_runs(monkeypatch: pytest.MonkeyPatch) -> None:
    design = pv.load_design(EXAMPLE)
    starts = sample_initial_states(design, 3, 2)
    compiled = pv.simulate_batch(design, starts)
    monkeypatch.setattr(_batch_compiled, "numba_available", lambda: False)
    fallback = pv.simulate_batch(design, starts)
    assert all("numpy" in r.stats.method for r in fallback if r.stats.method.startswith("DOP5"))
    for c, f in zip(compiled, fallback, strict=True):
        assert_same(c, f)
    monkeypatch.setattr(_simulation_batch, "numba_available", lambda: False)
    with pytest.raises(pv.InputError, match="numba"):
        pv.simulate_batch(design, starts, compiled=True)


EXPRESSIONS = [
    "(5 - 0.1)*exp(-0.8*t) + 0.1",
    "Piecewise((3 - t, t < 1), (2, True))",
    "Piecewise((4, t <= 0.5), (3 + sin(t), t < 2), (1 + exp(-t), True))",
    "Piecewise((2 + t, t < pi/2), (2 + pi/2, True))",
    "sqrt(t + 1)/(t + 2)**2 + 1",
    "2**(-t) + atan(t) + 1/sqrt(t + 4)",
    "cosh(t)/sinh(t + 1) + tanh(3*t) + log(t + 2)",
    "E**(-t/3) + pi/10 + cos(t)**2 + tan(t/4)",
    "tan(t + pi/2) + 5",
    "1 - t",
]


def test_funnel_programs_equal_sympys_numpy_code() -> None:
    times = np.linspace(0.0, 6.0, 241)
    for text in EXPRESSIONS:
        spec = ExpressionPerformance(expr=text)
        func = SimpleNamespace(spec=spec, path="p", sympy_expr=lambda text=text: parse_expression(text))
        program = compile_functions([func])  # type: ignore[list-item]
        assert program is not None, text
        stack = np.empty(len(program.code) + 1)
        got = np.array([_batch_kernel_core._column(program.code, program.consts, 0, len(program.code), t, stack)
                        for t in times])
        reference = spec.numpy_function("p")
        with np.errstate(all="ignore"):
            want = np.array([float(reference(t)) for t in times])
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-15, err_msg=text)


def test_a_node_without_an_opcode_has_no_program() -> None:
    import sympy

    func = SimpleNamespace(spec=ExpressionPerformance(expr="t"), path="p", sympy_expr=lambda: sympy.besselj(0, T) + 2)
    assert compile_functions([func]) is None  # type: ignore[list-item]


def test_the_kernels_jacobian_is_the_models() -> None:
    data = _data()
    data["dimension"] = 2
    data["jacobian"] = "chain-rule"
    data.pop("initial_state")
    design = design_from_data(data)
    model = _Model(design)
    inputs = _batch_compiled.kernel_inputs(model)
    assert inputs is not None
    x, v = sample_initial_states(design, 1, 7)[0]
    y = np.concatenate([np.ravel(x), np.ravel(v)])
    par = np.array([1e-8, 1e-10, 1 - 1e-6, model.phi, 1 - 1e-13, 1.0])
    work = (np.empty(8), np.empty(len(inputs.fun[0]) + 1), np.zeros(1, dtype=np.int64))
    for k, g in enumerate(model.graphs.values()):
        jac = np.empty((y.size, y.size))
        assert _batch_rosenbrock.jacobian(0.3, y, k, inputs.net, inputs.fun, work, par, 2, jac)
        np.testing.assert_allclose(jac, model.jacobian(g, 0.3, y).toarray(), rtol=1e-14, atol=1e-14)
        out = np.empty(y.size)
        assert _batch_kernel_core.rhs(0.3, y, out, k, inputs.net, inputs.fun, work, par, 2)
        np.testing.assert_allclose(out, model.rhs(g, 0.3, y), rtol=1e-13, atol=1e-13)
    assert math.isfinite(float(jac.sum()))


@pytest.mark.parametrize(("module", "embedded"), [
    ("_batch_kernel_core", ["closed_loop/_formulas.py"]),
    ("_batch_rosenbrock", ["simulation/_batch_kernel_core.py", "simulation/_tableaus.py"]),
    ("_batch_kernels", ["simulation/_batch_kernel_core.py", "simulation/_batch_rosenbrock.py",
                        "simulation/_tableaus.py", "simulation/_events.py"]),
])
def test_the_kernels_carry_the_digest_of_their_helpers(module: str, embedded: list[str]) -> None:
    # numba caches each compiled function keyed on its own file: an edit of a module whose code or
    # constants it embeds must change the embedding file too, or its cache would run the old code
    import importlib

    import ppc_verify

    root = Path(ppc_verify.__file__).parent
    digest = hashlib.sha256()
    for name in embedded:
        digest.update((root / name).read_bytes())
    found = importlib.import_module(f"ppc_verify.simulation.{module}").HELPERS_DIGEST
    assert found == digest.hexdigest(), f"update HELPERS_DIGEST in {module}.py"


def test_the_compiled_path_checks_the_wall_time_between_chunks(monkeypatch: pytest.MonkeyPatch) -> None:
    design = pv.load_design(EXAMPLE)
    starts = sample_initial_states(design, 3, 2)
    readings = iter([-math.inf])  # the clock passes the deadline after the first chunk

    monkeypatch.setattr(_batch_compiled, "CHUNK", 100)
    monkeypatch.setattr(_batch_compiled, "time", SimpleNamespace(monotonic=lambda: next(readings, math.inf)))
    results = pv.simulate_batch(design, starts)
    assert [r.status for r in results] == ["error"] * 3
    assert all("wall-time budget" in r.message for r in results)
    # the first copy had its 100 attempts, the others none; all report the earliest time reached
    assert results[0].t_final == results[1].t_final == 0.0
    assert results[0].spread_x != results[0].initial_spread_x
    assert results[1].spread_x == results[1].initial_spread_x


def test_one_specialization_of_the_kernel_serves_every_design() -> None:
    # the kernel's argument types depend on no design: compiled (or loaded) once, never again
    from ppc_verify.simulation import _batch_kernels

    _batch_compiled.prepare()  # compiled or loaded from the cache
    data = _data()
    data["dimension"] = 2
    data["jacobian"] = "chain-rule"
    data.pop("initial_state")
    for design in (pv.load_design(EXAMPLE), design_from_data(data)):
        results = pv.simulate_batch(design, sample_initial_states(design, 3, 5))
        assert "compiled" in results[0].stats.method
    assert _batch_kernels.run.signatures == [_batch_compiled._signature()]  # type: ignore[attr-defined]
    assert _batch_compiled.prepare(lambda estimate: pytest.fail("nothing to compile")) == 0.0


class _Dispatcher:
    """A stand-in for the kernel's numba dispatcher: empty in memory, the disk cache as given."""

    def __init__(self, cached: bool, log: list[str]) -> None:
        self.overloads: dict[object, object] = {}
        self.targetctx = None
        self._cache = SimpleNamespace(load_overload=lambda sig, ctx: object() if cached else None)
        self.log = log

    def compile(self, sig: object) -> None:
        self.log.append("compile")


@pytest.mark.parametrize("cached", [False, True])
def test_prepare_says_it_compiles_before_it_does_and_only_then(monkeypatch: pytest.MonkeyPatch,
                                                               cached: bool) -> None:
    from ppc_verify.simulation import _batch_kernels

    log: list[str] = []
    monkeypatch.setattr(_batch_kernels, "run", _Dispatcher(cached, log))
    monkeypatch.setattr(_batch_compiled, "_signature", lambda: ("sig",))
    seconds = _batch_compiled.prepare(lambda estimate: log.append(f"notify {estimate}"))
    if cached:
        assert log == ["compile"] and seconds == 0.0  # numba's compile loads it from the cache
    else:
        assert log == [f"notify {_batch_compiled.COMPILE_ESTIMATE}", "compile"] and seconds >= 0.0


def test_falsify_keeps_the_compilation_out_of_its_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    from ppc_verify.falsification import _search

    def prepare(design: object, notify: object) -> float:
        assert callable(notify)
        notify(20.0)
        return 12.5

    import ppc_verify.simulation as simulation_face

    monkeypatch.setattr(simulation_face, "prepare_batch_kernel", prepare)  # what the falsifier calls
    events: list[object] = []
    result = _search.falsify(pv.load_design(EXAMPLE), max_sims=4, population=4, progress=events.append)
    first = events[0]
    assert first.phase == "compiling" and first.simulations == 0  # type: ignore[attr-defined]
    assert first.note == _search.COMPILING.format(estimate=20.0)  # type: ignore[attr-defined]
    assert "about 20 s" in first.note  # type: ignore[attr-defined]
    assert all(e.note is None for e in events[1:])  # type: ignore[attr-defined]
    data = result.to_json()
    assert data["compile_seconds"] == 12.5 and result.seconds < 12.5
    assert list(data)[list(data).index("seconds") + 1] == "compile_seconds"
    monkeypatch.setattr(simulation_face, "prepare_batch_kernel", lambda design, notify: 0.0)
    assert "compile_seconds" not in _search.falsify(pv.load_design(EXAMPLE), max_sims=4, population=4).to_json()


def test_the_warm_up_command(capsys: pytest.CaptureFixture[str]) -> None:
    from ppc_verify.simulation.__main__ import main

    assert main(["warm-up"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(("compiled in", "already compiled: loaded from numba's cache", "compiling the batch"))
    assert main(["warmup"]) == 2 and "usage" in capsys.readouterr().err
