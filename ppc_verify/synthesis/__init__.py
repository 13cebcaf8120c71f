"""Gain synthesis: the geometric program, exact rounding and re-verification, infeasibility proofs,
the validated search over candidates, certificates and funnel-rate repair (docs/synthesis.md)."""
