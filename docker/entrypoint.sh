#!/usr/bin/env bash
# Source ROS 2, the omnibase venv and its install space, then run the command.
set -e
source /omnibase/env.sh
exec "$@"
