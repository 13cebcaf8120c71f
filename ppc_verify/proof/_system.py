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

from collections.abc import Sequence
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

Values = Sequence[Any]
"""A state or the funnels' values of every edge, in one arithmetic."""

__all__ = ["GraphLoop", "ProofSystem", "RelativeLoop", "coordinate_change", "physical_projector"]


@dataclass(frozen=True)
class RelativeLoop:
    """`ClosedLoop` in the prover's coordinates ``ξ = P x`` (docs/proof.md, "Coordinates"): the
    positions ``(x̄, e_0, …, e_{N−1})`` — the agents' mean and each agent's deviation from it,
    ``e_k = x_k − x̄`` — then the velocities ``(v̄, w_0, …, w_{N−1})`` alike (``d`` values each).
    Protocol (u1) sees only differences (``x_i − x_j = e_i − e_j``), so ``u`` is `ClosedLoop.control`
    at the state ``(e, w)``, and ``Σ_i u_i = 0`` (every edge takes ``f`` from its tail and gives it
    to its head): ``ξ̇ = (v̄, w, 0, u)``. Nothing is approximated; the mean, which drifts with
    ``v̄``, never enters the force, so its uncertainty does not widen the edges' errors."""

    loop: ClosedLoop

    @property
    def tail(self) -> Any:
        return self.loop.tail

    @property
    def head(self) -> Any:
        return self.loop.head

    @property
    def size(self) -> int:
        """``2 (N + 1) d``."""
        return 2 * (self.loop.agents + 1) * self.loop.dimension

    def _deviations(self, state: Values) -> list[Any]:
        d, half = self.loop.dimension, (self.loop.agents + 1) * self.loop.dimension
        return list(state[d:half]) + list(state[half + d:])

    def _position(self, q: int) -> int:
        """The index in ``ξ`` of entry ``q`` of the loop's state ``(e, w)``."""
        d, nd = self.loop.dimension, self.loop.agents * self.loop.dimension
        return d + q if q < nd else 2 * d + q

    def normalized(self, state: Values, rho_y: Values, rho_z: Values) -> tuple[list[Any], list[Any]]:
        """``ŷ``, ``ẑ`` of every edge (`ClosedLoop.normalized` at ``(e, w)``)."""
        return self.loop.normalized(self._deviations(state), rho_y, rho_z)

    def control(self, a: Arithmetic, state: Values, rho_y: Values, rho_z: Values) -> list[Any]:
        """``u`` of every agent (`ClosedLoop.control` at ``(e, w)``: the same as at ``P⁻¹ ξ``)."""
        return self.loop.control(a, self._deviations(state), rho_y, rho_z)

    def vector_field(self, a: Arithmetic, state: Values, rho_y: Values, rho_z: Values) -> list[Any]:
        """``ξ̇ = (v̄, w, 0, u)``: ``P f(P⁻¹ ξ)`` on the image of ``P``, where every solution from a
        design's state stays (``Σ e`` moves with ``Σ w``, which stays 0)."""
        d, half = self.loop.dimension, (self.loop.agents + 1) * self.loop.dimension
        u = self.control(a, state, rho_y, rho_z)
        return list(state[half:]) + [a.constant(0) for _ in range(d)] + u

    def jacobian(self, a: Arithmetic, state: Values, rho_y: Values, rho_z: Values) -> list[list[Any]]:
        """``∂ξ̇/∂ξ``: ``ClosedLoop.jacobian`` at ``(e, w)`` moved to ξ's layout; the mean's rows are
        ``ẋ̄ = v̄`` and ``v̄̇ = 0``, and nothing depends on the mean."""
        d, nd = self.loop.dimension, self.loop.agents * self.loop.dimension
        half, n = nd + d, self.size
        jac = self.loop.jacobian(a, self._deviations(state), rho_y, rho_z)
        zero = a.constant(0)
        out: list[list[Any]] = [[zero] * n for _ in range(n)]
        for k in range(d):
            out[k][half + k] = a.constant(1)
        for q, row in enumerate(jac):
            target = out[self._position(q)]
            for col, value in enumerate(row):
                target[self._position(col)] = value
        return out

    def pattern(self) -> list[list[int]]:
        """The columns of `jacobian`'s structurally nonzero entries, row by row."""
        d, nd = self.loop.dimension, self.loop.agents * self.loop.dimension
        half = nd + d
        rows: list[set[int]] = [set() for _ in range(self.size)]
        for k in range(d):
            rows[k].add(half + k)
        for p in range(nd):
            rows[self._position(p)].add(self._position(nd + p))
        for i, j in zip(self.loop.tail, self.loop.head, strict=True):
            for k in range(d):
                p, q = i * d + k, j * d + k
                for row in (nd + p, nd + q):
                    rows[self._position(row)].update(self._position(c) for c in (p, q, nd + p, nd + q))
        return [sorted(r) for r in rows]


