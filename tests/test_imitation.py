"""``ampc`` (agents.imitation): nmpc's estimator and inverse with a learned planner, DAgger's teacher,
training, the model folder and its loading, and the command line's refusals."""

from __future__ import annotations

import copy
import json

import gymnasium as gym
import numpy as np
import pytest

import backlash_envs  # noqa: F401
from agents.imitation.dagger import Shadowed, make_teacher, task_settings, train_ampc, train_ampc_grid
from agents.imitation.network import Network, features
from agents.imitation.policy import ACTIVITY_MARGIN, DEADBANDS, LoadedApproximateMPC, load_ampc, make_ampc
from backlash_envs.rollout import run_batch
from backlash_envs.suites import make_suite
from baselines import make_policy

pytest.importorskip("casadi")

EXAMPLE = "backlash_envs/Example1-v1"
MOTOR = "backlash_envs/MotorArm-v1"


def small_network(width: int, seed: int = 0, gain: float = 0.3) -> Network:
    rng = np.random.default_rng(seed)
    return Network(
        [rng.normal(0.0, 0.3, (width, 16)), rng.normal(0.0, 0.3, (16, 1))],
        [rng.normal(0.0, 0.1, 16), np.zeros(1)],
        np.zeros(width),
        np.ones(width),
        gain,
    )


def batch(env_id: str, count: int = 4) -> tuple[object, list[int]]:
    suite = make_suite("validation", count)
    return gym.make_vec(env_id, num_envs=count, vectorization_mode="vector_entry_point", **suite.env_kwargs), list(suite.seeds)


def teacher(envs, learner, beta, seed=0, **kinds) -> Shadowed:
    return make_teacher(envs, learner, beta, np.random.default_rng(seed), **kinds)


def test_the_features_are_the_errors_states_reference_and_estimates():
    obs = {"yr": 0.5, "yr_d1": 1.0, "yr_d2": -0.5, "yr_d3": 0.25}
    x = np.array([[0.4], [1.5], [2.0]])
    row = features(obs, x, np.array([3.0]), np.array([-1.0]), 3)
    assert row.shape == (1, 11)
    np.testing.assert_allclose(row[0], [-0.1, 0.5, 0.4, 1.5, 2.0, 0.5, 1.0, -0.5, 0.25, 3.0, -1.0])
    assert features({"yr": 0.0, "yr_d1": 0.0}, np.zeros((1, 5)), np.zeros(5), np.zeros(5), 1).shape == (5, 6)


def test_a_network_reads_back_what_it_saved(tmp_path):
    network = small_network(7, gain=2.5)
    network.save(tmp_path / "n.npz")
    again = Network.read(tmp_path / "n.npz")
    inputs = np.random.default_rng(1).normal(size=(9, 7))
    np.testing.assert_array_equal(again(inputs), network(inputs))
    # tanh between the layers, none after the last; the output scaled.
    hidden = np.tanh(inputs @ network.weights[0] + network.biases[0])
    np.testing.assert_allclose(network(inputs), 2.5 * (hidden @ network.weights[1] + network.biases[1])[:, 0])


def test_the_learned_policy_is_nmpcs_inverse_of_the_estimate_plus_the_network():
    env = gym.make(EXAMPLE)
    network = small_network(9)
    policy = make_ampc(env, network)
    obs, _ = env.reset(seed=3)
    names = env.unwrapped.obs_names
    b = env.unwrapped.nominal_backlash
    entries = {name: float(obs[names.index(name)]) for name in names}
    x = np.array([[entries["x1"]], [entries["x2"]]])
    u_d = float(np.clip(network(features(entries, x, np.zeros(1), np.zeros(1), 2))[0], policy.u_low, policy.u_high))
    expected = u_d / b.m_r + b.b_r if u_d > 0.0 else u_d / b.m_l + b.b_l  # from u_hat = 0 at rest
    action, _ = policy.predict(obs)
    assert action.dtype == np.float32 and action[0] == np.float32(np.clip(expected, -50.0, 50.0))
    assert policy.adaptive_state()["u"][0] == pytest.approx(min(max(0.0, b.m_r * (action[0] - b.b_r)), b.m_l * (action[0] - b.b_l)), rel=1e-6)


