"""The cart EKF (§6.3.3): analytic Jacobians, the laser model against MuJoCo's rays, the sliding
window, convergence and consistency (NEES) on a straight push."""
import math

import mujoco
import numpy as np
import pytest

from mm_cart_pushing.cart_ekf import (CartEkf, CartEkfParams, disturbance_statistic,
                                      face_ranges_and_jacobian,
                                      handle_jacobian, handle_measurement,
                                      handle_wrench_from_wrist_ft, laser_origin_world, nees,
                                      nees_bound, process_step, ray_box_ranges, select_cart_beams)
from mm_cart_pushing.cart_model import (CartModel, CartModelParams, cart_params_from_simulator,
                                        handle_position, world_force_from_components)
from mm_cart_pushing.errors import InvalidCartParameter
from mm_cart_pushing.motion_planning import wrap_angle
from mm_sim_bridge.params import SimBridgeParams
from mm_sim_bridge.simulation import Simulation

CART = CartModelParams()
ANGLES = np.linspace(-math.pi / 2, math.pi / 2, 360)
LASER = (0.28, 0.0)
P0 = np.diag([0.03, 0.03, 0.03, 0.03, 0.03]) ** 2


def _synthetic_scan(base_pose, cart_pose, rng, noise=0.01, resolution=0.05):
    """The simulator's laser model on the box outline: noise, then 50 mm quantisation."""
    o = laser_origin_world(base_pose, LASER)
    a = ANGLES + base_pose[2]
    r, _, _ = ray_box_ranges(o, np.stack([np.cos(a), np.sin(a)], 1), cart_pose, CART)
    hit = np.isfinite(r)
    r[hit] = np.round((r[hit] + rng.normal(0.0, noise, hit.sum())) / resolution) * resolution
    return r


def test_process_jacobian_matches_finite_differences():
    """process_step's Phi is d X(t + dt) / d X(t) of the sub-stepped model."""
    F = np.array([20.0, 9.0])
    for x in ([1.0, 2.0, 0.4, 0.15, 0.2], [0.0, 0.5, -1.0, 0.002, -0.05]):
        x = np.array(x)
        _, Phi = process_step(x, F, 0.05, CART, 0.5)
        N = np.zeros((5, 5))
        for j in range(5):
            h = np.zeros(5)
            h[j] = 1e-7
            N[:, j] = (process_step(x + h, F, 0.05, CART, 0.5)[0]
                       - process_step(x - h, F, 0.05, CART, 0.5)[0]) / 2e-7
        assert np.allclose(Phi, N, rtol=1e-5, atol=1e-5)


def test_external_force_columns_match_finite_differences():
    """d X(t + dt) / d (d, tau_e) of process_step (the EKF's external force along the heading and
    yaw torque) equals central differences of the sub-stepped model."""
    x = np.array([0.1, 1.8, 1.4, 0.08, 0.05])
    F = np.array([12.0, 30.0])
    ext = np.array([-15.0, 2.0])
    _, _, G = process_step(x, F, 0.05, CART, 0.5, external=ext, with_external_columns=True)
    for j, h in enumerate((1e-3, 1e-3)):
        dp, dm = ext.copy(), ext.copy()
        dp[j] += h
        dm[j] -= h
        N = (process_step(x, F, 0.05, CART, 0.5, external=dp)[0]
             - process_step(x, F, 0.05, CART, 0.5, external=dm)[0]) / (2 * h)
        np.testing.assert_allclose(G[:, j], N, atol=1e-7)
    assert G[3, 0] > 0.0 and G[4, 1] > 0.0       # a forward force speeds the cart up


