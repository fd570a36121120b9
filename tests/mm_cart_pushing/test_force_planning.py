"""Force planning (§6.3.2): x'' = w under the linearisation, backstepping (6.8)-(6.9), the force
map's sign, and the explicit rules where the linearisation is singular."""
import math

import numpy as np
import pytest

from mm_cart_pushing.cart_model import (CartModel, CartModelParams, body_accelerations,
                                        world_accelerations, world_force_from_components)
from mm_cart_pushing.errors import InvalidCartParameter
from mm_cart_pushing.force_planning import (CartForcePlanner, ForcePlannerParams,
                                            decoupling_matrix, held_force, inverse_dynamics,
                                            invert_decoupling)
from mm_cart_pushing.motion_planning import (CartPathProjector, SinePath, corner_path,
                                             reference_at, straight_path)

EXACT = ForcePlannerParams(v1_regularisation_mps=1e-9, max_yaw_rate_radps=1e6, max_force_n=1e6,
                           use_friction_feedforward=False,
                           max_curvature_per_m=1e12)


def _closed_loop(path, x0, s_dot, seconds, planner, model, dt=0.02, use_friction=True):
    """Projector -> reference -> planner -> model; returns the state history and the plans."""
    proj = CartPathProjector(path)
    x = np.array(x0, float)
    xs, plans = [], []
    for _ in range(int(round(seconds / dt))):
        s = proj.update(x[:3])
        if proj.done():
            break
        plan = planner.plan(x, reference_at(path, s, s_dot))
        x = model.step(x, plan.force_world, dt, use_friction=use_friction, max_substep_s=2e-3)
        xs.append(x.copy())
        plans.append((s, plan))
    return np.array(xs), plans


def test_decoupling_matrix_determinant_and_inverse():
    """det D = v1 / m_c, and away from v1 = 0 invert_decoupling is D^-1."""
    for th, v1 in ((0.3, 0.2), (-2.0, -0.1), (1.0, 1.5)):
        D = decoupling_matrix(th, v1, 45.0)
        assert np.linalg.det(D) == pytest.approx(v1 / 45.0)
        w = np.array([0.3, -0.7])
        f1, v2 = invert_decoupling(th, v1, w, 45.0, 1e-12)
        assert D @ np.array([f1, v2]) == pytest.approx(w)


def test_linearisation_gives_xddot_equal_w():
    """With theta_c' = phi (z = 0), the planned (f1, f2) in the model (COM offset included, no
    friction) give (x_c'', y_c'') = w exactly: the input-output linearisation of §6.3.2."""
    cart = CartModelParams()
    planner = CartForcePlanner(cart, EXACT)
    ref = reference_at(SinePath(), 0.7, 0.08)
    rng = np.random.default_rng(0)
    for _ in range(20):
        x = np.array([rng.uniform(-0.3, 0.3), 0.7 + rng.uniform(-0.1, 0.1), rng.uniform(0.8, 2.2),
                      rng.uniform(0.05, 0.3), 0.0])
        x[4] = planner.plan(x, ref).phi                 # on the manifold z = 0
        plan = planner.plan(x, ref)
        acc = body_accelerations(x[3], x[4], plan.f1, plan.f2, cart, use_friction=False)
        assert world_accelerations(x[2], x[3], x[4], acc[0]) == pytest.approx(plan.w, rel=1e-8)
        assert acc[1] == pytest.approx(plan.omega_dot, rel=1e-8)


def test_backstepping_error_decays_at_k_theta():
    """z = theta_c' - phi obeys z' = -k_theta z ((6.8) with the corrected (6.9))."""
    cart = CartModelParams()
    planner = CartForcePlanner(cart, EXACT)
    path = SinePath()
    x = np.array([0.0, 0.0, math.atan2(1.0, 0.36), 0.1, 0.3])
    ref = reference_at(path, 0.0, 0.1)
    z0 = x[4] - planner.plan(x, ref).phi
    model, dt, t = CartModel(cart), 1e-3, 0.25
    for _ in range(int(t / dt)):
        plan = planner.plan(x, reference_at(path, x[1], 0.1))
        x = model.step_body_force(x, plan.f1, plan.f2, dt, use_friction=False)
    z = x[4] - planner.plan(x, reference_at(path, x[1], 0.1)).phi
    assert z == pytest.approx(z0 * math.exp(-EXACT.k_theta_per_s * t), rel=0.05)


def test_closed_loop_tracks_the_sine_with_friction():
    """On the full model (COM offset, friction) the planner with the projected s tracks
    x_c = 0.2 sin(1.8 y_c) from a 5 cm, 0.1 rad initial error to < 2 mm; the heading stays within
    45 degrees of the path's while it corrects (the internal dynamics do not flip the cart round,
    thanks to the bound on phi), and the cart rolls forward."""
    path = SinePath(y_end_m=1.5)
    x0 = (0.05, 0.0, math.atan2(1.0, 0.36) + 0.1, 0.0, 0.0)
    xs, plans = _closed_loop(path, x0, 0.06, 30.0, CartForcePlanner(), CartModel())
    assert plans[-1][0] > 1.45
    late = len(xs) // 2
    err = [abs(x[0] - path.sample(x[1]).p[0]) for x in xs[late:]]
    assert max(err) < 2e-3
    assert all(math.cos(x[2] - path.sample(x[1]).theta) > math.cos(math.pi / 4) for x in xs)
    assert min(x[3] for x in xs[late:]) > 0.0


