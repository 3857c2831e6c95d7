"""The integrators: RK4 with the input held, and RK4 that locates a piecewise plant's switches
inside each step (:func:`~backlash_envs.integrators.rk4_events`)."""

from __future__ import annotations

import numpy as np
import pytest

from backlash_envs.array_ops import NUMPY, SCALAR
from backlash_envs.integrators import EVENTS_PER_STEP, integrate, rk4_events, rk4_hold
from backlash_envs.plants import RobotArm, TwoMassDrive


def test_integrate_is_rk4_on_a_smooth_plant_and_locates_switches_on_a_piecewise_one():
    arm, drive = RobotArm(), TwoMassDrive()
    assert integrate(arm, [0.3, 0.1], 2.0, 0.01, 3, SCALAR) == rk4_hold(arm, [0.3, 0.1], 2.0, 0.01, 3, SCALAR)
    x = [0.0, 0.0, 0.029, 1.0]  # the motor about to hit the right edge
    assert integrate(drive, x, 0.5, 1e-3, 4, SCALAR) == rk4_events(drive, x, 0.5, 1e-3, 4, SCALAR) != rk4_hold(drive, x, 0.5, 1e-3, 4, SCALAR)


def _drive(step, substeps, torques, xp=SCALAR, x=None):
    plant, x = TwoMassDrive(), [0.0, 0.0, 0.0, 0.0] if x is None else x
    for u in torques:
        x = step(plant, x, u, 1e-3, substeps, xp)
    return np.array(x, dtype=float)


TORQUES = [float(u) for u in 0.8 * np.sin(2 * np.pi * np.arange(120) * 1e-3 * 8) + 0.4 * np.random.default_rng(0).standard_normal(120)]


def test_locating_the_switches_keeps_rk4s_fourth_order_across_the_gaps_edges():
    fine = _drive(rk4_events, 640, TORQUES)
    errors = [np.abs(_drive(rk4_events, s, TORQUES) - fine).max() for s in (20, 40, 80)]
    assert errors[0] / errors[1] > 10.0 and errors[1] / errors[2] > 10.0  # 16 for a fourth-order method
    plain = np.abs(_drive(rk4_hold, 80, TORQUES) - fine).max()
    assert plain > 100 * errors[2]  # RK4 across the kinks stalls where the located steps go on converging


def test_a_switch_is_placed_where_the_twist_meets_the_edge():
    # Free motion at constant rates until the twist reaches gap_r: the switch's time is known exactly.
    plant = TwoMassDrive(F_c=1e-12, B_L=1e-12)
    x = [0.0, 0.0, 0.0, 10.0]  # the motor at 10 rad/s reaches the edge (0.03 rad) after 3 ms
    free = [rk4_events(plant, x, 0.0, t, 1, SCALAR) for t in (2.9e-3, 3.1e-3)]
    assert plant.mode(free[0], SCALAR) == 0.0 and plant.mode(free[1], SCALAR) == 1.0
    # After the switch the doubled spring acts on the twist w t: over 0.1 ms of contact the motor's speed
    # drops by (2 K_S w / J_M) (0.1 ms)^2 / 2, the load's rises by as much times J_M / J_L.
    assert 10.0 - free[1][3] == pytest.approx(700.0 * 10.0 / 0.005 * (1e-4) ** 2, rel=0.01)
    assert free[1][1] == pytest.approx(700.0 * 10.0 / 0.005 * (1e-4) ** 2, rel=0.01)
    assert free[1][2] - free[1][0] == pytest.approx(0.03 + 10.0 * 1e-4, abs=1e-6)


def test_the_batch_steps_each_row_as_the_single_path_and_a_row_without_switch_keeps_its_one_step():
    rows = [[0.0, 0.0, 0.029, 1.0], [0.0, 0.0, 0.0, 0.0], [0.1, -0.5, 0.1 - 0.0195, -1.0]]
    batch = [np.array([row[i] for row in rows]) for i in range(4)]
    torques = np.array([0.5, 0.0, -0.3])
    with np.errstate(all="raise"):  # rows done early (no time left) give no 0 / 0 in the search
        stepped = rk4_events(TwoMassDrive(), batch, torques, 1e-3, 3, NUMPY)
    for k, row in enumerate(rows):
        single = rk4_events(TwoMassDrive(), row, float(torques[k]), 1e-3, 3, SCALAR)
        assert [float(c[k]) for c in stepped] == single
    assert rk4_events(TwoMassDrive(), rows[1], 0.0, 1e-3, 3, SCALAR) == rows[1]  # at rest in the gap: nothing moves
    assert EVENTS_PER_STEP >= 2  # an edge and the damper's switch right after it fit in one step


