"""The benchmark: every policy scored on the task's suites, the statistics' tables and the figures,
and the commands that regenerate what the README quotes."""
