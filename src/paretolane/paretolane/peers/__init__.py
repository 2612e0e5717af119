"""The planners users would run instead of the RSU, as their users run them: CommonRoad's
reactive (Frenet) planner (`peers.frenet`), MOBIL (`vehicle_sim.mobil`), on the same scenes
in the same closed loop (`paretolane.offline.peer_runs`); CommonRoad scenario export
(`peers.commonroad_scene`).

commonroad-io 2024.3 ships protobuf files generated for protobuf <= 3.20, while Ray needs a
newer protobuf (requirements-peers.txt): they load only with protobuf's pure-Python
implementation, which must be chosen before protobuf is first imported. Importing this
package chooses it; `require_python_protobuf` says clearly when it is too late.
"""

from __future__ import annotations

import os
import sys

PROTOBUF_KEY = "PROTOCOL_BUFFERS_PYTHON_IMPLEMENTATION"

if "google.protobuf" not in sys.modules:
    os.environ.setdefault(PROTOBUF_KEY, "python")


def require_python_protobuf() -> None:
    """Raise RuntimeError (one line) if protobuf was loaded with another implementation."""
    from google.protobuf.internal import api_implementation

    if api_implementation.Type() != "python":
        raise RuntimeError(
            f"CommonRoad needs protobuf's pure-Python implementation: set {PROTOBUF_KEY}=python before "
            f"anything imports protobuf (it is {api_implementation.Type()!r} in this process)"
        )
