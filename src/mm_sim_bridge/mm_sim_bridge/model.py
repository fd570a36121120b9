"""The MJCF scene of the mobile manipulator, built in Python from published parameters.

Everything is generated from :mod:`mm_common.puma560_params` (Corke & Armstrong-Hélouvry via
Robotics Toolbox) and the assumptions in :class:`SceneParams` (each documented with its source or
marked as an assumption). See docs/mm_sim_bridge.md for the table.

Scene layout (world frame = ``odom``, z up, metres):

* ``base_link``: the XR4000-like holonomic base on three planar joints (``base_x``, ``base_y``
  slides along world x/y, ``base_yaw`` hinge about z). A round body 0.6 m across. It does not
  touch the floor (the planar joints carry its weight); it collides with obstacles and the cart.
  Its drive forces come from the velocity loop in :mod:`mm_sim_bridge.simulation` through the
  ``base_*`` actuators (``motor``, force-limited).
* ``arm_base``: DH frame 0 of the PUMA 560 (shoulder; d1 dropped) at
  :data:`mm_common.puma560.MOUNT_XYZ_IN_BASE` / ``MOUNT_YAW_IN_BASE`` in ``base_link``.
* ``link1``..``link6``: body i is DH frame i (standard DH); joint i rotates about z of frame i-1,
  so the MuJoCo kinematics equal ``prod_i Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`` exactly.
  Inertial: mass, COM and principal inertias of the table in frame i; armature Jm G^2; viscous
  damping B G^2; Coulomb friction (``frictionloss``) mean(|Tc+|, |Tc-|) |G|, both scaled by
  ``friction_scale``; joint limits; torque motors limited to the peak torques 97.6 ... 21.3 N m.
* ``ft_sensor``: a body fixed to ``link6`` at ``ft_offset_m`` along the flange z axis carrying
  the 6-axis force/torque sensor site ``ft_sensor`` (the measuring plane; the sensor's own mass
  sits in ``ft_housing`` on the arm side, so only the gripper and its load are measured); ``gripper`` below it with the ``tool`` site at
  :data:`mm_common.puma560.DEFAULT_TOOL_OFFSET_M` from the flange (the ground-truth EE frame).
* ``cart``: the nonholonomic cart on planar joints; its frame is the midpoint of the fixed-wheel
  axle, x along the heading (from handle to axle), the handle ``cart_handle_length_m`` behind.
  Wheel forces are applied by :mod:`mm_sim_bridge.simulation`.
* ``obstacle0``..: a pool of mocap boxes parked far below the floor, moved in by events.

Geom groups: 0 = world, obstacles and cart (the laser sees them); 1 = the robot itself (excluded
from the scan); 2 = visual-only markers. Collision bits: contype/conaffinity 1 for base, cart and
obstacles; the arm and the floor have no collisions (the arm is not a collision model; nothing in
the scene rests on the floor, the planar joints carry the weights).

Link 3 inertia: the table's principal inertias (0.066, 0.086, 0.0125) kg m^2 violate the triangle
inequality (0.066 + 0.0125 < 0.086) that a physical body and MuJoCo's compiler require. The model
uses Iyy = Ixx + Izz = 0.0785 kg m^2 (``LINK3_IYY_USED``), a 0.0075 kg m^2 model error the
controllers (which use the table) see as hardware would. Link 1 has no mass in the table and
inertia only about its own axis; it gets 1 g on the axis and Ixx = Izz = Iyy/2, which cannot
change the arm's dynamics because link 1 only rotates about that vertical axis.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mm_common import puma560 as PM
from mm_common import puma560_params as P

#: Link 3's Iyy as modelled (see module docstring) [kg m^2].
LINK3_IYY_USED = P.LINKS[2]['inertia'][0] + P.LINKS[2]['inertia'][2]

ROBOT_GROUP = 1
VISUAL_GROUP = 2
ARM_JOINTS = tuple(f'joint{i + 1}' for i in range(6))
BASE_JOINTS = ('base_x', 'base_y', 'base_yaw')
CART_JOINTS = ('cart_x', 'cart_y', 'cart_yaw')


@dataclass(frozen=True)
class SceneParams:
    """Physical parameters of the scene that are not in the PUMA table.

    Attributes:
        timestep_s: physics step [s] (1 ms: the controllers' period).
        base_radius_m: base radius [m]. XR4000: about 0.6 m across (Nomadic XR4000 brochure).
        base_height_m: base deck height [m] (assumption, 0.38 m).
        base_mass_kg: base mass incl. the arm pedestal [kg] (assumption for an XR4000-class base).
        base_izz_kgm2: base yaw inertia [kg m^2] (solid cylinder 0.5 m r^2 if <= 0).
        base_force_limit_n: drive force limit per axis (x, y in the base frame) [N] (assumption).
        base_torque_limit_nm: drive yaw torque limit [N m] (assumption).
        friction_scale: multiplies the PUMA's viscous and Coulomb friction (1 = Corke's values).
        tool_offset_m: tool point along the flange z axis [m].
        ft_offset_m: F/T sensor position along the flange z axis [m] (assumption, 0.05 m).
        ft_mass_kg: F/T sensor mass [kg] (assumption; ATI-class sensor plus adapter).
        gripper_mass_kg: gripper mass [kg] (assumption), COM halfway between sensor and tool.
        cart_enabled: include the cart.
        cart_mass_kg: 45 kg (dissertation, §6.4).
        cart_handle_length_m: axle midpoint to handle [m], 0.89 m (dissertation, §6.4).
        cart_width_m: cart width [m] (assumption).
        cart_izz_kgm2: cart yaw inertia about its COM [kg m^2] (uniform deck if <= 0).
        cart_height_m: top of the cart's box [m] (assumption).
        cart_handle_height_m: handle bar height above the floor [m] (assumption).
        n_obstacles: size of the obstacle pool.
        laser_xyz_in_base: laser origin in base_link [m] (front of the base, 0.30 m high).
    """

    timestep_s: float = 0.001
    base_radius_m: float = 0.30
    base_height_m: float = 0.38
    base_mass_kg: float = 160.0
    base_izz_kgm2: float = 0.0
    base_force_limit_n: float = 400.0
    base_torque_limit_nm: float = 120.0
    friction_scale: float = 1.0
    tool_offset_m: float = PM.DEFAULT_TOOL_OFFSET_M
    ft_offset_m: float = 0.05
    ft_mass_kg: float = 0.10
    gripper_mass_kg: float = 0.20
    cart_enabled: bool = True
    cart_mass_kg: float = 45.0
    cart_handle_length_m: float = 0.89
    cart_width_m: float = 0.60
    cart_izz_kgm2: float = 0.0
    cart_height_m: float = 0.80
    cart_handle_height_m: float = 1.035
    n_obstacles: int = 8              # = params.OBSTACLE_POOL
    laser_xyz_in_base: tuple = (0.28, 0.0, 0.30)
    fixed_base: bool = False
    fixed_base_pose: tuple = (0.0, 0.0, 0.0)
    extra: dict = field(default_factory=dict)

    @property
    def base_yaw_inertia(self) -> float:
        if self.base_izz_kgm2 > 0:
            return self.base_izz_kgm2
        return 0.5 * self.base_mass_kg * self.base_radius_m ** 2

    @property
    def cart_deck_length_m(self) -> float:
        """Deck from 0.05 m behind the handle to 0.05 m ahead of the axle [m]."""
        return self.cart_handle_length_m + 0.10

    @property
    def cart_com_x_m(self) -> float:
        """COM x in the cart frame (axle midpoint) [m]: the deck's centre."""
        return 0.05 - 0.5 * self.cart_deck_length_m

    @property
    def cart_yaw_inertia_com(self) -> float:
        if self.cart_izz_kgm2 > 0:
            return self.cart_izz_kgm2
        return self.cart_mass_kg * (self.cart_deck_length_m ** 2 + self.cart_width_m ** 2) / 12.0


