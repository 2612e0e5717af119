"""ROS messages to plain Python data (dicts, lists, floats) and YAML text.

rosidl_runtime_py is not among the PyPI wheels, so this is the small converter that
`paretolane topic echo`, the smoke test and the reports use.
"""

from __future__ import annotations

from typing import Any

import yaml


def message_to_dict(message: Any) -> Any:
    """Recursively convert a ROS message (or sequence/array of them) to plain data."""
    if hasattr(message, "get_fields_and_field_types"):
        return {name: message_to_dict(getattr(message, name)) for name in message.get_fields_and_field_types()}
    if isinstance(message, (list, tuple)) or type(message).__name__ in ("ndarray", "array"):
        return [message_to_dict(item) for item in message]
    if hasattr(message, "item"):  # numpy scalar
        return message.item()
    return message


def field_value(data: Any, dotted: str) -> Any:
    """`data['a']['b']` for dotted = 'a.b'; integer parts index lists. KeyError if absent."""
    for part in dotted.split("."):
        data = data[int(part)] if isinstance(data, list) else data[part]
    return data


def to_yaml(data: Any) -> str:
    """YAML text as `ros2 topic echo` prints it (block style, keys in field order)."""
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=False)
