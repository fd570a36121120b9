"""Simulation: arm under gravity, laser, F/T, base velocity loop, cart, events, determinism, bad input."""
import math

import mujoco
import numpy as np
import pytest

from mm_common.errors import InvalidParameter
from mm_common.puma560 import Puma560
from mm_sim_bridge.params import InvalidEvent, SimBridgeParams, parse_events
from mm_sim_bridge.simulation import Simulation, stiction_force, stribeck_limit

Q_DOWN = (0.0, math.pi / 4, -math.pi, 0.0, -math.pi / 4, 0.0)   # flange z pointing down
QUIET = dict(ft_noise_force_std_n=0.0, ft_noise_torque_std_nm=0.0, scan_noise_std_m=0.0)


def test_zero_torque_lets_the_arm_fall():
    """With zero commanded torque (no hold) the shoulder and elbow fall under gravity."""
    sim = Simulation(SimBridgeParams(base_fixed=True, arm_hold_without_command=False,
                                     initial_arm_q=(0.0, 0.3, -1.2, 0.0, 0.0, 0.0)))
    q0 = sim.joint_state()[0]
    for _ in range(500):
        sim.set_arm_effort(np.zeros(6))
        sim.step()
    q1 = sim.joint_state()[0]
    assert abs(q1[1] - q0[1]) > 0.2 or abs(q1[2] - q0[2]) > 0.2


def test_gravity_compensation_holds_the_arm():
    """Commanding Pinocchio's g(q) of the table model holds the arm (no friction to help)."""
    q_init = (0.0, 0.3, -1.2, 0.0, 0.4, 0.0)
    sim = Simulation(SimBridgeParams(base_fixed=True, arm_hold_without_command=False,
                                     friction_scale=0.0, ft_mass_kg=0.0, gripper_mass_kg=0.0,
                                     initial_arm_q=q_init))
    robot = Puma560.create()
    for _ in range(1000):
        q, _, _ = sim.joint_state()
        sim.set_arm_effort(robot.gravity(q))
        sim.step()
    q, dq, tau = sim.joint_state()
    np.testing.assert_allclose(q, q_init, atol=2e-3)
    assert np.abs(dq).max() < 1e-2
    np.testing.assert_allclose(tau, robot.gravity(q), atol=1e-9)   # effort = applied torque


def test_internal_hold_keeps_the_arm_without_a_controller():
    """arm_hold_without_command: no command ever received, the arm stays where it started."""
    sim = Simulation(SimBridgeParams(base_fixed=True))
    q0 = sim.joint_state()[0]
    sim.step(1000)
    assert sim.arm_holding
    np.testing.assert_allclose(sim.joint_state()[0], q0, atol=5e-3)


def test_beam_reads_a_placed_obstacle_within_one_resolution_step():
    """The centre beam reads the distance to an obstacle's face within one 50 mm step."""
    for d_face in (0.73, 1.5, 3.21):
        ev = (f'[{{t: 0.0, action: place_obstacle, name: box, x: {0.28 + d_face + 0.1}, y: 0.0, '
              'size: [0.2, 1.0, 0.6], frame: base}]')
        sim = Simulation(SimBridgeParams(events=ev, **QUIET))
        r = sim.scan()
        mid = len(r) // 2
        assert abs(r[mid] - d_face) <= 0.05 / 2 + 1e-9
        assert abs(sim.scan_true()[mid] - d_face) < 1e-4   # mj_multiRay is ~2e-5 m accurate
        assert r[mid] % 0.05 == pytest.approx(0.0, abs=1e-9) or r[mid] % 0.05 == pytest.approx(0.05)


def test_scan_shape_rep117_and_noise():
    """360 beams over [-pi/2, pi/2]; +inf without return; noisy ranges stay near the truth."""
    sim = Simulation(SimBridgeParams())
    r = sim.scan()
    assert r.shape == (360,)
    assert sim.scan_angles[0] == pytest.approx(-math.pi / 2)
    assert sim.scan_angles[-1] == pytest.approx(math.pi / 2)
    assert np.all(np.isposinf(r))          # empty world: no returns
    ev = '[{t: 0, action: place_obstacle, name: w, x: 2.38, y: 0, size: [0.2, 6.0, 1.0], frame: base}]'
    sim = Simulation(SimBridgeParams(events=ev, scan_noise_std_m=0.01))
    errs = sim.scan()[150:210] - sim.scan_true()[150:210]
    assert np.all(np.abs(errs) <= 0.025 + 4 * 0.01)


