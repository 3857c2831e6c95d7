"""Runnable experiments built on the scoring library (:mod:`agents.evaluation`): each a module
with its own command, ``python -m agents.experiments.<name> --out DIR``."""
