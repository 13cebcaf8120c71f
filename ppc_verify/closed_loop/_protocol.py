"""Protocol (u1) on one graph: the per-edge force and the right-hand side ``ẋ = v, v̇ = u``.

For edge ``l = (i, j)`` (tail i, head j), ``y_l = x_i − x_j`` and ``z_l = v_i − v_j``, normalized
``ŷ = y/ρ_y``, ``ẑ = z/ρ_z``. The edge's force is ``f_l = F(ŷ)/c_y + φ F(ẑ)/c_z`` with
``F = J ε`` and ``c = ρ`` under the chain-rule Jacobian (``c = 1`` as printed in the paper);
``u_i = −Σ_l b_il f_l``: the tail loses ``f_l``, the head gains it. A state is laid out as the
simulator's: positions ``x[agent·d + k]`` then velocities, ``2·N·d`` values.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from ._arithmetic import Arithmetic
from ._transformation import LOG, Transformation

Values = Sequence[Any]
"""A state or the funnels' values of every edge, in one arithmetic."""


def edge_force(
    a: Arithmetic, y_hat: Any, z_hat: Any, rho_y: Any, rho_z: Any, phi: Any, chain: bool,
    transformation: Transformation = LOG, transformation_z: Transformation | None = None,
) -> Any:
    """``f = F(ŷ)/c_y + φ F(ẑ)/c_z`` of one edge and coordinate (``c = ρ`` when ``chain``);
    ``F`` of ``transformation`` (of ``transformation_z`` for ẑ when given)."""
    fy = transformation.force(a, y_hat)
    fz = (transformation if transformation_z is None else transformation_z).force(a, z_hat)
    if chain:
        fy = fy / rho_y
        fz = fz / rho_z
    return fy + phi * fz


def edge_force_slope(
    a: Arithmetic, y_hat: Any, z_hat: Any, rho_y: Any, rho_z: Any, phi: Any, chain: bool,
    transformation: Transformation = LOG, transformation_z: Transformation | None = None,
) -> tuple[Any, Any]:
    """``(∂f/∂y, ∂f/∂z)`` of one edge and coordinate: ``F'(ŷ)/(ρ_y c_y)`` and
    ``φ F'(ẑ)/(ρ_z c_z)`` (both positive; ``transformation_z`` as in `edge_force`)."""
    wy = transformation.force_slope(a, y_hat) / rho_y
    wz = phi * (transformation if transformation_z is None else transformation_z).force_slope(a, z_hat) / rho_z
    if chain:
        wy = wy / rho_y
        wz = wz / rho_z
    return wy, wz


@dataclass(frozen=True)
class ClosedLoop:
    """Protocol (u1) on one graph of ``agents`` agents in ``dimension`` coordinates.

    ``tail[l]``, ``head[l]`` are the 0-based agents of edge ``l``; the funnels are given per call
    as ``ρ_y``, ``ρ_z`` of every edge, in the arithmetic's values. ``transformation`` is ε of
    both errors, unless ``transformation_z`` gives ε_z.
    """

    agents: int
    dimension: int
    tail: Sequence[int]
    head: Sequence[int]
    phi: Any
    chain: bool = False
    transformation: Transformation = LOG
    transformation_z: Transformation | None = None

    def normalized(self, state: Values, rho_y: Values, rho_z: Values) -> tuple[list[Any], list[Any]]:
        """``ŷ``, ``ẑ`` of every edge and coordinate, edge-major (``[l·d + k]``)."""
        d, nd = self.dimension, self.agents * self.dimension
        ys: list[Any] = []
        zs: list[Any] = []
        for edge, (i, j) in enumerate(zip(self.tail, self.head, strict=True)):
            for k in range(d):
                ys.append((state[i * d + k] - state[j * d + k]) / rho_y[edge])
                zs.append((state[nd + i * d + k] - state[nd + j * d + k]) / rho_z[edge])
        return ys, zs

    def control(self, a: Arithmetic, state: Values, rho_y: Values, rho_z: Values) -> list[Any]:
        """``u``: every agent's input ``u_i = −Σ_l b_il f_l`` at ``state`` (``[i·d + k]``), with the
        funnels' values ``ρ_y``, ``ρ_z``; the tail of edge ``l`` loses ``f_l``, the head gains it."""
        d, nd = self.dimension, self.agents * self.dimension
        ys, zs = self.normalized(state, rho_y, rho_z)
        u: list[Any] = [a.constant(0)] * nd
        for edge, (i, j) in enumerate(zip(self.tail, self.head, strict=True)):
            for k in range(d):
                f = edge_force(a, ys[edge * d + k], zs[edge * d + k], rho_y[edge], rho_z[edge], self.phi, self.chain,
                               self.transformation, self.transformation_z)
                u[i * d + k] = u[i * d + k] - f
                u[j * d + k] = u[j * d + k] + f
        return u

    def vector_field(self, a: Arithmetic, state: Values, rho_y: Values, rho_z: Values) -> list[Any]:
        """``[v, u]``: the right-hand side at ``state`` with the funnels' values ``ρ_y``, ``ρ_z``."""
        nd = self.agents * self.dimension
        return list(state[nd:]) + self.control(a, state, rho_y, rho_z)

    def jacobian(self, a: Arithmetic, state: Values, rho_y: Values, rho_z: Values) -> list[list[Any]]:
        """``∂(ẋ, v̇)/∂(x, v)``, dense: ``[[0, I], [−L_y, −L_z]]`` with the edges' slopes as weights."""
        d, nd = self.dimension, self.agents * self.dimension
        zero = a.constant(0)
        jac: list[list[Any]] = [[zero] * (2 * nd) for _ in range(2 * nd)]
        for p in range(nd):
            jac[p][nd + p] = a.constant(1)
        ys, zs = self.normalized(state, rho_y, rho_z)
        for edge, (i, j) in enumerate(zip(self.tail, self.head, strict=True)):
            for k in range(d):
                wy, wz = edge_force_slope(a, ys[edge * d + k], zs[edge * d + k], rho_y[edge], rho_z[edge], self.phi,
                                          self.chain, self.transformation, self.transformation_z)
                p, q = i * d + k, j * d + k
                for row, sign in ((nd + p, -1), (nd + q, 1)):
                    jac[row][p] = jac[row][p] + sign * wy
                    jac[row][q] = jac[row][q] - sign * wy
                    jac[row][nd + p] = jac[row][nd + p] + sign * wz
                    jac[row][nd + q] = jac[row][nd + q] - sign * wz
        return jac
