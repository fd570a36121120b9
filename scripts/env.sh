# Source me: the project's environment (venv, colcon overlay, DDS kept on this machine).
# Usage: . scripts/env.sh     (from the repository root)
_mm_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")/.." && pwd)"
if [ -f "$_mm_root/.venv/bin/activate" ]; then . "$_mm_root/.venv/bin/activate"; fi
if [ -z "${ROS_AUTOMATIC_DISCOVERY_RANGE:-}" ] && [ -z "${ROS_LOCALHOST_ONLY:-}" ]; then
  export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
fi
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# the project's Fast DDS participant profile (docs/architecture.md "Discovery") unless you set one
if [ -z "${FASTRTPS_DEFAULT_PROFILES_FILE:-}" ] && [ -z "${FASTDDS_DEFAULT_PROFILES_FILE:-}" ]; then
  export FASTRTPS_DEFAULT_PROFILES_FILE="$_mm_root/src/mm_common/mm_common/fastdds_profile.xml"
fi
export AMENT_PREFIX_PATH="${VIRTUAL_ENV:-$_mm_root/.venv}${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
if [ -f "$_mm_root/ros2_ws/install/setup.bash" ]; then
  # colcon's setup scripts read unset variables
  set +u; . "$_mm_root/ros2_ws/install/setup.bash"
fi
# mm-scenario (the scenario runner) on PATH
case ":$PATH:" in *":$_mm_root/ros2_ws/install/mm_bringup/lib/mm_bringup:"*) ;;
  *) export PATH="$_mm_root/ros2_ws/install/mm_bringup/lib/mm_bringup:$PATH" ;; esac
# mm-bag (bag info, export and playback) on PATH
case ":$PATH:" in *":$_mm_root/ros2_ws/install/mm_bag/lib/mm_bag:"*) ;;
  *) export PATH="$_mm_root/ros2_ws/install/mm_bag/lib/mm_bag:$PATH" ;; esac
export MM_CONFIG_DIR="${MM_CONFIG_DIR:-$_mm_root/config}"
export MUJOCO_GL="${MUJOCO_GL:-egl}"
unset _mm_root
