"""YAML parameter files with validation: unknown keys, wrong types and out-of-range values
are rejected with a message naming the file, the key and the allowed range.

A schema is a dict of key -> Field (or a nested schema dict). `load_config` merges, in
order: the schema defaults, a YAML file, and `key.sub=value` overrides from the command
line, validating every value.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

# Exit status of a command line given bad input (argparse uses the same).
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130  # 128 + SIGINT: the shells' code for a command stopped by Ctrl-C


class ConfigError(ValueError):
    """A parameter file or override is wrong; the message names source, key and range."""


@dataclass(frozen=True)
class Field:
    """One parameter: its type, default, allowed range or choices, unit and meaning."""

    kind: type  # float, int, bool, str or list
    default: Any
    unit: str = ""
    help: str = ""
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[Any, ...] | None = None
    allow_infinite: bool = False  # a float that may be inf (e.g. a bound that is off)
    distribution: bool = False  # a float that may instead be a distribution (see check_distribution)

    def describe_range(self) -> str:
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind not in (int, float):  # a string, flag or list: no numeric range
            return self.kind.__name__ + (f", {self.unit}" if self.unit else "")
        low = "-inf" if self.minimum is None else f"{self.minimum:g}"
        high = "inf" if self.maximum is None else f"{self.maximum:g}"
        return f"[{low}, {high}]" + (f" {self.unit}" if self.unit else "")

    def check(self, value: Any, where: str) -> Any:
        if self.distribution and isinstance(value, Mapping):
            return check_distribution(self, value, where)
        if self.kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, self.kind) or (self.kind is not bool and isinstance(value, bool)):
            raise ConfigError(f"{where}: expected {self.kind.__name__}, got {value!r}")
        if self.kind is float and not math.isfinite(value) and not (self.allow_infinite and value == math.inf):
            raise ConfigError(f"{where}: {value!r} is not finite; allowed {self.describe_range()}")
        if self.choices is not None and value not in self.choices:
            raise ConfigError(f"{where}: {value!r} not allowed; allowed {self.describe_range()}")
        if self.kind in (int, float) and (
            (self.minimum is not None and value < self.minimum) or (self.maximum is not None and value > self.maximum)
        ):
            raise ConfigError(f"{where}: {value!r} out of range; allowed {self.describe_range()}")
        return value


# distribution specs a `Field(distribution=True)` accepts: their keys (required, optional)
DISTRIBUTIONS = {
    "normal": (("mean", "sd"), ("min", "max")),  # truncated to [min, max]
    "uniform": (("low", "high"), ()),
    "lognormal": (("median", "sigma"), ("min", "max")),  # log x ~ N(log median, sigma^2), truncated
}


def check_distribution(field: Field, spec: Mapping, where: str) -> dict:
    """A validated distribution spec with its support inside the field's range.

    Normal and lognormal specs are truncated: min and max default to the field's range, and
    a given one must lie inside it, so that no draw is physically out of range.
    """
    kind = spec.get("dist")
    if kind not in DISTRIBUTIONS:
        raise ConfigError(f"{where}.dist: {kind!r} not allowed; allowed one of " + ", ".join(map(repr, DISTRIBUTIONS)))
    required, optional = DISTRIBUTIONS[kind]
    unknown = set(spec) - {"dist", *required, *optional}
    if unknown:
        allowed = ", ".join(("dist", *required, *optional))
        raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)} for dist {kind}; allowed keys here: {allowed}")
    out: dict[str, Any] = {"dist": kind}
    for key in (*required, *optional):
        if key not in spec:
            if key in required:
                raise ConfigError(f"{where}.{key}: missing; dist {kind} needs " + ", ".join(required))
            continue
        value = spec[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ConfigError(f"{where}.{key}: expected a finite number, got {value!r}")
        out[key] = float(value)
    for key in ("sd", "sigma"):
        if out.get(key, 0.0) < 0:
            raise ConfigError(f"{where}.{key}: {out[key]:g} is negative; allowed >= 0")
    if kind == "uniform":
        out["min"], out["max"] = out["low"], out["high"]
    low = -math.inf if field.minimum is None else field.minimum
    high = math.inf if field.maximum is None else field.maximum
    out.setdefault("min", low)
    out.setdefault("max", high)
    if out["min"] > out["max"]:
        raise ConfigError(f"{where}: min {out['min']:g} > max {out['max']:g}; allowed min <= max")
    for key in ("min", "max"):
        if not low <= out[key] <= high:
            name = {"uniform": {"min": "low", "max": "high"}}.get(kind, {}).get(key, key)
            raise ConfigError(
                f"{where}.{name}: {out[key]:g} would draw out of the physical range; allowed {field.describe_range()}"
            )
    if kind == "lognormal" and out["median"] <= 0:
        raise ConfigError(f"{where}.median: {out['median']:g} must be > 0 for a lognormal")
    centre = {"normal": "mean", "lognormal": "median"}.get(kind)
    if centre and not out["min"] <= out[centre] <= out["max"]:
        raise ConfigError(f"{where}.{centre}: {out[centre]:g} outside [min, max] = [{out['min']:g}, {out['max']:g}]")
    return out


Schema = Mapping[str, Any]  # key -> Field | Schema


def defaults(schema: Schema) -> dict[str, Any]:
    return {k: defaults(f) if isinstance(f, Mapping) else f.default for k, f in schema.items()}


def merge(schema: Schema, base: dict[str, Any], update: Mapping[str, Any], source: str, prefix: str = "") -> None:
    """Validate `update` against `schema` and write it into `base` in place."""
    if not isinstance(update, Mapping):
        raise ConfigError(f"{source}: {prefix or 'top level'} must be a mapping, got {update!r}")
    for key, value in update.items():
        path = f"{prefix}{key}"
        if key not in schema:
            allowed = ", ".join(sorted(schema))
            raise ConfigError(f"{source}: unknown key {path!r}; allowed keys here: {allowed}")
        field = schema[key]
        if isinstance(field, Mapping):
            merge(field, base[key], value, source, path + ".")
        else:
            base[key] = field.check(value, f"{source}: {path}")


def parse_override(text: str) -> tuple[list[str], Any]:
    """'a.b=3.5' -> (['a', 'b'], 3.5); the value is read as YAML (numbers, lists, ...)."""
    if "=" not in text:
        raise ConfigError(f"override {text!r}: expected key=value")
    key, raw = text.split("=", 1)
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError as error:
        raise ConfigError(f"override {text!r}: value is not valid YAML ({error})") from None
    if isinstance(value, str):  # YAML 1.1 reads '1e-05' as a string: accept numbers Python reads
        with contextlib.suppress(ValueError):
            value = int(value) if value.lstrip("+-").isdigit() else float(value)
    return key.strip().split("."), value


def load_config(schema: Schema, path: Path | str | None = None, overrides: Sequence[str] = ()) -> dict[str, Any]:
    """Defaults <- YAML file <- overrides, each validated; raises ConfigError."""
    config = defaults(schema)
    if path is not None:
        path = Path(path)
        try:
            data = yaml.safe_load(path.read_text(encoding="utf-8"))
        except OSError as error:
            raise ConfigError(f"{path}: cannot read ({error.strerror})") from None
        except UnicodeDecodeError as error:
            raise ConfigError(f"{path}: not UTF-8 text (byte {error.start}); a parameter file is YAML") from None
        except yaml.YAMLError as error:
            raise ConfigError(f"{path}: not valid YAML ({error})") from None
        if data is None:  # a user who passes a file means its contents: an empty one is a mistake
            raise ConfigError(
                f"{path}: empty; a parameter file holds a mapping of keys (see --schema or the shipped file)"
            )
        merge(schema, config, data, str(path))
    for text in overrides:
        keys, value = parse_override(text)
        nested: Any = value
        for key in reversed(keys):
            nested = {key: nested}
        merge(schema, config, nested, f"override {text!r}")
    return config


def node_file_values(schema: Schema, package: str, file_name: str) -> dict[str, Any]:
    """A node's own parameter values from its shipped YAML file (`package`/config/`file_name`),
    validated against `schema`: what the node declares, without ROS."""
    from importlib import resources

    return load_config(schema, Path(str(resources.files(package) / "config" / file_name)))


def schema_yaml(schema: Schema, indent: int = 0) -> str:
    """The schema as a commented YAML document (defaults, units, ranges)."""
    lines = []
    for key, field in schema.items():
        pad = " " * indent
        if isinstance(field, Mapping):
            lines.append(f"{pad}{key}:")
            lines.append(schema_yaml(field, indent + 2))
        else:
            value = yaml.safe_dump(field.default, default_flow_style=True).strip().removesuffix("...").strip()
            lines.append(f"{pad}{key}: {value}  # {field.help} ({field.describe_range()})")
    return "\n".join(lines)
