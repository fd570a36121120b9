"""Cart state estimation (§6.3.3): an EKF on the laser, the wrist F/T sensor and the arm's kinematics.

State X = (x_c, y_c, theta_c, v1, omega): the axle-midpoint pose and the forward and yaw rates.
The text's (6.10) uses (x_c, x_c', y_c, y_c', theta_c, theta_c'), six numbers for a cart whose
velocity has two degrees of freedom: (6.6) ties (x_c', y_c') to theta_c. A filter on the six would
have to learn the constraint from the data (or be given it as a pseudo-measurement); with
(v1, omega) the constraint holds exactly for every estimate, and the covariance has no directions
the cart cannot move in (docs/mm_cart_pushing.md#ekf-state).

Process model (6.10): :func:`mm_cart_pushing.cart_model.state_derivative` driven by the measured
handle force (world frame, :func:`handle_wrench_from_wrist_ft`): v1' from the push force along the
heading, omega' = (L f2 + tau_z + ...) / I_c with f2 = -F . e2 (the lateral component, sign of the
force map), friction as the simulator models it. Euler sub-steps; the transition Jacobian is the
product of the sub-steps' analytic Jacobians. Process noise: white accelerations on v1 and omega and
a lateral random walk of the axle (slip).

Measurements (6.11) (the text's G, here ``h``): (a) laser ranges of the beams that fall on the
cart's box outline inside a sliding window (:func:`select_cart_beams`), (b) the handle position
from the arm's kinematics (the grasped handle is the tool point).

The laser's range quantisation (50 mm) is not white noise for this filter: the base holds the
handle, so the outline sits at almost the same pose in the laser frame scan after scan and the
quantised ranges of a face err the same way every time, a face orientation error of about 1 deg
that a filter of independent beams would average down to nothing (docs/mm_cart_pushing.md#ekf-state).
The filter carries it as a sixth, internal state b: the laser sees the outline at heading
theta_c + b, b a first-order Gauss-Markov process (stationary ``laser_heading_bias_std_rad``,
correlation time ``laser_heading_bias_time_s``). b is separated from theta_c by the handle's
motion: the handle (arm kinematics) moves along e1 (6.6), which the laser's bias does not affect.
:attr:`CartEkf.x` and :attr:`CartEkf.P` are the cart state's five components.

The measured handle force is not the only force on the cart: an obstacle that holds it back, a
floor that resists more than the friction model, a heavier cart than modelled. A seventh state d,
an external force along the heading (a random walk, ``external_force_density``), takes them:
m v1' = f1 + d + Q1 - m d_c omega^2; an eighth, tau_e, a yaw torque about the axle midpoint
(``external_torque_density``), takes the moment of an obstacle's contact, which would otherwise
turn the estimate's heading by the measured lateral push of an impact. Without it the filter drives v1 with the measured push alone,
so a cart pushed against an obstacle is predicted to accelerate and the estimate runs on until the
kinematic handle pulls it back; with it the mismatch between the measured push and the handle's
motion becomes d (:attr:`CartEkf.external_force`), the quantity the speed law's hold-back test
uses (:mod:`.motion_reference`). Their random walks are fast only while the handle's innovations
say so (:func:`disturbance_statistic`, :attr:`CartEkf.disturbed`); otherwise they hold their
values and v1 keeps leaning on the measured force instead of on the handle's track alone.

The grasp and the laser outline (a ninth, internal state o_r). The arm's kinematics give the
grasped point, which the filter takes as the handle, L behind the axle (L = ``handle_to_axle_m``
is assumed: with the rear face and the grasp alone the axle's distance ahead of them is not
observable in a straight push). Where the deck's rear face, the only face the laser sees from
behind, lies relative to that grasp is not assumed: o_r, the rear face's distance behind the
grasped handle (:attr:`~.cart_model.CartModelParams.rear_overhang_m`), is a state with the prior
``cart.box_x_range_m`` gives (0.05 m for the default cart) and ``rear_face_std_m``, a slow random
walk (``rear_face_density``). The first scans fix it against the kinematic handle; a cart whose
deck sits differently on its handle (another handle length with the same grasp) no longer pulls
the pose estimate by the difference. :attr:`CartEkf.rear_overhang` is (o_r, sigma).

filterpy's :class:`~filterpy.kalman.ExtendedKalmanFilter` carries x, P and the update; its
``predict_x`` is replaced by the nonlinear model.
"""
from __future__ import annotations

import dataclasses
import math

import functools

import numpy as np

from .cart_model import CartModelParams, cart_pose_from_handle, state_derivative, state_jacobian
from .errors import InvalidCartParameter
from .motion_planning import wrap_angle

STATE_DIM = 5
#: The filter's own state: the cart's five, the laser's heading bias b [rad], the external force
#: d on the cart along its heading [N], the external yaw torque tau_e about the axle [N m] and the
#: rear face's distance o_r behind the grasped handle [m].
FILTER_DIM = 9
REAR = 8


