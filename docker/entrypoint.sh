#!/usr/bin/env bash
# Container entry: ROS + workspace overlay, then the given command (an entry script).
set -e
source /opt/ros/jazzy/setup.bash
source /paretolane/ros_ws/install/setup.bash
for d in /paretolane/ros_ws/install/*/lib/*/; do PATH="${d%/}:$PATH"; done
export PATH
# Containers talk over the compose network: the loopback profile is for single-host runs.
export PARETOLANE_DDS_PROFILE="${PARETOLANE_DDS_PROFILE:-off}"
exec "$@"
