"""Hand-written baseline: a ring of N agents, protocol (u1), scipy.sparse + RK45 (solve_ivp).

    python benchmarks/baseline_rk45.py N X.npy V.npy [HORIZON]

The same closed loop as ``ppc-verify simulate`` on a ring design with the paper's funnels and
φ = 1 (rtol 1e-8, atol 1e-10), without any event or funnel checks: the reference time.
"""

import sys

import numpy as np
import scipy.sparse as sp
from scipy.integrate import solve_ivp

n, horizon = int(sys.argv[1]), float(sys.argv[4]) if len(sys.argv) > 4 else 5.0
x0, v0 = np.load(sys.argv[2]).ravel(), np.load(sys.argv[3]).ravel()
k = np.arange(n)
bt = sp.csr_matrix((np.r_[np.ones(n), -np.ones(n)], (np.r_[k, k], np.r_[k, (k + 1) % n])), shape=(n, n))
b = bt.T.tocsr()


def force(s):
    return 4.0 * np.arctanh(s) / (1.0 - s * s)


def rhs(t, state):
    x, v = state[:n], state[n:]
    ry, rz = 4.9 * np.exp(-1.5 * t) + 0.1, 4.9 * np.exp(-0.8 * t) + 0.1
    return np.concatenate([v, -(b @ (force((bt @ x) / ry) + force((bt @ v) / rz)))])


sol = solve_ivp(rhs, (0.0, horizon), np.concatenate([x0, v0]), method="RK45", rtol=1e-8, atol=1e-10)
print(f"status {sol.status} steps {len(sol.t) - 1} nfev {sol.nfev}")