def test_start_from_rest_breaks_static_friction_without_steering():
    """At rest (det D = 0) the damped inverse gives phi = 0 and f1 = m_c e1 . w plus the
    breakaway feed-forward: the cart starts along its heading (Fig. 6.8's first seconds)."""
    path = straight_path((1.0, 1.675), (1.0, 2.675))
    planner = CartForcePlanner()
    x = np.array([1.0, 1.675, math.pi / 2, 0.0, 0.0])
    plan = planner.plan(x, reference_at(path, 0.0, 0.05))
    assert plan.phi == 0.0
    assert plan.f1 > CartModelParams().static_coeff * CartModelParams().axle_load_n
    xs, plans = _closed_loop(path, x, 0.08, 15.0, planner, CartModel())
    assert plans[-1][0] > 0.99 and abs(xs[-1][0] - 1.0) < 1e-3


def test_blocked_reference_sets_the_force_to_zero():
    """With s frozen (ds/dt = 0) and the cart stopped on the path, the desired force is zero
    (Fig. 6.9: the cart stops instead of being shoved)."""
    path = straight_path((1.0, 1.675), (1.0, 2.675))
    x = np.array([1.0, 2.0, math.pi / 2, 0.0, 0.0])
    plan = CartForcePlanner().plan(x, reference_at(path, 0.325, 0.0))
    assert np.linalg.norm(plan.force_world) < 1e-9


def test_corner_pivot_uses_heading_control():
    """On the corner (Fig. 6.10) the pivot is planned in 'pivot' mode; the cart ends on the second
    line heading along +x, the axle within 2 cm of the corner during the pivot (it overshoots the
    corner a little: the reference's velocity steps to zero there)."""
    path = corner_path((1.0, 1.0))
    xs, plans = _closed_loop(path, (1.0, 1.0, math.pi / 2, 0.0, 0.0), 0.06, 60.0,
                             CartForcePlanner(), CartModel())
    modes = [p.mode for _, p in plans]
    assert 'pivot' in modes and modes[0] == 'track' and modes[-1] == 'track'
    piv = [x for x, (_, p) in zip(xs, plans) if p.mode == 'pivot']
    assert max(np.hypot(x[0] - 1.0, x[1] - 1.4) for x in piv) < 0.02
    assert xs[-1][0] > 1.35 and abs(xs[-1][2]) < 0.01


def test_force_map_sign_for_a_held_static_cart():
    """Pushing along the heading is a world force along e1; a cart that must turn left
    (counter-clockwise) gets f2 > 0, i.e. its handle is pushed to the cart's right, and that
    force does turn the model counter-clockwise."""
    th = 0.5
    e1, e2 = np.array([math.cos(th), math.sin(th)]), np.array([-math.sin(th), math.cos(th)])
    path = straight_path((0.0, 0.0), (2 * e1[0], 2 * e1[1]))
    planner = CartForcePlanner()
    plan = planner.plan(np.array([0.0, 0.0, th, 0.0, 0.0]), reference_at(path, 0.0, 0.05))
    F = plan.force_world
    assert F @ e1 > 0 and abs(F @ e2) < 1e-9
    # Moving along e1 with the path 5 cm to the left: steer left.
    left = straight_path(0.05 * e2, 0.05 * e2 + 2 * e1)
    x = np.array([0.0, 0.0, th, 0.1, 0.0])
    plan = planner.plan(x, reference_at(left, 0.0, 0.1))
    assert plan.f2 > 0 and plan.force_world @ e2 < 0
    x1 = CartModel().step(x, plan.force_world, 0.1)
    assert x1[4] > 0 and x1[2] > th


def test_inverse_dynamics_inverts_body_accelerations():
    """inverse_dynamics then body_accelerations returns the demanded (v1', omega')."""
    cart = CartModelParams()
    for v1, w, a, al in ((0.2, 0.3, 0.1, -0.4), (-0.1, 0.0, 0.0, 1.0), (0.0, 0.5, -0.2, 0.0)):
        f1, f2 = inverse_dynamics(v1, w, a, al, cart)
        assert body_accelerations(v1, w, f1, f2, cart, use_friction=False) == pytest.approx((a, al))


def test_force_limit_keeps_direction():
    """A demand beyond max_force_n is scaled down as a vector."""
    planner = CartForcePlanner(params=ForcePlannerParams(max_force_n=10.0))
    path = straight_path((0.0, 0.0), (1.0, 0.0))
    plan = planner.plan(np.array([0.0, 0.3, 0.0, 0.0, 0.0]), reference_at(path, 0.0, 0.5))
    assert plan.saturated and np.linalg.norm(plan.force_world) == pytest.approx(10.0)
    assert world_force_from_components(plan.f1, plan.f2, 0.0) == pytest.approx(plan.force_world)


def test_bad_gains_refused():
    """Non-positive gains raise InvalidCartParameter naming the field."""
    with pytest.raises(InvalidCartParameter, match='k_theta_per_s'):
        ForcePlannerParams(k_theta_per_s=0.0)


def test_held_force_is_zero_at_rest_and_damps_a_rebound():
    """Held back (Fig. 6.9): zero for a cart at rest; for a cart rebounding backwards it pushes
    along the heading (and pulls one that moves on), with no lateral component."""
    th = 1.2
    e1 = np.array([math.cos(th), math.sin(th)])
    np.testing.assert_allclose(held_force(th, 0.0, 45.0, 20.0), 0.0)
    F = held_force(th, -0.03, 45.0, 20.0)
    assert F @ e1 == pytest.approx(45.0 * 20.0 * 0.03)
    assert abs(F @ np.array([-e1[1], e1[0]])) < 1e-9
    assert held_force(th, 0.02, 45.0, 20.0) @ e1 < 0.0
