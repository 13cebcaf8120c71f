"""Theorem 1 and what it misses: conditions C0–C5 with exact slacks, switching and Assumption 2,
Assumption 3 at t = 0, funnel compatibility F1 and its counterexample (docs/theory.md)."""
