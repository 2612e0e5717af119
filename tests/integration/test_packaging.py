"""Package manifests, entry scripts and the docker files agree with each other."""

from __future__ import annotations

import ast
import re
import shutil
import xml.etree.ElementTree as ET

import pytest
import yaml
from conftest import REPO_ROOT

PYTHON_PACKAGES = ["vehicle_sim", "rsu_planner", "mpc_tracker", "paretolane"]


def console_scripts() -> dict[str, str]:
    """Every console_scripts entry of the ament_python packages: name -> module:function."""
    scripts = {}
    for package in PYTHON_PACKAGES:
        tree = ast.parse((REPO_ROOT / "src" / package / "setup.py").read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Dict):
                for key, value in zip(node.keys, node.values, strict=True):
                    if isinstance(key, ast.Constant) and key.value == "console_scripts":
                        for item in ast.literal_eval(value):
                            name, target = (part.strip() for part in item.split("="))
                            scripts[name] = target
    return scripts


def test_package_xml_format3_and_valid():
    from catkin_pkg.package import parse_package

    for package in [*PYTHON_PACKAGES, "lc_msgs"]:
        path = REPO_ROOT / "src" / package / "package.xml"
        assert ET.parse(path).getroot().get("format") == "3"
        parsed = parse_package(path)  # validates maintainer e-mail, names, dependencies
        assert parsed.name == package
        build_type = parsed.get_build_type()
        assert build_type == ("ament_cmake" if package == "lc_msgs" else "ament_python")


def test_entry_scripts_import_and_are_installed():
    import importlib

    scripts = console_scripts()
    assert "paretolane" in scripts
    for name, target in scripts.items():
        module, function = target.split(":")
        assert callable(getattr(importlib.import_module(module), function)), name
        assert shutil.which(name), f"entry script {name} not on PATH inside the environment"


def test_compose_commands_are_entry_scripts():
    compose = yaml.safe_load((REPO_ROOT / "docker" / "compose.yaml").read_text())
    scripts = console_scripts()
    assert compose["services"]
    for service, spec in compose["services"].items():
        command = spec["command"]
        assert command[0] in scripts, f"service {service}: {command[0]} is no entry script"


def test_dockerfile_installs_the_pinned_requirements():
    dockerfile = (REPO_ROOT / "docker" / "Dockerfile").read_text()
    assert "FROM ros:jazzy" in dockerfile
    assert "COPY requirements.in" in dockerfile and "-r /dev/stdin" in dockerfile
    pins = [line for line in (REPO_ROOT / "requirements.in").read_text().splitlines() if "==" in line]
    assert pins and all(re.fullmatch(r"[A-Za-z0-9_.\-]+==[\w.]+", p) for p in pins)


def test_interfaces_importable_with_constants():
    from rclpy.serialization import deserialize_message, serialize_message
    from vehicle_sim.scenario import ROLE_AV, ROLE_AV_LC, ROLE_HV, ROLE_OBSTACLE

    from lc_msgs.msg import (
        ControlCommand,
        LaneChangePlan,
        LaneChangeRequest,
        ParetoFront,
        TrafficState,
        VehicleState,
    )

    # the core's role codes are the message's (they are written into every TrafficState)
    roles = (VehicleState.ROLE_HV, VehicleState.ROLE_AV, VehicleState.ROLE_AV_LC, VehicleState.ROLE_OBSTACLE)
    assert roles == (ROLE_HV, ROLE_AV, ROLE_AV_LC, ROLE_OBSTACLE)
    # every generated type serializes and reads back equal, fixed-size arrays included
    plan = LaneChangePlan(request_id=2**63 + 5, status=LaneChangePlan.STATUS_INFEASIBLE, reason="r", t0=300.0)
    plan.x_coeffs = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    state = TrafficState(vehicles=[VehicleState(id=3, lane=-1, role=2, x=1.5, width=2.0)])
    messages = (
        plan,
        state,
        ControlCommand(vehicle_id=1, acceleration=-2.5, steering_angle=0.1),
        LaneChangeRequest(request_id=7, vehicle_id=0, target_lane=0, t0=300.0),
        ParetoFront(request_id=7, j_lc=[1.0, 2.0], j_tf=[3.0, 4.0], selected_index=1, baseline_index=-1),
    )
    for msg in messages:
        assert deserialize_message(serialize_message(msg), type(msg)) == msg, type(msg).__name__


@pytest.mark.parametrize(
    ("package", "module", "file_name"),
    [
        ("vehicle_sim", "vehicle_sim.node_parameters", "vehicle_sim_node.yaml"),
        ("rsu_planner", "rsu_planner.node_parameters", "rsu_planner_node.yaml"),
        ("mpc_tracker", "mpc_tracker.node_parameters", "mpc_tracker_node.yaml"),
    ],
)
def test_node_parameter_files_are_shipped_and_hold_the_schema_defaults(package, module, file_name):
    """Each node declares its own parameters from its YAML file: the file must be installed,
    valid against the node's schema, and list every parameter at the schema's default."""
    import importlib
    from importlib import resources
    from pathlib import Path

    import yaml
    from lc_ros.config_io import defaults, load_config

    schema = importlib.import_module(module).NODE_PARAMETERS
    path = Path(str(resources.files(package) / "config" / file_name))
    assert set(yaml.safe_load(path.read_text())) == set(schema)  # every parameter, nothing else
    assert load_config(schema, path) == defaults(schema)
    installed = REPO_ROOT / "ros_ws" / "install" / package / "share" / package / "config" / file_name
    assert installed.is_file()


ROSDEP_KEYS = {  # import name -> the rosdep key package.xml must declare for it
    "numpy": "python3-numpy",
    "numba": "python3-numba",
    "scipy": "python3-scipy",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "pymoo": "python3-pymoo-pip",
    "osqp": "python3-osqp-pip",
    "mcap": "python3-mcap-pip",
    "mcap_ros2": "python3-mcap-ros2-support-pip",
    "ray": "python3-ray-pip",
    "commonroad": "python3-commonroad-io-pip",
    "commonroad_rp": "python3-commonroad-reactive-planner-pip",
    "commonroad_clcs": "python3-commonroad-reactive-planner-pip",  # comes with the planner
}


@pytest.mark.parametrize("package", ["vehicle_sim", "rsu_planner", "mpc_tracker", "paretolane"])
def test_package_xml_declares_every_third_party_import(package):
    """What a package's modules import from PyPI is in its package.xml (rosdep install pulls it);
    the -pip keys are defined in config/rosdep.yaml."""
    imported = set()
    for module in (REPO_ROOT / "src" / package / package).rglob("*.py"):
        imported |= set(re.findall(r"^\s*(?:import|from)\s+([A-Za-z_0-9]+)", module.read_text(), re.MULTILINE))
    declared = set(
        re.findall(r"<exec_depend>([^<]+)</exec_depend>", (REPO_ROOT / "src" / package / "package.xml").read_text())
    )
    missing = {name: key for name, key in ROSDEP_KEYS.items() if name in imported and key not in declared}
    assert not missing, f"{package}/package.xml lacks {missing}"
    defined = (REPO_ROOT / "config" / "rosdep.yaml").read_text()
    assert all(f"{key}:" in defined for key in declared if key.endswith("-pip"))
