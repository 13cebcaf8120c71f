"""Hand-written baseline: protocol (u1) on a ring of N agents whose edges are dealt round-robin
into three graphs switched every 0.1 s, with scipy.sparse and RK45 (solve_ivp), restarted at
every switching instant.

    python benchmarks/baseline_rk45.py N X.npy V.npy [HORIZON]

The same closed loop as ``ppc-verify simulate`` on the design of benchmarks/bench_scale.py (the
paper's funnels, φ = 1, rtol 1e-8, atol 1e-10), without Assumption 3 or funnel checks.
"""

import sys

import numpy as np
import scipy.sparse as sp
from scipy.integrate import solve_ivp

n, horizon = int(sys.argv[1]), float(sys.argv[4]) if len(sys.argv) > 4 else 5.0
state = np.concatenate([np.load(sys.argv[2]).ravel(), np.load(sys.argv[3]).ravel()])
incidence = []
for r in range(3):  # graph r holds the edges [k, k + 1 mod n] with k = r, r + 3, ...
    k = np.arange(r, n, 3)
    m = len(k)
    bt = sp.csr_matrix((np.r_[np.ones(m), -np.ones(m)], (np.r_[np.arange(m), np.arange(m)],
                        np.r_[k, (k + 1) % n])), shape=(m, n))
    incidence.append((bt, bt.T.tocsr()))


def rhs(t, s, bt, b):
    x, v = s[:n], s[n:]
    sy = (bt @ x) / (4.9 * np.exp(-1.5 * t) + 0.1)
    sz = (bt @ v) / (4.9 * np.exp(-0.8 * t) + 0.1)
    force = 4.0 * np.arctanh(sy) / (1.0 - sy * sy) + 4.0 * np.arctanh(sz) / (1.0 - sz * sz)
    return np.concatenate([v, -(b @ force)])


steps = nfev = 0
for seg in range(round(horizon / 0.1)):
    sol = solve_ivp(rhs, (0.1 * seg, 0.1 * (seg + 1)), state, method="RK45", rtol=1e-8, atol=1e-10,
                    args=incidence[seg % 3])
    state, steps, nfev = sol.y[:, -1], steps + len(sol.t) - 1, nfev + sol.nfev
print(f"status {sol.status} steps {steps} nfev {nfev}")
