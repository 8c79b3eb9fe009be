# Source this file (bash) to use an omnibase workspace that ./omnibase.sh has set up:
#   source env.sh
# It activates the project venv, the ROS 2 underlay (system /opt/ros/jazzy or the venv's wheels)
# and the colcon install space, so that the nodes, tests and tools run in this shell.
_omnibase_root=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
_omnibase_system_ros=${OMNIBASE_SYSTEM_ROS:-/opt/ros/jazzy}

if [ "${OMNIBASE_USE_WHEELS:-0}" != 1 ] && [ -f "$_omnibase_system_ros/setup.bash" ]; then
  export OMNIBASE_ROS_MODE=system
  # shellcheck disable=SC1091
  . "$_omnibase_system_ros/setup.bash"
else
  export OMNIBASE_ROS_MODE=wheels
fi
export VIRTUAL_ENV="$_omnibase_root/.venv"
export PATH="$VIRTUAL_ENV/bin:$PATH"
if [ "$OMNIBASE_ROS_MODE" = wheels ]; then
  # The wheels install a ROS prefix (share/, lib/) into the venv, like /opt/ros/jazzy.
  case ":${AMENT_PREFIX_PATH:-}:" in *":$VIRTUAL_ENV:"*) ;; *)
    export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;; esac
  case ":${CMAKE_PREFIX_PATH:-}:" in *":$VIRTUAL_ENV:"*) ;; *)
    export CMAKE_PREFIX_PATH="$VIRTUAL_ENV${CMAKE_PREFIX_PATH:+:$CMAKE_PREFIX_PATH}" ;; esac
fi
if [ -f "$_omnibase_root/ros2_ws/install/setup.bash" ]; then
  # shellcheck disable=SC1091
  . "$_omnibase_root/ros2_ws/install/setup.bash"
fi
unset _omnibase_root _omnibase_system_ros