def _fmt(v) -> str:
    return ' '.join(f'{float(x):.10g}' for x in np.atleast_1d(v))


def _quat_wxyz(R: np.ndarray) -> np.ndarray:
    from mm_common.frames import quat_xyzw_from_matrix
    x, y, z, w = quat_xyzw_from_matrix(R)
    return np.array([w, x, y, z])


def _arm_xml(p: SceneParams) -> str:
    """The PUMA 560 chain (body i = DH frame i), nested, as an MJCF fragment."""
    fs = p.friction_scale
    arm = P.armature()
    damp = P.viscous_friction() * fs
    fric = P.coulomb_friction() * fs
    lo, hi = P.joint_limits()
    open_tags, close_tags = [], []
    for i, link in enumerate(P.LINKS):
        T = P.dh_transform(0.0, link['d'], link['a'], link['alpha'])
        R, t = T[:3, :3], T[:3, 3]
        # Joint i: axis z of frame i-1 through its origin, expressed in frame i.
        jpos = -R.T @ t
        jaxis = R.T @ np.array([0.0, 0.0, 1.0])
        mass = link['mass']
        ixx, iyy, izz = link['inertia']
        com = np.array(link['com'])
        if i == 0:
            mass, ixx, izz = 1e-3, 0.5 * iyy, 0.5 * iyy
        if i == 2:
            iyy = LINK3_IYY_USED
        # Visual capsule from the joint anchor to the frame origin (or along z for a = d = 0).
        seg_from = jpos
        seg_to = np.zeros(3) if np.linalg.norm(jpos) > 1e-6 else np.array([0.0, 0.0, 0.06])
        radius = (0.09, 0.07, 0.06, 0.045, 0.04, 0.035)[i]
        open_tags.append(
            f'<body name="link{i + 1}" pos="{_fmt(t)}" quat="{_fmt(_quat_wxyz(R))}">'
            f'<inertial pos="{_fmt(com)}" mass="{mass:.10g}" diaginertia="{_fmt((ixx, iyy, izz))}"/>'
            f'<joint name="joint{i + 1}" type="hinge" pos="{_fmt(jpos)}" axis="{_fmt(jaxis)}" '
            f'limited="true" range="{lo[i]:.10g} {hi[i]:.10g}" armature="{arm[i]:.10g}" '
            f'damping="{damp[i]:.10g}" frictionloss="{fric[i]:.10g}"/>'
            f'<geom type="capsule" fromto="{_fmt(seg_from)} {_fmt(seg_to)}" size="{radius}" '
            f'group="{ROBOT_GROUP}" contype="0" conaffinity="0" mass="0" rgba="0.75 0.75 0.78 1"/>')
        close_tags.append('</body>')
    # Flange = frame 6 origin. F/T sensor body, gripper, tool site.
    ft = p.ft_offset_m
    tool = p.tool_offset_m
    g_com = 0.5 * (ft + tool)
    gmass = max(p.gripper_mass_kg, 1e-6)
    fmass = max(p.ft_mass_kg, 1e-6)
    tail = (
        f'<site name="flange" pos="0 0 0" size="0.01" group="{VISUAL_GROUP}"/>'
        f'<body name="ft_housing" pos="0 0 {0.5 * ft:.10g}">'
        f'<inertial pos="0 0 0" mass="{fmass:.10g}" diaginertia="{_fmt(fmass * np.array([1e-3, 1e-3, 8e-4]))}"/>'
        f'</body>'
        f'<body name="ft_sensor" pos="0 0 {ft:.10g}">'
        f'<inertial pos="0 0 0" mass="1e-6" diaginertia="1e-9 1e-9 1e-9"/>'
        f'<site name="ft_sensor" pos="0 0 0" size="0.015" group="{VISUAL_GROUP}"/>'
        f'<geom type="cylinder" fromto="0 0 -{ft:.10g} 0 0 0" size="0.04" group="{ROBOT_GROUP}" '
        f'contype="0" conaffinity="0" mass="0" rgba="0.2 0.2 0.2 1"/>'
        f'<body name="gripper" pos="0 0 0">'
        f'<inertial pos="0 0 {g_com - ft:.10g}" mass="{gmass:.10g}" diaginertia="{_fmt(gmass * np.array([2.5e-3, 2.5e-3, 1e-3]))}"/>'
        f'<geom type="box" pos="0 0 {0.5 * (tool - ft):.10g}" size="0.03 0.05 {0.5 * (tool - ft):.10g}" '
        f'group="{ROBOT_GROUP}" contype="0" conaffinity="0" mass="0" rgba="0.3 0.3 0.6 1"/>'
        f'<site name="tool" pos="0 0 {tool - ft:.10g}" size="0.012" group="{VISUAL_GROUP}" rgba="1 0 0 1"/>'
        f'</body></body>')
    return ''.join(open_tags) + tail + ''.join(close_tags)


