"""The cart model (6.3)-(6.7) against its own invariants and against the simulated cart in MuJoCo."""
import math

import numpy as np
import pytest

from mm_cart_pushing.cart_model import (CartModel, CartModelParams, body_accelerations,
                                        cart_params_from_simulator, force_components_from_world,
                                        forward_velocity, friction_generalised_forces,
                                        handle_position, lateral_velocity, state_derivative,
                                        state_jacobian, world_force_from_components)
from mm_cart_pushing.errors import InvalidCartParameter
from mm_sim_bridge.model import SceneParams
from mm_sim_bridge.params import SimBridgeParams
from mm_sim_bridge.simulation import Simulation


def _sim(pose):
    p = SimBridgeParams(cart_enabled=True, initial_cart_pose=pose)
    return Simulation(p), p


def _push(sim, f1, f2, seconds, each_step=None):
    """Apply (f1, f2) (cart frame, turning with it) at the handle through xfrc_applied."""
    m, d = sim.model, sim.data
    cart = m.body('cart').id
    handle = m.site('cart_handle').id
    for _ in range(int(round(seconds / sim.params.timestep_s))):
        sim._fresh_kinematics()
        th = sim.cart_pose()[2]
        F = np.r_[world_force_from_components(f1, f2, th), 0.0]
        at = d.site_xpos[handle].copy()
        at[2] = d.xipos[cart][2]                      # keep the push horizontal through the COM height
        d.xfrc_applied[cart] = np.r_[F, np.cross(at - d.xipos[cart], F)]   # xfrc acts at the COM
        sim.step()
        if each_step is not None:
            each_step(sim)
    d.xfrc_applied[cart] = 0.0


def _sim_state(sim):
    x, y, th = sim.cart_pose()
    vx, vy, w = sim.cart_twist()
    return np.array([x, y, th, forward_velocity(th, vx, vy), w])


def test_defaults_are_the_simulated_cart():
    """CartModelParams' defaults equal the numbers read from SceneParams and SimBridgeParams."""
    p = cart_params_from_simulator(SceneParams(), SimBridgeParams())
    d = CartModelParams()
    for f in ('mass_kg', 'handle_to_axle_m', 'width_m', 'deck_overhang_m', 'com_behind_axle_m',
              'yaw_inertia_com_kgm2', 'rolling_coeff', 'static_coeff', 'breakaway_speed_mps',
              'lateral_mu'):
        assert getattr(p, f) == pytest.approx(getattr(d, f), abs=1e-12), f
    assert d.yaw_inertia_com_kgm2 == pytest.approx(5.025, abs=1e-3)
    assert d.yaw_inertia_axle_kgm2 == pytest.approx(13.94, abs=1e-2)
    assert d.axle_load_n + d.caster_load_n == pytest.approx(45.0 * 9.81)
    assert d.box_x_range_m == pytest.approx((-0.94, 0.05))


@pytest.mark.parametrize('kw, match', [({'mass_kg': 0.0}, 'mass_kg'),
                                       ({'com_behind_axle_m': 1.0}, 'between the axle'),
                                       ({'static_coeff': 0.01}, 'static_coeff'),
                                       ({'rolling_coeff': -0.1}, 'rolling_coeff')])
def test_bad_cart_numbers_refused(kw, match):
    """Invalid cart numbers raise InvalidCartParameter naming the field."""
    with pytest.raises(InvalidCartParameter, match=match):
        CartModelParams(**kw)


def test_reduces_to_the_text_model_without_offset_and_friction():
    """With d = 0 and no friction: v1' = f1 / m_c and theta'' = L f2 / I_c ((6.7), erratum)."""
    p = CartModelParams(com_behind_axle_m=0.0)
    a = body_accelerations(0.3, 0.4, 20.0, 5.0, p, use_friction=False)
    assert a[0] == pytest.approx(20.0 / 45.0)
    assert a[1] == pytest.approx(0.89 * 5.0 / p.yaw_inertia_com_kgm2)


def test_force_map_round_trip_and_sign():
    """F = f1 e1 - f2 e2: pushing along the heading is f1 > 0; pushing the handle to the cart's
    right (-e2) is f2 > 0, and it turns the cart counter-clockwise."""
    th = 0.7
    F = world_force_from_components(10.0, 3.0, th)
    assert force_components_from_world(F, th) == pytest.approx((10.0, 3.0))
    assert F == pytest.approx(10.0 * np.array([math.cos(th), math.sin(th)])
                              - 3.0 * np.array([-math.sin(th), math.cos(th)]))
    acc = body_accelerations(0.0, 0.0, 0.0, 30.0, CartModelParams(), use_friction=False)
    assert acc[1] > 0.0


def test_state_jacobian_matches_finite_differences():
    """state_jacobian is d(state_derivative)/dX (central differences, 1e-6)."""
    p = CartModelParams()
    F = np.array([12.0, -7.0])
    for x in ([1.0, 2.0, 0.4, 0.15, 0.2], [0.0, 0.0, -2.0, -0.05, 0.0], [0.3, 0.1, 1.2, 0.001, -0.3]):
        x = np.array(x)
        A = state_jacobian(x, F, p)
        N = np.zeros((5, 5))
        for j in range(5):
            h = np.zeros(5)
            h[j] = 1e-7
            N[:, j] = (state_derivative(x + h, F, p) - state_derivative(x - h, F, p)) / 2e-7
        assert np.allclose(A, N, rtol=1e-5, atol=1e-4), (A - N)


