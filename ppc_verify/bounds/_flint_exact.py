"""Exact work with python-flint and no sympy: Fraction ↔ arb conversions, the working precision,
and ᾱ of a (piecewise) rational ρ exactly (real roots isolated, no tail).

The conversions and `working_precision` are kept free of sympy so that the closed-form paths
(exponential family) can use arb without importing it; every evaluator imports them from here.


On a piece ``ρ = P/Q`` (integer polynomials), ``α = −ρ'/ρ = A/B`` with ``A = PQ' − P'Q`` and
``B = PQ``, and ``α' = C/B²`` with ``C = A'B − AB'``. The supremum over a piece is the largest of
α at the piece's ends, α at the real roots of ``C`` inside it, and — on the last piece — the
limit 0 at infinity (``deg A < deg B``). Every root is isolated rigorously
(``fmpz_poly.complex_roots``: disjoint balls, real roots with zero imaginary part), so no
tail threshold and no branch-and-bound is needed. Validity (``ρ`` defined, ``ρ > 0``,
``inf ρ > 0``, C¹ at the breaks) is decided exactly the same way. Comparisons of the supremum
with a rational ``q`` are exact: ``α(r) = q`` iff ``r`` is a root of ``gcd(C, A − qB)``.
See docs/theory.md, "Computing ᾱ".
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

from flint import arb, arb_poly, ctx, fmpq, fmpq_poly, fmpz_poly

__all__ = [
    "RationalPiece",
    "RationalResult",
    "Unbounded",
    "Undecided",
    "analyse_rational",
    "arb_to_fraction",
    "fraction_to_arb",
    "working_precision",
]

# ------------------------------------------------------------------------ Fractions and arb balls
@contextmanager
def working_precision(bits: int) -> Iterator[None]:
    """Set ``flint.ctx.prec`` to at least ``bits`` for the block, then restore it."""
    old = ctx.prec
    ctx.prec = max(int(bits), 2)
    try:
        yield
    finally:
        ctx.prec = old


def arb_to_fraction(x: arb) -> Fraction:
    """The exact value of an exact (radius 0), finite arb point."""
    if not x.is_finite() or not x.is_exact():
        raise ValueError(f"not an exact finite point: {x}")
    man, exp = x.mid().man_exp()
    m = int(man)
    e = int(exp)
    return Fraction(m * 2**e) if e >= 0 else Fraction(m, 2**-e)


def fraction_to_arb(q: Fraction) -> arb:
    """A ball containing ``q`` (exact when ``q`` is dyadic and fits the precision)."""
    return arb(fmpq(q.numerator, q.denominator))


# ------------------------------------------------------------------------ rational ρ, exactly

MAX_DEGREE = 160  # of the critical-point polynomial C; larger problems take the general route
MAX_PREC = 4096


class Undecided(Exception):
    """A comparison could not be decided within the precision cap (the caller falls back)."""


class Unbounded(Exception):
    """The objective tends to +inf or -inf (only for ``objective=True``)."""

    def __init__(self, piece: _Piece) -> None:
        super().__init__("the function tends to +-oo")
        self.upward = bool(piece.A.leading_coefficient() * piece.B.leading_coefficient() > 0)


@dataclass(frozen=True)
class RationalPiece:
    """``ρ = num/den`` on ``[a, b]`` (``b`` None: ``+∞``); coefficients ascending."""

    num: Sequence[Fraction]
    den: Sequence[Fraction]
    a: Fraction
    b: Fraction | None


def _integer_pair(num: Sequence[Fraction], den: Sequence[Fraction]) -> tuple[fmpz_poly, fmpz_poly]:
    """P, Q with integer coefficients, coprime, ``P/Q = num/den``."""
    p = fmpq_poly([fmpq(c.numerator, c.denominator) for c in num])
    q = fmpq_poly([fmpq(c.numerator, c.denominator) for c in den])
    if q.is_zero():
        raise ZeroDivisionError("zero denominator")
    g = p.gcd(q)
    if not g.is_one() and not p.is_zero():
        p, q = divmod(p, g)[0], divmod(q, g)[0]
    scale = p.denom() * q.denom()
    pz = fmpz_poly([int(c * scale) for c in p.coeffs()])
    qz = fmpz_poly([int(c * scale) for c in q.coeffs()])
    return pz, qz


def _value(p: fmpz_poly, x: Fraction) -> Fraction:
    v = fmpq_poly(p)(fmpq(x.numerator, x.denominator))
    return Fraction(int(v.p), int(v.q))


def _squarefree(p: fmpz_poly) -> fmpz_poly:
    _content, factors = p.factor_squarefree()
    out = fmpz_poly([1])
    for f, _mult in factors:
        out *= f
    return out


def _exact_ball(q: Fraction, prec: int) -> arb:
    with working_precision(prec):
        return fraction_to_arb(q)


def _real_roots(p: fmpz_poly, prec: int) -> list[arb]:
    """Disjoint balls, one per distinct real root of ``p`` (p not zero), at ``prec`` bits."""
    if p.degree() <= 0:
        return []
    with working_precision(prec):
        roots: Any = _squarefree(p).complex_roots()  # (root, multiplicity) pairs at runtime
        return [r.real for r, _m in roots if r.imag == 0]


def _where(root: arb, c: Fraction, p: fmpz_poly, prec: int) -> int:
    """Sign of ``root − c`` for a ball isolating a root of ``p`` (0: the root is ``c``)."""
    cb = _exact_ball(c, prec)
    if root < cb:
        return -1
    if root > cb:
        return 1
    if _value(p, c) == 0:
        return 0
    raise Undecided


def _roots_in(p: fmpz_poly, a: Fraction, b: Fraction | None, *, closed: bool) -> list[int]:
    """Indices (in `_real_roots` order) of the roots of p in [a, b] (closed) or (a, b)."""
    prec = 64
    while prec <= MAX_PREC:
        roots = _real_roots(p, prec)
        try:
            inside = []
            for i, r in enumerate(roots):
                lo = _where(r, a, p, prec)
                hi = -1 if b is None else _where(r, b, p, prec)
                if (lo > 0 or (closed and lo == 0)) and (hi < 0 or (closed and hi == 0)):
                    inside.append(i)
            return inside
        except Undecided:
            prec *= 2
    raise Undecided


@dataclass
class _Piece:
    p: fmpz_poly
    q: fmpz_poly
    a: Fraction
    b: Fraction | None
    objective: bool = False  # maximize P/Q itself instead of alpha = -(P/Q)'/(P/Q)

    def __post_init__(self) -> None:
        if self.objective:
            self.A, self.B = self.p, self.q
        else:
            self.A = self.p * self.q.derivative() - self.p.derivative() * self.q
            self.B = self.p * self.q
        c = self.A.derivative() * self.B - self.A * self.B.derivative()
        # irreducible factors of C: a linear one has a rational root (an exact candidate)
        self.factors = [] if c.is_zero() or c.degree() <= 0 else [f for f, _m in c.factor()[1]]

    def rho(self, x: Fraction) -> Fraction:
        return _value(self.p, x) / _value(self.q, x)

    def drho(self, x: Fraction) -> Fraction:
        q = _value(self.q, x)
        return (_value(self.p.derivative(), x) * q - _value(self.p, x) * _value(self.q.derivative(), x)) / (q * q)

    def alpha(self, x: Fraction) -> Fraction:
        return _value(self.A, x) / _value(self.B, x)


@dataclass(frozen=True)
class _Candidate:
    """A value of α that the supremum may take: exact, or α at the i-th real root of C."""

    piece: int
    exact: Fraction | None
    root: tuple[int, int] | None = None  # (factor of the piece's C, index of its real root)
    at: float | str = 0.0


@dataclass
class RationalResult:
    """Outcome of `analyse_rational`: a problem, or the enclosure and an exact comparator."""

    problem: str | None
    upper: Fraction | None = None
    lower: Fraction | None = None
    exact: Fraction | None = None  # the supremum when it is rational
    argmax: float | str | None = None
    pieces: list[_Piece] | None = None
    candidates: list[_Candidate] | None = None

    def compare(self, q: Fraction) -> int | None:
        """Exact sign of ``sup − q``: the max over the candidates of ``sign(value − q)``."""
        assert self.pieces is not None and self.candidates is not None
        try:
            return max(_candidate_sign(self.pieces, c, q) for c in self.candidates)
        except Undecided:
            return None


def _at(p: fmpz_poly, index: int) -> str:
    """``t = x`` for the index-th real root of p (6 significant digits)."""
    return f"t = {float(_real_roots(p, 64)[index].mid()):.6g}"


def _validity(pieces: list[_Piece]) -> str | None:
    for k, pc in enumerate(pieces):
        poles = _roots_in(pc.q, pc.a, pc.b, closed=True)
        if pc.p.is_zero():
            return "rho(t) = 0"
        if poles:
            return f"rho is not defined at {_at(pc.q, poles[0])} (a pole of the rational function)"
        zeros = _roots_in(pc.p, pc.a, pc.b, closed=True)
        if zeros:
            return f"rho(t) <= 0 at {_at(pc.p, zeros[0])} (rho reaches 0)"
        if pc.rho(pc.a) <= 0:
            return f"rho(t) <= 0 at t = {float(pc.a):.6g} (rho = {float(pc.rho(pc.a)):.6g})"
        if pc.b is None and pc.p.degree() < pc.q.degree():
            return "inf rho = 0 (rho -> 0 as t -> infinity)"
        if k and (pieces[k - 1].rho(pc.a) != pc.rho(pc.a)):
            return f"rho is not continuous at t = {pc.a}"
        if k and (pieces[k - 1].drho(pc.a) != pc.drho(pc.a)):
            return f"rho is not C^1 at t = {pc.a} (rho' jumps)"
    return None


def _limit(pc: _Piece) -> Fraction | None:
    """lim A/B at infinity (None: +inf or -inf)."""
    if pc.A.is_zero() or pc.A.degree() < pc.B.degree():
        return Fraction(0)
    if pc.A.degree() > pc.B.degree():
        return None
    return Fraction(int(pc.A.leading_coefficient()), int(pc.B.leading_coefficient()))


def _poles(pieces: list[_Piece]) -> str | None:
    for pc in pieces:
        poles = _roots_in(pc.q, pc.a, pc.b, closed=True)
        if poles:
            return f"the function is not defined at {_at(pc.q, poles[0])} (a pole)"
    return None


def _candidates(pieces: list[_Piece]) -> list[_Candidate]:
    out: list[_Candidate] = []
    for k, pc in enumerate(pieces):
        out.append(_Candidate(k, pc.alpha(pc.a), at=float(pc.a)))
        if pc.b is not None:
            out.append(_Candidate(k, pc.alpha(pc.b), at=float(pc.b)))
        else:
            limit = _limit(pc)
            if limit is None:
                if Unbounded(pc).upward:
                    raise Unbounded(pc)
                # -> -oo at infinity: no candidate there
            else:
                out.append(_Candidate(k, limit, at="inf"))
        if sum(f.degree() for f in pc.factors) > MAX_DEGREE:
            raise Undecided
        for j, f in enumerate(pc.factors):
            for i in _roots_in(f, pc.a, pc.b, closed=False):
                if f.degree() == 1:
                    r = Fraction(-int(f.coeffs()[0]), int(f.coeffs()[1]))
                    out.append(_Candidate(k, pc.alpha(r), at=float(r)))
                else:
                    out.append(_Candidate(k, None, (j, i), at="root"))
    return out


def _root(pc: _Piece, c: _Candidate, prec: int) -> arb:
    assert c.root is not None
    j, i = c.root
    return _real_roots(pc.factors[j], prec)[i]


def _ball(pieces: list[_Piece], c: _Candidate, prec: int) -> arb:
    if c.exact is not None:
        return _exact_ball(c.exact, prec)
    pc = pieces[c.piece]
    r = _root(pc, c, prec)
    with working_precision(prec):
        return arb_poly(pc.A)(r) / arb_poly(pc.B)(r)


def _candidate_sign(pieces: list[_Piece], c: _Candidate, q: Fraction) -> int:
    if c.exact is not None:
        return (c.exact > q) - (c.exact < q)
    pc = pieces[c.piece]
    assert c.root is not None
    f = pc.factors[c.root[0]]
    # f is irreducible and f(r) = 0: alpha(r) = q iff f divides A - qB
    if divmod(pc.A * q.denominator - pc.B * q.numerator, f)[1].is_zero():
        return 0
    prec = 64
    while prec <= MAX_PREC:
        v = _ball(pieces, c, prec)
        qb = _exact_ball(q, prec + q.numerator.bit_length() + q.denominator.bit_length())
        if v > qb:
            return 1
        if v < qb:
            return -1
        prec *= 2
    raise Undecided


def _maximum(pieces: list[_Piece], cands: list[_Candidate]) -> tuple[arb, arb, list[_Candidate]]:
    """(lower, upper) ball ends of the largest value and the candidates that may attain it."""
    prec = 128
    alive = list(cands)
    while True:
        balls = [_ball(pieces, c, prec) for c in alive]
        best = max((b.lower() for b in balls), key=lambda x: x)  # noqa: B023
        keep = [(c, b) for c, b in zip(alive, balls, strict=True) if not b.upper() < best]
        alive = [c for c, _ in keep]
        if len(alive) == 1 or prec >= 1024:
            upper = max((b.upper() for _, b in keep), key=lambda x: x)  # noqa: B023
            return best, upper, alive
        prec *= 2


def analyse_rational(spec: Sequence[RationalPiece], *, objective: bool = False) -> RationalResult:
    """Validity and ᾱ of a piecewise rational ρ; raises `Undecided` when out of reach.

    ``objective=True``: the supremum of the (piecewise) rational function itself, which need
    only be defined (no pole on [0, ∞)); `Unbounded` when it tends to ±∞.
    """
    from ._flint_exact import arb_to_fraction

    pieces = []
    for s in spec:
        p, q = _integer_pair(s.num, s.den)
        pieces.append(_Piece(p, q, s.a, s.b, objective))
    problem = _poles(pieces) if objective else _validity(pieces)
    if problem:
        return RationalResult(problem)
    cands = _candidates(pieces)
    lower, upper, alive = _maximum(pieces, cands)
    exacts = {c.exact for c in alive if c.exact is not None}
    if len(exacts) == 1 and all(c.exact is not None for c in alive):
        value = exacts.pop()
        at = next(c.at for c in alive if c.at != "inf") if any(c.at != "inf" for c in alive) else "inf"
        return RationalResult(None, value, value, value, at, pieces, cands)
    lo, hi = arb_to_fraction(lower), arb_to_fraction(upper)
    argmax: float | str | None = None
    if len(alive) == 1 and alive[0].root is not None:
        argmax = float(_root(pieces[alive[0].piece], alive[0], 64).mid())
    return RationalResult(None, hi, lo, None, argmax, pieces, cands)
