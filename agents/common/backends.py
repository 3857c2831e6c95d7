"""The training paths ``backlash train --backend`` chooses between, as one table (:data:`BACKENDS`):
what each trains, whether the env runs inside its program, whose model it trains, what it records.
A run's path is resolved once, by :func:`~agents.common.config.load_config`, into its
:class:`~agents.common.config.TrainingConfig`; the training code reads the path's entry, never its name."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from agents.common.names import ALGOS, COMPILED_ALGOS


@dataclass(frozen=True)
class Backend:
    """One training path.

    :param name: its ``--backend`` name.
    :param algos: the algorithms it trains.
    :param compiled: the env, the buffer and the updates in one JAX program (:mod:`agents.compiled`;
        a grid's seeds run in one program; no TensorBoard log).
    :param jax_model: the model trained is SBX's (JAX), shipped as its torch twin
        (:class:`~agents.training.sbx_backend.TorchTwin`).
    :param libraries: the distributions whose versions a run records beside SB3's and torch's.
    :param options: algorithm options it does not train (``use_sde``, ``smoothness``).
    """

    name: str
    algos: tuple[str, ...]
    compiled: bool = False
    jax_model: bool = False
    libraries: tuple[str, ...] = ()
    options: tuple[str, ...] = ()


#: The paths: SB3 (torch), SBX (JAX updates, SB3's loop) and the compiled loop.
BACKENDS = {
    "sb3": Backend("sb3", tuple(ALGOS)),
    "sbx": Backend("sbx", ("sac", "ppo"), jax_model=True, libraries=("sbx-rl", "jax", "flax"), options=("use_sde", "smoothness")),
    "jax": Backend("jax", tuple(COMPILED_ALGOS), compiled=True, libraries=("jax", "flax", "optax"), options=("smoothness",)),
}


def check_backend(backend: str, algo: str, algo_kwargs: dict[str, Any]) -> str:
    """Return ``backend`` if it can train ``algo`` with these keywords.

    :param backend: one of :data:`BACKENDS`.
    :param algo: the algorithm.
    :param algo_kwargs: its constructor's keywords.
    :raises ValueError: on an unknown backend, or an algorithm or option it does not train.
    """
    from backlash_envs.checks import check_choice

    path = BACKENDS[check_choice("backend", backend, tuple(BACKENDS))]
    if algo not in path.algos:
        listed = ", ".join(path.algos[:-1]) + f" or {path.algos[-1]}" if len(path.algos) > 1 else path.algos[0]
        raise ValueError(f"backend {backend} trains {listed}, not {algo!r}; use --backend sb3")
    for option in path.options:
        if algo_kwargs.get(option):
            raise ValueError(f"backend {backend} has no {option} here ({algo} with {option}); use --backend sb3 or drop {option}")
    return backend