def test_robot_is_invisible_to_its_own_laser():
    """The base and arm are in the excluded geom group: an empty scene gives no returns at all."""
    sim = Simulation(SimBridgeParams(initial_arm_q=(1.5, 1.2, -0.3, 0.0, 0.0, 0.0)))
    assert np.all(np.isposinf(sim.scan_true()))


def test_ft_reads_the_weight_of_the_held_mass():
    """Flange down and still: F_z in the sensor frame equals the gripper's weight m g."""
    for mass in (0.2, 2.0):
        sim = Simulation(SimBridgeParams(base_fixed=True, initial_arm_q=Q_DOWN, gripper_mass_kg=mass,
                                         **QUIET))
        sim.step(300)
        w = sim.wrist_ft()
        assert w[2] == pytest.approx(mass * 9.81, rel=1e-3)
        assert np.abs(w[:2]).max() < 1e-3 * mass * 9.81 + 1e-6
        assert np.abs(w[3:]).max() < 1e-3      # COM on the sensor axis: no moment


def test_ft_bias_and_noise_options():
    """The bias adds in the sensor frame; the noise has the configured standard deviation."""
    p = dict(base_fixed=True, initial_arm_q=Q_DOWN, ft_bias_force_n=(1.0, -2.0, 3.0))
    sim = Simulation(SimBridgeParams(ft_noise_force_std_n=0.0, ft_noise_torque_std_nm=0.0, **p))
    sim.step(300)
    np.testing.assert_allclose(sim.wrist_ft()[:3] - sim.wrist_ft_true()[:3], [1.0, -2.0, 3.0], atol=1e-12)
    sim = Simulation(SimBridgeParams(ft_noise_force_std_n=0.5, **p))
    sim.step(300)
    samples = np.array([sim.wrist_ft()[0] - sim.wrist_ft_true()[0] - 1.0 for _ in range(2000)])
    assert np.std(samples) == pytest.approx(0.5, rel=0.1)


def test_blocked_base_stays_put_while_its_velocity_loop_saturates():
    """An obstacle 0.2 m ahead stops the base; the drive force sits at its limit."""
    ev = '[{t: 0, action: place_obstacle, name: wall, x: 0.6, y: 0, size: [0.2, 2.0, 0.8], frame: base}]'
    sim = Simulation(SimBridgeParams(events=ev))
    for _ in range(300):
        sim.set_cmd_vel(0.5, 0.0, 0.0)
        sim.step(10)
    x_blocked = sim.base_pose()[0]
    assert x_blocked == pytest.approx(0.2, abs=0.01)     # front face at 0.5 m, radius 0.3 m
    for _ in range(100):
        sim.set_cmd_vel(0.5, 0.0, 0.0)
        sim.step(10)
    assert sim.base_pose()[0] == pytest.approx(x_blocked, abs=2e-3)
    assert abs(sim.base_twist()[0]) < 1e-2
    assert sim.base_saturated[0]
    assert sim.base_force_body[0] == pytest.approx(sim.params.base_force_limit_n)


def test_free_base_tracks_commanded_twist_with_acceleration_limit():
    """Free base: velocity follows the command, reaching it no faster than the acceleration limit."""
    sim = Simulation(SimBridgeParams(base_max_lin_acc_mps2=1.0))
    for _ in range(10):
        sim.set_cmd_vel(0.4, 0.0, 0.0)
        sim.step(10)
    assert sim.base_twist()[0] <= 0.1 + 0.02           # 0.1 s at 1 m/s^2
    for _ in range(100):
        sim.set_cmd_vel(0.4, -0.2, 0.3)
        sim.step(10)
    np.testing.assert_allclose(sim.base_twist(), [0.4, -0.2, 0.3], atol=0.02)
    assert not sim.base_saturated.any()


