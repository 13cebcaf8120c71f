"""Performance functions of the prescribed-performance literature, by class.

Each entry: an id, the expression as a design file writes it, its class and where the class
comes from. The true supremum of α = −ρ'/ρ of each entry (50 digits) is in ``reference.json``,
computed independently of ppc-verify by ``reference.py`` (mpmath only). ``F1_PAIRS`` are
(ρ_y, ρ_z) pairs for funnel compatibility, inf_t (ρ_z(t) + ρ̇_y(t)).
"""

from __future__ import annotations

from typing import NamedTuple


class Funnel(NamedTuple):
    id: str
    expr: str
    cls: str
    source: str


EXP = "exponential PPF (rho0 - rho_inf) e^{-l t} + rho_inf (Bechlioulis & Rovithakis 2008)"
PAPER = "Hou & Cheng 2024, the example's funnels (docs/paper-example.md)"
SUMEXP = "sums of exponentials (two-rate funnels; class member)"
RATPOW = "rational (rho0 - rho_inf)/(1 + t)^k + rho_inf (polynomial-rate PPF)"
RAT = "rational, not necessarily monotone (class member)"
POLYEXP = "polynomial-exponential (a + b t) e^{-l t} + rho_inf (class member)"
BUMP = "t^k e^{-t} bumps on a constant (class member)"
GAUSS = "Gaussian e^{-c t^2} funnels (class member)"
HYP = "hyperbolic: coth(kappa t + theta) - 1 + rho_inf, sech, tanh (finite-time PPF class)"
LOG = "logarithmic (class member)"
PT = "prescribed-time ((T - t)/T)^h joined C^1 to a constant (prescribed-time PPC)"
PW = "Piecewise, sup at the break (class member)"
PER = "periodic (class member)"
MIX = "sums and products of the classes above"
POW = "power law (rho0 - rho_inf)(1 + c t)^{-p} + rho_inf, p not an integer"

