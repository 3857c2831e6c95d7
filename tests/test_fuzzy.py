import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from baselines.fuzzy import FuzzySystem, Memberships, membership_grid
from baselines.fuzzy_backstepping import make_fuzzy_system

values = st.floats(-6.0, 6.0)


def small_system():
    return FuzzySystem([(2.0, 0.0, -2.0), (1.0, -1.0)], [2.0, (4.0, 3.0)])


@given(values, values)
def test_basis_sums_to_one_and_equals_the_brute_force_product(z1, z2):
    system = small_system()
    phi = system.basis([z1, z2])
    assert phi.sum() == pytest.approx(1.0)
    products = [
        np.exp(-((z1 - a) ** 2) / 2.0) * np.exp(-((z2 - c) ** 2) / b) for a, (c, b) in itertools.product((2.0, 0.0, -2.0), [(1.0, 4.0), (-1.0, 3.0)])
    ]
    total = sum(products)
    if total > 1e-300:
        np.testing.assert_allclose(phi, np.array(products) / total, rtol=1e-9, atol=1e-15)


@given(values, values)
def test_factorised_phi_squared_equals_the_sum_over_rules(z1, z2):
    system = small_system()
    assert system.phi_squared([z1, z2]) == pytest.approx(float(np.sum(system.basis([z1, z2]) ** 2)), rel=1e-9)


def test_far_from_every_centre_it_is_finite():
    system = small_system()
    value = system.phi_squared([1e6, -1e6])
    assert np.isfinite(value) and 0.0 < value <= 1.0
    assert np.all(np.isfinite(system.basis([1e3, -1e3])))
    # Where every membership degree underflows (exp(-(z - a)^2 / b) < 1e-150), still the sum over rules.
    for z in ([40.0, -35.0], [-50.0, 0.5], [3.0, 60.0]):
        assert system.phi_squared(z) == pytest.approx(float(np.sum(system.basis(z) ** 2)), rel=1e-9)
    # There one membership dominates, unless two are equally far in the widths' units: centres +-100
    # with widths 2 and 3 at z where (z + 100)^2 / 2 = (z - 100)^2 / 3 (z = -990), two equal degrees.
    wide = FuzzySystem([(-100.0, 100.0)], [(2.0, 3.0)])
    z = -100.0 * (np.sqrt(2.0) + np.sqrt(3.0)) / (np.sqrt(3.0) - np.sqrt(2.0))
    assert wide.phi_squared([z]) == pytest.approx(0.5, rel=1e-9) == float(np.sum(wide.basis([z]) ** 2))
    # Three degrees exp(-400), exp(-401), exp(-403) at z = -1000 (widths 900^2/400, 1000^2/401, 1100^2/403):
    # (1 + e^-2 + e^-6) / (1 + e^-1 + e^-3)^2, which no relabelling of the three gives.
    three = FuzzySystem([(-100.0, 0.0, 100.0)], [(900.0**2 / 400, 1000.0**2 / 401, 1100.0**2 / 403)])
    expected = (1 + np.exp(-2) + np.exp(-6)) / (1 + np.exp(-1) + np.exp(-3)) ** 2
    assert three.phi_squared([-1000.0]) == pytest.approx(expected, rel=1e-9)


def test_batch_equals_scalar():
    system = make_fuzzy_system(2, 3)
    rng = np.random.default_rng(0)
    z = rng.normal(0.0, 3.0, (system.n_inputs, 7))
    batch = system.phi_squared(list(z), np)
    for column in range(7):
        assert batch[column] == pytest.approx(system.phi_squared(list(z[:, column])))


def test_the_paper_grid_sizes_and_membership_counts():
    assert make_fuzzy_system(1, 3).n_rules == 27
    assert make_fuzzy_system(2, 3).n_rules == 729
    assert make_fuzzy_system(2, 5).n_rules == 15625
    assert membership_grid(-2.0, 2.0, 3) == (2.0, 0.0, -2.0)
    assert membership_grid(-1.0, 3.0, 2) == (3.0, -1.0) and membership_grid(-1.0, 3.0, 1) == (1.0,)  # one: midway


def test_memberships_without_a_name_are_called_input_in_their_errors():
    with pytest.raises(ValueError, match=r"^input has no membership$"):
        Memberships((), 1.0)
    with pytest.raises(ValueError, match=r"^input: widths must be one number or one per centre$"):
        Memberships((0.0, 1.0), (1.0, 2.0, 3.0))


