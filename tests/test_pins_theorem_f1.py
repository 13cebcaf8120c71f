"""Pins of funnel compatibility F1 (theorem/_compatibility) and its counterexample: answers derived
by hand in exact Fractions or from laws (docs/theory.md, 'Funnel compatibility (beyond the paper)')."""

from __future__ import annotations