CATALOGUE: list[Funnel] = [
    Funnel("paper-z", "(5 - 0.1)*exp(-0.8*t) + 0.1", "exponential", PAPER),
    Funnel("paper-y", "(5 - 0.1)*exp(-1.5*t) + 0.1", "exponential", PAPER),
    Funnel("exp-1", "2*exp(-t) + 0.5", "exponential", EXP),
    Funnel("exp-2", "(1 - 0.05)*exp(-3*t) + 0.05", "exponential", EXP),
    Funnel("exp-3", "10*exp(-0.1*t) + 1", "exponential", EXP),
    Funnel("exp-4", "0.5*exp(-2*t) + 2", "exponential", EXP),
    Funnel("exp-5", "exp(-t/2)*3 + 0.3", "exponential", EXP),
    Funnel("sumexp-1", "exp(-t) + exp(-2*t) + 0.1", "sum of exponentials", SUMEXP),
    Funnel("sumexp-2", "3*exp(-t) - exp(-2*t) + 0.5", "sum of exponentials", SUMEXP),
    Funnel("sumexp-3", "2*exp(-0.5*t) + 2*exp(-3*t) + 0.2", "sum of exponentials", SUMEXP),
    Funnel("sumexp-4", "exp(-t) - 0.5*exp(-3*t) + 1", "sum of exponentials", SUMEXP),
    Funnel("ratpow-1", "4.9/(1 + t) + 0.1", "rational", RATPOW),
    Funnel("ratpow-2", "4.9/(1 + t)**2 + 0.1", "rational", RATPOW),
    Funnel("ratpow-3", "2/(1 + 0.5*t)**3 + 0.2", "rational", RATPOW),
    Funnel("ratpow-4", "1/(1 + t)**4 + 0.01", "rational", RATPOW),
    Funnel("rat-1", "1 + t/(1 + t**2)", "rational", RAT),
    Funnel("rat-2", "3 + (t - 1)/(t**2 + 1)", "rational", RAT),
    Funnel("rat-3", "(3 + t)/(1 + t + t**2) + 1", "rational", RAT),
    Funnel("rat-4", "1 + 2*t/(1 + t**2)", "rational", RAT),
    Funnel("rat-5", "(t**2 + 2)/(t**2 + 1)", "rational", RAT),
    Funnel("rat-6", "(2*t + 5)/(t + 1)", "rational", RAT),
    Funnel("rat-7", "1 + 1/(1 + t**2)", "rational", RAT),
    Funnel("rat-8", "1 + 4/(4 + t**4)", "rational", RAT),
    Funnel("rat-9", "(1 + t)/(1 + t + t**2) + 0.5", "rational", RAT),
    Funnel("rat-10", "2 - t/(1 + t)**2", "rational", RAT),
    Funnel("rat-11", "(t**3 + 1)/(t**3 + t + 1)", "rational", RAT),
    Funnel("rat-inc-1", "2 - 1/(1 + t)", "rational (increasing)", RAT),
    Funnel("rat-inc-2", "1 + t", "polynomial (increasing)", RAT),
    Funnel("polyexp-1", "(1 + 2*t)*exp(-t) + 0.1", "polynomial-exponential", POLYEXP),
    Funnel("polyexp-2", "(3 + t)*exp(-0.5*t) + 0.2", "polynomial-exponential", POLYEXP),
    Funnel("polyexp-3", "(1 + t)*exp(-2*t) + 0.05", "polynomial-exponential", POLYEXP),
    Funnel("polyexp-4", "(2 + 3*t + t**2)*exp(-t) + 0.5", "polynomial-exponential", POLYEXP),
    Funnel("bump-1", "1 + t**3*exp(-t)", "bump", BUMP),
    Funnel("bump-2", "1 + t*exp(-t)", "bump", BUMP),
    Funnel("bump-3", "0.5 + t**2*exp(-t)", "bump", BUMP),
    Funnel("bump-4", "1 + exp(-t)/(1 + t**2)", "bump", BUMP),
    Funnel("bump-5", "2 + t**2*exp(-2*t)", "bump", BUMP),
    Funnel("gauss-1", "4.9*exp(-t**2) + 0.1", "Gaussian", GAUSS),
    Funnel("gauss-2", "exp(-0.5*t**2) + 0.2", "Gaussian", GAUSS),
    Funnel("gauss-3", "2*exp(-(t - 1)**2) + 0.5", "Gaussian", GAUSS),
    Funnel("hyp-sech-1", "0.5 + 1/cosh(t)", "hyperbolic", HYP),
    Funnel("hyp-sinh-1", "1 + sinh(1)/sinh(1 + t)", "hyperbolic", HYP),
    Funnel("hyp-coth-1", "cosh(t + 1)/sinh(t + 1) - 1 + 0.1", "hyperbolic", HYP),
    Funnel("hyp-coth-2", "cosh(2*t + 0.5)/sinh(2*t + 0.5) - 1 + 0.2", "hyperbolic", HYP),
    Funnel("hyp-tanh-1", "1 + tanh(1) - tanh(t + 1)", "hyperbolic", HYP),
    Funnel("hyp-tanh-2", "2 - tanh(t)", "hyperbolic", HYP),
    Funnel("hyp-sech-2", "0.1 + 2/cosh(0.5*t)", "hyperbolic", HYP),
    Funnel("hyp-sech-3", "1 + 1/cosh(t)**2", "hyperbolic", HYP),
    Funnel("log-1", "2 - log(1 + t)/(1 + t)", "logarithmic", LOG),
    Funnel("log-2", "1 + 1/log(t + E)", "logarithmic", LOG),
    Funnel("log-3", "1 + log(1 + t)/(1 + t**2)", "logarithmic", LOG),
    Funnel("log-4", "0.5 + 1/(1 + log(1 + t))", "logarithmic", LOG),
    Funnel("log-5", "1 + log(1 + t)**2/(1 + t)", "logarithmic", LOG),
    Funnel("log-6", "1 + exp(-t)*log(2 + t)", "logarithmic", LOG),
    Funnel("pt-1", "Piecewise((4.9*((2 - t)/2)**2 + 0.1, t < 2), (0.1, True))", "prescribed-time", PT),
    Funnel("pt-2", "Piecewise((0.9*(1 - t)**3 + 0.1, t < 1), (0.1, True))", "prescribed-time", PT),
    Funnel("pt-3", "Piecewise((2*((3 - t)/3)**4 + 0.5, t < 3), (0.5, True))", "prescribed-time", PT),
    Funnel("pw-break", "Piecewise((2 - t**2/2, t < 1), (0.5 + exp(1 - t), True))", "Piecewise", PW),
    Funnel("per-1", "2 + sin(t)", "periodic", PER),
    Funnel("per-2", "3 + cos(2*t)", "periodic", PER),
    Funnel("per-3", "2 + 0.5*sin(3*t)", "periodic", PER),
    Funnel("mix-1", "(4.9*exp(-1.5*t) + 0.1)*(1 + 1/(1 + t))", "product", MIX),
    Funnel("mix-2", "0.1 + 2*exp(-t) + 1/(1 + t)**2", "sum", MIX),
    Funnel("mix-3", "(1 + t*exp(-t))*(0.5 + exp(-t))", "product", MIX),
    Funnel("mix-4", "1 + exp(-t) + 1/(1 + t**2)", "sum", MIX),
    Funnel("mix-5", "0.5 + exp(-t)/cosh(t)", "product", MIX),
    Funnel("mix-6", "(2/(1 + t) + 0.1)**2", "power of a rational", MIX),
    Funnel("mix-7", "sqrt(1 + 4*exp(-t))", "root of an exponential", MIX),
    Funnel("pow-1", "1 + 1/(1 + t)**0.5", "power law", POW),
    Funnel("pow-2", "0.1 + 4.9/(1 + t)**1.5", "power law", POW),
    Funnel("pow-3", "0.1 + 4.9*(1 + 2*t)**(-0.5)", "power law", POW),
]

F1_PAIRS: list[tuple[str, str, str, str]] = [
    # (id, rho_y, rho_z, lim_{t -> oo} (rho_z + rho_y')): the inf of rho_z(t) + rho_y'(t)
    ("f1-paper", "(5 - 0.1)*exp(-1.5*t) + 0.1", "(5 - 0.1)*exp(-0.8*t) + 0.1", "0.1"),
    ("f1-exp-slow-y", "4.9*exp(-0.5*t) + 0.1", "4.9*exp(-0.8*t) + 0.1", "0.1"),
    ("f1-rat", "4.9/(1 + t)**2 + 0.1", "2/(1 + t) + 0.5", "0.5"),
    ("f1-rat-2", "1 + t/(1 + t**2)", "0.5 + 1/(1 + t**2)", "0.5"),
    ("f1-bump", "1 + t**2*exp(-t)", "0.5 + exp(-t)", "0.5"),
    ("f1-gauss", "4.9*exp(-t**2) + 0.1", "5*exp(-t) + 1", "1"),
    ("f1-sech", "0.5 + 1/cosh(t)", "0.6 + exp(-t)", "0.6"),
    ("f1-log", "2 - log(1 + t)/(1 + t)", "0.5 + 1/(1 + t)", "0.5"),
    ("f1-pt", "Piecewise((4.9*((2 - t)/2)**2 + 0.1, t < 2), (0.1, True))", "5*exp(-t) + 0.2", "0.2"),
    ("f1-tanh", "2 - tanh(t)", "0.2 + exp(-2*t)", "0.2"),
]
