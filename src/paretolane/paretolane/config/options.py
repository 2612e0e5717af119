"""argparse types that check an option as a parameter file's Field does (clear errors, exit 2)."""

from __future__ import annotations

import argparse

from lc_ros.config_io import ConfigError, Field


def field_type(field: Field):
    """An argparse `type` that converts and checks a value as the parameter file's Field does.

    So that an option mirroring a node parameter (e.g. --publish-lead) is refused before any
    process starts, with the node's own range: "argument --publish-lead: -1.0 out of range ...".
    """

    def convert(text: str):
        try:
            value = field.kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {field.kind.__name__}, got {text!r}") from None
        try:
            return field.check(value, "value")
        except ConfigError as error:
            raise argparse.ArgumentTypeError(str(error).removeprefix("value: ")) from None

    return convert


def at_least(kind: type, minimum):
    """An argparse `type` for counts and durations: a `kind` no smaller than `minimum`."""
    return field_type(Field(kind, minimum, "", "", minimum, None))
