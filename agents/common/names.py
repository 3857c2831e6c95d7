"""The agents' names, in a module that imports nothing, so that the command line's ``--help`` and
argument errors need neither NumPy nor torch (:mod:`agents.common.config` re-exports them)."""

#: The algorithms ``backlash train`` runs.
ALGOS = ("ppo", "sac", "td3", "ppo_lstm")
#: The algorithms the compiled path trains (``backlash train --backend jax``, :mod:`agents.compiled`).
COMPILED_ALGOS = ("sac", "ppo", "td3")
#: Residual agents by name -> the algorithm that trains them (on top of a baseline).
RESIDUAL_AGENTS = {"residual_sac": "sac", "residual_td3": "td3", "residual_ppo": "ppo"}
#: Agents learned by imitating a baseline (:mod:`agents.imitation`): name -> the teacher.
IMITATION_AGENTS = {"ampc": "nmpc"}
#: Every learned agent's name (``backlash list`` shows which are shipped for which task).
AGENT_NAMES = ALGOS + tuple(RESIDUAL_AGENTS) + tuple(IMITATION_AGENTS)
#: The namespace of the package's env ids, which the command line and :func:`agents.load_pretrained` let one leave out.
NAMESPACE = "backlash_envs"


def full_env_id(value: str) -> str:
    """An env id as typed: the package's own ids may leave out their namespace (``Example1-v1``).

    :param value: the id.
    """
    return value if "/" in value else f"{NAMESPACE}/{value}"


#: Supervised agents (:mod:`agents.methods.simplex`): name -> the shipped agents that drive under a fallback controller.
SUPERVISED_AGENTS = {"simplex_sac": "sac"}
