"""Small pieces every node shell uses: parameters declared from a schema, string-array
overrides, and spinning until Ctrl-C or SIGINT."""

from __future__ import annotations

from collections.abc import Mapping

from lc_ros.config_io import EXIT_INTERRUPTED, ConfigError, Field, node_file_values


def declare(node, name: str, default, description: str, low=None, high=None):
    """Declare a parameter with a description (and a range for numbers); return its value.

    A value out of range or of the wrong type raises ConfigError naming the parameter.
    """
    from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

    descriptor = ParameterDescriptor(description=description)
    if isinstance(default, float) and low is not None:
        descriptor.floating_point_range = [FloatingPointRange(from_value=low, to_value=high, step=0.0)]
    elif isinstance(default, int) and not isinstance(default, bool) and low is not None:
        descriptor.integer_range = [IntegerRange(from_value=int(low), to_value=int(high), step=1)]
    try:
        return node.declare_parameter(name, default, descriptor).value
    except (InvalidParameterValueException, InvalidParameterTypeException) as error:
        raise ConfigError(f"parameter {name}: {error.args[0]}") from None


def declare_parameters(node, schema: Mapping[str, Field], package: str, file_name: str) -> dict:
    """Declare a node's own parameters from its shipped YAML file (`package`/config/`file_name`).

    The file holds the defaults (validated against `schema`, as every parameter file is);
    the schema gives each parameter's unit, meaning and range for its descriptor. A value
    given on the command line is checked again (choices; ROS checks the ranges).
    """
    values = node_file_values(schema, package, file_name)
    declared = {}
    for name, field in schema.items():
        unit = f" ({field.unit})" if field.unit else ""
        value = declare(node, name, values[name], field.help + unit, field.minimum, field.maximum)
        declared[name] = field.check(value, f"parameter {name}")
    return declared


def overrides(node, name: str, description: str) -> list[str]:
    """A string-array parameter of key=value overrides (empty entries dropped)."""
    return [text for text in declare(node, name, [""], description) if text]


def start_node(node_class, name: str, errors: tuple[type[Exception], ...] = (ConfigError,)):
    """`node_class()` after rclpy.init, or None once the reason it could not start (bad
    parameters or input: `errors`) is logged and rclpy shut down; the caller exits 2."""
    import rclpy

    try:
        return node_class()
    except errors as error:
        rclpy.logging.get_logger(name).error(str(error))
        rclpy.try_shutdown()
        return None
    except KeyboardInterrupt:  # Ctrl-C while the node starts (a warm-up takes seconds): stop, no traceback
        rclpy.try_shutdown()
        raise SystemExit(EXIT_INTERRUPTED) from None


def spin_until_stopped(node) -> None:
    """Spin until Ctrl-C / SIGINT (from the process group that started us), then clean up."""
    import rclpy
    from rclpy.executors import ExternalShutdownException

    # the executor is held and shut down before the node is destroyed: an executor left to the
    # garbage collector after Ctrl-C made 1 exit in 16 a segfault (rclpy destroying the node's
    # publishers while the executor's wait set went away; cf. ros2_controllers#1933). A Ctrl-C
    # before the spin (while the executor is imported or made) stops it the same way: it left
    # a traceback, and once a process that did not exit
    executor = None
    try:
        from lc_ros.lean_executor import LeanExecutor

        executor = LeanExecutor(context=node.context)
        rclpy.spin(node, executor)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if executor is not None:
            executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


def take_waiting(subscription, limit: int) -> list:
    """Up to `limit` messages already waiting in `subscription`'s reader, taken now without
    waiting (what the executor would hand its callback one spin at a time)."""
    taken = []
    with subscription.handle:
        while len(taken) < limit:
            message = subscription.handle.take_message(subscription.msg_type, subscription.raw)
            if message is None:
                break
            taken.append(message[0])
    return taken
