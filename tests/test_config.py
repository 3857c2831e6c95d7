import pytest

from agents.common.config import ALGOS, RESIDUAL_AGENTS, load_config
from backlash_envs.registration import RANDOMIZED_IDS


@pytest.mark.parametrize("algo", ALGOS)
@pytest.mark.parametrize("env_id", list(RANDOMIZED_IDS))
def test_committed_hyperparameters_load_for_every_training_id_with_the_default_reward(algo, env_id):
    config = load_config(algo, env_id)
    assert config.n_timesteps > 0 and config.policy == ("MlpLstmPolicy" if algo == "ppo_lstm" else "MlpPolicy")
    # Observations are normalised; PPO (and its recurrent version) also scales its rewards for learning (VecNormalize's
    # norm_reward), which leaves the task's reward, and what it scores, unchanged.
    assert config.normalize == {"norm_obs": True, "norm_reward": algo in ("ppo", "ppo_lstm")}
    assert isinstance(config.algo_kwargs["policy_kwargs"], dict)
    assert config.env_kwargs == {} and config.residual is None  # the benchmark's reward: no overrides


@pytest.mark.parametrize("name", list(RESIDUAL_AGENTS))
@pytest.mark.parametrize("env_id", list(RANDOMIZED_IDS))
def test_residual_hyperparameters_name_their_base(name, env_id):
    config = load_config(RESIDUAL_AGENTS[name], env_id, residual="scheme1_aw")
    assert config.residual == "scheme1_aw" and 0.0 < config.residual_scale <= 25.0
    # Observation keywords only (the residual SAC sees a history): every agent trains on the benchmark's reward.
    assert set(config.env_kwargs) <= {"history"}
    assert load_config(RESIDUAL_AGENTS[name], env_id, residual="pid", residual_scale=4.0).residual_scale == 4.0


def test_unknown_names_list_the_valid_ones():
    with pytest.raises(ValueError, match="ppo, sac, td3"):
        load_config("dqn", "backlash_envs/Example1Randomized-v1")
    with pytest.raises(ValueError, match="Example1-v1"):
        load_config("ppo", "Pendulum-v1")
    with pytest.raises(ValueError, match="residual_scale"):
        load_config("sac", "backlash_envs/Example1Randomized-v1", residual="pid", residual_scale=-1.0)


def test_each_training_path_refuses_what_its_table_entry_does_not_train():
    from agents.common.backends import BACKENDS, check_backend
    from agents.common.names import ALGOS

    assert [name for name, path in BACKENDS.items() if path.compiled] == ["jax"]
    assert [name for name, path in BACKENDS.items() if path.jax_model] == ["sbx"]
    for name, path in BACKENDS.items():
        for algo in ALGOS:
            if algo in path.algos:
                assert check_backend(name, algo, {}) == name
                for option in path.options:
                    with pytest.raises(ValueError, match=rf"^backend {name} has no {option} here \({algo} with {option}\)"):
                        check_backend(name, algo, {option: 1})
            else:
                with pytest.raises(ValueError, match=rf"^backend {name} trains .*, not '{algo}'; use --backend sb3$"):
                    check_backend(name, algo, {})
    with pytest.raises(ValueError, match="backend"):
        check_backend("torch", "ppo", {})
