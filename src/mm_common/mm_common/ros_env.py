"""Environment defaults every entry point applies before ``rclpy.init()``.

DDS stays on this machine unless the user chose otherwise: when neither
``ROS_AUTOMATIC_DISCOVERY_RANGE`` nor the older ``ROS_LOCALHOST_ONLY`` is set, discovery is
limited to localhost. With rmw_fastrtps, unless the user names a Fast DDS profile file
(``FASTRTPS_DEFAULT_PROFILES_FILE``), the project's :data:`FASTDDS_PROFILE` is used: participants
announce themselves every 0.25 s instead of every 3 s, so a graph of five or more processes is
connected in about a second, and reliable writers heartbeat every 0.1 s instead of 3 s
(docs/architecture.md "Discovery"). ``AMENT_PREFIX_PATH`` gets the virtual environment's prefix (where the
PyPI ROS wheels put their ament index) so rclpy's own package look-ups work from a venv.
No ROS import here: this module must run before rclpy loads its middleware.
"""
from __future__ import annotations

import os
import sys

LOCALHOST = 'LOCALHOST'
#: the Fast DDS profile shipped with mm_common (announcements 0.25 s, writer heartbeats 0.1 s)
FASTDDS_PROFILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'fastdds_profile.xml')
PROFILE_ENV = 'FASTRTPS_DEFAULT_PROFILES_FILE'


def apply_ros_env_defaults(environ: dict | None = None) -> dict:
    """Set the DDS and ament defaults in ``environ`` (default ``os.environ``) and return it."""
    env = os.environ if environ is None else environ
    if not env.get('ROS_AUTOMATIC_DISCOVERY_RANGE') and not env.get('ROS_LOCALHOST_ONLY'):
        env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = LOCALHOST
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    if (env['RMW_IMPLEMENTATION'] == 'rmw_fastrtps_cpp' and not env.get(PROFILE_ENV)
            and not env.get('FASTDDS_DEFAULT_PROFILES_FILE') and os.path.isfile(FASTDDS_PROFILE)):
        env[PROFILE_ENV] = FASTDDS_PROFILE
    prefix = env.get('VIRTUAL_ENV') or sys.prefix
    paths = [p for p in env.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    if prefix not in paths:
        paths.append(prefix)
        env['AMENT_PREFIX_PATH'] = os.pathsep.join(paths)
    return env
