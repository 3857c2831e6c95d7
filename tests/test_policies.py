"""Policies by name: built-ins, model folders, ``module:factory``, ``file.py:factory``, entry points,
and the guard that fails a broken user policy's own episodes only, with the reason."""

import sys
import textwrap

import numpy as np
import pytest

from agents.evaluation import policies
from agents.evaluation.jobs import evaluate_suite, make_jobs
from agents.evaluation.policies import GuardedPolicy, resolve_factory, spec_kind, spec_name
from baselines import make_policy

ARM = "backlash_envs/RobotArm-v1"


@pytest.fixture
def user_module(tmp_path, monkeypatch):
    """A package of the user's on ``sys.path``: ``mypkg.ctrl`` with good and broken factories."""
    package = tmp_path / "mypkg"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "ctrl.py").write_text(
        textwrap.dedent(
            """
            import numpy as np
            from baselines import make_policy

            def make_policy_pid(env):
                return make_policy("pid", env)

            def raises(env):
                raise RuntimeError("no gains for this plant")

            class _Constant:
                def __init__(self, value, shape):
                    self.value, self.shape = value, shape
                def predict(self, obs, state=None, episode_start=None, deterministic=True):
                    return np.full(self.shape(len(obs)), self.value), state

            def wrong_shape(env):
                return _Constant(1.0, lambda n: (n, 3))

            def nan_in_row_zero(env):
                class Policy:
                    def predict(self, obs, state=None, episode_start=None, deterministic=True):
                        action = np.zeros((len(obs), 1))
                        action[0] = np.nan
                        return action, state
                return Policy()

            def no_predict(env):
                return 42

            NOT_CALLABLE = 3
            """
        )
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    yield "mypkg.ctrl"
    for name in [name for name in sys.modules if name.startswith("mypkg")]:
        del sys.modules[name]


def test_a_factory_by_module_path_scores_like_the_builtin_it_returns(user_module):
    rows, _ = evaluate_suite([ARM], ["pid", f"{user_module}:make_policy_pid"], 2, progress=False)
    mine = [row for row in rows if row["policy"] == f"{user_module}:make_policy_pid"]
    builtin = [row for row in rows if row["policy"] == "pid"]
    assert len(mine) == len(builtin) == 3
    assert [row["rmse_ss"] for row in mine] == [row["rmse_ss"] for row in builtin]


def test_a_factory_by_file_path_and_a_callable(tmp_path):
    path = tmp_path / "my_controller.py"
    path.write_text("from baselines import make_policy\n\ndef make(env):\n    return make_policy('zero', env)\n")
    factory = resolve_factory(f"{path}:make")
    assert spec_kind(f"{path}:make") == "factory" and factory is resolve_factory(f"{path}:make")  # loaded once
    rows, _ = evaluate_suite([ARM], [f"{path}:make", factory], 1, progress=False)
    assert {row["policy"] for row in rows} == {f"{path}:make", spec_name(factory)}
    assert spec_name(factory).endswith(":make")


def test_a_broken_factory_fails_its_own_rows_with_the_reason(user_module):
    names = [f"{user_module}:{name}" for name in ("raises", "wrong_shape", "no_predict")]
    rows, _ = evaluate_suite([ARM], ["pid", *names], 2, progress=False)
    by_policy = {name: [row for row in rows if row["policy"] == name] for name in ["pid", *names]}
    assert all(not row["diverged"] and row["reason"] == "" for row in by_policy["pid"])
    expected = {
        "raises": "the factory raised RuntimeError: no gains for this plant",
        "wrong_shape": "predict returned an action of shape (1, 3), expected (1, 1)",
        "no_predict": "the factory returned int, which has no predict method",
    }
    for name, reason in expected.items():
        episodes = by_policy[f"{user_module}:{name}"]
        assert len(episodes) == 3 and all(row["diverged"] == 1.0 for row in episodes)
        assert {row["reason"] for row in episodes if row["split"] == "paper"} == {reason}


def test_nan_fails_only_the_rows_that_returned_it(user_module):
    import gymnasium as gym

    envs = gym.make_vec(ARM, num_envs=3, vectorization_mode="vector_entry_point")
    guarded = GuardedPolicy.build(f"{user_module}:nan_in_row_zero", envs)
    obs, _ = envs.reset(seed=[0, 1, 2])
    action, _ = guarded.predict(obs)
    assert guarded.failed.tolist() == [True, False, False]
    assert guarded.failure_reasons == {0: "predict returned a non-finite action"}
    assert np.isfinite(action).all() and action[0, 0] == 0.0
    guarded.reset()
    assert not guarded.failed.any() and not guarded.failure_reasons


def test_unknown_or_malformed_specs_are_refused_naming_them(user_module, tmp_path):
    with pytest.raises(ValueError, match=r"unknown policy 'mpc'.*package\.module:factory.*backlash_envs\.policies") as refused:
        make_jobs([ARM], ["mpc"], 1)
    assert "residual_sac" in str(refused.value) and "residual_td3" not in str(refused.value)  # the shipped ones only
    with pytest.raises(
        ValueError, match=r"^no shipped residual_td3 agent for backlash_envs/RobotArm-v1 \(residual_td3 is not shipped for any task; "
    ):
        make_jobs([ARM], ["residual_td3"], 1)
    with pytest.raises(ValueError, match="cannot import nosuchpkg"):
        make_jobs([ARM], ["nosuchpkg.ctrl:make"], 1)
    with pytest.raises(ValueError, match="has no attribute 'missing'"):
        make_jobs([ARM], [f"{user_module}:missing"], 1)
    with pytest.raises(ValueError, match="NOT_CALLABLE is not callable"):
        make_jobs([ARM], [f"{user_module}:NOT_CALLABLE"], 1)
    with pytest.raises(ValueError, match="does not exist"):
        make_jobs([ARM], [f"{tmp_path / 'nothere.py'}:make"], 1)
    with pytest.raises(ValueError, match="a name or a factory"):
        make_jobs([ARM], [3], 1)


def test_a_published_entry_point_is_a_policy_name(tmp_path, monkeypatch):
    # An installed distribution publishing one factory under backlash_envs.policies.
    (tmp_path / "pubpkg.py").write_text("from baselines import make_policy\n\ndef make(env):\n    return make_policy('pid', env)\n")
    info = tmp_path / "pubpkg-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: pubpkg\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text("[backlash_envs.policies]\nmy_pid = pubpkg:make\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert "my_pid" in policies.published_policies() and spec_kind("my_pid") == "factory"
    rows, _ = evaluate_suite([ARM], ["my_pid", "pid"], 1, progress=False)
    assert [row["rmse_ss"] for row in rows if row["policy"] == "my_pid"] == [row["rmse_ss"] for row in rows if row["policy"] == "pid"]
    sys.modules.pop("pubpkg", None)


def test_a_guarded_policy_passes_a_good_policy_through_unchanged():
    import gymnasium as gym

    envs = gym.make_vec(ARM, num_envs=2, vectorization_mode="vector_entry_point")
    guarded = GuardedPolicy(make_policy("pid", envs), 2)
    plain = make_policy("pid", envs)
    obs, _ = envs.reset(seed=[3, 4])
    np.testing.assert_array_equal(guarded.predict(obs)[0], plain.predict(obs)[0])
    assert not guarded.failed.any()


def test_a_guarded_policy_on_the_single_env_answers_in_its_shape(user_module):
    import gymnasium as gym

    from backlash_envs.rollout import run_episode

    env = gym.make(ARM, duration=11.0)
    guarded = GuardedPolicy.build(f"{user_module}:make_policy_pid", env)
    _, metrics = run_episode(env, guarded, seed=0)
    _, plain = run_episode(env, make_policy("pid", env), seed=0)
    assert metrics == plain
