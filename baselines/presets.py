"""Design constants per env id, with the reason for each choice (the paper's Tables I/II are lost).

Common to all presets:

- Initial estimates are the paper's (Section IV): Scheme I ``What = (0.4, 0.5)``,
  ``epshat = (0.5, 0.8)``, ``thhat = (1, -4, 3)``; Scheme II (Example 1) ``What = (0.4, 12)``,
  ``epshat = (0.1, 0.3)``, ``eta = 0.1``; Scheme II (arm) as Scheme I, but ``eta = 2`` (see below).
- The rest were tuned on the paper's scenario at ``dt = 1e-3``, 40 s (``python -m
  baselines.experiments.reproduce``), guided by Remark 6 (larger ``k_i, r_i, Gamma_i``, smaller ``a_i,
  varsigma_i`` shrink the error) and kept as small as the targets allow, because larger gains
  amplify chattering of ``v`` across the backlash gap.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from baselines.constants import (
    AdaptiveNMPCConstants,
    CascadeConstants,
    DriveAdaptiveNMPCConstants,
    DriveNMPCConstants,
    NMPCConstants,
    OracleConstants,
    PIDConstants,
    SchemeIAWConstants,
    SchemeIConstants,
    SchemeIIAWConstants,
    SchemeIIConstants,
)

#: The paper's initial estimates of What and epshat for Scheme I (both examples) and the arm's Scheme II.
PAPER_W0 = (0.4, 0.5)
PAPER_EPS0 = (0.5, 0.8)
#: The third plant (``MotorArm-v1``, order 3): the paper gives no constants for it. Its paper-form
#: presets (``scheme1``, ``scheme2``) are the arm's, the last step's entries repeated for step 3
#: (the paper's laws as they are, whatever they do). Its saturation-aware presets and PID were tuned
#: on its validation seeds only, like the arm's.
MOTOR = "backlash_envs/MotorArm-v1"
MOTOR_W0 = (*PAPER_W0, PAPER_W0[-1])
MOTOR_EPS0 = (*PAPER_EPS0, PAPER_EPS0[-1])
#: What MotorArm's two saturation-aware presets share (the reasons are with ``SCHEME_I_AW``): the
#: command filter's rates fed forward, the limits of the rate and the current, the narrow robust
#: term of step 2 and the slow leak of the ``epshat`` estimates.
MOTOR_COMMAND_FILTER: dict[str, Any] = {"alpha_max": (5.0, 40.0), "tau_alpha": 0.02, "varsigma": (0.5, 0.15, 1.0), "k_0": 0.01, "W0": MOTOR_W0}

#: Scheme I. ``k = (60, 30)``: the steady error scales as about ``1/k_1`` (step 1 has to
#: dominate ``f_1 - y_r'``); 60 gives the paper's 0.02 band with margin, and ``k_2 = 30`` keeps
#: ``k_2 dt`` small at the default ``dt``. ``Gamma_theta = 1e-4``: the start-up transient
#: (``|z_2|`` near 15) otherwise drives ``thhat_1`` to its floor within 0.1 s, after which a wrong
#: slope estimate makes ``v`` jump between the two lines every step; the transcription's note that
#: the theta gain must be small. ``kappa = 5``, ``tau_d = 0.05`` s: a switch sharp enough to cross
#: the gap within a few samples of a reversal, on a derivative filtered enough not to flip sign on
#: noise. The fuzzy gains stay moderate: larger ``r_i`` or smaller ``a_i`` let ``What`` grow without
#: bound during the transient and the loop diverges.
SCHEME_I = {
    "backlash_envs/Example1-v1": SchemeIConstants(k=(60.0, 30.0), Gamma_theta=(1e-4, 1e-4, 1e-4), W0=PAPER_W0, eps0=PAPER_EPS0),
    "backlash_envs/RobotArm-v1": SchemeIConstants(k=(60.0, 30.0), Gamma_theta=(1e-4, 1e-4, 1e-4), W0=PAPER_W0, eps0=PAPER_EPS0),
    MOTOR: SchemeIConstants(k=(60.0, 30.0, 30.0), Gamma_theta=(1e-4, 1e-4, 1e-4), W0=MOTOR_W0, eps0=MOTOR_EPS0),
}

#: Scheme II. ``gamma = 0.01``: ``eta`` only grows (``z_n Q >= 0``) and must settle in the first
#: negative lobe of ``eta^2 cos(eta)`` (``pi/2 < eta < 3 pi/2``); a larger gain carries it past
#: ``3 pi/2`` during the transient, where the gain turns positive again and the loop diverges.
#: ``k_1 = 40`` sets the error band as in Scheme I; ``k_2`` is multiplied by ``|N(eta)|`` (about 10
#: once settled), so it stays small: 1 for Example 1, whose ``What_2(0) = 12`` already makes ``Q``
#: large (with 3 the loop diverges at the default ``dt = 0.01``), 10 for the arm.
#: Example 1: ``r = Gamma = 0.1``; with 1, ``What_2`` and ``epshat_2`` grow so fast while ``v`` is
#: still inside the backlash gap that ``Q`` carries ``eta`` past the lobe (measured: diverges on
#: ``1.2 sin(0.5 t) + 0.3`` and on a half-width backlash with ``r = 1.1``).
#: Arm: ``eta(0) = 2`` instead of the paper's 0.1. From 0.1, ``N(eta)`` starts positive and small, so
#: ``v`` stays inside the gap while gravity pulls the link away, and ``eta`` overshoots the negative
#: lobe (measured: ``max |e| = 1.7`` on ``1.2 sin(0.5 t) + 0.3``, with any ``gamma`` or ``k`` tried).
#: Starting inside the lobe (``N(2) = -1.66``) keeps every robustness case within 0.03.
#: ``make_policy("scheme2", env, eta0=0.1)`` restores the paper's value.
SCHEME_II = {
    "backlash_envs/Example1-v1": SchemeIIConstants(k=(40.0, 1.0), gamma=0.01, r=0.1, Gamma=0.1, W0=(0.4, 12.0), eps0=(0.1, 0.3)),
    "backlash_envs/RobotArm-v1": SchemeIIConstants(k=(40.0, 10.0), gamma=0.01, eta0=2.0, W0=PAPER_W0, eps0=PAPER_EPS0),
    MOTOR: SchemeIIConstants(k=(40.0, 10.0, 10.0), gamma=0.01, eta0=2.0, W0=MOTOR_W0, eps0=MOTOR_EPS0),
}

#: PID, tuned by hand on the paper's scenario at ``dt = 1e-3``: ``kp = 400`` for a tight band,
#: ``kd = 40`` for damping (``kd dt`` stays below 1 at the default ``dt = 0.01``), ``ki = 1000`` to
#: remove the bias the backlash gap leaves behind.
#: MotorArm (validation seeds, dt = 0.01): the arm's PID reads no current and leaves the median
#: ``max|e|`` (t >= 10 s) at 0.55 (also with ``kp, ki, kd`` from 60 to 400); the acceleration term
#: ``kdd = 5`` on ``x3 - yr''`` with ``kd = 100`` brings it to 0.12 (``tv_rate`` 99 /s; ``kp = 800,
#: kd = 150``: 0.11 at 236 /s).
PID_GAINS = {
    "backlash_envs/Example1-v1": PIDConstants(kp=400.0, ki=1000.0, kd=40.0),
    "backlash_envs/RobotArm-v1": PIDConstants(kp=400.0, ki=1000.0, kd=40.0),
    MOTOR: PIDConstants(kp=400.0, ki=1000.0, kd=100.0, kdd=5.0),
}

#: Saturation-aware Scheme I (``scheme1_aw``), designed over the randomised distribution
#: (``randomize=True``, default ``dt = 0.01``, 20 s), tuned on the 50 reset seeds of the
#: ``validation`` list (:mod:`backlash_envs.suites`) and reported on the ``test`` list only.
#: ``alpha_max = 5``: over the distribution ``|y_r'| <= 1.5 * 1.5 = 2.25`` and ``|f_1| <~ 1.5`` near
#: the reference, so tracking asks ``x_2`` for at most about 4; 5 leaves margin, and 3 or 6 give the
#: same errors (measured), while without the limit ``e(0) = 1.2`` asks ``x_2`` for -70 and 17 of the
#: 50 Example 1 runs leave the state bound. ``k``: the steady error scales as about ``1 / k_1``; on
#: Example 1 ``k_1 = 70`` brings the 90th percentile of ``max|e|`` (t >= 10 s) to 0.028, and
#: ``k_2 = 10`` (not 30) because the inner loop's gain sets the limit cycle across the gap at
#: ``dt = 0.01`` (``tv_rate`` 135 /s median; 148 with ``k = (70, 30)``, 190 with ``(80, 15)``). The arm,
#: whose damping and gravity make it less sensitive, takes ``(80, 15)``: 90th percentile 0.027,
#: ``tv_rate`` 111 /s. ``Gamma_theta = (1e-4, 1, 1)``: the intercept estimates ``thhat_2, thhat_3``
#: now adapt (the randomised gap is 5.25 to 10.5 wide, the initial estimate 7); the compensated
#: errors keep the start-up transient from driving them, which is what forced 1e-4 on Scheme I;
#: the slope estimate stays slow for the reason given there. With ``gamma = 3`` instead of 1 the
#: adaptation itself starts to chatter on some runs (90th percentile of ``tv_rate`` 335 /s).
#: ``kappa = 1``, ``tau_d = 0.02`` s: a softer switch on a faster derivative; ``kappa`` from 0.3 to 10
#: changes little, ``tau_d = 0.2`` doubles ``tv_rate``.
#: MotorArm (``backlash_envs/MotorArm-v1``, order 3; validation seeds, dt = 0.01, 20 s; median
#: ``max|e|`` after 10 s). With the arm's design (``tau_alpha = 0``) no gains track: ``e`` lags by
#: ``f_2 / (k_1 k_2)`` with ``f_2 = -2 x_2 - 19.6 sin x_1`` unknown, and the product ``k_1 k_2 k_3``
#: that would shrink it (over 1,000) asks for more than the bounded input can slew the current, so
#: the loop falls into a relay cycle at +-v_max (median 0.8 to 1.6 for ``k`` from 5 to 50 per step).
#: What works: the command filter's rates fed forward (``tau_alpha = 0.02``: ``y_r'`` into
#: ``alpha_1``, the filtered ``alpha_1'`` into ``alpha_2``; 0.05 or more makes 8 to 44 of 50 runs
#: diverge), small linear gains ``k = (5, 10, 10)`` and the robust terms sized to the drive's
#: unknowns instead: ``epshat_2(0) = 20`` (gravity's 19.6) on a narrow ``varsigma_2 = 0.15``, with a
#: slow leak ``k_0 = 0.01`` (median 0.066 with the paper's ``epshat(0)``, 0.058 with 20 and
#: ``varsigma_2 = 0.5``, 0.030 with 0.2, 0.026 with 0.15 and ``epshat_3(0) = 5``). The price is
#: chatter: ``tv_rate`` 825 /s median, against 111 on the arm. Limits: ``alpha_1`` (the rate) 5,
#: ``alpha_2`` (the current) 40, beyond the 30 the fastest trained sines need.
SCHEME_I_AW = {
    "backlash_envs/Example1-v1": SchemeIAWConstants(
        k=(70.0, 10.0), Gamma_theta=(1e-4, 1.0, 1.0), kappa=1.0, tau_d=0.02, alpha_max=5.0, W0=PAPER_W0, eps0=PAPER_EPS0
    ),
    "backlash_envs/RobotArm-v1": SchemeIAWConstants(
        k=(80.0, 15.0), Gamma_theta=(1e-4, 1.0, 1.0), kappa=1.0, tau_d=0.02, alpha_max=5.0, W0=PAPER_W0, eps0=PAPER_EPS0
    ),
    MOTOR: SchemeIAWConstants(
        k=(5.0, 10.0, 10.0), Gamma_theta=(1e-4, 1.0, 1.0), kappa=1.0, tau_d=0.02, eps0=(0.5, 20.0, 5.0), **MOTOR_COMMAND_FILTER
    ),
}

#: Saturation-aware Scheme II (``scheme2_aw``), tuned like ``scheme1_aw`` on the validation seeds.
#: ``alpha_max = 5`` as for ``scheme1_aw``. Example 1: ``eta(0) = 2`` (inside the first negative lobe
#: of ``eta^2 cos eta``, as the paper's arm preset already needs): with the virtual control limited,
#: the transient no longer throws ``eta`` into the lobe, and from the paper's 0.1 it climbs too
#: slowly, so ``v`` pushes the wrong way until the state leaves its bound (measured: 46 to 50 of 50
#: runs diverge with ``k_2 = 1``; with ``eta(0) = 2`` none, for ``gamma`` 0.01 or 0.1 and ``alpha_max``
#: 3 or 6). ``k = (40, 10)``: ``k_2 = 10`` (the paper preset's 1 was needed only against its huge
#: start-up ``Q``) brings the 90th percentile of ``max|e|`` to 0.049; ``gamma = 0.01`` as for Scheme II.
#: Arm: Scheme II's preset as it is; the limits alone take it from ``max|e|`` 1.4 (median, does not
#: track) to 0.031.
#: MotorArm's: ``scheme1_aw``'s steps, with ``k_3 = 5`` (times ``|N(eta)|``),
#: ``gamma = 1e-4`` and ``epshat_3(0) = 0.5``: on the validation seeds 0 of 50 diverge, median
#: ``max|e|`` 0.022 but 90th percentile 0.74 and ``tv_rate`` 1,746 /s; with ``gamma = 0.01`` all 50
#: diverge, with ``1e-3`` and ``k_3`` 3 or 10, 19 or 24 do.
SCHEME_II_AW = {
    "backlash_envs/Example1-v1": SchemeIIAWConstants(
        k=(40.0, 10.0), gamma=0.01, r=0.1, Gamma=0.1, W0=(0.4, 12.0), eps0=(0.1, 0.3), eta0=2.0, alpha_max=5.0
    ),
    "backlash_envs/RobotArm-v1": SchemeIIAWConstants(k=(40.0, 10.0), gamma=0.01, eta0=2.0, alpha_max=5.0, W0=PAPER_W0, eps0=PAPER_EPS0),
    MOTOR: SchemeIIAWConstants(k=(5.0, 10.0, 5.0), gamma=1e-4, eta0=2.0, eps0=(0.5, 20.0, 0.5), **MOTOR_COMMAND_FILTER),
}

#: The oracle's law by env id (the generic :class:`~baselines.constants.OracleConstants` elsewhere).
#: MotorArm: ``lam = 10``, ``c = 20``; with the generic 20 and 30, the order-3 surface's weight
#: ``lam^2`` on ``e`` asks a far start for more than ``v_max``, and the input saturates (median
#: ``max|e|`` 0.81 on the validation seeds, against 2e-6).
ORACLE = {MOTOR: OracleConstants(lam=10.0, c=20.0)}

#: The nonlinear MPC (:class:`baselines.nmpc.NMPC`), chosen on each task's validation list only
#: (``python -m baselines.experiments.nmpc_tuning --env ID``: divergences first, then rmse_ss IQM;
#: the grids and their scores are in docs/policies/mpc.md). Example 1: horizon 15 (0.15 s), ``q_v = 10``,
#: ``r_du = 0.01``, ``d_gain = 1``: IQM 0.00038, none diverged (``d_gain = 0.3``: 0.00048; ``r_du = 0.03``:
#: 0.00043 to 0.00057; ``q_v = 100``: 0.015, the velocity term fighting the position one; horizon 25:
#: 0.0005-0.0006 with 12 % diverged before the state-bound penalty). The arm: the same. MotorArm (order 3,
#: the current between the input and the link): horizon 30 (0.3 s); at 15 the plan cannot see the link
#: move before its end (IQM 0.42).
NMPC: dict[str, NMPCConstants] = {
    "backlash_envs/Example1-v1": NMPCConstants(horizon=15, q_v=10.0, r_du=0.01, d_gain=1.0),
    "backlash_envs/RobotArm-v1": NMPCConstants(horizon=15, q_v=10.0, r_du=0.01, d_gain=1.0),
    MOTOR: NMPCConstants(horizon=30, q_v=10.0, r_du=0.01, d_gain=1.0),
    # The two-mass drive (baselines.drive_mpc), on its own validation list (python -m
    # baselines.experiments.nmpc_tuning --env backlash_envs/TwoMassDrive-v1, its grid in 1 ms periods):
    # horizon 30 ms, r_du 1.0 at 1 ms (0.01 here): IQM 0.0029 at rounding 1e-3 (horizons 20 and 50:
    # 0.0032 to 0.0039 and 0.0030 to 0.0032; r_du 0.3 and 3: 0.0031 and 0.0030); then the rounding
    # at those (--grid horizon=30 q_v=10.0 r_du=1.0 rounding=...): 3e-4 (the default) 0.00173, 1e-4
    # 0.00185, 3e-5 0.0028 (20 scenarios). cascade_gap: 0.0036.
    "backlash_envs/TwoMassDrive-v1": DriveNMPCConstants(horizon=3, q_v=10.0, r_du=0.01),
}

#: The adaptive MPC (:class:`baselines.adaptive_nmpc.AdaptiveNMPC`): ``nmpc``'s planner constants on
#: each task, the estimator's defaults (chosen on the validation list with model errors of their own,
#: never a split's: ``docs/policies``).
ADAPTIVE_NMPC: dict[str, NMPCConstants] = {
    task: AdaptiveNMPCConstants(**{field.name: getattr(constants, field.name) for field in dataclasses.fields(constants)})
    for task, constants in NMPC.items()
    if type(constants) is NMPCConstants
}

#: The drive's: its ``nmpc`` preset, and its disturbances' spread and walk chosen on its validation list
#: (python -m baselines.experiments.nmpc_tuning --env backlash_envs/TwoMassDrive-v1 --policy adaptive_nmpc
#: --count 20 --grid horizon=30 q_v=10.0 r_du=1.0 rounding=0.0003 disturbance_walk=0.01,0.03,0.1,1.0
#: disturbance_prior=0.03,0.3): a spread of 0.03 Nm and a walk of 0.1 Nm per square-root second 0.00197
#: (walks 0.01 and 0.03: 0.00212; 1, nmpc's: 0.0166; a spread of 0.3, nmpc's: 0.0057-0.0127); the
#: coefficients' prior 0.15 (a +-25 % draw's spread), not chosen.
ADAPTIVE_NMPC["backlash_envs/TwoMassDrive-v1"] = DriveAdaptiveNMPCConstants(
    **{
        **{field.name: getattr(NMPC["backlash_envs/TwoMassDrive-v1"], field.name) for field in dataclasses.fields(DriveNMPCConstants)},
        "disturbance_walk": 0.1,
        "disturbance_prior": 0.03,
    }
)


#: The control period the MPC presets were chosen at, s (the benchmark's ``dt``).
MPC_PRESET_DT = 0.01


def mpc_at_period(constants: NMPCConstants, dt: float, given: set[str]) -> NMPCConstants:
    """An MPC preset (chosen at :data:`MPC_PRESET_DT`) that means the same at the period ``dt``: the
    same look-ahead in seconds (``horizon`` periods scaled, at least 2), and the same balance of the
    output's rate against the error (``r_du`` scaled by ``(MPC_PRESET_DT / dt)^2``, since the cost
    sums the error per period and the output's change per period); what the user gave stays.

    :param constants: the preset.
    :param dt: the env's control period.
    :param given: the constants the user gave.
    """
    ratio = MPC_PRESET_DT / dt
    changes: dict[str, Any] = {}
    if "horizon" not in given:
        changes["horizon"] = max(2, int(round(constants.horizon * ratio)))
    if "r_du" not in given:
        changes["r_du"] = constants.r_du * ratio * ratio
    return dataclasses.replace(constants, **changes) if ratio != 1.0 else constants


#: The two-mass drive's cascade, by its stated rule (:class:`~baselines.constants.CascadeConstants`):
#: the speed loop's crossover a third of the shaft's antiresonance, the PI's zero and the position
#: loop each a quarter below it; ``cascade_gap`` adds the gap's inverse. Not tuned on any seed.
DRIVE = "backlash_envs/TwoMassDrive-v1"
CASCADE = {DRIVE: CascadeConstants()}
CASCADE_GAP = {DRIVE: CascadeConstants(gap_inverse=True)}
