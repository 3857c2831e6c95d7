"""The nonlinear MPC baseline, the delay predictor and the told controllers (``<name>_told``)."""

import sys

import gymnasium as gym
import numpy as np
import pytest

import backlash_envs  # noqa: F401
from backlash_envs.plants import MotorArm
from baselines import make_policy
from baselines.constants import NMPCConstants
from baselines.nmpc import MappedCall, box_gauss_newton_step, reference_ahead, step_function

TASKS = ["backlash_envs/Example1-v1", "backlash_envs/RobotArm-v1", "backlash_envs/MotorArm-v1"]


def closed_loop(env, policy, steps):
    obs, _ = env.reset(seed=0)
    errors, index = [], env.unwrapped.obs_names.index("e")
    for _ in range(steps):
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, _ = env.step(action)
        errors.append(float(obs[index]))
        if terminated or truncated:
            return np.array(errors), terminated
    return np.array(errors), False


@pytest.mark.parametrize("task", TASKS)
def test_nmpc_tracks_each_task_through_the_backlash(task):
    env = gym.make(task, duration=8.0)
    errors, diverged = closed_loop(env, make_policy("nmpc", env), 800)
    assert not diverged
    # The paper's 0.02 band, after the start; the scheme's own steady errors are 0.002-0.01.
    assert np.sqrt(np.mean(errors[400:] ** 2)) < 0.005


@pytest.mark.parametrize(("dt", "horizon", "r_du"), [(0.01, 15, 0.01), (0.005, 30, 0.04), (0.02, 8, 0.0025)])
def test_the_mpc_presets_look_as_far_ahead_in_seconds_at_any_period(dt, horizon, r_du):
    env = gym.make("backlash_envs/RobotArm-v1", dt=dt)
    for name in ("nmpc", "adaptive_nmpc"):
        constants = make_policy(name, env).constants
        assert constants.horizon == horizon and constants.r_du == pytest.approx(r_du, rel=1e-12)
    # What the user gives stays as given.
    given = make_policy("nmpc", env, horizon=12, r_du=0.5).constants
    assert (given.horizon, given.r_du) == (12, 0.5)


def test_nmpc_at_half_the_period_tracks_as_at_the_benchmarks():
    env = gym.make("backlash_envs/RobotArm-v1", duration=8.0, dt=0.005)
    errors, diverged = closed_loop(env, make_policy("nmpc", env), 1600)
    assert not diverged and np.sqrt(np.mean(errors[800:] ** 2)) < 0.005


@pytest.mark.parametrize(
    ("env_id", "name", "rtol"),
    [
        ("backlash_envs/RobotArmRandomized-v1", "nmpc", 1e-4),
        # The drive's MPCs (baselines.drive_mpc): the motor measured only, the load estimated.
        ("backlash_envs/TwoMassDriveRandomized-v1", "nmpc", 1e-6),
        ("backlash_envs/TwoMassDriveRandomized-v1", "adaptive_nmpc", 1e-6),
    ],
)
def test_nmpc_acts_the_same_on_a_single_env_and_a_batch(env_id, name, rtol):
    single = gym.make(env_id)
    batch = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
    one, many = make_policy(name, single), make_policy(name, batch)
    assert one.constants == many.constants and one.required_entries() == many.required_entries()
    obs, _ = batch.reset(seed=[5, 6, 7])
    first, _ = single.reset(seed=5)
    assert np.array_equal(first, obs[0])
    for _ in range(60):
        actions, _ = many.predict(obs)
        action, _ = one.predict(first)
        assert abs(float(action[0]) - float(actions[0, 0])) <= rtol * max(1.0, abs(float(action[0])))
        obs, *_ = batch.step(actions)
        first, *_ = single.step(actions[0])


@pytest.mark.parametrize("rows", [1, 3])
@pytest.mark.parametrize("estimated", [False, True])
def test_the_buffered_call_gives_casadis_own_call_bit_for_bit(rows, estimated):
    plant = MotorArm()
    names = ("J", "R") if estimated else ()
    function = step_function(plant, 0.01, 2, names, sensitivities=estimated)
    mapped = function if rows == 1 else function.map(rows)
    rng = np.random.default_rng(rows)
    inputs = [rng.normal(size=mapped.size_in(i)) for i in range(mapped.n_in())]
    if estimated:
        inputs[2] = 1.0 + 0.1 * inputs[2]  # coefficients near the nominal
    call = MappedCall(function)
    first = call(*inputs)
    expected = [np.asarray(output) for output in mapped(*inputs)]
    assert len(first) == len(expected) == mapped.n_out()
    assert all(np.array_equal(a, b) and a.shape == b.shape for a, b in zip(first, expected))
    # Each call's outputs are its own: the next call writes into the buffers, not into them.
    call(*(np.zeros_like(item) for item in inputs))
    assert all(np.array_equal(a, b) for a, b in zip(first, expected))