def coordinate_change(agents: int, dimension: int) -> tuple[list[list[Fraction]], arb_mat]:
    """``P`` (``ξ = P x``, `RelativeLoop`'s layout: ``x̄ = Σ x_i / N``, ``e_k = x_k − x̄``, the same
    for the velocities; ``2 (N + 1) d × 2 N d``, exact Fractions) and ``P⁻¹`` on its image
    (``x_k = x̄ + e_k``: integers, exact as balls)."""
    d, nd = dimension, agents * dimension
    half = nd + d
    n_xi, n = 2 * half, 2 * nd
    forward = [[Fraction(0)] * n for _ in range(n_xi)]
    back = arb_mat(n, n_xi)
    inv_n = Fraction(1, agents)
    for block in (0, 1):
        src, dst = block * nd, block * half
        for k in range(d):
            for i in range(agents):
                forward[dst + k][src + i * d + k] = inv_n
                for j in range(agents):
                    forward[dst + d + i * d + k][src + j * d + k] = (1 if i == j else 0) - inv_n
                back[src + i * d + k, dst + k] = 1
                back[src + i * d + k, dst + d + i * d + k] = 1
    return forward, back


def physical_projector(agents: int, dimension: int) -> arb_mat:
    """The orthogonal projector ``Π`` onto ``L = {ξ : Σ_k e_k = 0, Σ_k w_k = 0}`` (balls around its exact
    entries ``δ_ij − 1/N`` on the deviations, 1 on the means). ``L`` is the image of ``P``, and every
    solution from a design's state stays in it (``d/dt Σ e = Σ w``, ``d/dt Σ w = Σ u = 0``), so
    ``ξ = Π ξ`` for every solution the prover encloses (docs/proof.md, "One step", 4)."""
    d, nd = dimension, agents * dimension
    half = nd + d
    out = arb_mat(2 * half, 2 * half)
    off = fraction_to_arb(Fraction(-1, agents))
    on = fraction_to_arb(Fraction(agents - 1, agents))
    for start in (0, half):
        for k in range(d):
            out[start + k, start + k] = 1
            for i in range(agents):
                for j in range(agents):
                    out[start + d + i * d + k, start + d + j * d + k] = on if i == j else off
    return out


@dataclass(frozen=True)
class GraphLoop:
    """One graph: its edges (union indices, written form), the closed loop in arb and in series
    arithmetic in the prover's coordinates (`RelativeLoop`), and the difference rows that give
    ``y`` and ``z`` of its edges from a state in those coordinates."""

    name: str
    index: tuple[int, ...]
    written: tuple[tuple[int, int], ...]
    loop_arb: RelativeLoop
    loop_series: RelativeLoop
    rows_y: arb_mat  # (M·d, 2(N + 1)d): y = rows_y · ξ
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
        self.size = 2 * (model.n + 1) * model.d  # the prover's coordinates (`RelativeLoop`)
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
        self.into, self.back = coordinate_change(self.agents, self.dimension)  # ξ = P x, x = P⁻¹ ξ
        self.projector = physical_projector(self.agents, self.dimension)  # ξ = Π ξ on every solution
        d, nd = self.dimension, self.agents * self.dimension
        for name, g in model.graphs.items():
            tail, head = [int(a) for a in g.tail], [int(b) for b in g.head]
            rows_y = arb_mat(len(tail) * d, self.size)
            rows_z = arb_mat(len(tail) * d, self.size)
            for row, (i, j) in enumerate(zip(tail, head, strict=True)):
                for k in range(d):  # y = e_i − e_j, z = w_i − w_j (`RelativeLoop`'s layout)
                    rows_y[row * d + k, d + i * d + k] = 1
                    rows_y[row * d + k, d + j * d + k] = -1
                    rows_z[row * d + k, nd + 2 * d + i * d + k] = 1
                    rows_z[row * d + k, nd + 2 * d + j * d + k] = -1
            self.graphs[name] = GraphLoop(
                name, tuple(int(e) for e in g.index), tuple((int(a), int(b)) for a, b in g.written),
                RelativeLoop(ClosedLoop(self.agents, d, tail, head, phi_arb, self.chain, eps_y, eps_z)),
                RelativeLoop(ClosedLoop(self.agents, d, tail, head, phi_arb, self.chain, model.eps_y, model.eps_z)),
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
