"""``python -m ppc_verify``."""

from .cli import console_main

console_main()
