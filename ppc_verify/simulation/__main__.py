"""``python -m ppc_verify.simulation warm-up``: compile the batch integrator into numba's disk
cache ahead of the first ``falsify`` (docs/falsify.md, 'Compiled batch integrator')."""

from __future__ import annotations

import sys
import time


def main(argv: list[str] | None = None) -> int:
    """Compile (or load) the kernel and say which; exit 0, or 2 on a wrong command."""
    args = sys.argv[1:] if argv is None else argv
    if args != ["warm-up"]:
        sys.stderr.write("usage: python -m ppc_verify.simulation warm-up\n")
        return 2
    from ._batch_compiled import prepare
    from ._kernels import numba_available

    if not numba_available():
        sys.stdout.write("numba is not installed (or PPC_VERIFY_NUMBA=0): the numpy integrator needs no warm-up\n")
        return 0
    started = time.monotonic()

    def say(estimate: float) -> None:
        sys.stdout.write(f"compiling the batch integrator (about {estimate:.0f} s) …\n")
        sys.stdout.flush()

    compiled = prepare(say)
    seconds = time.monotonic() - started
    sys.stdout.write(f"compiled in {compiled:.1f} s and cached\n" if compiled
                     else f"already compiled: loaded from numba's cache in {seconds:.1f} s\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