def test_stale_cmd_vel_stops_the_base():
    """Without /cmd_vel for cmd_vel_timeout_s the base brakes to a stop."""
    sim = Simulation(SimBridgeParams(cmd_vel_timeout_s=0.2))
    for _ in range(50):
        sim.set_cmd_vel(0.3, 0.0, 0.0)
        sim.step(10)
    sim.step(1000)
    assert abs(sim.base_twist()[0]) < 1e-3


def _trajectory(seed):
    ev = ('[{t: 0.2, action: place_obstacle, name: a, x: 1.0, y: 0.3, size: [0.3, 0.3, 0.5], '
          'frame: base}, {t: 0.6, action: remove_obstacle, name: a}]')
    sim = Simulation(SimBridgeParams(seed=seed, events=ev))
    robot = Puma560.create()
    out = []
    for k in range(800):
        q, dq, _ = sim.joint_state()
        sim.set_arm_effort(robot.gravity(q) + 50.0 * (np.array(sim.params.initial_arm_q) - q) - 5.0 * dq)
        if k % 10 == 0:
            sim.set_cmd_vel(0.2, 0.0, 0.1)
        out.append(np.concatenate([q, sim.base_pose(), sim.wrist_ft(),
                                   sim.scan() if k % 50 == 0 else np.zeros(360)]))
        sim.step()
    return np.array(out)


def test_same_seed_gives_identical_trajectories():
    """Two runs with one seed are bit-identical (physics, events and sensor noise)."""
    a, b = _trajectory(7), _trajectory(7)
    assert np.array_equal(a, b)
    c = _trajectory(8)
    assert not np.array_equal(a, c)          # the noise depends on the seed ...
    np.testing.assert_allclose(a[:, :9], c[:, :9], atol=1e-12)   # ... the physics does not


def test_bad_arm_commands_are_refused_or_clamped_and_counted():
    """Wrong length and NaN/Inf are refused (last command held); over-limit values are clamped."""
    sim = Simulation(SimBridgeParams(base_fixed=True))
    assert sim.set_arm_effort([1.0, 2.0, 3.0, 0.0, 0.0, 0.0])
    assert not sim.set_arm_effort([1.0, 2.0])
    assert not sim.set_arm_effort([float('nan')] * 6)
    assert not sim.set_arm_effort([0, 0, float('inf'), 0, 0, 0])
    assert not sim.set_arm_effort('garbage')
    np.testing.assert_allclose(sim.arm_effort_cmd, [1, 2, 3, 0, 0, 0])
    assert sim.set_arm_effort([1000.0, -1000.0, 0, 0, 0, 50.0])
    np.testing.assert_allclose(sim.arm_effort_cmd, [97.6, -186.4, 0, 0, 0, 21.3])
    c = sim.counters
    assert (c.arm_received, c.arm_refused, c.arm_clamped) == (6, 4, 1)
    sim.step(10)
    assert np.all(np.isfinite(sim.joint_state()[0]))


def test_bad_base_commands_are_refused_or_clamped():
    """Non-finite twists are refused, over-limit twists clamped to the velocity limits."""
    sim = Simulation(SimBridgeParams())
    assert not sim.set_cmd_vel(float('nan'), 0.0, 0.0)
    assert sim.set_cmd_vel(5.0, 0.0, -9.0)
    np.testing.assert_allclose(sim.cmd_vel, [1.0, 0.0, -1.5])
    assert (sim.counters.base_refused, sim.counters.base_clamped) == (1, 1)


def _cart_sim(**kw):
    return Simulation(SimBridgeParams(base_fixed=True, cart_enabled=True,
                                      initial_cart_pose=(3.0, 0.0, 0.0), **kw))


def _push_cart(sim, force_world, steps, at='axle'):
    cid = sim.model.body('cart').id
    for _ in range(steps):
        sim.data.xfrc_applied[cid, :3] = force_world
        if at == 'axle':   # xfrc acts at the COM; add the moment that moves it to the axle point
            com = sim.data.xipos[cid]
            axle = sim.data.xpos[cid]
            sim.data.xfrc_applied[cid, 3:] = np.cross(axle - com, force_world)
        sim.step()
    sim.data.xfrc_applied[cid] = 0.0


