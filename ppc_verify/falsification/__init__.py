"""The falsifier: a robustness-guided search over admissible initial states for counterexamples to
Theorem 1's conclusion, on local processes or Dask (docs/falsify.md)."""
