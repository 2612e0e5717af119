"""DDS environment of ParetoLane processes: Fast DDS, loopback-only profile, private domain.

Every script and test that starts node processes builds their environment with
:func:`node_env`, which refuses to run without the loopback profile unless the user
switched it off on purpose (``PARETOLANE_DDS_PROFILE=off``, for real multi-host networks).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

PROFILE_VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
# Fast DDS maps domain d to UDP ports 7400 + 250 d + ...; above 101 these fall into
# Linux's ephemeral port range, so private domains are drawn from 1..101.
LOWEST_PRIVATE_DOMAIN_ID = 1
HIGHEST_PRIVATE_DOMAIN_ID = 101


class DdsConfigError(RuntimeError):
    """The process environment would not keep DDS on loopback."""


def private_domain_id(salt: int | None = None) -> int:
    """A ROS_DOMAIN_ID in [1, 101] derived from the process id (and an optional salt).

    Two runs started by different processes get different ids unless their pids collide
    modulo 101, which keeps parallel test runs and a user's demo apart.
    """
    span = HIGHEST_PRIVATE_DOMAIN_ID - LOWEST_PRIVATE_DOMAIN_ID + 1
    return LOWEST_PRIVATE_DOMAIN_ID + (os.getpid() * 7 + (salt or 0)) % span


def graph_env(domain_id: int | None) -> tuple[int, dict[str, str]]:
    """The domain (a private one when None) and the node environment on it (DdsConfigError as node_env)."""
    domain = private_domain_id() if domain_id is None else domain_id
    return domain, node_env(domain)


def loopback_profile(env: Mapping[str, str]) -> Path | None:
    """The Fast DDS profile file the environment selects, or None when switched off.

    Raises DdsConfigError when no profile is selected and it was not switched off.
    """
    if env.get("PARETOLANE_DDS_PROFILE") == "off":
        return None
    path = env.get("FASTRTPS_DEFAULT_PROFILES_FILE") or env.get("FASTDDS_DEFAULT_PROFILES_FILE")
    if not path:
        raise DdsConfigError(
            "no Fast DDS profile selected: run inside the environment (source scripts/env.sh), "
            "or set PARETOLANE_DDS_PROFILE=off to use the network on purpose"
        )
    if not Path(path).is_file():
        raise DdsConfigError(f"Fast DDS profile {path!r} does not exist")
    return Path(path)


def node_env(domain_id: int, base: Mapping[str, str] | None = None) -> dict[str, str]:
    """Environment for a node process on `domain_id`, DDS kept on the selected profile."""
    if not 0 <= domain_id <= 232:
        raise DdsConfigError(f"ROS_DOMAIN_ID {domain_id} out of range 0..232")
    env = dict(os.environ if base is None else base)
    profile = loopback_profile(env)
    for variable in PROFILE_VARIABLES:
        if profile is None:
            env.pop(variable, None)  # switched off: Fast DDS defaults, all interfaces
        else:
            env[variable] = str(profile)
    env["ROS_DOMAIN_ID"] = str(domain_id)
    env["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
    env["PYTHONUNBUFFERED"] = "1"
    return env
