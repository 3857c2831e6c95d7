"""The machinery every agent shares: settings (:mod:`~agents.common.config`), names, model folders
and their files, fingerprints, checkpoints, locks, progress, loading and the shipped agents."""
