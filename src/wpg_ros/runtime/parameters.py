"""Node parameters from ``params/*.yaml`` (ROS 2 parameter-file form), declared with descriptors.

A parameter file has one section per node (``node: {ros__parameters: {...}}``) holding the
defaults, and a section ``descriptors`` (not a node) giving each parameter's description and,
where it has one, its range (``range: [min, max]``, inclusive) or its ``choices``. A node
declares every parameter of its section with that descriptor, read-only (the nodes read their
parameters once, at start-up): ``--ros-args -p k:=v`` and ``--params-file`` still override the
defaults, and a value out of range, of the wrong type or not among the choices is refused by
rclpy's parameter machinery (or, for ``choices``, by :func:`declare_parameters`) with a one-line
message naming the parameter.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from wpg_core.config import read_yaml
from wpg_core.paths import PARAMS_DIR

#: the suite's parameter files
NODES_PARAMS = PARAMS_DIR / "nodes.yaml"
HAL_PARAMS = PARAMS_DIR / "nao_hal.yaml"
#: the section of a parameter file that describes its parameters (not a node)
DESCRIPTORS = "descriptors"


class ParameterError(ValueError):
    """A parameter file or value the node cannot use (one line)."""


def load_params_section(path: str | Path, section: str) -> dict[str, Any]:
    """The ``ros__parameters`` of ``section`` in a ROS 2 parameter file, flattened with dots.

    ``section`` may also be ``/**`` (wildcard) or a plain mapping without ``ros__parameters``.
    """
    path = Path(path)
    raw = read_yaml(path, empty={})
    if section not in raw:
        raise KeyError(f"{path}: no section {section!r} (sections: {', '.join(map(str, raw))})")
    body = raw[section] or {}
    if isinstance(body, Mapping) and "ros__parameters" in body:
        body = body["ros__parameters"] or {}
    out: dict[str, Any] = {}

    def flatten(prefix: str, value: Any) -> None:
        if isinstance(value, Mapping):
            for k, v in value.items():
                flatten(f"{prefix}{k}.", v)
        else:
            out[prefix[:-1]] = value

    flatten("", body)
    return out


def load_descriptors(path: str | Path) -> dict[str, dict[str, Any]]:
    """``name -> {description, range?, choices?}`` of the file's ``descriptors`` section."""
    raw = read_yaml(path, empty={})
    body = (raw.get(DESCRIPTORS) or {}).get("ros__parameters") or {}
    return {str(k): dict(v) for k, v in body.items()}


def descriptor(name: str, spec: Mapping[str, Any], default: Any) -> ParameterDescriptor:
    """The rclpy descriptor of ``name`` (read-only, with its range)."""
    d = ParameterDescriptor(name=name, description=str(spec.get("description", "")), read_only=True)
    lo_hi = spec.get("range")
    if lo_hi is not None:
        lo, hi = lo_hi
        if isinstance(default, bool) or not isinstance(default, (int, float)):
            raise ParameterError(f"parameter {name}: a range needs a numeric default")
        if isinstance(default, int):
            d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        else:
            d.floating_point_range = [
                FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)
            ]
    if spec.get("choices"):
        d.additional_constraints = "one of: " + ", ".join(map(str, spec["choices"]))
    return d


def declare_parameters(
    node: Node, path: str | Path, section: str, descriptors_file: str | Path | None = None
) -> dict[str, Any]:
    """Declare every parameter of ``section`` (YAML value = default) with its descriptor from
    the file's ``descriptors`` (over those of ``descriptors_file``, the suite's own file of
    that kind, so a user's file need not repeat them); return the values.

    ``use_sim_time`` (already declared by rclpy) is set instead of declared, unless it was
    overridden on the command line. A parameter without a descriptor is a file error.
    """
    specs = {
        **(load_descriptors(descriptors_file) if descriptors_file else {}),
        **load_descriptors(path),
    }
    values: dict[str, Any] = {}
    for name, default in load_params_section(path, section).items():
        if name == "use_sim_time":
            if name not in node._parameter_overrides:
                node.set_parameters([Parameter(name, value=bool(default))])
            values[name] = node.get_parameter(name).value
            continue
        if isinstance(default, list) and not default:
            raise ParameterError(
                f"{path}: parameter {section}.{name} is an empty list; "
                "give at least one element so its type is known"
            )
        if name not in specs:
            raise ParameterError(
                f"{path}: parameter {section}.{name} has no entry in {DESCRIPTORS}"
            )
        spec = specs[name]
        value = node.declare_parameter(name, default, descriptor(name, spec, default)).value
        choices = spec.get("choices")
        if choices and value not in choices:
            raise InvalidParameterValueException(
                name, value, f"{name} must be one of {', '.join(map(str, choices))}"
            )
        values[name] = value
    return values