def test_the_box_gauss_newton_step_solves_least_squares_within_bounds():
    rng = np.random.default_rng(0)
    jacobian, r, plan = rng.normal(size=(4, 12, 5)), rng.normal(size=(4, 12)), np.zeros((4, 5))
    free = box_gauss_newton_step(r, jacobian, plan, -1e9, 1e9)
    for row in range(4):
        expected = np.linalg.lstsq(jacobian[row], -r[row], rcond=None)[0]
        assert np.allclose(free[row], expected)
    boxed = box_gauss_newton_step(r, jacobian, plan, -0.1, 0.1)
    assert np.all(np.abs(boxed) <= 0.1 + 1e-12)

    def cost(step):
        return np.sum((r + np.einsum("bmi,bi->bm", jacobian, step)) ** 2, axis=1)

    assert np.all(cost(boxed) <= cost(np.clip(free, -0.1, 0.1)) + 1e-9)


def test_the_box_step_solves_again_only_the_rows_that_cross_a_bound_each_as_alone():
    rng = np.random.default_rng(3)
    jacobian, r, plan = rng.normal(size=(6, 12, 5)), rng.normal(size=(6, 12)), np.zeros((6, 5))
    free = box_gauss_newton_step(r, jacobian, plan, -1e9, 1e9)
    high = np.sort(np.abs(free).max(axis=1))[2]  # three rows cross the box's bound, three stay inside it
    boxed = box_gauss_newton_step(r, jacobian, plan, -high, high)
    inside = np.abs(free).max(axis=1) <= high
    assert inside.sum() == 3
    np.testing.assert_array_equal(boxed[inside], free[inside])  # the unconstrained step, bit for bit
    assert np.all(np.abs(boxed) <= high) and not np.array_equal(boxed[~inside], free[~inside])
    for row in range(6):
        np.testing.assert_array_equal(boxed[row], box_gauss_newton_step(r[[row]], jacobian[[row]], plan[[row]], -high, high)[0])


@pytest.mark.parametrize("beyond", [False, True])
def test_the_horizons_jacobian_is_its_residuals_derivative_with_the_state_bounds_block_where_a_plan_crosses_it(beyond):
    from baselines.nmpc import STATE_MARGIN, HorizonModel

    plant, steps = MotorArm(), 6
    x_limit = 0.35 / STATE_MARGIN if beyond else 100.0  # the link at 0.3 rad starts near the bound or far from it
    model = HorizonModel(plant, 0.01, 1, NMPCConstants(horizon=steps), x_limit)
    rng = np.random.default_rng(4)
    x0, u_prev, d = np.array([[0.3, -0.3], [2.0, -2.0], [0.5, 0.0]]), np.array([0.1, -0.2]), np.array([0.0, 0.05])
    reference, plan = 0.1 * rng.normal(size=(2 * steps, 2)), 5.0 * rng.normal(size=(steps, 2))
    r, jacobian = model(x0, u_prev, d, reference, plan)
    assert r.shape == (2, steps * (3 + plant.n * beyond)) and jacobian.shape == (*r.shape, steps)
    for k in range(steps):
        nudge = np.zeros_like(plan)
        nudge[k] = 1e-6
        ahead, _ = model(x0, u_prev, d, reference, plan + nudge)
        back, _ = model(x0, u_prev, d, reference, plan - nudge)
        np.testing.assert_allclose((ahead - back) / 2e-6, jacobian[:, :, k], rtol=1e-4, atol=1e-3)
    if beyond:  # the block holds the penalty where a state crosses
        assert np.abs(r[:, 3 * steps :]).max() > 0.0 and np.abs(jacobian[:, 3 * steps :]).max() > 0.0


def test_the_reference_ahead_is_taylors():
    position, rate = reference_ahead([np.sin(1.0), np.cos(1.0), -np.sin(1.0)], 3, 0.01)
    tau = 0.01 * np.arange(1, 4)
    assert np.allclose(position[:, 0], np.sin(1.0) + tau * np.cos(1.0) - tau**2 / 2 * np.sin(1.0))
    assert np.allclose(rate[:, 0], np.cos(1.0) - tau * np.sin(1.0))


