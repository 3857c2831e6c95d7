"""The task's splits as data: which scenarios train, select and test a policy.

- ``paper``: the paper's scenario (each id's defaults, reset seed 0).
- ``train``: the randomised distribution, registered as its own ids (``...Randomized-v0``); a
  training run draws its episodes from its envs' own generators, seeded with small integers.
- ``validation`` and ``test``: fixed lists of reset seeds of the randomised env, drawn once from
  :data:`BENCHMARK_ENTROPY` with their own ``SeedSequence`` spawn keys. Every such seed is at least
  ``2**32`` (:data:`HELD_OUT_FLOOR`), while training seeds are refused above ``2**31``
  (:func:`check_training_seed`): no training run is ever reset with a held-out seed, and its later
  episodes continue a generator seeded otherwise. Tuning and model selection use ``validation``;
  only the tables read ``test``.

A suite is versioned: changing its seeds or keywords is a new version, never an edit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from backlash_envs.validation import check_choice, check_int_at_least

#: The root entropy of every held-out list (fixed forever; a new list is a new spawn key).
BENCHMARK_ENTROPY = 20161106
#: Spawn keys of the held-out lists.
SPAWN_KEYS = {"validation": 1, "test": 2}
#: Every held-out seed is at least this.
HELD_OUT_FLOOR = 2**32
#: Training seeds must stay below this.
TRAINING_SEED_LIMIT = 2**31
#: Scenarios per held-out list by default.
DEFAULT_SIZES = {"validation": 50, "test": 100}
SPLITS = ("paper", "validation", "test")


@dataclass(frozen=True)
class ScenarioSuite:
    """Scenarios of one env family: keywords for ``gym.make`` and one reset seed per scenario.

    :param name: the split (``paper``, ``validation`` or ``test``).
    :param env_kwargs: keywords added to the base id's (``{"randomize": True}`` for the held-out lists).
    :param seeds: one reset seed per scenario.
    :param version: the suite's version.
    """

    name: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    seeds: tuple[int, ...] = (0,)
    version: str = "v0"

    def __len__(self) -> int:
        return len(self.seeds)

    def labels(self) -> list[str]:
        """One label per scenario: ``paper`` or ``<split>-<index>``."""
        return ["paper"] if self.name == "paper" else [f"{self.name}-{k}" for k in range(len(self.seeds))]


def held_out_seeds(split: str, count: int) -> tuple[int, ...]:
    """The first ``count`` reset seeds of a held-out list, each >= :data:`HELD_OUT_FLOOR`.

    The list for a larger ``count`` starts with the list for a smaller one.

    :param split: ``validation`` or ``test``.
    :param count: how many, >= 1.
    """
    check_choice("held-out split", split, tuple(SPAWN_KEYS))
    check_int_at_least("count", count, 1)
    sequence = np.random.SeedSequence(BENCHMARK_ENTROPY, spawn_key=(SPAWN_KEYS[split],))
    words = sequence.generate_state(count, np.uint64)
    # Each seed is two 32-bit halves above the floor: the high half is at least 1.
    return tuple(int(word | np.uint64(HELD_OUT_FLOOR)) for word in words)


def make_suite(split: str, count: int | None = None) -> ScenarioSuite:
    """The suite of a split.

    :param split: ``paper``, ``validation`` or ``test``.
    :param count: scenarios of a held-out list (default :data:`DEFAULT_SIZES`); the paper has one.
    """
    check_choice("split", split, SPLITS)
    if split == "paper":
        return ScenarioSuite("paper")
    size = DEFAULT_SIZES[split] if count is None else count
    return ScenarioSuite(split, {"randomize": True}, held_out_seeds(split, size))


def check_training_seed(seed: int) -> int:
    """Return ``seed`` if a training run may use it: an integer in ``[0, 2**31)``.

    :param seed: the seed.
    :raises ValueError: naming the accepted range otherwise.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed < TRAINING_SEED_LIMIT:
        raise ValueError(f"seed must be an integer in [0, 2**31) (held-out seeds lie above), got {seed!r}")
    return int(seed)
