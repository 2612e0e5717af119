#!/usr/bin/env bash
# Container entry: ROS + workspace overlay, then the given command (an entry script).
set -e
source /opt/ros/jazzy/setup.bash
source /paretolane/ros_ws/install/setup.bash
for d in /paretolane/ros_ws/install/*/lib/*/; do PATH="${d%/}:$PATH"; done
export PATH
# Containers talk over the compose network with the network profile (this container's
# address, its peers'), as two real hosts would (scripts/env.sh does the same); `off` for
# Fast DDS's defaults.
export PARETOLANE_DDS_PROFILE="${PARETOLANE_DDS_PROFILE:-off}"
if [ "$PARETOLANE_DDS_PROFILE" = network ]; then
  FASTRTPS_DEFAULT_PROFILES_FILE="$(python3 -m paretolane.graph.dds network "${PARETOLANE_DDS_ADDRESS:?}" \
    $(echo "${PARETOLANE_DDS_PEERS:-}" | tr ',' ' '))"
  export FASTRTPS_DEFAULT_PROFILES_FILE FASTDDS_DEFAULT_PROFILES_FILE="$FASTRTPS_DEFAULT_PROFILES_FILE"
fi
exec "$@"
