import pytest

from agents.config import ALGOS, load_config
from backlash_envs.registration import ENV_IDS


@pytest.mark.parametrize("algo", ALGOS)
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_committed_hyperparameters_load_for_every_env(algo, env_id):
    config = load_config(algo, env_id)
    assert config.n_timesteps > 0 and config.policy == "MlpPolicy"
    assert config.normalize == {"norm_obs": True, "norm_reward": False}
    assert isinstance(config.algo_kwargs["policy_kwargs"], dict)


def test_unknown_names_list_the_valid_ones():
    with pytest.raises(ValueError, match="ppo, sac, td3"):
        load_config("dqn", ENV_IDS[0])
    with pytest.raises(ValueError, match="Example1-v0"):
        load_config("ppo", "Pendulum-v1")
