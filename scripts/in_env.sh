#!/usr/bin/env bash
# Run one command inside the ParetoLane environment: scripts/in_env.sh CMD [ARGS...]
set -euo pipefail
# shellcheck disable=SC1091
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
exec "$@"
