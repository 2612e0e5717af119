#!/usr/bin/env bash
# Idempotent set-up: .venv with the pinned requirements, then the colcon build of ros_ws.
# Each step is skipped when the hash of its inputs matches the last successful run, so a
# re-run with nothing changed costs a second or two.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
venv="$root/.venv"
python="${PYTHON:-python3}"

hash_of() { sha256sum "$@" | sha256sum | cut -c1-16; }

req_hash=$(hash_of requirements.txt requirements-peers.txt)
if [ ! -f "$venv/.requirements-$req_hash" ]; then
  echo "[setup] creating $venv and installing pinned requirements (about a minute the first time)"
  "$python" -m venv "$venv"
  if ! "$venv/bin/pip" install --disable-pip-version-check -r requirements.txt >"$venv/pip-install.log" 2>&1; then
    grep -v '^WARNING: Location' "$venv/pip-install.log" | tail -40 >&2
    echo "[setup] pip install failed; full log: $venv/pip-install.log" >&2
    exit 1
  fi
  # the peers' CommonRoad stack, its dependencies pinned in the file itself (why --no-deps: its header)
  if ! "$venv/bin/pip" install --disable-pip-version-check --no-deps -r requirements-peers.txt \
      >>"$venv/pip-install.log" 2>&1; then
    grep -v '^WARNING: Location' "$venv/pip-install.log" | tail -40 >&2
    echo "[setup] pip install of requirements-peers.txt failed; full log: $venv/pip-install.log" >&2
    exit 1
  fi
  rm -f "$venv"/.requirements-*
  touch "$venv/.requirements-$req_hash"
fi

# Everything colcon reads to build and install the packages (Python sources are
# symlink-installed, so editing them needs no rebuild).
mapfile -d '' build_inputs < <(find src -type f \( -name package.xml -o -name CMakeLists.txt \
  -o -name '*.msg' -o -name setup.py -o -name setup.cfg -o -path '*/resource/*' \) -print0 | sort -z)
# the config files are installed as data files: a new or removed one needs a build, an edit does not
config_names=$(find src -path '*/config/*.yaml' | sort)
src_hash=$( (hash_of requirements.txt "${build_inputs[@]}"; echo "$config_names") | sha256sum | cut -c1-16)
if [ ! -f "ros_ws/install/.build-$src_hash" ]; then
  echo "[setup] building ros_ws with colcon"
  # shellcheck disable=SC1091
  source "$venv/bin/activate"
  export CMAKE_PREFIX_PATH="$VIRTUAL_ENV" AMENT_PREFIX_PATH="$VIRTUAL_ENV"
  mkdir -p ros_ws
  if ! (cd ros_ws && colcon --log-base log build --base-paths ../src --symlink-install \
        --event-handlers console_cohesion- summary+ >build.log 2>&1); then
    tail -60 ros_ws/build.log >&2
    echo "[setup] colcon build failed; full log: ros_ws/build.log" >&2
    exit 1
  fi
  rm -f ros_ws/install/.build-*
  touch "ros_ws/install/.build-$src_hash"
fi

# nftables, for the DDS firewall (paretolane.graph.firewall) and its test in network
# namespaces; needs root and apt (Debian): elsewhere the test is skipped, said so here.
if ! command -v nft >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "[setup] installing Debian's nftables (the DDS firewall test)"
    if ! DEBIAN_FRONTEND=noninteractive apt-get install -y -q nftables >"$root/.venv/apt-nftables.log" 2>&1; then
      tail -20 "$root/.venv/apt-nftables.log" >&2
      echo "[setup] apt-get install nftables failed; the firewall test will be skipped" >&2
    fi
  else
    echo "[setup] nft not found and not root with apt-get: the firewall test will be skipped" >&2
  fi
fi
