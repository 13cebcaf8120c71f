"""Independent reference values for the funnel catalogue (mpmath only, 50 digits).

Run ``python -m tests.funnels.reference`` to regenerate ``reference.json``. Nothing here uses
ppc-verify: ρ is evaluated by mpmath from the catalogue's own text (trusted test data, with no
builtins), ρ' and ρ'' by mpmath's numerical differentiation at 70 digits, the supremum of
α = −ρ'/ρ as the largest of α(0), the limit 0 at infinity (non-periodic entries), α at the
Piecewise breaks and the local maxima of α found on a grid and refined by ``findroot`` on α'.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

import mpmath as mp

from .catalogue import CATALOGUE, F1_PAIRS

HERE = Path(__file__).parent
DIGITS = 50


def _piecewise(*pairs: tuple[Any, bool]) -> Any:
    for value, condition in pairs:
        if condition:
            return value
    raise ValueError("no branch")


NAMESPACE = {
    "exp": mp.exp, "log": mp.log, "sqrt": mp.sqrt, "sin": mp.sin, "cos": mp.cos, "tan": mp.tan,
    "sinh": mp.sinh, "cosh": mp.cosh, "tanh": mp.tanh, "atan": mp.atan, "E": mp.e, "pi": mp.pi,
    "Piecewise": _piecewise,
}


def function(expr: str) -> Any:
    """ρ as a Python function of an mpf (decimals read exactly as mpmath numbers)."""
    text = re.sub(r"(?<![\w.])(\d+\.\d*|\d+)(?![\w.])", r"mpf('\1')", expr)
    code = compile("lambda t: " + text, "<catalogue>", "eval")
    return eval(code, {"__builtins__": {}, "mpf": mp.mpf, **NAMESPACE})  # noqa: S307


def breaks(expr: str) -> list[mp.mpf]:
    return [mp.mpf(b) for b in re.findall(r"t <=? ([\d.]+)\)", expr)]


def period(expr: str) -> mp.mpf | None:
    m = re.search(r"(sin|cos)\((\d*)\*?t\)", expr)
    if not m:
        return None
    k = mp.mpf(m.group(2) or 1)
    return 2 * mp.pi / k


def local_maxima(g: Any, grid: list[mp.mpf]) -> list[tuple[mp.mpf, mp.mpf]]:
    """Brackets [grid[i-1], grid[i+1]] around the grid's local maxima of g."""
    with mp.workdps(15):
        values = [g(x) for x in grid]
    peaks = [
        i for i in range(1, len(grid) - 1)
        if values[i] >= values[i - 1] and values[i] >= values[i + 1]
    ]
    peaks.sort(key=lambda i: values[i], reverse=True)
    return [(grid[i - 1], grid[i + 1]) for i in peaks[:4]]  # the four highest peaks


def golden_max(g: Any, a: mp.mpf, b: mp.mpf, steps: int = 200) -> mp.mpf:
    """max of a unimodal g on [a, b] by golden-section search (the value at the best point)."""
    r = (mp.sqrt(5) - 1) / 2
    c, d = b - r * (b - a), a + r * (b - a)
    gc, gd = g(c), g(d)
    for _ in range(steps):
        if gc > gd:
            b, d, gd = d, c, gc
            c = b - r * (b - a)
            gc = g(c)
        else:
            a, c, gc = c, d, gd
            d = a + r * (b - a)
            gd = g(d)
    return max(gc, gd, g(a), g(b))


def grid_for(expr: str) -> list[mp.mpf]:
    p = period(expr)
    if p is not None:
        return [p * i / 600 for i in range(601)]
    pts = [mp.mpf(i) / 40 for i in range(0, 1201)]  # [0, 30] step 1/40
    pts += [mp.mpf(30) * mp.mpf("1.03") ** i for i in range(1, 300)]  # out to ~2e5
    return pts


def alpha_sup(expr: str) -> mp.mpf:
    rho = function(expr)
    bs = breaks(expr)

    def alpha(t: mp.mpf, direction: int = 0) -> mp.mpf:
        return -mp.diff(rho, t, direction=direction) / rho(t)

    def alpha_smooth(t: mp.mpf) -> mp.mpf:
        return alpha(t, 1 if t == 0 or t in bs else 0)

    candidates = [alpha(mp.mpf(0), 1)]
    if period(expr) is None:
        candidates.append(mp.mpf(0))  # every non-periodic entry has alpha -> 0 at infinity
    candidates += [alpha(b, -1) for b in bs]
    grid = [x for x in grid_for(expr) if all(abs(x - b) > mp.mpf("1e-3") for b in bs)]
    candidates += [golden_max(alpha, a, b) for a, b in local_maxima(alpha_smooth, grid)]
    return max(candidates)


def f1_inf(rho_y: str, rho_z: str, limit: str) -> mp.mpf:
    fy, fz = function(rho_y), function(rho_z)
    bs = breaks(rho_y) + breaks(rho_z)

    def g(t: mp.mpf, direction: int = 0) -> mp.mpf:
        return fz(t) + mp.diff(fy, t, direction=direction)

    candidates = [g(mp.mpf(0), 1), mp.mpf(function(limit)(0))]
    candidates += [g(b, -1) for b in bs]
    grid = [x for x in grid_for(rho_y + rho_z) if all(abs(x - b) > mp.mpf("1e-3") for b in bs)]
    candidates += [-golden_max(lambda s: -g(s), a, b) for a, b in local_maxima(lambda s: -g(s), grid)]
    return min(candidates)


def main() -> None:
    mp.mp.dps = 70
    out: dict[str, Any] = {"alpha": {}, "f1": {}}
    for f in CATALOGUE:
        out["alpha"][f.id] = mp.nstr(alpha_sup(f.expr), DIGITS)
        print(f.id, out["alpha"][f.id], flush=True)
    for pid, y, z, lim in F1_PAIRS:
        out["f1"][pid] = mp.nstr(f1_inf(y, z, lim), DIGITS)
        print(pid, out["f1"][pid], flush=True)
    (HERE / "reference.json").write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
