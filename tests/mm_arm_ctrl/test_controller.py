"""ArmController: closed loop on a rigid-body plant through the wrist singularity, bad inputs,
target extrapolation and the switch-out blend."""
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from mm_arm_ctrl import scenario_design as sd
from mm_arm_ctrl.arm_state import ArmKinematics
from mm_arm_ctrl.controller import (STATE_CHANNELS, ArmController, ControllerStatus, TaskTarget,
                                    extrapolate_target)
from mm_arm_ctrl.ik import solve_ik
from mm_arm_ctrl.laws.hybrid_law import blend_offset
from mm_arm_ctrl.params import ArmControllerParams
from mm_common import puma560_params as P
from mm_coordinator.path_task import line_task

sys.path.insert(0, str(Path(__file__).resolve().parent))
from sim_plant import ArmPlant  # noqa: E402

CH = {n: i for i, n in enumerate(STATE_CHANNELS)}


def _run(variant, seconds=None, speed=0.2):
    kin = ArmKinematics()
    s, e, R, seed = sd.wrist_design(kin)
    q0 = sd.wrap_into_limits(solve_ik(kin, s, R, seed))
    task = line_task(s, e, R, speed, 2.0, 0.1)
    ctl = ArmController(ArmControllerParams(variant=variant))
    plant = ArmPlant(q0)
    T = seconds or task.duration + 0.3
    log = []
    while plant.t < T:
        smp = task.sample(plant.t)
        tau = ctl.tick(plant.t, plant.q, plant.dq, TaskTarget(plant.t, smp.p, smp.R, smp.twist,
                                                              smp.accel))
        log.append((plant.t, tau.copy(), ctl.state.copy()))
        plant.step(tau)
    return log, ctl


@pytest.fixture(scope='module')
def hybrid_wrist_run():
    return _run('hybrid')


def test_hybrid_passes_the_wrist_singularity(hybrid_wrist_run):
    """The hybrid enters Ω2 (|γ_w| < α_w), switches m8 on there and off beyond α_w + δ, once each,
    completes the path and keeps torques finite and within limits."""
    log, ctl = hybrid_wrist_run
    st = np.array([x[2] for x in log])
    tau = np.array([x[1] for x in log])
    gw = st[:, CH['gamma_w']]
    m8 = st[:, CH['m8']]
    assert np.min(np.abs(gw)) < 0.03
    changes = np.nonzero(np.diff(m8))[0] + 1
    assert len(changes) == 2
    assert abs(gw[changes[0]]) < 0.03 and m8[changes[0]] == 1
    assert abs(gw[changes[1]]) >= 0.07 and m8[changes[1]] == 0
    assert st[-1, CH['task_pos_err_m']] < 1e-3
    assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= P.TORQUE_LIMITS_NM + 1e-9)
    assert np.max(st[:, CH['task_pos_err_m']]) < 5e-3


def test_dls_never_switches():
    """The dls baseline keeps m_s2 ≡ 0 while passing the same singularity."""
    log, _ = _run('dls', seconds=2.3)
    st = np.array([x[2] for x in log])
    assert np.min(np.abs(st[:, CH['gamma_w']])) < 0.03
    assert not st[:, CH['m_s2']].any()


def test_bad_inputs_give_safe_finite_torques():
    """NaN joint state: last gravity torque and INVALID_STATE; NaN target: hold with INVALID_TARGET;
    stale target: STALE_TARGET; no target: WAITING. Always finite and within limits."""
    ctl = ArmController(ArmControllerParams())
    q = np.array([0.0, 0.6, -2.9, 0.0, 0.6, 0.0])
    kin = ArmKinematics(payload_mass_kg=0.3, payload_com_m=0.082)
    p, R = kin.tool_pose(q)
    good = TaskTarget(0.0, p, R, np.zeros(6), np.zeros(6))
    tau = ctl.tick(0.0, q, np.zeros(6), None)
    assert ctl.status is ControllerStatus.WAITING
    np.testing.assert_allclose(tau, kin.gravity(q), atol=1e-6)
    ctl.tick(0.001, q, np.zeros(6), good)
    assert ctl.status is ControllerStatus.OK
    bad = TaskTarget(0.002, p * np.nan, R, np.zeros(6), np.zeros(6))
    tau = ctl.tick(0.002, q, np.zeros(6), bad)
    assert ctl.status is ControllerStatus.INVALID_TARGET and np.all(np.isfinite(tau))
    ctl.tick(0.003, q, np.zeros(6), good, target_fresh=False)
    assert ctl.status is ControllerStatus.STALE_TARGET
    tau = ctl.tick(0.004, np.full(6, np.nan), np.zeros(6), good)
    assert ctl.status is ControllerStatus.INVALID_STATE
    np.testing.assert_allclose(tau, kin.gravity(q), atol=1e-6)
    tau = ctl.tick(0.005, np.zeros(5), np.zeros(6), good)
    assert ctl.status is ControllerStatus.INVALID_STATE
    assert np.all(np.abs(tau) <= P.TORQUE_LIMITS_NM)


def test_extrapolation_and_blend():
    """The target is moved to the tick's time by its feed-forward; the blend starts at the measured
    offset and velocity and decays to zero."""
    R = np.eye(3)
    tg = TaskTarget(1.0, np.zeros(3), R, np.array([0.1, 0, 0, 0, 0, 0.2]), np.zeros(6))
    p, Rt, v, a = extrapolate_target(tg, 1.01)
    np.testing.assert_allclose(p, [0.001, 0, 0])
    np.testing.assert_allclose(Rt, pin.exp3(np.array([0, 0, 0.002])))
    e0 = np.arange(6) * 0.01
    de0 = np.ones(6) * 0.1
    o, do, _ = blend_offset(e0, de0, 8.0, 0.0)
    np.testing.assert_allclose(o, e0)
    np.testing.assert_allclose(do, de0)
    o, do, _ = blend_offset(e0, de0, 8.0, 2.0)
    assert np.abs(o).max() < 1e-4 and np.abs(do).max() < 1e-3


class _PeriodSpy:
    """Wraps a law and records the period each update is given."""

    def __init__(self, law):
        self.law, self.periods = law, []
        self.variant, self.m7, self.m8 = law.variant, 0.0, 0.0

    def update(self, x):
        self.periods.append(x.dt)
        return self.law.update(x)

    def hold(self):
        self.law.hold()


def test_laws_get_the_measured_period():
    """The law is given t − t_prev of the joint-state stamps: exactly 1 ms on lockstep multiples
    of the step, the jittered gap otherwise; the first tick and a repeated stamp fall back to the
    nominal 1 ms, a long gap is bounded to 10 ms."""
    ctl = ArmController(ArmControllerParams(variant='dls'))
    ctl.law = spy = _PeriodSpy(ctl.law)
    q = np.array([0.0, 0.6, -2.9, 0.0, 0.6, 0.0])
    p, R = ctl.kin.tool_pose(q)
    target = TaskTarget(0.0, p, R, np.zeros(6), np.zeros(6))
    stamps = [0.0, 0.001, 0.002, 0.0033, 0.0041, 0.0041, 0.0049, 0.5, 0.501]
    for t in stamps:
        ctl.tick(t, q, np.zeros(6), target)
    assert spy.periods == [0.001, 0.001, 0.001, 0.0013, 0.0008, 0.001, 0.0008, 0.01, 0.001]
    lockstep = ArmController(ArmControllerParams(variant='dls'))
    lockstep.law = spy = _PeriodSpy(lockstep.law)
    for i in range(2000):
        lockstep.tick(i * 1e-3, q, np.zeros(6), target)
    assert set(spy.periods) == {0.001}
