import numpy as np
import pytest

from backlash_envs import metrics


def test_metrics_on_a_known_signal():
    t = np.linspace(0.0, 20.0, 2001)
    e = np.where(t < 10.0, 1.0, 0.1 * np.sin(t))
    v = np.sin(t)
    assert metrics.max_abs_ss(t, e) == pytest.approx(0.1, abs=1e-3)
    assert metrics.rmse_ss(t, e) == pytest.approx(0.1 / np.sqrt(2), rel=0.05)
    assert metrics.rmse(t, np.full_like(t, 2.0)) == pytest.approx(2.0)
    assert metrics.iae(t, np.ones_like(t)) == pytest.approx(20.0)
    assert metrics.itae(t, np.ones_like(t)) == pytest.approx(200.0)
    # sin over 20 s: total variation is the sum of |swings| over about 3.2 periods.
    assert metrics.tv_rate(t, v) == pytest.approx(np.sum(np.abs(np.diff(v))) / 20.0)
    assert metrics.peak_v(t, -3 * v) == pytest.approx(3.0, abs=1e-3)


def test_steady_state_of_a_short_episode_is_nan_not_a_number_made_up():
    t = np.linspace(0.0, 5.0, 51)
    assert np.isnan(metrics.max_abs_ss(t, np.zeros_like(t)))
    result = metrics.episode_metrics({"t": t, "e": np.zeros_like(t), "v": np.zeros_like(t), "diverged": [False, True]})
    assert set(result) == set(metrics.METRIC_NAMES)
    assert result["diverged"] == 1.0 and result["tv_rate"] == 0.0
