"""Reading the caller's synthesis options: ``--fix``/``--bound`` texts, fixed values, bounds, box, margin.

Everything is read exactly (``0.1`` is 1/10) and checked before any solve; a bad value is an
:class:`InputError` naming its path (see docs/cli.md, '`synthesize`: gains with the largest margin').
"""

from __future__ import annotations

from collections.abc import Mapping
from fractions import Fraction
from typing import Any

from .._errors import InputError
from .._numbers import format_exact, parse_exact
from ..design import GAIN_NAMES, REQUIRED_GAINS, UNCONDITIONED_GAINS

__all__ = [
    "GP_RANGE",
    "check_bound",
    "check_range",
    "normalise_bounds",
    "normalise_box",
    "normalise_fixed",
    "normalise_margin",
    "parse_bound",
    "parse_fix",
]


_SOLVER_LIMIT = Fraction(10) ** 12
"""Fixed values beyond [1e-12, 1e12] are refused: the solver works in floating point."""


def parse_fix(text: str) -> tuple[str, Fraction]:
    """``"phi=1"`` → ``("phi", Fraction(1))`` (the value is read exactly: ``0.1`` is 1/10)."""
    name, sep, value = text.partition("=")
    name = name.strip()
    if not sep or not name or not value.strip():
        raise InputError(f"expects NAME=VALUE (e.g. phi=1), got {text!r}", "--fix")
    _check_name(name, GAIN_NAMES, "--fix")
    try:
        return name, parse_exact(value.strip())
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: {exc}", "--fix") from None


def parse_bound(text: str, extra: tuple[str, ...] = ()) -> tuple[str, tuple[Fraction | None, Fraction | None]]:
    """``"h1=0.1:100"`` → ``("h1", (1/10, 100))``; an empty end keeps the default bound.

    ``extra``: further names allowed (``rate_y``, ``rate_z`` with ``--funnel-rates``)."""
    name, sep, rest = text.partition("=")
    name = name.strip()
    lo_text, colon, hi_text = rest.partition(":")
    if not sep or not name or not colon:
        raise InputError(f"expects NAME=LO:HI (e.g. h1=0.1:100), got {text!r}", "--bound")
    _check_name(name, (*REQUIRED_GAINS, *extra), "--bound")
    ends: list[Fraction | None] = []
    for label, part in (("lower", lo_text), ("upper", hi_text)):
        if not part.strip():
            ends.append(None)
            continue
        try:
            ends.append(parse_exact(part.strip()))
        except (TypeError, ValueError) as exc:
            raise InputError(f"{name}: {label} bound: {exc}", "--bound") from None
    lo, hi = ends
    check_bound(name, lo, hi, "--bound")
    return name, (lo, hi)


def _check_name(name: str, allowed: tuple[str, ...], path: str) -> None:
    if name not in allowed:
        hint = ""
        if name in UNCONDITIONED_GAINS:
            hint = f" ({name} enters no condition: fix it instead)"
        elif name in ("rate_y", "rate_z"):
            hint = f" ({name} is a decision variable only with --funnel-rates)"
        raise InputError(f"unknown gain {name!r}{hint}; expected one of {', '.join(allowed)}", path)


def check_bound(name: str, lo: Fraction | None, hi: Fraction | None, path: str) -> None:
    for end in (lo, hi):
        if end is not None and end <= 0:
            raise InputError(f"{name}: bounds must be > 0 (every gain is positive), got {format_exact(end)}",
                             path)
    if lo is not None and hi is not None and lo > hi:
        raise InputError(f"{name}: lower bound {format_exact(lo)} is above upper bound {format_exact(hi)}",
                         path)


def normalise_fixed(fixed: Mapping[str, Any] | None) -> dict[str, Fraction]:
    out: dict[str, Fraction] = {}
    for name, value in (fixed or {}).items():
        _check_name(name, GAIN_NAMES, f"fixed.{name}")
        try:
            q = parse_exact(value)
        except (TypeError, ValueError) as exc:
            raise InputError(str(exc), f"fixed.{name}") from None
        if q != 0 and not 1 / _SOLVER_LIMIT <= abs(q) <= _SOLVER_LIMIT:
            raise InputError(f"{format_exact(q)} is outside [1e-12, 1e12], beyond what the solver can use",
                             f"fixed.{name}")
        out[name] = q
    return out


def normalise_bounds(bounds: Mapping[str, Any] | None) -> dict[str, tuple[Fraction | None, Fraction | None]]:
    out: dict[str, tuple[Fraction | None, Fraction | None]] = {}
    for name, pair in (bounds or {}).items():
        _check_name(name, REQUIRED_GAINS, f"bounds.{name}")
        try:
            lo_raw, hi_raw = pair
        except (TypeError, ValueError):
            raise InputError("expected a pair (lo, hi)", f"bounds.{name}") from None
        try:
            lo = None if lo_raw is None else parse_exact(lo_raw)
            hi = None if hi_raw is None else parse_exact(hi_raw)
        except (TypeError, ValueError) as exc:
            raise InputError(str(exc), f"bounds.{name}") from None
        check_bound(name, lo, hi, f"bounds.{name}")
        out[name] = (lo, hi)
    return out


def normalise_box(box: Any) -> tuple[Fraction, Fraction] | None:
    if box is None:
        return None
    try:
        lo, hi = (parse_exact(q) for q in box)
    except (TypeError, ValueError) as exc:
        raise InputError(f"expected a pair (lo, hi) of positive numbers: {exc}", "box") from None
    check_bound("box", lo, hi, "box")
    return lo, hi


GP_RANGE = Fraction(10) ** 100
"""Largest magnitude (and inverse of the smallest nonzero one) the geometric program accepts."""


def check_range(values: Mapping[str, Fraction]) -> None:
    """Refuse numbers a floating-point solver cannot represent meaningfully (|x| > 1e100 or
    0 < |x| < 1e-100): the exact check handles them, the GP does not."""
    for name, value in values.items():
        if abs(value) > GP_RANGE or (value != 0 and abs(value) < 1 / GP_RANGE):
            raise InputError(
                f"{format_exact(value)[:40]} is outside the range the geometric program can represent "
                "(1e-100 to 1e100 in magnitude)", name,
            )


def normalise_margin(margin: Any) -> Fraction | None:
    """The required margin, exact and >= 1 (None: the objective's default)."""
    if margin is None:
        return None
    try:
        m = parse_exact(margin)
    except (TypeError, ValueError) as exc:
        raise InputError(str(exc), "margin") from None
    if m < 1:
        raise InputError(
            f"the margin must be >= 1 (> 1 means every condition holds), got {format_exact(m)}", "margin"
        )
    return m
