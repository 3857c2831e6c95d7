"""What SAC and TD3 share in the compiled loop, as SB3's ``OffPolicyAlgorithm`` runs them: the
settings' keywords, the replay buffer of raw observations (normalised when sampled, with the
statistics of the moment: ``VecNormalize`` beside an off-policy algorithm), uniform actions before
``learning_starts``, a truncated episode's bootstrap from its terminal observation, the critics'
stack, and ``gradient_steps`` updates after each vector step once ``learning_starts`` is passed.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, TypeVar

import jax
import jax.numpy as jnp
import optax

from agents.compiled.common import EnvSteps, mlp, new_stats, normalize, update_stats

#: The keywords of SB3's off-policy algorithms that this loop runs (others are refused, naming them).
KEYWORDS = {"learning_rate", "buffer_size", "batch_size", "learning_starts", "gamma", "tau", "train_freq", "gradient_steps", "policy_kwargs"}

Settings = TypeVar("Settings", bound="ReplaySettings")


@dataclass(frozen=True)
class ReplaySettings:
    """A run's settings, SB3's keywords and defaults.

    :param n_envs: envs stepped together.
    :param learning_rate: Adam's, for every network.
    :param buffer_size: replay capacity, transitions.
    :param batch_size: transitions per gradient step.
    :param learning_starts: env steps of uniform actions before the first update.
    :param gamma: the discount.
    :param tau: the targets' Polyak factor.
    :param gradient_steps: updates per vector step (``train_freq`` 1).
    :param net_arch: the hidden layers of the actor and of each critic.
    :param normalize_obs: whether observations are normalised (``VecNormalize(norm_obs=True)``).
    """

    #: The algorithm's name in messages.
    NAME: ClassVar[str] = ""
    #: Its keywords beside :data:`KEYWORDS`.
    EXTRA: ClassVar[frozenset[str]] = frozenset()

    n_envs: int
    learning_rate: float = 3e-4
    buffer_size: int = 1_000_000
    batch_size: int = 256
    learning_starts: int = 100
    gamma: float = 0.99
    tau: float = 0.005
    gradient_steps: int = 1
    net_arch: tuple[int, ...] = (256, 256)
    normalize_obs: bool = True

    @classmethod
    def from_kwargs(cls: type[Settings], n_envs: int, kwargs: dict[str, Any], normalize: dict[str, Any] | None) -> Settings:
        """The settings of SB3's keywords (``agents/hyperparams/<algo>.yml``).

        :param n_envs: envs stepped together.
        :param kwargs: the algorithm's keywords.
        :param normalize: the ``VecNormalize`` keywords, or ``None``.
        :raises ValueError: on a keyword or value this loop does not run, naming it.
        """
        name = cls.NAME
        unknown = sorted(set(kwargs) - KEYWORDS - cls.EXTRA)
        if unknown:
            raise ValueError(f"backend jax runs {name} without {', '.join(unknown)}; drop it or use --backend sb3")
        if kwargs.get("train_freq", 1) != 1:
            raise ValueError(f"backend jax runs {name} with train_freq 1, got {kwargs['train_freq']!r}; use --backend sb3")
        policy_kwargs = dict(kwargs.get("policy_kwargs", {}))
        arch = policy_kwargs.pop("net_arch", list(cls.net_arch))
        if policy_kwargs or not isinstance(arch, list):
            raise ValueError(f"backend jax runs {name}'s policy_kwargs net_arch=[...] alone, got {kwargs.get('policy_kwargs')!r}; use --backend sb3")
        # None: no VecNormalize (the identity); {}: VecNormalize's defaults, rewards normalised too.
        given, normalize = normalize is not None, dict(normalize or {})
        if given and (normalize.get("norm_reward", True) or set(normalize) - {"norm_obs", "norm_reward"}):
            raise ValueError(f"backend jax normalises {name}'s observations alone, got normalize={normalize!r}; use --backend sb3")
        numbers = {key: kwargs[key] for key in ("learning_rate", "gamma", "tau") if key in kwargs}
        counts = {key: int(kwargs[key]) for key in ("buffer_size", "batch_size", "learning_starts", "gradient_steps") if key in kwargs}
        return cls(
            n_envs=n_envs,
            net_arch=tuple(int(width) for width in arch),
            normalize_obs=given and bool(normalize.get("norm_obs", True)),
            **numbers,
            **counts,
            **cls.extra(kwargs),
        )

    @classmethod
    def extra(cls, kwargs: dict[str, Any]) -> dict[str, Any]:
        """The fields of the algorithm's own keywords (:attr:`EXTRA`).

        :param kwargs: the algorithm's keywords.
        """
        return {}


class OffPolicy:
    """The loop of an off-policy algorithm: its subclass gives the networks, the exploring action and
    one gradient step; its state is a ``NamedTuple`` with the fields :attr:`NETS` (what the gradient
    steps change) and ``buffer, size, env_states, obs, stats, key``.

    :param steps: the envs (:class:`~agents.compiled.common.EnvSteps`).
    :param settings: the run's settings.
    """

    #: The state's fields that a gradient step changes, in :meth:`update`'s order.
    NETS: ClassVar[tuple[str, ...]] = ()

    def __init__(self, steps: EnvSteps, settings: ReplaySettings) -> None:
        self.steps, self.settings = steps, settings
        self.optimizer = optax.adam(settings.learning_rate)
        self.capacity = settings.buffer_size

    def start(self, key: Any) -> dict[str, Any]:
        """The state's fields beside the networks: an empty replay, the envs' first observations, the
        statistics that have seen them, the key.

        :param key: a JAX key.
        """
        size, cap = self.steps.obs_size, self.capacity
        key, key_env = jax.random.split(key)
        obs, env_states = self.steps.reset(key_env)
        buffer = {
            "obs": jnp.zeros((cap, size)),
            "action": jnp.zeros((cap, 1)),
            "reward": jnp.zeros((cap,)),
            "next_obs": jnp.zeros((cap, size)),
            "terminated": jnp.zeros((cap,)),
        }
        stats = update_stats(new_stats((size,)), obs) if self.settings.normalize_obs else new_stats((size,))
        return {"buffer": buffer, "size": jnp.zeros((), jnp.int32), "env_states": env_states, "obs": obs, "stats": stats, "key": key}

    def critics(self, key: Any) -> Any:
        """Two new critics of ``(obs, action)``, stacked layer by layer: ``(2, in, out)``.

        :param key: a JAX key.
        """
        pair = [mlp(k, [self.steps.obs_size + 1, *self.settings.net_arch, 1]) for k in jax.random.split(key)]
        return jax.tree.map(lambda *layers: jnp.stack(layers), *pair)

    def _norm(self, stats: Any, obs: Any) -> Any:
        return normalize(stats, obs) if self.settings.normalize_obs else obs

    def batch(self, state: Any, key: Any) -> tuple[Any, Any, dict[str, Any]]:
        """A uniform draw of ``batch_size`` transitions: ``(obs, next_obs, batch)``, the observations
        normalised with the statistics of the moment.

        :param state: the run's state.
        :param key: a JAX key.
        """
        index = jax.random.randint(key, (self.settings.batch_size,), 0, state.size)
        batch = {name: values[index] for name, values in state.buffer.items()}
        return self._norm(state.stats, batch["obs"]), self._norm(state.stats, batch["next_obs"]), batch

    @staticmethod
    def q_values(critics: Any, obs: Any, action: Any) -> Any:
        """Both critics' values, ``(2, k)``: the critics are one stack of layers, ``(2, in, out)``.

        :param critics: the two critics' layers, stacked.
        :param obs: normalised observations, ``(k, size)``.
        :param action: actions in ``[-1, 1]``, ``(k, 1)``.
        """
        x = jnp.concatenate([obs, action], axis=-1)
        for index, layer in enumerate(critics):
            x = (x @ layer["kernel"] if index == 0 else jnp.einsum("cki,cio->cko", x, layer["kernel"])) + layer["bias"][:, None, :]
            if index < len(critics) - 1:
                x = jax.nn.relu(x)
        return x[..., 0]

    def polyak(self, targets: Any, online: Any) -> Any:
        """The targets' step towards the online networks, ``tau`` of the way.

        :param targets: the target networks.
        :param online: the online ones.
        """
        tau = self.settings.tau
        return jax.tree.map(lambda target, value: (1.0 - tau) * target + tau * value, targets, online)

    def explore(self, state: Any, obs: Any, key: Any) -> Any:
        """The actions of the envs' step after ``learning_starts``, in ``[-1, 1]``.

        :param state: the run's state.
        :param obs: the envs' normalised observations.
        :param key: a JAX key.
        """
        raise NotImplementedError

    def noise(self, action: Any, key: Any) -> Any:
        """The action after the run's action noise (none here): SB3 adds it to every action, the
        uniform ones of the warm-up too.

        :param action: actions in ``[-1, 1]``.
        :param key: a JAX key.
        """
        return action

    def update(self, nets: tuple[Any, ...], state: Any, key: Any) -> tuple[Any, ...]:
        """One gradient step.

        :param nets: the state's :attr:`NETS`.
        :param state: the run's state (its replay and statistics are read).
        :param key: a JAX key.
        :return: the networks and optimisers after the step.
        """
        raise NotImplementedError

    def iteration(self, step: Any, state: Any) -> Any:
        """One vector step of the envs (``n_envs`` env steps) and its gradient steps.

        :param step: the vector steps done before this one (unbatched over seeds).
        :param state: the run's state.
        """
        s, n = self.settings, self.steps.n_envs
        key, key_act, key_env, key_update = jax.random.split(state.key, 4)
        warm = step * n < s.learning_starts
        chosen = self.explore(state, self._norm(state.stats, state.obs), key_act)
        action = jnp.where(warm, jax.random.uniform(key_act, (n, 1), minval=-1.0, maxval=1.0), chosen)
        action = self.noise(action, jax.random.fold_in(key_act, 1))
        obs, env_states, reward, terminated, _, terminal_obs = self.steps.step(key_env, state.env_states, action)
        rows = (state.size + jnp.arange(n)) % self.capacity
        transition = {"obs": state.obs, "action": action, "reward": reward, "next_obs": terminal_obs, "terminated": terminated.astype(reward.dtype)}
        buffer = {name: values.at[rows].set(transition[name]) for name, values in state.buffer.items()}
        stats = update_stats(state.stats, obs) if s.normalize_obs else state.stats
        state = state._replace(buffer=buffer, size=jnp.minimum(state.size + n, self.capacity), env_states=env_states, obs=obs, stats=stats, key=key)

        # Only the networks pass through the branch, so that the replay is never copied.
        nets = tuple(getattr(state, name) for name in self.NETS)

        def train(nets: tuple[Any, ...]) -> tuple[Any, ...]:
            return jax.lax.fori_loop(0, s.gradient_steps, lambda k, nets: self.update(nets, state, jax.random.fold_in(key_update, k)), nets)

        nets = jax.lax.cond((step + 1) * n > s.learning_starts, train, lambda nets: nets, nets)
        return state._replace(**dict(zip(self.NETS, nets)))

    def advance(self, state: Any, start: Any, count: Any) -> Any:
        """``count`` vector steps from vector step ``start``.

        :param state: the run's state (one seed's; vmap over seeds with ``start``, ``count`` unbatched).
        :param start: the vector steps done.
        :param count: the vector steps to do.
        """
        return jax.lax.fori_loop(start, start + count, self.iteration, state)