@pytest.mark.parametrize(
    ("keywords", "message"),
    [
        ({"horizon": 1}, "horizon must be an integer >= 2"),
        ({"horizon": 2.5}, "horizon must be an integer"),
        ({"q_e": 0.0}, "q_e must be > 0"),
        ({"q_v": -1.0}, "q_v must be >= 0"),
        ({"d_gain": 1.5}, r"d_gain must be in \(0, 1\]"),
        ({"iterations": 0}, "iterations must be an integer >= 1"),
    ],
)
def test_bad_nmpc_constants_are_refused_by_name(keywords, message):
    with pytest.raises(ValueError, match=message):
        NMPCConstants(**keywords)


def test_nmpc_without_casadi_says_how_to_install_it(monkeypatch):
    from baselines import nmpc

    monkeypatch.setattr(nmpc, "_STEP_FUNCTIONS", {})
    monkeypatch.setitem(sys.modules, "casadi", None)
    with pytest.raises(ImportError, match=r"pip install 'backlash-envs\[mpc\]'"):
        make_policy("nmpc", gym.make("backlash_envs/Example1-v1"))


def test_default_policies_leave_out_what_is_not_installed(monkeypatch, capsys):
    from agents.evaluation import jobs
    from baselines import factory

    monkeypatch.setattr(factory, "is_available", lambda name: name not in factory.OPTIONAL)
    names = jobs.default_policies(["backlash_envs/Example1-v1"])
    assert "nmpc" not in names and "nmpc_told" not in names and "scheme1_aw" in names
    assert "pip install 'backlash-envs[mpc]'" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["scheme1_aw", "nmpc"])
def test_a_controller_told_the_delay_tracks_better_than_untold(name):
    env = gym.make("backlash_envs/RobotArm-v1", input_delay=2, duration=8.0)
    untold, _ = closed_loop(env, make_policy(name, env), 800)
    told, diverged = closed_loop(env, make_policy(name, env, delay=2), 800)
    assert not diverged
    # The untold one fails or shakes; told, it is within a few times its own delay-free error.
    assert np.sqrt(np.mean(told[400:] ** 2)) < 0.5 * np.sqrt(np.mean(untold[400:] ** 2))
    same = make_policy(f"{name}_told", env)
    assert closed_loop(env, same, 300)[0].tolist() == closed_loop(env, make_policy(name, env, delay=2), 300)[0].tolist()


@pytest.mark.parametrize(("env_id", "delay"), [("backlash_envs/RobotArm-v1", 2), ("backlash_envs/MotorArm-v1", 3)])
def test_the_predictor_lands_on_the_plants_state_when_its_model_is_the_plant(env_id, delay, monkeypatch):
    from baselines.delay_predictor import DelayPredictor

    landings = []
    landing = DelayPredictor.landing

    def recording(self, obs, state, xp):
        before = {key: list(value) for key, value in state.items()}
        x = landing(self, obs, state, xp)
        assert {key: list(value) for key, value in state.items()} == before  # the prediction changes no state
        landings.append(list(x))
        return x

    monkeypatch.setattr(DelayPredictor, "landing", recording)
    env = gym.make(env_id, input_delay=delay, duration=3.0)  # the nominal plant and backlash: the model is exact
    policy, (obs, info) = make_policy("scheme1_aw_told", env), env.reset(seed=0)
    reached = [info["x"]]
    for _ in range(250):
        obs, *_, info = env.step(policy.predict(obs)[0])
        reached.append(info["x"])
    # The prediction made at step j is the state at step j + delay, up to the observation's float32 rounding.
    assert len(landings) == 250
    np.testing.assert_allclose(np.array(landings[: 251 - delay]), np.array(reached[delay:]), rtol=0, atol=1e-6)
    assert np.ptp(np.array(reached)[:, 0]) > 0.5  # the arm moved: the line's commands mattered


@pytest.mark.parametrize(("env_id", "delay", "seed"), [("backlash_envs/RobotArmRandomized-v1", 2, 3), ("backlash_envs/Example1Randomized-v1", 4, 11)])
def test_the_corrected_prediction_has_no_bias_where_the_model_is_not_the_plant(env_id, delay, seed, monkeypatch):
    from baselines.delay_predictor import CALLS, DelayPredictor

    made = {"model": [], "corrected": [], "calls": []}
    corrected = DelayPredictor.corrected

    def recording(self, x, obs, state, xp):
        made["calls"].append(state[CALLS][0])
        out = corrected(self, x, obs, state, xp)
        made["model"].append(list(x)), made["corrected"].append(list(out))
        return out

    monkeypatch.setattr(DelayPredictor, "corrected", recording)
    env = gym.make(env_id, input_delay=delay, duration=6.0)  # each coefficient of the plant within 10 % of the model's
    policy, (obs, info) = make_policy("nmpc_told", env), env.reset(seed=seed)
    reached = [info["x"]]
    for _ in range(600):
        obs, *_, info = env.step(policy.predict(obs)[0])
        reached.append(info["x"])
    landed = np.array(reached[delay:601])
    model, better = (np.array(made[key][: 601 - delay]) for key in ("model", "corrected"))
    # Nothing to correct by until a prediction has landed, and no change of the error until two have.
    assert made["calls"][: delay + 3] == [*range(delay + 2), delay + 1]
    np.testing.assert_array_equal(better[:delay], model[:delay])
    # The model's prediction is off mostly by a bias, which the correction removes.
    steady = slice(200, None)
    raw, fixed = (np.mean(p[steady, 0] - landed[steady, 0]) for p in (model, better))
    assert abs(fixed) < 0.05 * abs(raw) and abs(raw) > 3e-5, (fixed, raw)