def test_the_teacher_shadows_the_learner_without_changing_its_states():
    # beta = 0: the learner acts everywhere, the teacher only labels; the trajectory is the learner's alone.
    network = small_network(9)
    envs, seeds = batch(EXAMPLE)
    alone, _ = run_batch(envs, make_ampc(envs, network), seeds)
    shadowed = teacher(envs, network, 0.0)
    together, _ = run_batch(envs, shadowed, seeds)
    np.testing.assert_array_equal(together["v"], alone["v"])
    np.testing.assert_array_equal(together["e"], alone["e"])
    # Each label is nmpc's first planned output at that state, less the estimate: not the learner's.
    learned = np.stack([np.asarray(row) for row in shadowed.labels[:5]])
    assert np.abs(learned).max() > 0.0 and len(shadowed.inputs) == len(shadowed.labels)


@pytest.mark.slow
def test_a_teacher_left_every_period_is_nmpc_itself():
    envs, seeds = batch(EXAMPLE, 3)
    reference, _ = run_batch(envs, make_policy("nmpc", envs), seeds)
    mixed, _ = run_batch(envs, teacher(envs, small_network(9), 1.0), seeds)
    np.testing.assert_array_equal(mixed["v"], reference["v"])


@pytest.mark.slow
def test_training_writes_a_model_folder_that_every_path_loads(tmp_path, monkeypatch):
    out = tmp_path / "ampc" / "seed3"
    lines: list[str] = []
    metadata = train_ampc(EXAMPLE, 3, out, rounds=1, episodes=2, hidden=(8,), epochs=1, validation_count=2, log=lines.append)
    assert sorted(path.name for path in out.iterdir()) == ["metadata.json", "network.npz", "probe.json"]
    assert not (tmp_path / "ampc" / "seed3.partial").exists()
    assert len(lines) == 2 and "round 1: 8,000 samples" in lines[1]
    written = json.loads((out / "metadata.json").read_text())
    assert written["selected_round"] in (0, 1) and [point["samples"] for point in written["curve"]] == [4000, 8000]
    assert written == json.loads(json.dumps(metadata))
    # What every shipped agent carries: the training id, the selected validation point, the paper's metrics and their band.
    assert written["env_id"] == "backlash_envs/Example1Randomized-v1" and written["env_kwargs"] == {}
    assert written["selected"] == {"split": "validation", "round": written["selected_round"], **written["validation"]}
    assert written["evaluation"]["scenario"] == "paper" and set(written["evaluation_band"]) >= {"rmse_ss", "max_abs_ss"}
    # The inverse's deadband, chosen on the validation list by the stated rule, among every candidate's figures.
    choice = written["deadband_choice"]
    assert [c["deadband"] for c in choice["candidates"]] == list(DEADBANDS) and written["deadband"] in DEADBANDS
    bound = ACTIVITY_MARGIN * choice["scheme1_aw"]["tv_rate_median"]
    passing = [c["deadband"] for c in choice["candidates"] if c["diverged_rate"] == 0.0 and c["tv_rate_median"] <= bound]
    assert written["deadband"] == (passing[0] if passing else DEADBANDS[-1])
    from agents.common.fingerprint import probe_error, read_probe

    assert probe_error(load_ampc(out), read_probe(out)) == 0.0
    from agents.common.loading import load_agent

    agent = load_agent(out)
    env = gym.make(EXAMPLE)
    obs, _ = env.reset(seed=5)
    single, _ = agent.predict(obs)
    envs = gym.make_vec(EXAMPLE, num_envs=2, vectorization_mode="vector_entry_point")
    observations, _ = envs.reset(seed=[5, 6])
    batched, _ = agent.predict(observations)
    assert single.shape == (1,) and batched.shape == (2, 1)
    assert batched[0, 0] == single[0]
    # A second grid over the same folder skips the finished seed.
    results = train_ampc_grid(EXAMPLE, [3], tmp_path / "ampc", hyperparams=write_settings(tmp_path))
    assert results == [{"seed": 3, "out": str(out), "skipped": True, "wall_time_s": 0.0}]


def write_settings(tmp_path):
    path = tmp_path / "ampc.yml"
    path.write_text(f"{EXAMPLE}:\n  rounds: 0\n  episodes: 2\n  beta: 0.5\n  hidden: [8]\n  epochs: 1\n")
    return path


