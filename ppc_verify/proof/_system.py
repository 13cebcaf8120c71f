"""The closed loop of a design as the prover evaluates it: the simulator's union orientation of
the edges, each graph's `ClosedLoop` (the one definition of protocol (u1)) in arb and in series
arithmetic, the funnels of every edge enclosed rigorously, and the exact switching instants.

The edges, their orientation and their funnel codes come from the simulator's own model
(`ppc_verify.simulation._model._Model`), the switching signal from
`ppc_verify.theorem._topology.signal_of`: the prover integrates the system the simulator
integrates.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from flint import arb, arb_mat

from .._errors import InputError
from ..closed_loop import LOG, ClosedLoop
from ..design import Design, SwitchingSignal, signal_of
from ..simulation import Model as _Model
from ._bounds_adapter import fraction_to_arb
from ._funnels import FunnelEnclosure, funnel_enclosure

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


class ProofSystem:
    """A design's closed loop, funnels and switching signal for the prover."""

    def __init__(self, design: Design) -> None:
        model = _Model(design, compiled=False)
        if model.eps_y is not LOG or model.eps_z is not LOG:
            # fail closed: the validated integrator's Taylor series are written for the paper's ε only
            raise InputError("the prover supports the paper's logarithmic transformation only "
                             f"(this design uses {model.eps_y.name} / {model.eps_z.name})", path="transformation")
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
                ClosedLoop(self.agents, d, tail, head, phi_arb, self.chain, model.eps_y, model.eps_z),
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