def test_cart_static_friction_then_rolls():
    """A push below the breakaway force leaves the cart at rest; above it the cart rolls forward."""
    sim = _cart_sim()
    _push_cart(sim, [15.0, 0.0, 0.0], 1000)        # breakaway 0.06 * 45 * 9.81 = 26.5 N
    assert abs(sim.cart_twist()[0]) < 1e-4
    assert abs(sim.cart_pose()[0] - 3.0) < 1e-4     # contact deflection only, no creep
    _push_cart(sim, [60.0, 0.0, 0.0], 1000)
    assert sim.cart_twist()[0] > 0.3


def test_cart_fixed_axle_does_not_slip_sideways_until_friction_limit():
    """A lateral push at the axle below mu N does not move it sideways; above it (slip patch) it slips."""
    sim = _cart_sim()
    _push_cart(sim, [0.0, 100.0, 0.0], 2000)        # mu N_axle = 0.8 * 221 N = 177 N
    assert abs(sim.cart_twist()[1]) < 1e-4
    assert abs(sim.cart_pose()[1]) < 1e-3           # (6.6) holds: no sideways creep of the axle
    assert not sim.cart_slipping
    sim = _cart_sim(events='[{t: 0, action: set_slip_patch, x0: 2, y0: -1, x1: 4, y1: 1, mu: 0.1}]')
    _push_cart(sim, [0.0, 100.0, 0.0], 300)
    assert sim.cart_slipping                     # limit 0.1 * 221 N = 22 N < 100 N
    assert sim.cart_pose()[1] > 0.05


def test_grasp_engages_at_the_current_pose_and_pushes_the_cart():
    """grasp engage welds gripper to handle without a jump; the base then pushes the cart along."""
    sim0 = Simulation(SimBridgeParams())
    tool = sim0.ee_pose()[0]
    sim = Simulation(SimBridgeParams(cart_enabled=True, initial_cart_pose=(tool[0] + 0.89, tool[1], 0.0),
                                     events='[{t: 0.05, action: grasp, engage: true}]', **QUIET))
    sim.step(60)
    assert sim.grasp_engaged
    cart0 = sim.cart_pose()
    assert cart0[0] == pytest.approx(tool[0] + 0.89, abs=1e-4)
    for _ in range(200):
        sim.set_cmd_vel(0.2, 0.0, 0.0)
        sim.step(10)
    moved = sim.cart_pose()[0] - cart0[0]
    assert moved == pytest.approx(sim.base_pose()[0], abs=0.01) and moved > 0.2
    assert sim.wrist_ft()[2] < -3.0        # the cart's rolling resistance pushes back on the tool


def test_place_obstacle_in_base_frame_and_remove():
    """frame: base places relative to the base pose at event time; remove parks it away."""
    ev = ('[{t: 0.0, action: place_obstacle, name: a, x: 1.5, y: 0.0, size: [0.2, 0.2, 0.5], frame: base},'
          ' {t: 0.01, action: remove_obstacle, name: a}]')
    sim = Simulation(SimBridgeParams(initial_base_pose=(1.0, 2.0, math.pi / 2), events=ev))
    bid = sim.model.body('obstacle0').id
    np.testing.assert_allclose(sim.data.xpos[bid][:2], [1.0, 3.5], atol=1e-9)
    sim.step(10)
    assert sim.data.xpos[bid][2] < -10
    assert [a for _, a in sim.event_log] == ['place_obstacle', 'remove_obstacle']


@pytest.mark.parametrize('text', ['{t: 1}', '[{t: -1, action: grasp, engage: true}]',
                                  '[{t: 1, action: fly}]', '[{t: 1, action: grasp}]',
                                  '[{t: 1, action: place_obstacle, name: a, x: 1}]',
                                  '[{t: 1, action: place_obstacle, name: a, x: 1, y: 0, size: [1, 0, 1]}]',
                                  '[{t: 1, action: set_slip_patch, x0: 0, y0: 0, x1: 1, y1: 1}]', '[: bad'])
def test_malformed_events_are_refused_with_a_reason(text):
    """Bad events raise InvalidEvent (the node refuses to start, exit 2)."""
    with pytest.raises(InvalidEvent):
        parse_events(text)