def test_external_force_takes_an_obstacle():
    """A cart pushed with 60 N that the handle shows at rest (an obstacle): the external force
    estimate goes to about -60 N + friction and the forward speed stays near zero, instead of
    the pushed model's acceleration."""
    x0 = np.array([0.15, 1.8, math.pi / 2, 0.0, 0.0])
    ekf = CartEkf(x0, np.diag([0.01, 0.01, 0.02, 0.02, 0.02]) ** 2, CART)
    F = np.array([0.0, 60.0])
    h = handle_measurement(x0, CART.handle_to_axle_m)
    for _ in range(100):                       # 0.5 s at 200 Hz
        ekf.predict(0.005, F)
        ekf.update_handle(h)
    d, sd = ekf.external_force
    assert d < -40.0 and abs(d + 60.0) < 2.0 * sd
    assert abs(ekf.x[3]) < 0.01
    assert np.linalg.norm(ekf.x[:2] - x0[:2]) < 0.005


def test_beam_jacobian_matches_finite_differences():
    """d r / d(x_c, y_c, theta_c) of each face model, against central differences."""
    base = np.array([0.1, -0.1, 0.2])
    pose = np.array([1.9, 0.1, 0.35])
    o = laser_origin_world(base, LASER)
    a = ANGLES + base[2]
    dirs = np.stack([np.cos(a), np.sin(a)], 1)
    r, face, _ = ray_box_ranges(o, dirs, pose, CART)
    hit = np.isfinite(r)
    assert len(set(face[hit])) >= 2                      # two faces seen
    rf, J = face_ranges_and_jacobian(o, dirs[hit], face[hit], pose, CART)
    assert rf == pytest.approx(r[hit])
    for j in range(3):
        h = np.zeros(3)
        h[j] = 1e-7
        d = (face_ranges_and_jacobian(o, dirs[hit], face[hit], pose + h, CART)[0]
             - face_ranges_and_jacobian(o, dirs[hit], face[hit], pose - h, CART)[0]) / 2e-7
        assert J[:, j] == pytest.approx(d, abs=1e-6)


def test_handle_jacobian_matches_finite_differences():
    """d h / d X of the handle position measurement."""
    x = np.array([1.0, 2.0, 0.7, 0.1, 0.0])
    H = handle_jacobian(x, 0.89)
    for j in range(5):
        e = np.zeros(5)
        e[j] = 1e-7
        d = (handle_measurement(x + e, 0.89) - handle_measurement(x - e, 0.89)) / 2e-7
        assert H[:, j] == pytest.approx(d, abs=1e-7)


@pytest.mark.parametrize('pose', [(1.756, -0.15, 0.0), (1.9, 0.2, 0.35), (1.5, 0.4, -0.6)])
def test_box_outline_ranges_equal_mujoco_rays(pose):
    """The predicted ranges on the box outline equal the simulator's mj_multiRay ranges (1e-9 m)
    for every beam that hits the cart, and the outline is hit exactly where MuJoCo hits it."""
    sp = SimBridgeParams(cart_enabled=True, initial_cart_pose=pose)
    sim = Simulation(sp)
    cart = cart_params_from_simulator(sim.scene, sp)
    r_sim = sim.scan_true()
    o = laser_origin_world(sim.base_pose(), sim.scene.laser_xyz_in_base[:2])
    a = sim.scan_angles + sim.base_pose()[2]
    r, _, _ = ray_box_ranges(o, np.stack([np.cos(a), np.sin(a)], 1), sim.cart_pose(), cart)
    assert np.array_equal(np.isfinite(r), np.isfinite(r_sim))
    assert np.isfinite(r).sum() > 50
    assert np.max(np.abs(r[np.isfinite(r)] - r_sim[np.isfinite(r)])) < 1e-9