@pytest.mark.parametrize("delay", [3, 5])
def test_the_correction_keeps_nmpc_told_nearer_its_reference_at_longer_delays(delay, monkeypatch):
    from baselines.delay_predictor import DelayPredictor

    env = gym.make("backlash_envs/RobotArmRandomized-v1", input_delay=delay, duration=8.0)  # a plant the model is not
    corrected, _ = closed_loop(env, make_policy("nmpc_told", env), 800)
    monkeypatch.setattr(DelayPredictor, "corrected", lambda self, x, obs, state, xp: x)
    model_only, _ = closed_loop(env, make_policy("nmpc_told", env), 800)
    rms = [np.sqrt(np.mean(errors[400:] ** 2)) for errors in (corrected, model_only)]
    assert len(corrected) == 800 and rms[0] < 0.5 * rms[1], rms


def test_told_of_no_delay_is_the_plain_controller():
    env = gym.make("backlash_envs/Example1-v1", duration=3.0)
    assert closed_loop(env, make_policy("scheme1_aw_told", env), 300)[0].tolist() == closed_loop(env, make_policy("scheme1_aw", env), 300)[0].tolist()


@pytest.mark.parametrize(
    ("name", "keywords", "message"),
    [
        ("pid", {"delay": -1}, r"^delay must be an integer >= 0 \(control periods; 0: no predictor\), got -1$"),
        ("pid", {"delay": 1.5}, r"^delay must be an integer >= 0 \(control periods; 0: no predictor\), got 1.5$"),
        ("zero", {"delay": 2}, "policy 'zero' takes no delay"),
        ("oracle", {"delay": 2}, "policy 'oracle' takes no delay"),
        ("scheme1_aw_told", {"delay": 2}, "is told the env's own input_delay"),
    ],
)
def test_a_bad_delay_is_refused_in_one_line(name, keywords, message):
    with pytest.raises(ValueError, match=message):
        make_policy(name, gym.make("backlash_envs/Example1-v1", input_delay=2), **keywords)


@pytest.mark.parametrize(("env_delay", "told"), [(2, 3), (0, 2), (2, 0)])
def test_a_told_delay_that_contradicts_the_envs_is_a_one_line_warning(env_delay, told):
    from baselines.factory import ToldDelayWarning

    env = gym.make("backlash_envs/Example1-v1", input_delay=env_delay)
    with pytest.warns(ToldDelayWarning) as caught:
        make_policy("scheme1_aw", env, delay=told)
    assert str(caught[0].message) == (
        f"make_policy('scheme1_aw', delay={told}): the env's input_delay is {env_delay} periods, so the controller acts on a wrong "
        f"prediction; pass delay={env_delay}, or use scheme1_aw_told"
    )
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        make_policy("scheme1_aw", env, delay=env_delay)  # the env's own: no word
        make_policy("pid", env)  # not told: the untold row, no word


def test_told_rows_are_scored_on_the_delayed_splits_only():
    from agents.evaluation.jobs import make_jobs

    jobs = make_jobs(["backlash_envs/Example1-v1"], ["scheme1_aw_told", "pid"], 2, splits=("test", "input_delay"))
    assert [(job.policy, job.splits) for job in jobs] == [("scheme1_aw_told", ("input_delay",)), ("pid", ("test", "input_delay"))]
    with pytest.raises(
        ValueError,
        match=r"^scheme1_aw_told is scored where the loop has an input delay: on the splits input_delay, or on every split with --env-kwargs input_delay=K",
    ):
        make_jobs(["backlash_envs/Example1-v1"], ["scheme1_aw_told"], 2, splits=("test",))
    # The user's input delay delays every split: the told row is scored on each.
    jobs = make_jobs(["backlash_envs/Example1-v1"], ["scheme1_aw_told"], 2, splits=("test", "sensor_noise"), env_kwargs={"input_delay": 2})
    assert [(job.policy, job.splits) for job in jobs] == [("scheme1_aw_told", ("test", "sensor_noise"))]