def test_parameter_checks():
    """Rates must divide the step rate; lockstep periods must match the sensor rates; q within limits."""
    with pytest.raises(InvalidParameter):
        SimBridgeParams(odom_rate_hz=300.0)
    with pytest.raises(InvalidParameter):
        SimBridgeParams(lockstep_inputs=('cmd_vel',), odom_rate_hz=50.0)
    with pytest.raises(InvalidParameter):
        SimBridgeParams(lockstep_inputs=('teleport',))
    with pytest.raises(InvalidParameter):
        SimBridgeParams(initial_arm_q=(0.0, 0.0, 3.0, 0.0, 0.0, 0.0))
    with pytest.raises(InvalidParameter):
        SimBridgeParams(mode='fast')
    with pytest.raises(InvalidEvent):
        SimBridgeParams(events='[{t: 1, action: grasp, engage: true}]')      # no cart
    many = ', '.join(f'{{t: 0, action: place_obstacle, name: o{i}, x: 5, y: {i}}}' for i in range(9))
    with pytest.raises(InvalidEvent):
        SimBridgeParams(events=f'[{many}]')                                   # pool of 8
    assert SimBridgeParams(lockstep_inputs=('arm_effort', 'cmd_vel')).sync_inputs == ('arm_effort', 'cmd_vel')
    assert SimBridgeParams().sync_inputs == ()


def test_mujoco_state_is_finite_after_a_long_mixed_run():
    """Smoke: base, arm hold, cart and events for 3 s keep every state finite."""
    ev = '[{t: 1.0, action: place_obstacle, name: a, x: 1.2, y: 0.0, size: [0.3, 0.3, 0.5], frame: base}]'
    sim = Simulation(SimBridgeParams(cart_enabled=True, initial_cart_pose=(-2.0, 0.0, 0.0), events=ev))
    for _ in range(300):
        sim.set_cmd_vel(0.3, 0.1, 0.2)
        sim.step(10)
    assert np.all(np.isfinite(sim.data.qpos)) and np.all(np.isfinite(sim.data.qvel))
    assert sim.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number == 0


def test_estop_brakes_the_base_and_holds_the_arm():
    """Emergency stop: the base comes to rest despite /cmd_vel, the arm is held despite zero torque."""
    sim = Simulation(SimBridgeParams(arm_hold_without_command=False))
    for _ in range(50):
        sim.set_cmd_vel(0.5, 0.0, 0.0)
        sim.set_arm_effort(np.zeros(6))
        sim.step(10)
    sim.set_estop(True)
    q_stop = sim.joint_state()[0]
    for _ in range(100):
        sim.set_cmd_vel(0.5, 0.0, 0.0)
        sim.set_arm_effort(np.zeros(6))
        sim.step(10)
    assert abs(sim.base_twist()[0]) < 1e-3
    assert np.abs(sim.joint_state()[1]).max() < 1e-2
    assert np.abs(sim.joint_state()[0] - q_stop).max() < 0.1
    sim.set_estop(False)
    for _ in range(100):
        sim.set_cmd_vel(0.5, 0.0, 0.0)
        sim.step(10)
    assert sim.base_twist()[0] == pytest.approx(0.5, abs=0.02)


def test_default_cart_handle_is_at_the_default_tool_point():
    """With default poses the handle site coincides with the tool point (grasp at t = 0 works)."""
    sim = Simulation(SimBridgeParams(cart_enabled=True))
    np.testing.assert_allclose(sim.site_pose('cart_handle')[0], sim.ee_pose()[0], atol=2e-3)


def test_place_obstacle_ahead_of_the_base_front():
    """ahead_m: the box's near face sits that far in front of the base's front; the laser agrees."""
    ev = '[{t: 0, action: place_obstacle, name: b, ahead_m: 0.05, size: [0.2, 0.6, 0.6]}]'
    sim = Simulation(SimBridgeParams(initial_base_pose=(1.0, 0.0, 0.0), events=ev, **QUIET))
    bid = sim.model.body('obstacle0').id
    assert sim.data.xpos[bid][0] == pytest.approx(1.0 + 0.3 + 0.05 + 0.1)
    assert sim.scan_true()[180] == pytest.approx(0.3 + 0.05 - 0.28, abs=1e-4)
    with pytest.raises(InvalidEvent):
        parse_events('[{t: 0, action: place_obstacle, name: b, ahead_m: 0.05, x: 1.0}]')