def test_window_drops_the_environment_beside_the_cart():
    """In a real MuJoCo scan with an obstacle just beside the cart, the selected beams are all on
    the cart (their true ranges agree with the outline at the true pose) though the prediction is
    off by 4 cm and 0.04 rad."""
    sp = SimBridgeParams(cart_enabled=True, initial_cart_pose=(1.756, -0.15, 0.0))
    sim = Simulation(sp)
    sim.place_obstacle('box', 1.2, 0.35, 0.0, (0.2, 0.2, 0.6))
    mujoco.mj_forward(sim.model, sim.data)
    r_meas, r_true = sim.scan(), sim.scan_true()
    truth = sim.cart_pose()
    o = laser_origin_world(sim.base_pose(), LASER)
    a = sim.scan_angles
    r_cart, _, _ = ray_box_ranges(o, np.stack([np.cos(a), np.sin(a)], 1), truth, CART)
    on_obstacle = np.isfinite(r_true) & ~np.isfinite(r_cart)
    assert on_obstacle.sum() > 5
    sel = select_cart_beams(r_meas, a, sim.base_pose(), truth + np.array([0.04, 0.03, 0.04]),
                            np.diag([0.03, 0.03, 0.03]) ** 2, CART,
                            handle_xy=handle_position(truth, 0.89))
    assert len(sel.indices) == CartEkfParams().max_beams
    assert not on_obstacle[sel.indices].any()
    assert np.all(np.abs(r_true[sel.indices] - r_cart[sel.indices]) < 1e-9)
    lo, hi = sel.window_rad
    assert lo < a[sel.indices].min() and a[sel.indices].max() < hi


def test_update_with_a_mujoco_scan_corrects_the_pose():
    """Five EKF scan updates (50 ms apart) with the simulator's noisy, quantised scans of a cart at
    rest correct a (4 cm, -3 cm, 0.05 rad) prior error of the rear face's position along its
    normal and of the heading (to < 1.5 cm, 0.03 rad; the quantisation errors of a cart at rest
    repeat from scan to scan); the face alone does not fix the axle (the rear face's offset o_r
    behind the handle is a state) nor the lateral position: the handle position from kinematics
    does (the estimated handle within 5 mm, o_r within 1.5 cm of the simulated 0.05 m)."""
    sp = SimBridgeParams(cart_enabled=True, initial_cart_pose=(1.8, -0.1, 0.1), seed=3)
    sim = Simulation(sp)
    truth = sim.cart_pose()
    prior = np.r_[truth + np.array([0.04, -0.03, 0.05]), 0.0, 0.0]
    ekf = CartEkf(prior, np.diag([0.05, 0.05, 0.06, 0.03, 0.03]) ** 2)
    for _ in range(5):
        ekf.predict(0.05, np.zeros(2))
        sel = ekf.update_scan(sim.scan(), sim.scan_angles, sim.base_pose())
        assert len(sel.indices) >= 10 and set(sel.faces) == {0}
        sim.step(50)
    e1 = np.array([math.cos(truth[2]), math.sin(truth[2])])
    rear = e1 @ ekf.x[:2] - 0.89 - ekf.rear_overhang[0]          # the rear face along e1
    assert abs(rear - (e1 @ truth[:2] - 0.89 - 0.05)) < 0.015 and abs(ekf.x[2] - truth[2]) < 0.03
    for _ in range(3):
        ekf.update_handle(handle_position(truth, 0.89))
    assert np.linalg.norm(handle_position(ekf.x, 0.89) - handle_position(truth, 0.89)) < 0.005
    assert abs(ekf.rear_overhang[0] - 0.05) < 0.015


def _straight_push_run(seed, x0_error, seconds=6.0, disturb=True, params=None):
    """A cart pushed along its heading (32 N plus a slow steering wiggle), with ``disturb`` white
    disturbance accelerations of the filter's own intensity, the base following the handle; the EKF at 100 Hz
    with the measured force (0.2 N noise), the handle from kinematics (5 mm) and the laser
    (synthetic scan of the box, 0.01 m noise, 50 mm quantisation) at 20 Hz."""
    rng = np.random.default_rng(seed)
    prm = params if params is not None else CartEkfParams()
    model = CartModel(CART)
    truth = np.array([1.756, -0.15, 0.0, 0.0, 0.0])
    ekf = CartEkf(truth + x0_error, P0, CART, prm)
    dt, out = 0.01, []
    for k in range(int(seconds / dt)):
        t = k * dt
        F_body = (32.0, 4.0 * math.sin(1.5 * t))
        F = world_force_from_components(*F_body, truth[2])
        truth = model.step(truth, F, dt, max_substep_s=2e-3)
        n = rng.normal(size=3) if disturb else np.zeros(3)
        truth[3] += math.sqrt(prm.accel_noise_density * dt) * n[0]
        truth[4] += math.sqrt(prm.yaw_accel_noise_density * dt) * n[1]
        e2 = np.array([-math.sin(truth[2]), math.cos(truth[2])])
        truth[:2] += math.sqrt(prm.lateral_slip_density * dt) * n[2] * e2
        ekf.predict(dt, F + rng.normal(0.0, 0.2, 2))
        if k % 5 == 4:
            hx = handle_position(truth, 0.89)
            base = np.array([hx[0] - 0.616, hx[1], 0.0])       # the base follows the handle
            ekf.update_scan(_synthetic_scan(base, truth, rng), ANGLES, base)
            ekf.update_handle(hx + rng.normal(0.0, prm.handle_position_std_m, 2))
            out.append((t, truth.copy(), ekf.x, ekf.P))
    return out


