"""The mixed batch (:meth:`BacklashTrackingVectorEnv.mixed`): envs of one rule drawing from several distributions."""

import copy
import re

import numpy as np
import pytest

import backlash_envs
from backlash_envs.registration import registered_kwargs
from backlash_envs.suites import make_suite
from backlash_envs.vector_env import BacklashTrackingVectorEnv

IDS = backlash_envs.ENV_IDS
ONE_RULE = (
    "^"
    + re.escape("parts: the keywords may differ in randomize, plant_uncertainty and a variant some parts have off only (one rule steps the batch)")
    + "$"
)


@pytest.mark.parametrize("env_id", IDS)
def test_a_mixed_batch_is_each_parts_batch_row_by_row_and_refuses_parts_of_another_rule(env_id):
    base = {**registered_kwargs(env_id), "duration": 16.0}  # past every load's onset (5-15 s)
    names = ("nominal_plant", "test", "load_disturbance", "wide_backlash", "friction", "backlash_wear", "plant_mismatch")
    suites = [make_suite(name, 2 + k % 2) for k, name in enumerate(names)]
    mixed = BacklashTrackingVectorEnv.mixed([({**base, **suite.env_kwargs}, len(suite)) for suite in suites])
    alone = [BacklashTrackingVectorEnv(len(suite), **base, **suite.env_kwargs) for suite in suites]
    obs, _ = mixed.reset(seed=[seed for suite in suites for seed in suite.seeds])
    parts = [env.reset(seed=list(suite.seeds))[0] for env, suite in zip(alone, suites)]
    assert np.array_equal(obs, np.concatenate(parts))
    rng = np.random.default_rng(3)
    rows = np.cumsum([0] + [len(suite) for suite in suites])
    for _ in range(1700):  # an episode and the next's start: each autoreset draws from the row's own part
        actions = rng.uniform(-20.0, 20.0, (mixed.num_envs, 1))
        got = mixed.step(actions)
        each = [env.step(actions[a:b]) for env, a, b in zip(alone, rows[:-1], rows[1:])]
        for k in range(4):
            assert np.array_equal(got[k], np.concatenate([part[k] for part in each]))
    test = {**base, **make_suite("test", 1).env_kwargs}
    friction = {**base, **make_suite("friction", 1).env_kwargs}
    # Keywords equal but not the same objects are one rule; a variant's setting may be given twice;
    # one part alone, or parts none of which has a variant, are a batch too.
    assert BacklashTrackingVectorEnv.mixed([(test, 1), (copy.deepcopy(friction), 1), (copy.deepcopy(friction), 2)]).num_envs == 4
    assert BacklashTrackingVectorEnv.mixed([(test, 3)]).num_envs == 3
    plain = BacklashTrackingVectorEnv.mixed([(test, 2), ({**base, **make_suite("nominal_plant", 1).env_kwargs}, 2)])
    assert plain.params.friction is None and plain.params.disturbance is None
    for other, says in [
        ({**base, **make_suite("sensor_noise", 1).env_kwargs}, ONE_RULE),
        ({**base, **make_suite("point_to_point", 1).env_kwargs}, ONE_RULE),
        ({**friction, "friction": {"coulomb": 0.1}}, "^parts: friction must be off or one and the same setting in every part, got "),
        ({**base, "randomize": None}, r"^parts: every part must randomise \(randomize=True or its ranges\)$"),
        (
            {**base, "randomize": {"b_l": ("scale", 0.9, 1.1)}},
            r"^parts: every part must draw the same quantities \(the same ranges' keys; the plant's coefficients or none\)$",
        ),
    ]:
        with pytest.raises(ValueError, match=says):
            BacklashTrackingVectorEnv.mixed([(test, 2), (friction, 1), (other, 2)])
    for count in (0, 1.5, True):
        with pytest.raises(ValueError, match="each count must be an integer >= 1"):
            BacklashTrackingVectorEnv.mixed([(test, count)])
    with pytest.raises(ValueError, match="at least one"):
        BacklashTrackingVectorEnv.mixed([])
