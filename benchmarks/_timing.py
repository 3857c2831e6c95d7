"""Shared timing helper for the benchmark scripts: best-of-repeats rate, robust to a noisy machine."""

from __future__ import annotations

import time
from collections.abc import Callable


def best_rate(run: Callable[[], int], repeats: int = 5) -> float:
    """Run ``run`` (which returns how many items it processed) ``repeats`` times; the best items/s.

    :param run: the workload.
    :param repeats: how many timed runs.
    """
    best = 0.0
    for _ in range(repeats):
        start = time.perf_counter()
        items = run()
        best = max(best, items / (time.perf_counter() - start))
    return best
