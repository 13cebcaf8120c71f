"""The paper's force ``F = J ε`` and its slope as plain functions of ``artanh ŝ`` and ``ŝ``.

Written once and evaluated three ways: by every `Arithmetic` (`Transformation.force` passes
``a.atanh(ŝ)``), by numba (the compiled kernels of `ppc_verify.simulation` wrap these very
functions with ``numba.njit``: the module imports nothing, so its bytecode compiles as it
stands), and, through `ppc_verify.closed_loop.log_force_inplace`, in place on numpy arrays.
The operation order is the simulator's, so that floats agree bit for bit wherever they are
evaluated (``x * 4`` and ``4.0 * x`` are the same float).

The simulator evaluates the force at ``ŝ`` saturated to ``±SATURATION`` and the slope at
``±SLOPE_SATURATION`` (`saturate`): trial states outside the funnel then get a huge but finite
force. A rigorous evaluation does not saturate.
"""

from __future__ import annotations

from typing import Any


def log_force(atanh_s: Any, s: Any) -> Any:
    """``F(ŝ) = J(ŝ) ε(ŝ) = 4 artanh(ŝ) / ((1 − ŝ)(1 + ŝ))`` from ``artanh ŝ`` and ``ŝ``."""
    return atanh_s * 4 / ((1 - s) * (1 + s))


def log_force_slope(atanh_s: Any, s: Any) -> Any:
    """``F'(ŝ) = 4 (1 + 2 ŝ artanh ŝ) / ((1 − ŝ)(1 + ŝ))²`` (positive) from ``artanh ŝ`` and ``ŝ``."""
    one_minus = (1 - s) * (1 + s)
    return 4 * (1 + s * 2 * atanh_s) / (one_minus * one_minus)


SATURATION = 1.0 - 1e-13
"""Saturation of ``ŝ`` inside the simulator's right-hand side (trial states only)."""
SLOPE_SATURATION = 1.0 - 1e-8
"""Saturation of ``ŝ`` in the simulator's Jacobian: it only steers Newton's iteration, and larger
slopes make ``I − cJ`` numerically singular (``1 + a − a`` with ``a ≈ 1e27``)."""


def saturate(s: float, bound: float) -> float:
    """``s`` clipped to ``[−bound, bound]`` (a float; numpy arrays use ``np.clip``)."""
    return min(max(s, -bound), bound)
