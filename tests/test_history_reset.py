"""ObservationHistory after reset(): every batch size starts afresh, an empty one too."""

import numpy as np

from backlash_envs.history import ObservationHistory

NAMES = ["x1", "x2", "yr", "e", "v_prev"]


def test_after_reset_any_batch_starts_afresh_an_empty_one_too():
    history = ObservationHistory(NAMES, 2)
    history.extend(np.ones((3, 5)))
    history.reset()
    empty = history.extend(np.zeros((0, 5)))
    assert empty.shape == (0, history.full_size) and empty.dtype == np.float32
    history.reset()
    row = np.array([0.0, 0.0, 0.0, 0.25, 1.0])
    # Afresh: the e lags hold the present e, the v lags 0.
    np.testing.assert_array_equal(history.extend(row), [0.0, 0.0, 0.0, 0.25, 1.0, 0.25, 0.25, 0.0, 0.0])