def _cart_xml(p: SceneParams) -> str:
    L = p.cart_handle_length_m
    w = p.cart_width_m
    h = p.cart_height_m
    deck = p.cart_deck_length_m
    cx = p.cart_com_x_m
    izz = p.cart_yaw_inertia_com
    # Planar joints only: roll/pitch inertias are irrelevant but must be valid.
    ixx = iyy = 0.5 * izz
    hh = p.cart_handle_height_m
    return (
        f'<body name="cart" pos="0 0 0">'
        f'<joint name="cart_x" type="slide" axis="1 0 0" damping="0"/>'
        f'<joint name="cart_y" type="slide" axis="0 1 0" damping="0"/>'
        f'<joint name="cart_yaw" type="hinge" axis="0 0 1" damping="0"/>'
        f'<inertial pos="{cx:.10g} 0 {0.5 * h:.10g}" mass="{p.cart_mass_kg:.10g}" '
        f'diaginertia="{ixx:.10g} {iyy:.10g} {izz:.10g}"/>'
        f'<geom name="cart_box" type="box" pos="{cx:.10g} 0 {0.5 * (h + 0.15):.10g}" '
        f'size="{0.5 * deck:.10g} {0.5 * w:.10g} {0.5 * (h - 0.15):.10g}" mass="0" '
        f'contype="1" conaffinity="1" rgba="0.55 0.4 0.25 1"/>'
        f'<geom name="cart_handle_post_l" type="capsule" fromto="{-L:.10g} {0.25 * w:.10g} {h:.10g} '
        f'{-L:.10g} {0.25 * w:.10g} {hh:.10g}" size="0.012" mass="0" contype="0" conaffinity="0" '
        f'rgba="0.2 0.2 0.2 1"/>'
        f'<geom name="cart_handle_post_r" type="capsule" fromto="{-L:.10g} {-0.25 * w:.10g} {h:.10g} '
        f'{-L:.10g} {-0.25 * w:.10g} {hh:.10g}" size="0.012" mass="0" contype="0" conaffinity="0" '
        f'rgba="0.2 0.2 0.2 1"/>'
        f'<geom name="cart_handle" type="capsule" fromto="{-L:.10g} {-0.25 * w:.10g} {hh:.10g} '
        f'{-L:.10g} {0.25 * w:.10g} {hh:.10g}" size="0.015" mass="0" contype="0" conaffinity="0" '
        f'rgba="0.1 0.1 0.1 1"/>'
        f'<site name="cart_handle" pos="{-L:.10g} 0 {hh:.10g}" size="0.02" group="{VISUAL_GROUP}"/>'
        f'<site name="cart_axle" pos="0 0 0.1" size="0.02" group="{VISUAL_GROUP}"/>'
        f'<geom type="cylinder" fromto="0 {0.5 * w + 0.01:.10g} 0.1 0 {0.5 * w + 0.05:.10g} 0.1" '
        f'size="0.1" mass="0" contype="0" conaffinity="0" group="{VISUAL_GROUP}" rgba="0.1 0.1 0.1 1"/>'
        f'<geom type="cylinder" fromto="0 {-0.5 * w - 0.01:.10g} 0.1 0 {-0.5 * w - 0.05:.10g} 0.1" '
        f'size="0.1" mass="0" contype="0" conaffinity="0" group="{VISUAL_GROUP}" rgba="0.1 0.1 0.1 1"/>'
        f'</body>')


