"""The work zone over the node graph: recorder, rsu_planner and workzone_sim as processes, stopped
exactly (by process group) on every exit path."""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from lc_ros import qos
from paretolane.graph.launch import RECORDER_NODE, GraphError, _executable, _wait_for_log, node_list, supervise
from paretolane.graph.processes import ProcessGroup

FIGURES_FILE = "figures.json"  # the simulator's figures, in the run folder


@dataclass
class WorkzoneGraphRun:
    mcap: Path
    figures: dict
    wall_time: float
    logs: Path


def workzone_rsu_parameters(config: dict, drivers: dict, arm: str) -> list[str]:
    """The rsu_planner node's parameters for the work zone's `arm`: the offline run's RSU (its scenario
    and planner settings, paretolane.offline.workzone_run), planning in one process as it does there."""
    from paretolane.config.workzone_rsu import rsu_planner_overrides, rsu_scenario_overrides

    return [
        f"overrides:={node_list(rsu_scenario_overrides(config))}",
        f"planner_overrides:={node_list(rsu_planner_overrides(config, drivers, arm))}",
        "evaluation_processes:=1",
    ]


def run_workzone_graph(
    folder: Path,
    env: dict[str, str],
    arm: str,
    seed: int,
    config: dict,
    drivers: dict,
    overrides: list[str],
    timeout: float,
    keys: Path | None = None,
) -> WorkzoneGraphRun:
    """One work-zone run over the graph in `folder` (run.mcap, logs/, sumo/, figures.json) of the work zone
    `config` (from `overrides`) and `drivers`; with `keys` (`paretolane keys init`) the RSU and the
    simulator sign what they send and check what they take."""
    started, logs, mcap = time.monotonic(), folder / "logs", folder / "run.mcap"
    signed = [] if keys is None else ["-p", f"keys_folder:={Path(keys).resolve()}"]
    with ProcessGroup(env, logs) as group:
        info = json.dumps({"arm": arm, "seed": seed, "overrides": overrides, "driver_overrides": []})
        record = ["record", "--out", str(mcap), "--ready-when", qos.TOPIC_PLAN, "--metadata", f"workzone={info}"]
        recorder = group.start("recorder", [sys.executable, "-m", "paretolane.cli", *record])
        rsu = [x for p in workzone_rsu_parameters(config, drivers, arm) for x in ("-p", p)]
        group.start(
            "rsu_planner", [_executable("rsu_planner_node"), "--ros-args", "-p", "use_sim_time:=true", *signed, *rsu]
        )
        _wait_for_log(group, recorder, "recording", "recorder did not open its file", finish_first=True)
        _wait_for_log(group, recorder, "ready:", "recorder did not discover the planner")
        sim = [f"arm:={arm}", f"seed:={seed}", f"figures_file:={(folder / FIGURES_FILE).resolve()}",
               f"sumo_folder:={(folder / 'sumo').resolve()}",
               f"expected_readers:={RECORDER_NODE},rsu_planner"]  # fmt: skip
        sim += [f"overrides:={node_list(overrides)}"] if overrides else []
        argv = [sys.executable, "-m", "paretolane.graph.workzone_node", "--ros-args", *signed]
        sim = group.start("workzone_sim", argv + [x for p in sim for x in ("-p", p)])
        supervise(group, sim, recorder, timeout)
    if recorder.popen.returncode != 0:
        raise GraphError(f"recorder exited with status {recorder.popen.returncode}:\n{recorder.log_tail()}")
    figures = json.loads((folder / FIGURES_FILE).read_text())
    return WorkzoneGraphRun(mcap, figures, time.monotonic() - started, logs)