@pytest.mark.parametrize('v, drift, limit, f_expected, drift_expected', [
    ([0.0], [0.0], 10.0, [0.0], [0.0]),                  # at rest, no load
    ([0.0], [1e-5], 10.0, [-2.0], [1e-5]),               # sticking: spring force k d
    ([0.0], [1e-3], 10.0, [-10.0], [5e-5]),              # would exceed: slides at the limit
    ([1.0], [0.0], 10.0, [-10.0], [-(-10.0 + 5e3) / 2e5]),
    ([0.3, 0.4], [0.0, 0.0], 10.0, [-6.0, -8.0], None),  # 2-D: opposes the velocity, |f| = limit
])
def test_stiction_force_table(v, drift, limit, f_expected, drift_expected):
    """Elastoplastic contact: spring-damper below the limit, sliding at the limit above it."""
    f, d = stiction_force(np.array(v), np.array(drift), 2e5, 5e3, limit)
    np.testing.assert_allclose(f, f_expected, atol=1e-9)
    if drift_expected is not None:
        np.testing.assert_allclose(d, drift_expected, atol=1e-12)


def test_stribeck_limit_falls_from_static_to_rolling():
    """The friction bound is the static level at rest and the rolling level at speed."""
    assert stribeck_limit(0.0, 2.0, 6.0, 0.02) == pytest.approx(6.0)
    assert stribeck_limit(0.2, 2.0, 6.0, 0.02) == pytest.approx(2.0)
    assert 2.0 < stribeck_limit(0.02, 2.0, 6.0, 0.02) < 6.0


def test_ground_truth_pose_is_of_the_published_joint_state():
    """mj_step computes site poses before integrating: read after a step they lag qpos by one
    period. ee_pose() must describe the same configuration as joint_state() (FK of its q)."""
    from mm_common.frames import rot_z
    from mm_common.puma560 import MOUNT_XYZ_IN_BASE, MOUNT_YAW_IN_BASE, build_model
    import pinocchio as pin
    sim = Simulation(SimBridgeParams(base_fixed=True, arm_hold_without_command=False,
                                     friction_scale=0.0))
    model = build_model()
    data = model.createData()
    fid = model.getFrameId('tool')
    for _ in range(50):                     # the arm falls: it moves every step
        sim.set_arm_effort(np.zeros(6))
        sim.step()
    q, dq, _ = sim.joint_state()
    assert np.linalg.norm(dq) > 0.1
    pin.framesForwardKinematics(model, data, q)
    x, y, yaw = sim.base_pose()
    R_wa = rot_z(yaw) @ rot_z(MOUNT_YAW_IN_BASE)
    p_expected = np.array([x, y, 0.0]) + rot_z(yaw) @ np.array(MOUNT_XYZ_IN_BASE) \
        + R_wa @ data.oMf[fid].translation
    p, R = sim.ee_pose()
    np.testing.assert_allclose(p, p_expected, atol=1e-9)
    np.testing.assert_allclose(R, R_wa @ data.oMf[fid].rotation, atol=1e-9)


def test_the_actuator_check_replaces_a_non_finite_or_over_limit_drive_output():
    """The last check at the actuator (never taken through set_arm_effort, which refuses or
    clamps): a NaN or a too large stored command is applied as a finite, clipped torque and
    counted; the input staleness flags follow the command timeouts."""
    sim = Simulation(SimBridgeParams(arm_hold_without_command=False))
    assert sim.arm_command_stale and sim.cmd_vel_stale
    sim.set_arm_effort(np.zeros(6))
    sim.set_cmd_vel(0.0, 0.0, 0.0)
    sim.step(1)
    assert not sim.arm_command_stale and not sim.cmd_vel_stale
    sim.arm_effort_cmd = np.array([np.nan, 1e6, 0.0, 0.0, 0.0, 0.0])   # bypasses the checks
    sim.step(1)
    assert sim.counters.drive_guarded == 1
    assert np.all(np.isfinite(sim.arm_applied))
    assert np.all(np.abs(sim.arm_applied) <= sim.torque_limits)
    sim.step(int(round(max(sim.params.arm_command_timeout_s, sim.params.cmd_vel_timeout_s)
                       / sim.params.timestep_s)) + 2)
    assert sim.arm_command_stale and sim.cmd_vel_stale