def test_the_settings_file_is_checked(tmp_path):
    assert task_settings("backlash_envs/MotorArmRandomized-v1")["hidden"] == (128, 128)
    path = tmp_path / "bad.yml"
    path.write_text(f"{EXAMPLE}:\n  rounds: 1\n  speed: 3\n")
    with pytest.raises(ValueError, match=r"unknown ampc settings \['speed'\]"):
        task_settings(EXAMPLE, path)
    with pytest.raises(ValueError, match="sets no ampc up for backlash_envs/MotorArm-v1"):
        task_settings(MOTOR, write_settings(tmp_path))


def test_the_command_line_refuses_what_only_sb3_takes(capsys):
    from agents.cli import main

    for flags in (["--timesteps", "10"], ["--backend", "jax"], ["--residual", "scheme1_aw"]):
        with pytest.raises(SystemExit) as stop:
            main(["train", "--algo", "ampc", "--env", "Example1Randomized-v1", *flags])
        assert stop.value.code == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and f"{flags[0]}: not taken by --algo ampc" in err[0]


def test_a_folder_without_a_network_is_refused(tmp_path):
    with pytest.raises(FileNotFoundError, match="holds no network.npz"):
        load_ampc(tmp_path)


def test_the_command_ablation_imitates_nmpcs_commands_from_the_observation():
    envs, seeds = batch(EXAMPLE, 3)
    reference, _ = run_batch(envs, make_policy("nmpc", envs), seeds)
    shadow = teacher(envs, None, 1.0, inputs="observation", output="command")
    mixed, _ = run_batch(envs, shadow, seeds)
    np.testing.assert_array_equal(mixed["v"], reference["v"])
    # The labels are nmpc's commands themselves, and the inputs end with v_prev.
    np.testing.assert_allclose(np.stack(shadow.labels)[:10], reference["v"][1:11], rtol=1e-6)
    assert np.stack(shadow.inputs).shape[-1] == 8
    # The learned command is the network's output from the observation, clipped to v_max.
    network = copy.copy(small_network(8, gain=80.0))
    network.inputs, network.output = "observation", "command"
    env = gym.make(EXAMPLE)
    policy = make_ampc(env, network)
    obs, _ = env.reset(seed=2)
    entries = {name: float(obs[i]) for i, name in enumerate(env.unwrapped.obs_names)}
    x = np.array([[entries["x1"]], [entries["x2"]]])
    expected = np.clip(network(features(entries, x, np.zeros(1), np.zeros(1), 2, "observation"))[0], -50.0, 50.0)
    assert policy.predict(obs)[0][0] == np.float32(expected)


def test_a_network_acts_only_at_the_period_it_was_trained_at():
    with pytest.raises(ValueError, match=r"dt: this ampc network was trained at dt = 0.01 s .* dt = 0.001"):
        make_ampc(gym.make(EXAMPLE, dt=1e-3), small_network(9))


@pytest.mark.parametrize(
    ("setting", "value", "message"),
    [
        ("rounds", -1, "rounds must be an integer >= 0"),
        ("episodes", 0, "episodes must be an integer >= 1"),
        ("beta", 1.5, r"beta must be a number in \[0, 1\]"),
        ("hidden", (), "hidden must list one or more layer widths"),
        ("inputs", "history", "inputs must be one of estimates, observation"),
        ("output", "torque", "output must be one of plan, command"),
    ],
)
def test_a_setting_out_of_range_is_refused_by_name(tmp_path, setting, value, message):
    with pytest.raises(ValueError, match=message):
        train_ampc(EXAMPLE, 0, tmp_path / "never", **{setting: value})
    assert not any(tmp_path.iterdir())


def test_the_policy_built_for_an_env_follows_its_episodes_in_a_hand_written_loop(tmp_path):
    network = small_network(9)
    env = gym.make(EXAMPLE)
    loaded = LoadedApproximateMPC(network, EXAMPLE, {})
    follower = loaded.for_env(env)

    def episode(policy, seed, steps=30):
        obs, _ = env.reset(seed=seed)
        actions = []
        for _ in range(steps):
            action, _ = policy.predict(obs)
            actions.append(float(action[0]))
            obs, *_ = env.step(action)
        return actions

    episode(follower, 1)
    second = episode(follower, 2)
    assert second == episode(make_ampc(env, network), 2)  # afresh at the new episode
    loaded.predict(env.reset(seed=1)[0])
    loaded.reset()
    assert episode(loaded, 2)[:1] == second[:1]


