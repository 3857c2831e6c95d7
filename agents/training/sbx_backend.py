"""Training on JAX: SBX (Stable-Baselines-Jax), SB3's algorithms with jitted updates, behind the same
``backlash train``; what ships is still SB3's (torch) model file.

SBX keeps SB3's API and loop (its ``VecEnv``, ``VecNormalize``, callbacks, replay and rollout
buffers), so the validation, the checkpoints and the model selection of :mod:`agents.training.train`
run unchanged; only the networks' updates are compiled (SAC's gradient steps run in one jitted
loop). It was chosen over a hand-written jitted trainer (rejax, PureJaxRL) because those need the
env inside the jitted program, which ours (NumPy) is not, and over ``torch.compile``, which does
not remove SB3's per-step Python. The model a run writes is the SB3 model of the same algorithm
and networks with the trained weights copied in (:class:`TorchTwin`), so ``load_pretrained``,
the fingerprints and every evaluation read it as before, with torch alone, and nothing in it is a
pickle. A checkpoint adds the JAX training state (networks, optimisers, target networks, random
keys) as Flax's msgpack bytes: data, not a pickle.
"""

from __future__ import annotations

import re
import signal
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

#: The checkpoint's file of the JAX training state.
JAX_STATE_FILE = "jax_state.msgpack"
#: The JAX training state's parts, as (owner, attribute); ``""`` is the algorithm, ``policy`` its policy.
_STATE_PARTS = (
    ("policy", "actor_state"),
    ("policy", "qf_state"),
    ("policy", "vf_state"),
    ("", "ent_coef_state"),
    ("", "key"),
    ("policy", "key"),
    ("policy", "noise_key"),
)


@contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back for the block; one that came is delivered as it ends.

    jaxlib's import aborts the process (``Fatal Python error``) when a signal's exception is raised
    inside it: the import of SBX and JAX runs with them held back. Python's handlers are swapped for
    ones that take note (a signal mask would not do: another thread may take the signal).
    """
    caught: list[int] = []
    kept = [sig for sig in (signal.SIGINT, signal.SIGTERM) if signal.getsignal(sig) != signal.SIG_IGN]
    previous = {sig: signal.signal(sig, lambda signum, frame: caught.append(signum)) for sig in kept}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for signum in dict.fromkeys(caught):
            signal.raise_signal(signum)


def jax_class(algo: str) -> Any:
    """SBX's class of ``algo``.

    :param algo: one of the algorithms SBX trains here (:data:`agents.common.backends.BACKENDS`' ``sbx``).
    :raises ImportError: in one line, saying how to install SBX, if it is not installed.
    """
    try:
        with signals_deferred():
            import sbx
    except ImportError as error:
        raise ImportError(f"backend sbx needs SBX and JAX: pip install 'backlash-envs[jax]' (or train with --backend sb3): {error}") from None
    return {"sac": sbx.SAC, "ppo": sbx.PPO}[algo]


def is_jax_model(model: Any) -> bool:
    """Whether ``model`` is an SBX (JAX) model.

    :param model: an SB3 or SBX model.
    """
    return type(model).__module__.startswith("sbx.")


class TorchTwin:
    """The SB3 (torch) model a JAX model ships as: the same algorithm, spaces and networks, with the
    JAX model's weights copied in by :meth:`update`. Built once per run; no buffer of its own.

    :param model_class: the SB3 class (``SAC`` or ``PPO``).
    :param policy: the policy's alias (``MlpPolicy``).
    :param venv: the run's training ``VecEnv`` (for the spaces).
    :param algo_kwargs: the run's keywords (the networks' ``policy_kwargs`` among them).
    """

    def __init__(self, model_class: Any, policy: str, venv: Any, algo_kwargs: dict[str, Any]) -> None:
        kwargs = {key: value for key, value in algo_kwargs.items() if key in ("policy_kwargs", "gamma", "learning_rate")}
        if "buffer_size" in _keywords(model_class):
            kwargs["buffer_size"] = 1
        self.model = model_class(policy, venv, device="cpu", verbose=0, **kwargs)

    def update(self, jax_model: Any) -> Any:
        """Copy the JAX model's weights into the twin and return it.

        :param jax_model: the SBX model in training.
        :raises ValueError: if the two networks' layers do not match.
        """
        import torch

        policy = self.model.policy
        with torch.no_grad():
            if hasattr(policy, "critic"):  # SAC
                _copy_dense(jax_model.policy.actor_state.params, _linears(policy.actor.latent_pi) + [policy.actor.mu, policy.actor.log_std])
                critics = jax_model.policy.qf_state
                for index, (online, target) in enumerate(zip(policy.critic.q_networks, policy.critic_target.q_networks)):
                    _copy_dense(critics.params, _linears(online), index)
                    _copy_dense(critics.target_params, _linears(target), index)
                log_ent = getattr(jax_model.ent_coef_state, "params", {}).get("log_ent_coef")
                if log_ent is not None and getattr(self.model, "log_ent_coef", None) is not None:
                    self.model.log_ent_coef.copy_(torch.tensor(np.array(log_ent, dtype=np.float32)).reshape(self.model.log_ent_coef.shape))
            else:  # PPO
                actor = jax_model.policy.actor_state.params
                _copy_dense(actor, _linears(policy.mlp_extractor.policy_net) + [policy.action_net])
                policy.log_std.copy_(torch.tensor(np.array(actor["params"]["log_std"], dtype=np.float32)))
                _copy_dense(jax_model.policy.vf_state.params, _linears(policy.mlp_extractor.value_net) + [policy.value_net])
        self.model.num_timesteps = jax_model.num_timesteps
        return self.model


def zero_jax_residual(model: Any) -> None:
    """Set the JAX actor's mean layer to zero (:func:`agents.methods.residual.zero_residual`'s JAX half):
    the untrained residual policy is exactly its base.

    :param model: an SBX SAC or PPO model.
    """
    import jax.numpy as jnp

    state = model.policy.actor_state
    params = state.params["params"]
    dense = _dense_names(params)
    # SAC's actor ends with the mean and the log-std layers; PPO's with the mean alone.
    mean = dense[-2] if hasattr(model.policy, "qf_state") else dense[-1]
    zeroed = {**params, mean: {name: jnp.zeros_like(value) for name, value in params[mean].items()}}
    model.policy.actor_state = state.replace(params={**state.params, "params": zeroed})


def save_jax_state(model: Any, folder: Path) -> None:
    """Write the JAX training state into a checkpoint folder (:data:`JAX_STATE_FILE`, msgpack).

    :param model: the SBX model.
    :param folder: the checkpoint's folder.
    """
    from flax import serialization

    (Path(folder) / JAX_STATE_FILE).write_bytes(serialization.to_bytes(_state(model)))


def restore_jax_state(model: Any, folder: Path) -> None:
    """Put a freshly built SBX model's training state where the checkpoint left it.

    :param model: the SBX model, built as at the run's start.
    :param folder: the checkpoint's folder.
    :raises ValueError: if the checkpoint holds no JAX state.
    """
    from flax import serialization

    path = Path(folder) / JAX_STATE_FILE
    if not path.is_file():
        raise ValueError(f"{path} is missing: the checkpoint is not of a JAX run")
    restored = serialization.from_bytes(_state(model), path.read_bytes())
    for (owner, name), value in zip(_parts(model), restored.values()):
        setattr(model.policy if owner == "policy" else model, name, value)


def _parts(model: Any) -> list[tuple[str, str]]:
    return [(owner, name) for owner, name in _STATE_PARTS if hasattr(model.policy if owner == "policy" else model, name)]


def _state(model: Any) -> dict[str, Any]:
    return {f"{owner or 'algo'}.{name}": getattr(model.policy if owner == "policy" else model, name) for owner, name in _parts(model)}


def _keywords(model_class: Any) -> set[str]:
    import inspect

    return {name for cls in model_class.__mro__ if "__init__" in vars(cls) for name in inspect.signature(cls.__init__).parameters}


def _linears(sequential: Any) -> list[Any]:
    import torch

    return [module for module in sequential if isinstance(module, torch.nn.Linear)]


def _dense_names(params: dict[str, Any]) -> list[str]:
    return sorted((name for name in params if re.fullmatch(r"Dense_\d+", name)), key=lambda name: int(name.split("_")[1]))


def _copy_dense(variables: Any, linears: list[Any], index: int | None = None) -> None:
    # Flax's Dense keeps kernel (in, out), torch's Linear weight (out, in); vmapped critics carry a leading critic axis.
    import torch

    params = variables["params"]
    if index is not None:
        (params,) = (value for name, value in params.items() if name.startswith("Vmap"))
    names = _dense_names(params)
    if len(names) != len(linears):
        raise ValueError(f"the JAX network has {len(names)} dense layers, the torch one {len(linears)}: not the same architecture")
    for name, linear in zip(names, linears):
        kernel, bias = np.asarray(params[name]["kernel"]), np.asarray(params[name]["bias"])
        if index is not None:
            kernel, bias = kernel[index], bias[index]
        if kernel.T.shape != tuple(linear.weight.shape):
            raise ValueError(f"layer {name}: JAX kernel {kernel.shape} does not fit torch weight {tuple(linear.weight.shape)}")
        linear.weight.copy_(torch.as_tensor(kernel.T.astype(np.float32)))
        linear.bias.copy_(torch.as_tensor(bias.astype(np.float32)))
