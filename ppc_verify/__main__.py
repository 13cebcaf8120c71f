"""``python -m ppc_verify``."""

from .cli._main import console_main

console_main()
