"""`log_force` in place on a numpy array: the simulator's right-hand side for small and mid-size
designs, where a temporary per operation would cost a fifth of the evaluation."""

from __future__ import annotations

import numpy as np


def log_force_inplace(s: np.ndarray) -> None:
    """``s ← F(s)`` (`ppc_verify.closed_loop.log_force`): the same operations in the same order,
    with one temporary. No saturation: entries outside ``(−1, 1)`` give ±inf or NaN."""
    den = 1.0 - s
    den *= 1.0 + s
    np.arctanh(s, out=s)
    s *= 4.0
    s /= den
