"""Environment defaults every entry point applies before ``rclpy.init()``.

DDS stays on this machine unless the user chose otherwise: when neither
``ROS_AUTOMATIC_DISCOVERY_RANGE`` nor the older ``ROS_LOCALHOST_ONLY`` is set, discovery is
limited to localhost. ``AMENT_PREFIX_PATH`` gets the virtual environment's prefix (where the
PyPI ROS wheels put their ament index) so rclpy's own package look-ups work from a venv.
No ROS import here: this module must run before rclpy loads its middleware.
"""
from __future__ import annotations

import os
import sys

LOCALHOST = 'LOCALHOST'


def apply_ros_env_defaults(environ: dict | None = None) -> dict:
    """Set the DDS and ament defaults in ``environ`` (default ``os.environ``) and return it."""
    env = os.environ if environ is None else environ
    if not env.get('ROS_AUTOMATIC_DISCOVERY_RANGE') and not env.get('ROS_LOCALHOST_ONLY'):
        env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = LOCALHOST
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    prefix = env.get('VIRTUAL_ENV') or sys.prefix
    paths = [p for p in env.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    if prefix not in paths:
        paths.append(prefix)
        env['AMENT_PREFIX_PATH'] = os.pathsep.join(paths)
    return env