def test_the_located_steps_follow_scipys_event_locating_integration_to_1e_8():
    from test_two_mass import _exact_period

    plant, x, exact = TwoMassDrive(), [0.0, 0.0, 0.0, 0.0], np.zeros(4)
    modes = set()
    for u in TORQUES:
        x = rk4_events(plant, x, u, 1e-3, 160, SCALAR)  # fine steps: the switches' placing shows, not RK4's own error
        exact = _exact_period(plant, exact, u, 1e-3)
        modes.add(plant.mode(list(exact), SCALAR))
    assert {1.0, 2.0} & modes and {3.0, 4.0} & modes  # both contacts met
    np.testing.assert_allclose(x, exact, rtol=0.0, atol=1e-8 * np.abs(exact).max())


def test_a_step_that_meets_its_last_located_switch_finishes_on_the_branch_reached(monkeypatch):
    # Here no RK4 step meets two switches, so locating one a step, then finishing the step on the new
    # branch, is the same computation as locating up to EVENTS_PER_STEP: the same bits.
    import backlash_envs.integrators as integrators

    located = _drive(rk4_events, 40, TORQUES)
    monkeypatch.setattr(integrators, "EVENTS_PER_STEP", 1)
    np.testing.assert_array_equal(_drive(rk4_events, 40, TORQUES), located)
    batch = [np.array([0.0, 0.0]), np.array([0.0, 0.5]), np.array([0.029, 0.0]), np.array([1.0, 0.0])]
    stepped = rk4_events(TwoMassDrive(), batch, np.array([0.5, 0.0]), 1e-3, 4, NUMPY)
    assert [float(c[0]) for c in stepped] == rk4_events(TwoMassDrive(), [0.0, 0.0, 0.029, 1.0], 0.5, 1e-3, 4, SCALAR)


#: A state and torque whose one RK4 step of 25 us (the task's dt / 40) meets two switches: the right
#: edge (branch 1, the doubled spring), then the damper's engagement (branch 2).
TWO_SWITCHES = ([0.0, 0.0, 0.029999877008604285, 0.05092089691017776], -10.000983911708303)
SPAN = 1e-3 / 40


class _CountingDrive(TwoMassDrive):
    # The drive, counting the derivative evaluations of its branches.
    calls = 0

    def modal_derivatives(self, x, u, law, xp):
        self.calls += 1
        return super().modal_derivatives(x, u, law, xp)


def test_a_step_that_meets_two_switches_places_both_and_follows_a_fine_integration():
    plant, (x, u) = TwoMassDrive(), TWO_SWITCHES
    modes, fine = [plant.mode(x, SCALAR)], list(x)
    for _ in range(2000):
        fine = rk4_events(plant, fine, u, SPAN / 2000, 1, SCALAR)
        if plant.mode(fine, SCALAR) != modes[-1]:
            modes.append(plant.mode(fine, SCALAR))
    assert modes == [0.0, 1.0, 2.0]
    one = rk4_events(plant, x, u, SPAN, 1, SCALAR)
    # The second switch placed: 3.6e-10 off in the load's speed (the twist's rate is slow here, so the
    # interpolant's error moves the switch's time most); RK4 across both kinks misses by 9e-8.
    error = np.abs(np.subtract(one, fine)).max()
    assert error < 2e-9 and np.abs(np.subtract(rk4_hold(plant, x, u, SPAN, 1, SCALAR), fine)).max() > 20 * error
    # In a batch, beside a row without a switch and one with one, each row is its single step.
    rows = [x, [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.029, 1.0]]
    torques = [u, 0.0, 0.5]
    batch = rk4_events(plant, [np.array([row[i] for row in rows]) for i in range(4)], np.array(torques), SPAN, 1, NUMPY)
    for k, (row, torque) in enumerate(zip(rows, torques)):
        assert [float(c[k]) for c in batch] == rk4_events(plant, row, torque, SPAN, 1, SCALAR)


@pytest.mark.parametrize(
    ("limit", "state", "calls"),
    [
        (3, ([0.0, 0.0, 0.0, 0.0], 0.0), 4),
        (3, ([0.0, 0.0, 0.02999, 1.0], 0.5), 14),
        (3, TWO_SWITCHES, 24),
        (1, TWO_SWITCHES, 14),
        (2, TWO_SWITCHES, 24),
    ],
)
def test_the_search_runs_once_per_switch_met_up_to_its_limit_and_not_at_all_without_one(monkeypatch, limit, state, calls):
    # One RK4 (4 evaluations) without a switch; each switch adds the interpolant's two end rates, the
    # step to it and the rest of the step anew (10).
    import backlash_envs.integrators as integrators

    monkeypatch.setattr(integrators, "EVENTS_PER_STEP", limit)
    plant = _CountingDrive()
    rk4_events(plant, state[0], state[1], SPAN, 1, SCALAR)
    assert plant.calls == calls
