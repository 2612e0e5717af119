# shellcheck shell=bash
# The one way into the ParetoLane environment:   source scripts/env.sh
# (after `make setup`, which `make test` and `make demo` run for you).
# Activates .venv, overlays the colcon workspace, selects Fast DDS with the
# loopback-only profile and sets a ROS_DOMAIN_ID.
#   PARETOLANE_DDS_PROFILE=network  a real network: PARETOLANE_DDS_ADDRESS (this host),
#                                PARETOLANE_DDS_PEERS (the others, comma-separated); unicast only
#   PARETOLANE_DDS_PROFILE=off   use Fast DDS defaults (multicast discovery, every interface)
#   PARETOLANE_DDS_PROFILE=FILE  use your own Fast DDS XML profile
#   ROS_DOMAIN_ID=N              keep your own domain id (default 42)
_pl_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")/.." && pwd)"
if [ ! -f "$_pl_root/ros_ws/install/local_setup.bash" ] || [ ! -x "$_pl_root/.venv/bin/python" ]; then
  echo "paretolane: environment not set up; run 'make setup' in $_pl_root first" >&2
  return 1 2>/dev/null || exit 1
fi
# shellcheck disable=SC1091
source "$_pl_root/.venv/bin/activate"
case ":${AMENT_PREFIX_PATH:-}:" in
  *":$VIRTUAL_ENV:"*) ;;
  *) export AMENT_PREFIX_PATH="$VIRTUAL_ENV${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;;
esac
# colcon's and venv's scripts read unset variables: relax nounset while sourcing them
case $- in *u*) _pl_nounset=1; set +u ;; *) _pl_nounset= ;; esac
# shellcheck disable=SC1091
source "$_pl_root/ros_ws/install/local_setup.bash"
[ -n "$_pl_nounset" ] && set -u
for _pl_pkg in "$_pl_root"/ros_ws/install/*/lib/*/; do
  case ":$PATH:" in *":${_pl_pkg%/}:"*) ;; *) PATH="${_pl_pkg%/}:$PATH" ;; esac
done
export PATH
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
# commonroad-io 2024.3's protobuf files load only on protobuf's pure-Python implementation
# (requirements-peers.txt; the peers also set it themselves when imported first)
export PROTOCOL_BUFFERS_PYTHON_IMPLEMENTATION=python
export PARETOLANE_ROOT="$_pl_root"
case "${PARETOLANE_DDS_PROFILE:-loopback}" in
  off) unset FASTRTPS_DEFAULT_PROFILES_FILE FASTDDS_DEFAULT_PROFILES_FILE ;;
  network)  # this host's address and its peers' (docs/GUIDE.md, "Two hosts")
    FASTRTPS_DEFAULT_PROFILES_FILE="$("$_pl_root/.venv/bin/python" -m paretolane.graph.dds network \
      "${PARETOLANE_DDS_ADDRESS:?PARETOLANE_DDS_PROFILE=network needs PARETOLANE_DDS_ADDRESS}" \
      $(echo "${PARETOLANE_DDS_PEERS:-}" | tr ',' ' '))" || return 1 2>/dev/null || exit 1
    export FASTRTPS_DEFAULT_PROFILES_FILE ;;
  loopback) export FASTRTPS_DEFAULT_PROFILES_FILE="$_pl_root/config/fastdds_loopback.xml" ;;
  *) export FASTRTPS_DEFAULT_PROFILES_FILE="$PARETOLANE_DDS_PROFILE" ;;
esac
[ -n "${FASTRTPS_DEFAULT_PROFILES_FILE:-}" ] && export FASTDDS_DEFAULT_PROFILES_FILE="$FASTRTPS_DEFAULT_PROFILES_FILE"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-42}"
unset _pl_root _pl_pkg _pl_nounset