@pytest.mark.parametrize('switched', [False, True], ids=['default', 'switched_quiet_2N'])
def test_ekf_converges_on_a_straight_push(switched):
    """Without disturbances in the truth, from a (8 cm, -6 cm, 0.1 rad, 0.05 m/s) initial error the
    estimate is near the truth after 2 s of pushing and stays there, three seeds.

    Default (the external force and torque always fast random walks): v1 is observable only
    through the 5 mm handle track, so the speed is as noisy as the filter says (its sigma
    0.09 m/s): RMS < 1.5 cm, 0.015 rad, 0.08 m/s (measured 0.79-1.10 cm, 0.009-0.013 rad,
    0.056-0.063 m/s) and every sample within 3.5 of the filter's own standard deviations
    (measured at most 2.5). Switched (quiet densities (2 N)^2/s while the handle innovations are
    white): the speed leans on the measured force again: RMS < 1 cm, 0.01 rad, 0.02 m/s
    (measured 0.38-0.57 cm, 0.006-0.007 rad, 0.010-0.015 m/s), every sample within 2.5 cm,
    0.03 rad, 0.05 m/s (filter sigma 1.0 cm, 0.012 rad, 0.026 m/s)."""
    kw = dict(external_force_quiet_density=4.0, external_torque_quiet_density=4.0) if switched \
        else {}
    err, z = [], []
    for seed in (1, 2, 3):
        out = _straight_push_run(seed, np.array([0.08, -0.06, 0.1, 0.05, 0.0]), disturb=False,
                                 params=CartEkfParams(**kw))
        assert out[-1][1][0] > 2.3                               # the cart really moved
        for t, x, xe, P in out:
            if t > 2.0:
                e = x - xe
                e[2] = wrap_angle(e[2])
                err.append((np.linalg.norm(e[:2]), abs(e[2]), abs(e[3])))
                z.append((math.sqrt(e[:2] @ np.linalg.solve(P[:2, :2], e[:2])),
                          abs(e[2]) / math.sqrt(P[2, 2]), abs(e[3]) / math.sqrt(P[3, 3])))
    err, z = np.array(err), np.array(z)
    rms = np.sqrt(np.mean(err ** 2, axis=0))
    if switched:
        assert np.all(rms < (0.01, 0.01, 0.02)), rms
        assert np.all(err.max(axis=0) < (0.025, 0.03, 0.05)), err.max(axis=0)
    else:
        assert np.all(rms < (0.015, 0.015, 0.08)), rms
        assert np.all(z.max(axis=0) < 3.5), z.max(axis=0)


def test_disturbance_statistic_switches_on_a_biased_innovation():
    """The external states' switch: white normalised handle innovations keep the weighted mean
    within 4 of its standard deviations (sqrt(alpha / (2 - alpha))); innovations biased by
    1.5 sigma along the heading (a force the model does not know) exceed it within 0.05 s at
    200 Hz, and the component is along e1 whatever the heading."""
    rng = np.random.default_rng(3)
    alpha = 1.0 - math.exp(-0.005 / 0.05)
    std = math.sqrt(alpha / (2.0 - alpha))
    S = np.diag([0.005 ** 2, 0.005 ** 2])
    th = 0.7
    e1 = np.array([math.cos(th), math.sin(th)])
    m = np.zeros(2)
    peak = 0.0
    for _ in range(2000):
        m = disturbance_statistic(m, rng.normal(0.0, 0.005, 2), S, th, alpha)
        peak = max(peak, np.abs(m).max())
    assert peak < 4.0 * std
    m = np.zeros(2)
    for k in range(10):
        m = disturbance_statistic(m, -1.5 * 0.005 * e1, S, th, alpha)
    assert m[0] < -4.0 * std and abs(m[1]) < 1e-9