def test_friction_jacobian_matches_finite_differences():
    """friction_generalised_forces' Jacobian is dQ/d(v1, omega)."""
    p = CartModelParams()
    for v1, w in ((0.1, 0.2), (0.003, -0.01), (-0.04, 0.5)):
        _, J = friction_generalised_forces(v1, w, p, with_jacobian=True)
        N = np.zeros((2, 2))
        for j, h in enumerate(np.eye(2) * 1e-8):
            N[:, j] = (friction_generalised_forces(v1 + h[0], w + h[1], p)
                       - friction_generalised_forces(v1 - h[0], w - h[1], p)) / 2e-8
        assert np.allclose(J, N, rtol=1e-5, atol=1e-3)


def test_model_satisfies_the_nonholonomic_constraint():
    """The integrated model keeps x' sin theta - y' cos theta = 0 (6.6) while it turns."""
    model = CartModel()
    x = np.array([0.0, 0.0, 0.3, 0.0, 0.0])
    for _ in range(100):
        x = model.step_body_force(x, 40.0, 10.0, 0.01)
        xd = model.derivative(x, world_force_from_components(40.0, 10.0, x[2]))
        assert abs(lateral_velocity(x[2], xd[0], xd[1])) < 1e-12
    assert x[4] > 0.1


@pytest.mark.parametrize('f1, f2', [(40.0, 0.0), (40.0, 8.0), (35.0, -12.0)])
def test_model_predicts_the_simulated_cart(f1, f2):
    """1 s of a handle push in MuJoCo (scene from mm_sim_bridge's builder, wheel forces of its
    Simulation, force through xfrc_applied) against CartModel from the same rest state.

    Tolerance 5 mm in position, 5 mrad in heading, 5 mm/s and 5 mrad/s: the simulator's wheel
    contacts are stiff spring-dampers with stick-slip (about 1 mm of deflection and a breakaway
    transient of a few ms) where the model has a regularised Coulomb sign; over 1 s (0.3 m of
    travel) that differs by 1.0-1.4 mm, 1.3-1.8 mrad and up to 2.3 mm/s (measured).
    """
    sim, bp = _sim((2.5, 0.0, 0.3))
    x0 = _sim_state(sim)
    _push(sim, f1, f2, 1.0)
    x_sim = _sim_state(sim)
    x_model = CartModel(cart_params_from_simulator(sim.scene, bp)).step_body_force(x0, f1, f2, 1.0)
    assert x_sim[3] > 0.2                                     # it really moved
    assert np.linalg.norm(x_sim[:2] - x_model[:2]) < 0.005
    assert abs(x_sim[2] - x_model[2]) < 0.005
    assert abs(x_sim[3] - x_model[3]) < 0.005
    assert abs(x_sim[4] - x_model[4]) < 0.005


def test_simulated_cart_keeps_the_constraint_under_a_lateral_push():
    """The simulated axle does not move sideways (6.6) under a 60 N lateral handle push: the cart
    yaws about its axle instead: the lateral speed stays < 5 mm/s at every step (the wheel
    contact's spring transient) and the integrated sideways slip < 1 mm while it turns by more
    than 0.5 rad."""
    sim, _ = _sim((2.5, 0.0, 0.0))
    th0 = sim.cart_pose()[2]
    lat = []

    def record(s):
        x, y, th = s.cart_pose()
        vx, vy, _ = s.cart_twist()
        lat.append(lateral_velocity(th, vx, vy))
    _push(sim, 0.0, 60.0, 0.6, record)
    assert max(abs(v) for v in lat) < 5e-3
    assert abs(sum(lat) * sim.params.timestep_s) < 1e-3
    assert sim.cart_pose()[2] - th0 > 0.5                     # positive f2: counter-clockwise


def test_static_cart_force_map_sign_in_the_simulator():
    """From rest: a push along the heading moves the simulated cart forward (not sideways), and a
    positive f2 turns it counter-clockwise with the handle going to the cart's right."""
    th0 = 0.7
    sim, _ = _sim((2.5, 0.5, th0))
    p0 = sim.cart_pose()
    _push(sim, 40.0, 0.0, 0.5)
    d = sim.cart_pose()[:2] - p0[:2]
    e1, e2 = np.array([math.cos(th0), math.sin(th0)]), np.array([-math.sin(th0), math.cos(th0)])
    assert e1 @ d > 0.02 and abs(e2 @ d) < 1e-3
    sim, _ = _sim((2.5, 0.5, th0))
    h0 = handle_position(sim.cart_pose(), 0.89)
    _push(sim, 0.0, 40.0, 0.5)
    assert sim.cart_pose()[2] - th0 > 0.02
    assert e2 @ (handle_position(sim.cart_pose(), 0.89) - h0) < -0.01


def test_static_friction_holds_a_small_push():
    """Below the breakaway force (0.06 of the load, 26.5 N) the model creeps less than 3 mm/s,
    above it the cart accelerates (the simulator's static friction, docs/mm_sim_bridge.md)."""
    model = CartModel()
    x = model.step_body_force(np.zeros(5), 20.0, 0.0, 1.0)
    assert abs(x[3]) < 3e-3
    x = model.step_body_force(np.zeros(5), 35.0, 0.0, 1.0)
    assert x[3] > 0.3