@pytest.mark.parametrize("env_id", [EXAMPLE, MOTOR])
def test_one_observation_on_floats_gives_the_batched_paths_actions(env_id):
    network = small_network(2 * gym.make(env_id).unwrapped.plant.n + 5, seed=4, gain=0.05)
    env = gym.make(env_id)
    envs = gym.make_vec(env_id, num_envs=1, vectorization_mode="vector_entry_point")
    one, batched = make_ampc(env, network), make_ampc(envs, network)
    obs, _ = env.reset(seed=8)
    rows, _ = envs.reset(seed=[8])
    for _ in range(300):
        action, _ = one.predict(obs)
        actions, _ = batched.predict(rows)
        assert action.shape == (1,) and action[0] == actions[0, 0]
        obs, _, terminated, _, _ = env.step(action)
        rows, *_ = envs.step(actions)
        if terminated:
            break
    np.testing.assert_array_equal(one.adaptive_state()["d"], batched.adaptive_state()["d"][:, 0])


def test_the_deadband_holds_the_command_in_the_gap_while_the_plan_moves_less():
    # A network that asks for a small rise of the output: without a deadband the command jumps across
    # the gap to the rising edge; with one wider than the rise, it stays where it was (0, at rest).
    network = Network([np.zeros((9, 1))], [np.array([1.0])], np.zeros(9), np.ones(9), 0.01)
    env = gym.make(EXAMPLE)
    obs, _ = env.reset(seed=0)
    b = env.unwrapped.nominal_backlash
    assert make_ampc(env, network).predict(obs)[0][0] == np.float32(0.01 / b.m_r + b.b_r)
    assert make_ampc(env, network, deadband=0.1).predict(obs)[0][0] == 0.0
    loaded = LoadedApproximateMPC(network, EXAMPLE, {"deadband": 0.1})
    assert loaded.predict(obs)[0][0] == 0.0 and loaded.for_env(env).constants.deadband == 0.1


def test_the_fast_path_keeps_the_base_classs_checks_and_units():
    network = small_network(9)
    env = gym.make(EXAMPLE)
    policy = make_ampc(env, network)
    obs, _ = env.reset(seed=1)
    first, _ = policy.predict(obs)
    with pytest.raises(ValueError, match="observation must be finite"):
        policy.predict(np.full_like(obs, np.nan))
    with pytest.raises(ValueError, match=r"observation must have shape \(7,\)"):
        policy.predict(obs[:3])
    # An env that takes actions in [-1, 1]: the same command, scaled, on every call after the first too.
    scaled_env = gym.wrappers.RescaleAction(gym.make(EXAMPLE), np.float32(-1.0), np.float32(1.0))
    scaled = make_ampc(scaled_env, network)
    plain = make_ampc(env, network)
    for _ in range(3):
        a, _ = scaled.predict(obs)
        b, _ = plain.predict(obs)
        assert a.dtype == np.float64 and a[0] == pytest.approx(float(b[0]) / 50.0, rel=1e-12)
    assert first.dtype == np.float32


def test_backlash_train_runs_a_grid_of_ampc_and_skips_what_is_there(tmp_path, capsys):
    from agents.cli import main

    settings = write_settings(tmp_path)
    command = [
        "train",
        "--algo",
        "ampc",
        "--env",
        "Example1Randomized-v1",
        "--seeds",
        "5",
        "--out",
        str(tmp_path / "grid"),
        "--hyperparams",
        str(settings),
    ]
    assert main(command) == 0
    assert f"seed 5: {tmp_path / 'grid' / 'seed5'} (trained in " in capsys.readouterr().out
    metadata = json.loads((tmp_path / "grid" / "seed5" / "metadata.json").read_text())
    assert metadata["settings"]["rounds"] == 0 and metadata["seed"] == 5
    assert main(command) == 0
    assert "(already there, skipped)" in capsys.readouterr().out