def test_a_delayed_split_without_the_told_rows_names_them_once(capsys):
    from agents.evaluation import jobs as jobs_module

    jobs_module._SAID.clear()
    for _ in range(2):  # a command plans its jobs twice: one note
        jobs_module.make_jobs(["backlash_envs/Example1-v1"], ["pid"], 2, splits=("test", "input_delay"))
    assert capsys.readouterr().err == (
        "note: the loop has an input delay on input_delay: the told rows (nmpc_told, scheme1_aw_told: each controller told the delay, "
        "with a predictor) are scored there if added to --policies\n"
    )
    jobs_module.make_jobs(["backlash_envs/Example1-v1"], ["pid", "nmpc_told"], 2, splits=("test", "input_delay"))
    jobs_module.make_jobs(["backlash_envs/Example1-v1"], ["pid"], 2, splits=("test", "sensor_noise"))
    assert capsys.readouterr().err == ""
    # A wrong keyword is the one line the user reads: no note about the delay before its error.
    jobs_module._SAID.clear()
    with pytest.raises(ValueError, match="input_delay must be an integer >= 0, got 'two'"):
        jobs_module.make_jobs(["backlash_envs/Example1-v1"], ["pid"], 2, env_kwargs={"input_delay": "two"})
    assert capsys.readouterr().err == ""


def test_pid_told_the_delay_is_no_better_so_it_has_no_told_row():
    # PID barely notices two periods of delay; the predictor buys it nothing (so no pid_told row).
    from baselines.factory import TOLD

    env = gym.make("backlash_envs/RobotArm-v1", input_delay=2, duration=8.0)
    untold, told = closed_loop(env, make_policy("pid", env), 800)[0], closed_loop(env, make_policy("pid", env, delay=2), 800)[0]
    assert np.sqrt(np.mean(told[400:] ** 2)) > 0.7 * np.sqrt(np.mean(untold[400:] ** 2)) and "pid_told" not in TOLD


def test_a_singular_row_of_the_batched_gauss_newton_step_is_nan_and_the_other_rows_are_their_own_solve():
    from baselines.nmpc import box_gauss_newton_step

    rng = np.random.default_rng(5)
    jacobian, r, plan = rng.normal(size=(4, 6, 3)), rng.normal(size=(4, 6)), rng.normal(size=(4, 3)) * 0.1
    jacobian[2] = 0.0  # its Hessian is zero: np.linalg.solve raises LinAlgError on a stack holding it
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.solve(np.swapaxes(jacobian, 1, 2) @ jacobian, np.zeros((4, 3, 1)))
    for low, high in ((-1e9, 1e9), (-0.2, 0.2)):  # without and with the active-set pass
        out = box_gauss_newton_step(r, jacobian, plan, low, high)
        assert np.all(np.isnan(out[2]))
        for row in (0, 1, 3):
            np.testing.assert_array_equal(out[row], box_gauss_newton_step(r[[row]], jacobian[[row]], plan[[row]], low, high)[0])


def test_a_row_whose_linear_algebra_breaks_fails_that_episode_and_the_batch_goes_on(monkeypatch):
    import baselines.nmpc as nmpc_module
    from backlash_envs.rollout import run_batch

    def batch():
        envs = gym.make_vec("backlash_envs/RobotArmRandomized-v1", num_envs=3, vectorization_mode="vector_entry_point", duration=12.0)
        return envs, make_policy("nmpc", envs)

    envs, policy = batch()
    clean, clean_metrics = run_batch(envs, policy, [7, 8, 9])
    real, calls = nmpc_module.box_gauss_newton_step, []

    def breaks_row_one(r, jacobian, plan, low, high):
        calls.append(1)
        jacobian = jacobian.copy()
        if len(calls) == 40 * policy.constants.iterations and len(r) == 3:
            jacobian[1] = 0.0  # a singular system in row 1 only
        return real(r, jacobian, plan, low, high)

    envs, policy = batch()
    monkeypatch.setattr(nmpc_module, "box_gauss_newton_step", breaks_row_one)
    broken, broken_metrics = run_batch(envs, policy, [7, 8, 9])
    assert broken["diverged"].tolist() == [False, True, False] and "non-finite" in broken["reason"][1]
    assert broken["length"][1] < clean["length"][1]
    for row in (0, 2):
        assert broken_metrics[row] == clean_metrics[row]
