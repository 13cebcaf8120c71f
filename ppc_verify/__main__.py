"""``python -m ppc_verify``."""

from ._cli import console_main

console_main()