def build_mjcf(p: SceneParams = SceneParams()) -> str:
    """Build the scene's MJCF XML string.

    Args:
        p: scene parameters.

    Returns:
        MJCF XML for ``mujoco.MjModel.from_xml_string``.
    """
    mx, my, mz = PM.MOUNT_XYZ_IN_BASE
    myaw = PM.MOUNT_YAW_IN_BASE
    r, hb = p.base_radius_m, p.base_height_m
    lim = P.TORQUE_LIMITS_NM
    base_joints = '' if p.fixed_base else (
        '<joint name="base_x" type="slide" axis="1 0 0"/>'
        '<joint name="base_y" type="slide" axis="0 1 0"/>'
        '<joint name="base_yaw" type="hinge" axis="0 0 1"/>')
    lx, ly, lz = p.laser_xyz_in_base
    pedestal_h = mz - hb
    obstacles = ''.join(
        f'<body name="obstacle{i}" mocap="true" pos="{100.0 + 3.0 * i:.3f} 100 -50">'
        f'<geom name="obstacle{i}" type="box" size="0.1 0.1 0.1" contype="1" conaffinity="1" '
        f'rgba="0.8 0.2 0.2 1"/></body>' for i in range(p.n_obstacles))
    actuators = ''.join(
        f'<motor name="joint{i + 1}" joint="joint{i + 1}" gear="1" ctrllimited="true" '
        f'ctrlrange="{-lim[i]:.6g} {lim[i]:.6g}"/>' for i in range(6))
    if not p.fixed_base:
        # Drive forces are computed in the base frame and applied in world coordinates; the
        # limits are enforced by the velocity loop (per base-frame axis), the ctrlrange only bounds
        # the world-frame components.
        fl = p.base_force_limit_n * math.sqrt(2.0)
        actuators += (
            f'<motor name="base_x" joint="base_x" gear="1" ctrllimited="true" ctrlrange="{-fl:.6g} {fl:.6g}"/>'
            f'<motor name="base_y" joint="base_y" gear="1" ctrllimited="true" ctrlrange="{-fl:.6g} {fl:.6g}"/>'
            f'<motor name="base_yaw" joint="base_yaw" gear="1" ctrllimited="true" '
            f'ctrlrange="{-p.base_torque_limit_nm:.6g} {p.base_torque_limit_nm:.6g}"/>')
    cart = _cart_xml(p) if p.cart_enabled else ''
    if p.fixed_base:
        bpos, byaw = f'{p.fixed_base_pose[0]:.10g} {p.fixed_base_pose[1]:.10g} 0', p.fixed_base_pose[2]
    else:
        bpos, byaw = '0 0 0', 0.0
    xml = f"""<mujoco model="mobile_manipulator">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{p.timestep_s:.10g}" gravity="0 0 -9.81" integrator="implicitfast"/>
  <visual><global offwidth="1280" offheight="720"/><quality shadowsize="2048"/></visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" width="512" height="512" rgb1="0.82 0.82 0.82" rgb2="0.7 0.7 0.7"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/>
    <material name="slip" rgba="0.3 0.6 1.0 0.35"/>
  </asset>
  <worldbody>
    <light pos="0 0 6" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" contype="0" conaffinity="0" group="{VISUAL_GROUP}"/>
    <geom name="slip_patch" type="box" pos="0 0 -20" size="0.5 0.5 0.001" material="slip" contype="0" conaffinity="0" group="{VISUAL_GROUP}"/>
    <body name="base_link" pos="{bpos}" euler="0 0 {byaw:.10g}">
      {base_joints}
      <inertial pos="0 0 {0.5 * hb:.10g}" mass="{p.base_mass_kg:.10g}" diaginertia="{0.5 * p.base_yaw_inertia:.10g} {0.5 * p.base_yaw_inertia:.10g} {p.base_yaw_inertia:.10g}"/>
      <geom name="base_body" type="cylinder" pos="0 0 {0.5 * hb + 0.005:.10g}" size="{r:.10g} {0.5 * hb - 0.005:.10g}" mass="0"
            group="{ROBOT_GROUP}" contype="1" conaffinity="1" rgba="0.85 0.85 0.8 1"/>
      <geom name="pedestal" type="cylinder" fromto="{mx:.10g} {my:.10g} {hb:.10g} {mx:.10g} {my:.10g} {mz - 0.1:.10g}" size="0.09" mass="0"
            group="{ROBOT_GROUP}" contype="0" conaffinity="0" rgba="0.5 0.5 0.55 1"/>
      <site name="laser" pos="{lx:.10g} {ly:.10g} {lz:.10g}" size="0.03" group="{VISUAL_GROUP}" rgba="0 0 1 1"/>
      <body name="arm_base" pos="{mx:.10g} {my:.10g} {mz:.10g}" euler="0 0 {myaw:.10g}">
        <site name="arm_base" pos="0 0 0" size="0.02" group="{VISUAL_GROUP}"/>
        {_arm_xml(p)}
      </body>
    </body>
    {cart}
    {obstacles}
  </worldbody>
  <equality>
    {'<weld name="grasp" body1="gripper" body2="cart" active="false" solref="0.01 1" solimp="0.95 0.99 0.001"/>' if p.cart_enabled else ''}
    {'' if p.fixed_base else '<weld name="base_block" body1="base_link" active="false" solref="0.005 1"/>'}
  </equality>
  <actuator>{actuators}</actuator>
  <sensor>
    <force name="ft_force" site="ft_sensor"/>
    <torque name="ft_torque" site="ft_sensor"/>
  </sensor>
</mujoco>
"""
    del pedestal_h
    return xml


def build_model(p: SceneParams = SceneParams()):
    """Compile the scene: returns ``mujoco.MjModel``."""
    import mujoco
    return mujoco.MjModel.from_xml_string(build_mjcf(p))