def test_invalid_widths_name_the_input():
    with pytest.raises(ValueError, match="widths"):
        FuzzySystem([(0.0, 1.0)], [0.0])


def test_each_steps_phi_squared_is_the_brute_force_sum_over_its_rules():
    # Scheme I on the third-order arm, 3 memberships per input, the adaptive parameters off their
    # start so that each step's new inputs (x_i, epshat_{i-1}, What_{i-1}) all matter.
    import gymnasium as gym

    import backlash_envs  # noqa: F401
    from backlash_envs.array_ops import SCALAR
    from baselines import make_policy

    policy = make_policy("scheme1", gym.make("backlash_envs/MotorArm-v0"), memberships=3)
    obs = {"x1": 0.3, "x2": -0.7, "x3": 1.1, "yr": 0.2, "yr_d1": 0.9, "e": 0.1}
    state = {"W": [-0.4, -1.3, -2.2], "eps": [-0.2, -0.9, -1.7]}
    _, terms, _ = policy.backstep(obs, state, SCALAR)
    for i, (_, phi_sq, _) in enumerate(terms, start=1):
        # Z_i = (x_1..x_i, epshat_1..epshat_{i-1}, What_1..What_{i-1}, y_r, y_r'); Z_1 = (y, y_r, y_r').
        xs = [obs[f"x{j}"] for j in range(1, i + 1)]
        z = [obs["x1"], obs["yr"], obs["yr_d1"]] if i == 1 else [*xs, *state["eps"][: i - 1], *state["W"][: i - 1], obs["yr"], obs["yr_d1"]]
        basis = make_fuzzy_system(i, 3).basis(z)
        assert phi_sq == pytest.approx(float(np.sum(basis**2)), rel=1e-10)


def test_a_system_needs_inputs_with_one_width_entry_each_and_names_the_input_at_fault():
    for centres, widths in (([], []), ([(0.0, 1.0)], [1.0, 2.0]), ([(0.0,), (1.0,)], [1.0])):
        with pytest.raises(ValueError, match=r"^centres and widths must be non-empty and give one entry per input$"):
            FuzzySystem(centres, widths)
    with pytest.raises(ValueError, match=r"^widths of input 1 must be a finite number > 0, got -1\.0$"):
        FuzzySystem([(0.0, 1.0), (2.0,)], [1.0, -1.0])


def test_a_first_order_loop_is_the_papers_virtual_control_and_laws_with_every_constant_off_one():
    # n = 1: u_d = alpha_1 = -k z - z What phi^T phi / (2 a^2) - epshat tanh(z / varsigma) (18), and
    # one Euler step of (23)-(24); every constant away from 1 so that each enters where the paper puts it.
    from backlash_envs.array_ops import SCALAR
    from backlash_envs.plants import CustomPlant
    from backlash_envs.tracking_env import BacklashTrackingEnv
    from baselines import make_policy

    env = BacklashTrackingEnv(plant=CustomPlant(1, lambda x: -x), v_max=10.0)
    constants = {"k": 3.0, "a": 2.0, "r": 0.7, "Gamma": 1.5, "varsigma": 0.4, "sigma_0": 0.2, "k_0": 0.3}
    policy = make_policy("scheme1", env, **constants)
    obs = {"x1": 0.9, "yr": 0.2, "yr_d1": 0.5, "e": 0.7}
    state = {"W": [0.8], "eps": [0.6]}
    u_d, terms, excess = policy.backstep(obs, state, SCALAR)
    z, phi_sq, smooth_sign = terms[0]
    assert z == pytest.approx(0.7) and smooth_sign == pytest.approx(np.tanh(0.7 / 0.4)) and excess == []
    assert 0.0 < phi_sq <= 1.0
    assert u_d == pytest.approx(-3.0 * z - z * 0.8 * phi_sq / (2 * 2.0**2) - 0.6 * smooth_sign, rel=1e-12)
    policy.adapt(terms, state)
    dt = env.dt
    assert state["W"][0] == pytest.approx(0.8 + dt * (0.7 * z * z * phi_sq / (2 * 2.0**2) - 0.2 * 0.8), rel=1e-12)
    assert state["eps"][0] == pytest.approx(0.6 + dt * (1.5 * z * smooth_sign - 0.3 * 0.6), rel=1e-12)