def test_external_force_follows_an_obstacle():
    """The switched filter (quiet densities (2 N)^2/s): a cart pushed at 0.1 m/s stopped dead (the
    handle track stops, the measured push rises to 100 N): the switch turns on and -d exceeds 20 N within 0.12 s (measured 0.105 s: the
    switch at 0.07 s; with the high densities always on, 0.035 s); before the stop, with the
    handle agreeing with the model, the switch stays off."""
    ekf = CartEkf(np.array([0.0, 0.0, 0.0, 0.1, 0.0]), np.diag([1e-4, 1e-4, 1e-4, 1e-4, 1e-4]),
                  CART, CartEkfParams(external_force_quiet_density=4.0,
                                      external_torque_quiet_density=4.0))
    model = CartModel(CART)
    truth = np.array([0.0, 0.0, 0.0, 0.1, 0.0])
    dt = 0.005
    rng = np.random.default_rng(4)
    for _ in range(200):                     # 1 s of free pushing with the rolling resistance
        F = np.array([9.0, 0.0])
        truth = model.step(truth, F, dt)
        ekf.predict(dt, F)
        ekf.update_handle(handle_position(truth, 0.89) + rng.normal(0.0, 0.001, 2))
        assert not ekf.disturbed
    stopped = handle_position(truth, 0.89)
    t_hold = None
    for k in range(40):
        ekf.predict(dt, np.array([100.0, 0.0]))
        ekf.update_handle(stopped + rng.normal(0.0, 0.001, 2))
        if t_hold is None and -ekf.external_force[0] > 20.0:
            t_hold = (k + 1) * dt
    assert t_hold is not None and t_hold <= 0.12, t_hold


def test_nees_inside_the_chi2_bound():
    """With the truth disturbed at the filter's own noise intensities and the initial error drawn
    from P0, NEES of the 5-state estimate is inside the 95 % chi^2 bound (11.07) at least 90 % of
    the updates (three seeds pooled; the scan's quantisation is not in the filter's model)."""
    inside, n = 0, 0
    bound = nees_bound(5, 0.95)
    assert bound == pytest.approx(11.07, abs=0.01)
    for seed in (11, 12, 13):
        rng = np.random.default_rng(100 + seed)
        e0 = rng.multivariate_normal(np.zeros(5), P0)
        for _, x, xe, P in _straight_push_run(seed, e0):
            inside += nees(x, xe, P) <= bound
            n += 1
    assert inside / n >= 0.9, inside / n


def test_wrench_from_the_wrist_sensor():
    """The F/T reading (tool side on the arm) becomes the gripper's force on the cart, -R f, and
    the yaw torque is moved from the sensor to the handle."""
    R = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])   # tool z along world x
    F, tau = handle_wrench_from_wrist_ft([0.0, 2.0, -30.0], [0.0, 0.0, 0.0], R,
                                         [1.0, 0.0], [1.12, 0.0])
    assert F == pytest.approx((30.0, -2.0))                  # pushes forward (+x), 2 N to the right
    assert tau == pytest.approx(-(0.12 * -2.0))


def test_bad_filter_parameters_refused():
    """Invalid EKF parameters raise InvalidCartParameter naming the field."""
    with pytest.raises(InvalidCartParameter, match='beam_range_std_m'):
        CartEkfParams(beam_range_std_m=0.0)
    with pytest.raises(InvalidCartParameter, match='min_beams'):
        CartEkfParams(min_beams=30, max_beams=20)