@dataclasses.dataclass(frozen=True)
class CartEkfParams:
    """Noise, window and gating of the cart EKF.

    Attributes:
        laser_xy_in_base_m: laser origin in ``base_link`` (the simulator's (0.28, 0) m); beams
            are horizontal, angles in the base frame.
        beam_range_std_m: sigma_r per beam [m]. The laser's 0.01 m noise and 0.05 m quantisation
            give 0.018 m per beam, but quantisation errors of neighbouring beams on one face are
            correlated; the default 0.03 m with at most ``max_beams`` beams keeps the filter
            consistent (NEES test).
        handle_position_std_m: sigma of the handle position from the arm's kinematics [m]
            (the grasp's compliance and the arm's calibration).
        accel_noise_density: q of the white forward acceleration noise [m^2/s^3].
        yaw_accel_noise_density: q of the white yaw acceleration noise [rad^2/s^3].
        lateral_slip_density: q of the axle's lateral random walk (the cart slipping) [m^2/s].
        window_sigma: the sliding window extends the predicted outline's angular extent by this
            many standard deviations of the outline's position.
        innovation_gate_sigma: beams whose range differs from the prediction by more than this
            many innovation sigmas are dropped (the environment behind or beside the cart).
        max_beams: at most this many beams per scan, spread evenly over the selected ones.
        min_beams: fewer selected beams than this skip the scan update.
        edge_margin_m: beams that hit the predicted outline this close to a corner are dropped
            (the face they hit is ambiguous) [m].
        min_incidence_cos: beams hitting a face at a grazing angle (|cos| below this) are dropped.
        max_substep_s: Euler sub-step of the prediction [s].
        laser_heading_bias_std_rad: stationary sigma of the laser's face-orientation error b
            (the quantisation pattern of a face at a fixed pose in the laser frame) [rad].
        laser_heading_bias_time_s: correlation time of b (the pattern changes as the cart turns
            relative to the base) [s].
        external_force_density: q of the random walk of the external force d along the heading
            [N^2/s] (how fast an obstacle's force is taken up: sigma grows by sqrt(q dt)).
        external_torque_density: q of the random walk of the external yaw torque tau_e about
            the axle midpoint [N^2 m^2/s].
        external_force_quiet_density, external_torque_quiet_density: the same while the handle's
            track agrees with the model (:func:`disturbance_statistic` below
            ``disturbance_threshold_sigma``): d and tau_e keep their values and only drift slowly, so
            the velocity leans on the measured force, not on the handle's track. At the switch to
            the high densities, the variance they gather over ``disturbance_time_s`` is added at
            once (the detection's delay). The defaults equal the high densities: the switch is
            off (docs/mm_cart_pushing.md#external-force: with (2 N)^2/s the blocked cart's
            detection comes later and a stale obstacle force outlives the obstacle).
        disturbance_time_s: time constant of the exponentially weighted mean of the normalised
            handle innovations [s].
        rear_face_std_m: prior sigma of o_r, the deck's rear face behind the grasped handle [m]
            (the prior mean is the cart numbers'; 0.1 m covers a handle 9 cm off).
        rear_face_density: q of o_r's random walk [m^2/s] (the grasp's slow settling).
        disturbance_threshold_sigma: the external states take the high densities while the
            mean normalised innovation (along the heading or across it) exceeds this many of its
            standard deviations under white innovations, sqrt(alpha / (2 - alpha)) with
            alpha = 1 - exp(-dt / tau) (0.22 for handle updates at 200 Hz and tau = 0.05 s,
            0.68 at 20 Hz).
    """

    laser_xy_in_base_m: tuple = (0.28, 0.0)
    beam_range_std_m: float = 0.03
    handle_position_std_m: float = 0.005
    accel_noise_density: float = 0.05 ** 2
    yaw_accel_noise_density: float = 0.1 ** 2
    lateral_slip_density: float = 0.002 ** 2
    window_sigma: float = 3.0
    innovation_gate_sigma: float = 4.0
    max_beams: int = 20
    min_beams: int = 3
    edge_margin_m: float = 0.02
    min_incidence_cos: float = 0.2
    max_substep_s: float = 0.002
    laser_heading_bias_std_rad: float = 0.025
    laser_heading_bias_time_s: float = 5.0
    external_force_density: float = 200.0 ** 2
    external_torque_density: float = 100.0 ** 2
    external_force_quiet_density: float = 200.0 ** 2
    external_torque_quiet_density: float = 100.0 ** 2
    disturbance_time_s: float = 0.05
    disturbance_threshold_sigma: float = 3.0
    rear_face_std_m: float = 0.1
    rear_face_density: float = 1e-5

    def __post_init__(self):
        if len(self.laser_xy_in_base_m) != 2:
            raise InvalidCartParameter(
                f'laser_xy_in_base_m needs 2 entries, got {len(self.laser_xy_in_base_m)}')
        for name in ('beam_range_std_m', 'handle_position_std_m', 'accel_noise_density',
                     'yaw_accel_noise_density', 'window_sigma', 'innovation_gate_sigma',
                     'max_substep_s', 'laser_heading_bias_std_rad', 'laser_heading_bias_time_s',
                     'external_force_density', 'external_torque_density',
                     'external_force_quiet_density', 'external_torque_quiet_density',
                     'disturbance_time_s', 'disturbance_threshold_sigma', 'rear_face_std_m'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise InvalidCartParameter(f'{name} must be a finite number > 0, got {v}')
        for name in ('lateral_slip_density', 'edge_margin_m', 'rear_face_density'):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise InvalidCartParameter(f'{name} must be a finite number >= 0, got {v}')
        if not 0.0 <= self.min_incidence_cos < 1.0:
            raise InvalidCartParameter(
                f'min_incidence_cos must be in [0, 1), got {self.min_incidence_cos}')
        if not 1 <= self.min_beams <= self.max_beams:
            raise InvalidCartParameter(
                f'need 1 <= min_beams ({self.min_beams}) <= max_beams ({self.max_beams})')


# ---------------------------------------------------------------------------- the F/T input
def handle_wrench_from_wrist_ft(force_sensor, torque_sensor, rotation_world_sensor,
                                sensor_xy_world, handle_xy_world) -> tuple[np.ndarray, float]:
    """The end effector's planar wrench on the cart, at the handle, from the wrist F/T reading.

    The sensor reports the wrench the tool side exerts on the arm (docs/mm_sim_bridge.md); with
    the gripper's inertia neglected and its weight vertical, the gripper's force on the cart is
    -(R f)_xy and its yaw torque about the sensor -(R tau)_z; moved to the handle:
    tau_h = tau_s - ((p_h - p_s) x F)_z.

    Args:
        force_sensor, torque_sensor: (3,) in the sensor frame [N], [N m].
        rotation_world_sensor: (3, 3) the sensor frame in the world (arm kinematics).
        sensor_xy_world, handle_xy_world: (2,) positions [m].

    Returns:
        (F (2,) world [N], tau_z [N m] about the handle).
    """
    R = np.asarray(rotation_world_sensor, float)
    F = -(R @ np.asarray(force_sensor, float))[:2]
    tau_s = -float((R @ np.asarray(torque_sensor, float))[2])
    d = np.asarray(handle_xy_world, float) - np.asarray(sensor_xy_world, float)
    return F, tau_s - float(d[0] * F[1] - d[1] * F[0])


# ---------------------------------------------------------------------------- the laser model
def laser_origin_world(base_pose, laser_xy_in_base) -> np.ndarray:
    """Laser origin in the world from the base pose (x, y, yaw) [m], (2,)."""
    c, s = math.cos(base_pose[2]), math.sin(base_pose[2])
    lx, ly = laser_xy_in_base
    return np.array([base_pose[0] + c * lx - s * ly, base_pose[1] + s * lx + c * ly])


def _box_faces(cart: CartModelParams):
    """Outward normals n_c (4, 2) and offsets c (4,) of the outline n_c . q = c, cart frame.

    Faces: 0 rear (behind the handle), 1 front (ahead of the axle), 2 left, 3 right.
    """
    xr, xf = cart.box_x_range_m
    hw = 0.5 * cart.width_m
    n = np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    c = np.array([-xr, xf, hw, hw])
    return n, c


def ray_box_ranges(origin, directions, cart_pose, cart: CartModelParams):
    """Ranges of rays against the cart's box outline (2D: the laser plane cuts the box's sides).

    Args:
        origin: (2,) ray origin in the world.
        directions: (n, 2) unit directions in the world.
        cart_pose: (x_c, y_c, theta_c).

    Returns:
        (ranges (n,) with inf for a miss, face index (n,) with -1 for a miss, hit point in the
        cart frame (n, 2)).
    """
    th = float(cart_pose[2])
    c, s = math.cos(th), math.sin(th)
    Rt = np.array([[c, s], [-s, c]])
    o = Rt @ (np.asarray(origin, float) - np.asarray(cart_pose[:2], float))
    u = np.asarray(directions, float) @ Rt.T
    xr, xf = cart.box_x_range_m
    hw = 0.5 * cart.width_m
    with np.errstate(divide='ignore', invalid='ignore'):
        tx1 = (xr - o[0]) / u[:, 0]
        tx2 = (xf - o[0]) / u[:, 0]
        ty1 = (-hw - o[1]) / u[:, 1]
        ty2 = (hw - o[1]) / u[:, 1]
    txn, txf = np.minimum(tx1, tx2), np.maximum(tx1, tx2)
    tyn, tyf = np.minimum(ty1, ty2), np.maximum(ty1, ty2)
    # Rays parallel to a slab: inside it for all t (or never).
    par_x = u[:, 0] == 0.0
    inside_x = (o[0] > xr) & (o[0] < xf)
    txn = np.where(par_x, np.where(inside_x, -np.inf, np.inf), txn)
    txf = np.where(par_x, np.where(inside_x, np.inf, -np.inf), txf)
    par_y = u[:, 1] == 0.0
    inside_y = abs(o[1]) < hw
    tyn = np.where(par_y, np.where(inside_y, -np.inf, np.inf), tyn)
    tyf = np.where(par_y, np.where(inside_y, np.inf, -np.inf), tyf)
    t_in = np.maximum(txn, tyn)
    t_out = np.minimum(txf, tyf)
    hit = (t_in <= t_out) & (t_in > 0.0)
    face = np.where(txn >= tyn, np.where(u[:, 0] > 0, 0, 1), np.where(u[:, 1] > 0, 3, 2))
    face = np.where(hit, face, -1)
    r = np.where(hit, t_in, np.inf)
    q = o + np.where(hit, t_in, 0.0)[:, None] * u
    return r, face, q


def face_ranges_and_jacobian(origin, directions, faces, cart_pose, cart: CartModelParams):
    """Ranges of rays to given faces (planes) of the outline and d r / d(x_c, y_c, theta_c).

    r = (c + n . (t - o)) / (n . u) with n = R(theta) n_c (:func:`_box_faces`);
    dr/dt = n / (n . u), dr/dtheta = n' . (t - o - r u) / (n . u), n' = dn/dtheta.

    Returns:
        (ranges (k,), Jacobian (k, 3)).
    """
    n_c, c_f = _box_faces(cart)
    th = float(cart_pose[2])
    cs, sn = math.cos(th), math.sin(th)
    R = np.array([[cs, -sn], [sn, cs]])
    n = n_c[faces] @ R.T                       # (k, 2) world normals
    dn = np.stack([-n[:, 1], n[:, 0]], axis=1)  # d n / d theta
    u = np.asarray(directions, float)
    t_o = np.asarray(cart_pose[:2], float) - np.asarray(origin, float)
    nu = np.sum(n * u, axis=1)
    r = (c_f[faces] + n @ t_o) / nu
    J = np.empty((len(r), 3))
    J[:, :2] = n / nu[:, None]
    J[:, 2] = np.sum(dn * (t_o[None, :] - r[:, None] * u), axis=1) / nu
    return r, J


@dataclasses.dataclass(frozen=True)
class BeamSelection:
    """The laser beams an update uses.

    Attributes:
        indices: (k,) indices into the scan.
        measured, predicted: (k,) ranges [m] (predicted against the outline at the prior).
        faces: (k,) outline face each beam hits (0 rear, 1 front, 2 left, 3 right).
        jacobian: (k, 5) d r / d X at the prior.
        window_rad: (alpha_1, alpha_2): the sliding window in the laser frame [rad].
        candidates: beams inside the window with a return, before gating and thinning.
    """

    indices: np.ndarray
    measured: np.ndarray
    predicted: np.ndarray
    faces: np.ndarray
    jacobian: np.ndarray
    window_rad: tuple
    candidates: int


def _outline_window(origin, yaw_laser, pose, pos_cov, theta_var, cart, sigma):
    """Angular extent (laser frame) of the outline at ``pose``, widened by ``sigma`` standard
    deviations of a corner's position perpendicular to the line of sight."""
    xr, xf = cart.box_x_range_m
    hw = 0.5 * cart.width_m
    th = float(pose[2])
    c, s = math.cos(th), math.sin(th)
    corners_c = np.array([[xr, -hw], [xr, hw], [xf, -hw], [xf, hw]])
    corners = corners_c @ np.array([[c, s], [-s, c]]) + np.asarray(pose[:2], float)
    d = corners - origin
    bearings = np.array([wrap_angle(math.atan2(v[1], v[0]) - yaw_laser) for v in d])
    dist = np.linalg.norm(d, axis=1)
    lever = np.linalg.norm(corners_c - np.array([0.5 * (xr + xf), 0.0]), axis=1).max()
    centre = d.mean(axis=0)
    perp = np.array([-centre[1], centre[0]]) / max(np.linalg.norm(centre), 1e-9)
    sd = math.sqrt(max(float(perp @ pos_cov @ perp), 0.0) + theta_var * lever ** 2)
    margin = sigma * sd / max(dist.min(), 1e-3)
    return bearings.min() - margin, bearings.max() + margin


def select_cart_beams(ranges, angles, base_pose, cart_pose, cart_cov, cart: CartModelParams,
                      params: CartEkfParams = CartEkfParams(), handle_xy=None) -> BeamSelection:
    """The beams of one scan that fall on the cart (§6.3.3's sliding window), a pure function.

    1. Window w = (alpha_1, alpha_2): the angular extent of the cart's box outline at the
       predicted pose, widened by ``window_sigma`` standard deviations of its position from
       ``cart_cov``; with the handle position from the arm's kinematics, the extent of the outline
       placed on that handle (at the predicted heading) is added, so that the window stays on the
       cart when the estimate has drifted.
    2. In the window: beams with a return that hit the predicted outline away from its corners
       and not at a grazing angle.
    3. Innovation gate: |r - r_pred| <= innovation_gate_sigma sqrt(H P H^T + sigma_r^2).
    4. At most ``max_beams``, spread evenly.

    Args:
        ranges: (n,) measured ranges [m] (REP 117: inf / -inf without a return).
        angles: (n,) beam angles in the laser frame (= base frame orientation) [rad].
        base_pose: (x_b, y_b, theta_b) in the world.
        cart_pose: the predicted (x_c, y_c, theta_c); cart_cov: its (3, 3) or the full (5, 5) P.
        handle_xy: the handle position from the arm's kinematics (world), optional.
    """
    ranges = np.asarray(ranges, float)
    angles = np.asarray(angles, float)
    P = np.asarray(cart_cov, float)[:3, :3]
    o = laser_origin_world(base_pose, params.laser_xy_in_base_m)
    yaw = float(base_pose[2])
    lo, hi = _outline_window(o, yaw, cart_pose, P[:2, :2], P[2, 2], cart, params.window_sigma)
    if handle_xy is not None:
        pose_h = cart_pose_from_handle(handle_xy, float(cart_pose[2]), cart.handle_to_axle_m)
        cov_h = np.eye(2) * params.handle_position_std_m ** 2
        lo2, hi2 = _outline_window(o, yaw, pose_h, cov_h, P[2, 2], cart, params.window_sigma)
        lo, hi = min(lo, lo2), max(hi, hi2)
    in_window = (angles >= lo) & (angles <= hi) & np.isfinite(ranges)
    idx = np.flatnonzero(in_window)
    empty = BeamSelection(np.zeros(0, int), np.zeros(0), np.zeros(0), np.zeros(0, int),
                          np.zeros((0, STATE_DIM)), (lo, hi), int(len(idx)))
    if len(idx) == 0:
        return empty
    dirs = np.stack([np.cos(angles[idx] + yaw), np.sin(angles[idx] + yaw)], axis=1)
    r_pred, face, q = ray_box_ranges(o, dirs, cart_pose, cart)
    xr, xf = cart.box_x_range_m
    hw = 0.5 * cart.width_m
    along = np.where(face <= 1, np.minimum(q[:, 1] + hw, hw - q[:, 1]),
                     np.minimum(q[:, 0] - xr, xf - q[:, 0]))
    ok = (face >= 0) & (along >= params.edge_margin_m)
    if not ok.any():
        return empty
    idx, dirs, face, r_pred = idx[ok], dirs[ok], face[ok], r_pred[ok]
    r_f, J3 = face_ranges_and_jacobian(o, dirs, face, cart_pose, cart)
    n_c, _ = _box_faces(cart)
    th = float(cart_pose[2])
    R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    incidence = np.abs(np.sum((n_c[face] @ R.T) * dirs, axis=1))
    var = np.einsum('ij,jk,ik->i', J3, P, J3) + params.beam_range_std_m ** 2
    gate = np.abs(ranges[idx] - r_f) <= params.innovation_gate_sigma * np.sqrt(var)
    keep = gate & (incidence >= params.min_incidence_cos)
    idx, face, r_f, J3 = idx[keep], face[keep], r_f[keep], J3[keep]
    if len(idx) > params.max_beams:
        pick = np.unique(np.round(np.linspace(0, len(idx) - 1, params.max_beams)).astype(int))
        idx, face, r_f, J3 = idx[pick], face[pick], r_f[pick], J3[pick]
    J = np.zeros((len(idx), STATE_DIM))
    J[:, :3] = J3
    return BeamSelection(idx, ranges[idx], r_f, face, J, (lo, hi), int(in_window.sum()))


def rear_face_range_derivative(directions, faces, theta: float) -> np.ndarray:
    """d r / d o_r of beams on the outline's faces (o_r: the rear face behind the handle).

    The rear face is n . q = c with n = -e1 and c = L + o_r (:func:`_box_faces`), so for its
    beams d r / d o_r = 1 / (n . u) (negative for a beam from behind: the face comes closer);
    the other faces do not move with o_r.

    Returns:
        (k,) derivatives [m/m].
    """
    u = np.asarray(directions, float)
    n = -np.array([math.cos(theta), math.sin(theta)])
    nu = u @ n
    rear = np.asarray(faces) == 0
    out = np.zeros(len(u))
    out[rear] = 1.0 / nu[rear]
    return out


# ---------------------------------------------------------------------------- models
def handle_measurement(x, handle_to_axle_m: float) -> np.ndarray:
    """h(X) = (x_c - L cos theta_c, y_c - L sin theta_c): the handle position [m], (2,)."""
    return np.array([x[0] - handle_to_axle_m * math.cos(x[2]),
                     x[1] - handle_to_axle_m * math.sin(x[2])])


def handle_jacobian(x, handle_to_axle_m: float) -> np.ndarray:
    """d h / d X of :func:`handle_measurement`, shape (2, 5)."""
    L = handle_to_axle_m
    return np.array([[1.0, 0.0, L * math.sin(x[2]), 0.0, 0.0],
                     [0.0, 1.0, -L * math.cos(x[2]), 0.0, 0.0]])


def process_step(x, force_world, dt: float, cart: CartModelParams, yaw_torque_nm: float = 0.0,
                 max_substep_s: float = 0.002, external=(0.0, 0.0), with_external_columns=False):
    """X(t + dt) of (6.10) by Euler sub-steps and its analytic Jacobian d X(t + dt) / d X(t).

    The force (world frame) and the yaw torque are held over dt (the mean of the F/T samples).
    ``external`` = (d, tau_e): a force along the heading and a yaw torque about the axle midpoint
    besides the handle's (they add d / m_c to v1' and tau_e / I_c to omega').

    Returns:
        (X (5,), Phi (5, 5)), and with ``with_external_columns`` also d X(t + dt) / d (d, tau_e),
        (5, 2).
    """
    n = max(1, int(math.ceil(dt / max_substep_s - 1e-9)))
    h = dt / n
    x = np.asarray(x, float).reshape(STATE_DIM).copy()
    Phi = np.eye(STATE_DIM)
    gamma = np.zeros((STATE_DIM, 2))
    B = np.zeros((STATE_DIM, 2))
    B[3, 0] = 1.0 / cart.mass_kg
    B[4, 1] = 1.0 / cart.yaw_inertia_axle_kgm2
    ext = np.asarray(external, float).reshape(2)
    for _ in range(n):
        A = state_jacobian(x, force_world, cart)
        x = x + h * (state_derivative(x, force_world, cart, yaw_torque_nm) + B @ ext)
        step = np.eye(STATE_DIM) + h * A
        Phi = step @ Phi
        gamma = step @ gamma + h * B
    if with_external_columns:
        return x, Phi, gamma
    return x, Phi


def process_noise(x, dt: float, params: CartEkfParams) -> np.ndarray:
    """Q over dt: white accelerations on v1 (along the heading) and omega, lateral slip, (5, 5)."""
    c, s = math.cos(x[2]), math.sin(x[2])
    e1, e2 = np.array([c, s]), np.array([-s, c])
    qv, qw, ql = params.accel_noise_density, params.yaw_accel_noise_density, params.lateral_slip_density
    Q = np.zeros((STATE_DIM, STATE_DIM))
    Q[:2, :2] = qv * dt ** 3 / 3.0 * np.outer(e1, e1) + ql * dt * np.outer(e2, e2)
    Q[:2, 3] = Q[3, :2] = qv * dt ** 2 / 2.0 * e1
    Q[3, 3] = qv * dt
    Q[2, 2] = qw * dt ** 3 / 3.0
    Q[2, 4] = Q[4, 2] = qw * dt ** 2 / 2.0
    Q[4, 4] = qw * dt
    return Q


def disturbance_statistic(previous, innovation, innovation_cov, heading: float, alpha: float):
    """The external states' switch: an exponentially weighted mean of the handle's innovation,
    normalised, along the heading and across it.

    m_k = (1 - alpha) m_{k-1} + alpha (e_i . nu) / sqrt(e_i^T S e_i),  i = 1, 2,

    nu = z - h(X^-) the handle innovation and S = H P H^T + R its covariance. While the cart moves
    as the measured force and the model say, the normalised innovations are white and the mean
    stays near 0 (standard deviation sqrt(alpha / (2 - alpha))); a force the model does not know
    (an obstacle, a heavier cart) biases them and the mean grows.

    Returns:
        (2,) the new means (along e1, along e2).
    """
    c, s = math.cos(heading), math.sin(heading)
    E = np.array([[c, s], [-s, c]])
    nu = E @ np.asarray(innovation, float).reshape(2)
    S = E @ np.asarray(innovation_cov, float) @ E.T
    z = nu / np.sqrt(np.maximum(np.diag(S), 1e-18))
    return (1.0 - alpha) * np.asarray(previous, float) + alpha * z


@functools.cache
def _model_predict_ekf_class():
    """filterpy's EKF whose state prediction is the nonlinear model (F, Q set per step).

    Built on first use: filterpy imports scipy.stats, which takes seconds, and the parameter
    dataclasses of this module (imported by the node's parameters and the evaluation) do not
    need it."""
    from filterpy.kalman import ExtendedKalmanFilter

    class ModelPredictEKF(ExtendedKalmanFilter):
        def __init__(self, dim_x: int, dim_z: int):
            super().__init__(dim_x, dim_z)
            self.next_x = None

        def predict_x(self, u=0):
            self.x = self.next_x.reshape(-1, 1)
    return ModelPredictEKF


def import_filter() -> None:
    """Import filterpy (and scipy.stats) now: a node calls this at start-up, so that the
    first tick, which starts the EKF, does not spend seconds importing."""
    _model_predict_ekf_class()


class CartEkf:
    """The cart EKF of §6.3.3 (state and models: module docstring).

    Args:
        x0: initial (x_c, y_c, theta_c, v1, omega); P0: its (5, 5) covariance (the laser bias b
            starts at 0 with its stationary variance).
        cart: cart numbers; params: noise, window and gating.
    """

    def __init__(self, x0, P0, cart: CartModelParams = CartModelParams(),
                 params: CartEkfParams = CartEkfParams(),
                 initial_external_force_std_n: float = 5.0):
        self.cart = cart
        self.params = params
        P0 = np.asarray(P0, float)
        if P0.shape != (STATE_DIM, STATE_DIM):
            raise InvalidCartParameter(f'P0 must be 5 x 5, got {P0.shape}')
        x0 = np.asarray(x0, float).reshape(-1)
        if x0.shape != (STATE_DIM,) or not np.all(np.isfinite(x0)):
            raise InvalidCartParameter(f'x0 must be 5 finite numbers, got {x0}')
        self._kf = _model_predict_ekf_class()(FILTER_DIM, 2)
        rear0 = -cart.box_x_range_m[0] - cart.handle_to_axle_m
        self._kf.x = np.append(x0, [0.0, 0.0, 0.0, rear0]).reshape(-1, 1)
        P = np.zeros((FILTER_DIM, FILTER_DIM))
        P[:STATE_DIM, :STATE_DIM] = P0
        P[5, 5] = params.laser_heading_bias_std_rad ** 2
        P[6, 6] = initial_external_force_std_n ** 2
        P[7, 7] = (initial_external_force_std_n * cart.handle_to_axle_m) ** 2
        P[REAR, REAR] = params.rear_face_std_m ** 2
        self._kf.P = P
        self._disturbance = np.zeros(2)
        self._disturbance_std = 1.0
        self._since_handle_s = 0.0
        self._was_disturbed = False

    @property
    def x(self) -> np.ndarray:
        """The cart estimate (5,) (a copy)."""
        return self._kf.x.reshape(-1)[:STATE_DIM].copy()

    @property
    def P(self) -> np.ndarray:
        """The cart estimate's covariance (5, 5) (a copy)."""
        return self._kf.P[:STATE_DIM, :STATE_DIM].copy()

    @property
    def laser_heading_bias(self) -> tuple[float, float]:
        """(b, its standard deviation) [rad]: the laser's face-orientation error."""
        return float(self._kf.x[5, 0]), math.sqrt(max(float(self._kf.P[5, 5]), 0.0))

    @property
    def rear_overhang(self) -> tuple[float, float]:
        """(o_r, its standard deviation) [m]: the deck's rear face behind the grasped handle."""
        return float(self._kf.x[REAR, 0]), math.sqrt(max(float(self._kf.P[REAR, REAR]), 0.0))

    def outline(self, x=None) -> CartModelParams:
        """The cart numbers with the rear face at o_r (of ``x``, default the estimate): the
        outline the laser model uses."""
        o_r = float((self._kf.x if x is None else x).reshape(-1)[REAR])
        L = self.cart.handle_to_axle_m
        o_r = min(max(o_r, -0.999 * L), L)   # inside the range CartModelParams accepts
        return dataclasses.replace(self.cart, rear_overhang_m=o_r)

    @property
    def external_force(self) -> tuple[float, float]:
        """(d, its standard deviation) [N]: the estimated force on the cart along its heading
        besides the measured handle force and the modelled friction (negative: holding it
        back)."""
        return float(self._kf.x[6, 0]), math.sqrt(max(float(self._kf.P[6, 6]), 0.0))

    @property
    def external_torque(self) -> tuple[float, float]:
        """(tau_e, its standard deviation) [N m]: the estimated yaw torque on the cart about the
        axle midpoint besides the handle's."""
        return float(self._kf.x[7, 0]), math.sqrt(max(float(self._kf.P[7, 7]), 0.0))

    @property
    def disturbed(self) -> bool:
        """True while the handle's innovations say a force the model does not know acts
        (:func:`disturbance_statistic` above ``disturbance_threshold_sigma`` of its standard
        deviation): the external states then take their high densities."""
        return bool(np.max(np.abs(self._disturbance))
                    > self.params.disturbance_threshold_sigma * self._disturbance_std)

    @property
    def disturbance(self) -> np.ndarray:
        """(2,) the mean normalised handle innovation along and across the heading."""
        return self._disturbance.copy()

    def predict(self, dt: float, force_world, yaw_torque_nm: float = 0.0) -> None:
        """Propagate over dt [s] with the measured handle force (world) and yaw torque."""
        if not dt > 0.0:
            return
        kf = self._kf
        p = self.params
        x = kf.x.reshape(-1)
        x_new, Phi5, gamma = process_step(x[:STATE_DIM], force_world, dt, self.cart,
                                          yaw_torque_nm, p.max_substep_s, x[6:8], True)
        a = math.exp(-dt / p.laser_heading_bias_time_s)
        F = np.zeros((FILTER_DIM, FILTER_DIM))
        F[:STATE_DIM, :STATE_DIM] = Phi5
        F[:STATE_DIM, 6:8] = gamma
        F[5, 5] = a
        F[6, 6] = F[7, 7] = F[REAR, REAR] = 1.0
        Q = np.zeros((FILTER_DIM, FILTER_DIM))
        Q[REAR, REAR] = p.rear_face_density * dt
        Q[:STATE_DIM, :STATE_DIM] = process_noise(x, dt, p)
        Q[5, 5] = p.laser_heading_bias_std_rad ** 2 * (1.0 - a * a)
        disturbed = self.disturbed
        if disturbed:
            # at the switch, the variance the high density gathers over the statistic's time
            # constant (the detection's delay) is added at once
            switched = (p.external_force_quiet_density < p.external_force_density
                        and not self._was_disturbed)
            lag = dt + (p.disturbance_time_s if switched else 0.0)
            Q[6, 6] = p.external_force_density * lag
            Q[7, 7] = p.external_torque_density * lag
        else:
            Q[6, 6] = p.external_force_quiet_density * dt
            Q[7, 7] = p.external_torque_quiet_density * dt
        self._since_handle_s += dt
        self._was_disturbed = disturbed
        kf.F, kf.Q = F, Q
        kf.next_x = np.concatenate([x_new, [a * x[5], x[6], x[7], x[REAR]]])
        kf.predict()
        kf.x[2, 0] = wrap_angle(kf.x[2, 0])

    def update_handle(self, handle_xy) -> None:
        """Update with the handle position from the arm's kinematics (world) [m]."""
        L = self.cart.handle_to_axle_m
        R = np.eye(2) * self.params.handle_position_std_m ** 2

        def H(x):
            J = np.zeros((2, FILTER_DIM))
            J[:, :STATE_DIM] = handle_jacobian(x.reshape(-1), L)
            return J
        x = self._kf.x.reshape(-1)
        Hx = H(self._kf.x)
        nu = np.asarray(handle_xy, float).reshape(2) - handle_measurement(x, L)
        S = Hx @ self._kf.P @ Hx.T + R
        alpha = 1.0 - math.exp(-self._since_handle_s / self.params.disturbance_time_s)
        self._disturbance = disturbance_statistic(self._disturbance, nu, S, float(x[2]), alpha)
        self._disturbance_std = math.sqrt(alpha / (2.0 - alpha)) if alpha > 0.0 else 1.0
        self._since_handle_s = 0.0
        self._kf.update(np.asarray(handle_xy, float).reshape(2, 1), H,
                        lambda x: handle_measurement(x.reshape(-1), L).reshape(2, 1), R=R)
        self._kf.x[2, 0] = wrap_angle(self._kf.x[2, 0])

    def laser_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The outline's pose as the laser sees it, (x_c, y_c, theta_c + b), and its (3, 3)
        covariance."""
        x = self._kf.x.reshape(-1)
        T = np.zeros((3, FILTER_DIM))
        T[0, 0] = T[1, 1] = T[2, 2] = T[2, 5] = 1.0
        return np.array([x[0], x[1], x[2] + x[5]]), T @ self._kf.P @ T.T

    def update_scan(self, ranges, angles, base_pose, handle_xy=None) -> BeamSelection:
        """Update with the beams of one scan that fall on the cart; returns the selection
        (the update is skipped when fewer than ``min_beams`` remain)."""
        kf = self._kf
        pose, cov = self.laser_pose()
        outline = self.outline()
        sel = select_cart_beams(ranges, angles, base_pose, pose, cov, outline, self.params,
                                handle_xy)
        if len(sel.indices) < self.params.min_beams:
            return sel
        o = laser_origin_world(base_pose, self.params.laser_xy_in_base_m)
        yaw = float(base_pose[2])
        a = np.asarray(angles, float)[sel.indices]
        dirs = np.stack([np.cos(a + yaw), np.sin(a + yaw)], axis=1)
        faces = sel.faces

        def seen(x):
            x = x.reshape(-1)
            return np.array([x[0], x[1], x[2] + x[5]])

        def hx(x):
            return face_ranges_and_jacobian(o, dirs, faces, seen(x), self.outline(x)
                                            )[0].reshape(-1, 1)

        def H(x):
            sx = seen(x)
            J3 = face_ranges_and_jacobian(o, dirs, faces, sx, self.outline(x))[1]
            J = np.zeros((len(faces), FILTER_DIM))
            J[:, :3] = J3
            J[:, 5] = J3[:, 2]
            J[:, REAR] = rear_face_range_derivative(dirs, faces, float(sx[2]))
            return J
        R = np.eye(len(faces)) * self.params.beam_range_std_m ** 2
        kf.update(sel.measured.reshape(-1, 1), H, hx, R=R)
        kf.x[2, 0] = wrap_angle(kf.x[2, 0])
        return sel


# ---------------------------------------------------------------------------- consistency
def nees(x_true, x_est, P) -> float:
    """Normalised estimation error squared e^T P^-1 e (heading error wrapped)."""
    e = np.asarray(x_true, float) - np.asarray(x_est, float)
    e[2] = wrap_angle(e[2])
    return float(e @ np.linalg.solve(np.asarray(P, float), e))


def nees_bound(dof: int = STATE_DIM, probability: float = 0.95) -> float:
    """Upper chi^2 quantile of the NEES for ``dof`` degrees of freedom (11.07 for 5 at 95 %)."""
    from scipy.stats import chi2
    return float(chi2.ppf(probability, dof))
