"""The benchmark's defaults, in a module that imports nothing (the command line's ``--help`` reads them)."""

#: Held-out test scenarios per task and seed besides the paper's.
DEFAULT_SCENARIOS = 100
