"""The closed loop of a design as the prover evaluates it: the simulator's union orientation of
the edges, each graph's `ClosedLoop` (the one definition of protocol (u1)) in arb and in series
arithmetic, the funnels of every edge enclosed rigorously, and the exact switching instants.

The edges, their orientation and their funnel codes come from the simulator's own model
(`ppc_verify.simulation._model._Model`), the switching signal from
`ppc_verify.theorem._topology.signal_of`: the prover integrates the system the simulator
integrates.

Every transformation ε of `ppc_verify.closed_loop.TRANSFORMATIONS` and every expression ε(s) is
evaluated in both arithmetics from its one definition (an expression from its tree and sympy's
derivatives of it: `ppc_verify.proof._series.SeriesFunction` over series, the bounds engine's
`ArbFunction` over balls); a tree with a node that has no rigorous series form is refused here
(an `InputError` at ``transformation.y`` / ``.z``), before anything is integrated.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from flint import arb, arb_mat

from .._errors import InputError
from ..closed_loop import ARB, LOG, Arithmetic, ClosedLoop, Transformation
from ..design import Design, SwitchingSignal, signal_of
from ..simulation import Model as _Model
from ._bounds_adapter import Undefined, UnsupportedExpression, fraction_to_arb
from ._funnels import FunnelEnclosure, funnel_enclosure
from ._series import SERIES

__all__ = ["GraphLoop", "ProofSystem"]


@dataclass(frozen=True)
class GraphLoop:
    """One graph: its edges (union indices, written form), the closed loop in arb and in series
    arithmetic, and the difference rows that give ``y`` and ``z`` of its edges from a state."""

    name: str
    index: tuple[int, ...]
    written: tuple[tuple[int, int], ...]
    loop_arb: ClosedLoop
    loop_series: ClosedLoop
    rows_y: arb_mat  # (M·d, 2Nd): y = rows_y · state
    rows_z: arb_mat


def _require_series_form(eps: Transformation, path: str) -> None:
    """Fail closed: build ε's functions in series and ball arithmetic (at ŝ = 0); a node without a
    rigorous evaluation refuses the design with the reason."""
    try:
        for a, zero in ((SERIES, SERIES.constant(0)), (ARB, arb(0))):
            try:
                eps.force(a, zero)
                eps.force_slope(a, zero)
            except Undefined:
                pass  # built; undefined at 0 is the admissibility check's concern, never a wrong ball here
    except UnsupportedExpression as exc:
        raise InputError(f"the prover cannot evaluate the transformation {eps.text!r} rigorously: {exc}",
                         path=path) from None


@dataclass(frozen=True)
class _BallGuard(Transformation):
    """ε in ball arithmetic for the prover: where the bounds engine's evaluator of an expression
    raises `Undefined` (a ball reaching outside ε's domain) the value is a NaN ball, as the named
    transformations give there, so that the step fails (a non-finite ball) instead of the proof."""

    inner: Transformation = LOG

    def _guard(self, fn: Any, a: Arithmetic, s: Any) -> Any:
        try:
            return fn(a, s)
        except Undefined:
            return arb("nan")

    def epsilon(self, a: Arithmetic, s: Any) -> Any:
        return self._guard(self.inner.epsilon, a, s)

    def jacobian(self, a: Arithmetic, s: Any) -> Any:
        return self._guard(self.inner.jacobian, a, s)

    def force(self, a: Arithmetic, s: Any) -> Any:
        return self._guard(self.inner.force, a, s)

    def force_slope(self, a: Arithmetic, s: Any) -> Any:
        return self._guard(self.inner.force_slope, a, s)


class ProofSystem:
    """A design's closed loop, funnels and switching signal for the prover."""

    def __init__(self, design: Design) -> None:
        model = _Model(design, compiled=False)
        for which, eps in (("y", model.eps_y), ("z", model.eps_z)):
            _require_series_form(eps, f"transformation.{which}")
        eps_y, eps_z = _BallGuard(model.eps_y.name, model.eps_y), _BallGuard(model.eps_z.name, model.eps_z)
        self.design = design
        self.agents, self.dimension = model.n, model.d
        self.size = 2 * model.n * model.d
        assert design.gains.phi is not None  # _Model raises an InputError otherwise
        self.phi = Fraction(design.gains.phi)
        self.chain = model.chain
        self.edges = [(int(a), int(b)) for a, b in model.edges]
        self.funnels_y: list[FunnelEnclosure] = [funnel_enclosure(f) for f in model.funcs_y]
        self.funnels_z: list[FunnelEnclosure] = [funnel_enclosure(f) for f in model.funcs_z]
        self.codes_y = [int(c) for c in model.codes_y]
        self.codes_z = [int(c) for c in model.codes_z]
        self.signal: SwitchingSignal = signal_of(design)
        phi_arb = fraction_to_arb(self.phi)
        self.graphs: dict[str, GraphLoop] = {}
        d, nd = self.dimension, self.agents * self.dimension
        for name, g in model.graphs.items():
            tail, head = [int(a) for a in g.tail], [int(b) for b in g.head]
            rows_y = arb_mat(len(tail) * d, self.size)
            rows_z = arb_mat(len(tail) * d, self.size)
            for row, (i, j) in enumerate(zip(tail, head, strict=True)):
                for k in range(d):
                    rows_y[row * d + k, i * d + k] = 1
                    rows_y[row * d + k, j * d + k] = -1
                    rows_z[row * d + k, nd + i * d + k] = 1
                    rows_z[row * d + k, nd + j * d + k] = -1
            self.graphs[name] = GraphLoop(
                name, tuple(int(e) for e in g.index), tuple((int(a), int(b)) for a, b in g.written),
                ClosedLoop(self.agents, d, tail, head, phi_arb, self.chain, eps_y, eps_z),
                ClosedLoop(self.agents, d, tail, head, phi_arb, self.chain, model.eps_y, model.eps_z),
                rows_y, rows_z,
            )

    def graph_at(self, t: Fraction) -> GraphLoop:
        """The graph active on the dwell segment that starts at ``t``."""
        return self.graphs[self.signal.graph_at(t)]

    def instants(self, horizon: Fraction) -> list[Fraction]:
        """The switching instants in (0, horizon), exactly (the simulator's)."""
        return list(self.signal.switching_instants(horizon))

    def rho_series(self, g: GraphLoop, t: arb, terms: int) -> tuple[list[Any], list[Any]]:
        """ρ_y, ρ_z of ``g``'s edges as Taylor series in ``τ`` enclosed for every time in ``t``."""
        ys = [f.coefficients(t, terms) for f in self.funnels_y]
        zs = [f.coefficients(t, terms) for f in self.funnels_z]
        return [ys[self.codes_y[e]] for e in g.index], [zs[self.codes_z[e]] for e in g.index]

    def rho_balls(self, g: GraphLoop, t: arb) -> tuple[list[arb], list[arb]]:
        """ρ_y, ρ_z of ``g``'s edges, each a ball containing its values on the time ball ``t``."""
        ys = [f.value(t) for f in self.funnels_y]
        zs = [f.value(t) for f in self.funnels_z]
        return [ys[self.codes_y[e]] for e in g.index], [zs[self.codes_z[e]] for e in g.index]
