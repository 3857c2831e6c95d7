import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from backlash_envs.actuator import AsymmetricBacklash
from backlash_envs.smooth_inverse import exact_inverse, regressor, smooth_inverse, switch_left, switch_right, theta

backlashes = st.builds(AsymmetricBacklash, st.floats(0.5, 2.0), st.floats(0.5, 2.0), st.floats(-5, -0.1), st.floats(0.1, 5))


@given(backlashes, st.floats(-20, 20), st.floats(-5, 5), st.floats(0.1, 100))
def test_parameterisation_reproduces_the_desired_output(backlash, u_s, rate, kappa):
    # (11)-(13): theta^T w(BI(u_s)) = u_s exactly, for any kappa.
    v = smooth_inverse(u_s, rate, backlash, kappa)
    w = regressor(v, rate, backlash.ratio, kappa)
    assert theta(backlash) @ w == pytest.approx(u_s, abs=1e-9 * (1 + abs(u_s)))


@given(st.floats(-5, 5), st.floats(0.1, 50))
def test_switches_sum_to_one(rate, kappa):
    assert switch_right(rate, kappa) + switch_left(rate, kappa) == pytest.approx(1.0)


@given(backlashes, st.floats(-20, 20), st.floats(0.05, 5).flatmap(lambda r: st.sampled_from([r, -r])))
def test_smooth_inverse_tends_to_the_exact_inverse(backlash, u, rate):
    exact = exact_inverse(u, rate, backlash)
    errors = [abs(smooth_inverse(u, rate, backlash, kappa) - exact) for kappa in (1.0, 10.0, 100.0, 1000.0)]
    assert all(later <= earlier + 1e-12 for earlier, later in zip(errors, errors[1:]))
    assert errors[-1] < 1e-6 * (1 + abs(exact))


def test_exact_inverse_lands_on_the_right_line():
    backlash = AsymmetricBacklash(1.0, 1.05, -3.0, 4.0)
    v = exact_inverse(2.0, 1.0, backlash)
    assert backlash.update(0.0, v) == pytest.approx(2.0)


def test_exact_inverse_picks_a_line_by_the_sign_of_the_rate_and_averages_them_at_rest():
    backlash = AsymmetricBacklash(1.0, 2.0, -3.0, 4.0)
    right, left = 2.0 / 2.0 + 4.0, 2.0 / 1.0 - 3.0
    np.testing.assert_allclose(exact_inverse(np.array([2.0, 2.0, 2.0]), np.array([0.5, -0.5, 0.0]), backlash), [right, left, 0.5 * (right + left)])


def test_kappa_must_be_positive():
    with pytest.raises(ValueError, match=r"^kappa must be a finite number > 0, got 0.0$"):
        smooth_inverse(1.0, 1.0, AsymmetricBacklash(), 0.0)
    assert np.isfinite(smooth_inverse(1.0, 1.0, AsymmetricBacklash(), 5.0))
