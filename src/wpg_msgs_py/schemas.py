"""ros2msg schema text of message types, built from the ``.msg`` files the wheels ship.

rosbag2 (``rosbag2_cpp``'s ``LocalMessageDefinitionSource``) stores, for each type, the text of
its ``.msg`` file followed by every nested type it depends on, recursively, each once,
depth-first in sorted order of the dependency names::

    <text of sensor_msgs/msg/JointState.msg>
    ================================================================================
    MSG: std_msgs/Header
    <text of std_msgs/msg/Header.msg>
    ================================================================================
    MSG: builtin_interfaces/Time
    <text of builtin_interfaces/msg/Time.msg>

This module does the same from ``<prefix>/share/<pkg>/msg/<Type>.msg`` (the
common_interfaces wheels install those files under the venv's ``share/``), so the schema is
exactly what ``ros2 bag record`` would write. It also gives the RIHS01 type hash
(``topic_type_hash``) from the ``<Type>.json`` type descriptions next to them.

Types with no wheel on PyPI (``tf2_msgs/msg/TFMessage``) have their ``.msg`` text here
(:data:`BUNDLED_MSG_TEXTS`, copied from ROS 2 Jazzy's ``tf2_msgs``) and their type hash is
computed from their fields with rosidl's algorithm (:func:`rihs01`).
"""

from __future__ import annotations

import copy
import functools
import hashlib
import importlib
import json
import os
import re
import sys
from pathlib import Path

SEPARATOR = "=" * 80 + "\n"

#: rosbag2's MSG_FIELD_TYPE_REGEX: the first word of each line (field or constant type).
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = frozenset(
    {
        "bool",
        "byte",
        "char",
        "float32",
        "float64",
        "int8",
        "uint8",
        "int16",
        "uint16",
        "int32",
        "uint32",
        "int64",
        "uint64",
        "string",
        "wstring",
    }
)
_MAX_DEPTH = 50


#: ``.msg`` texts of the types no installed wheel ships (ROS 2 Jazzy, verbatim), and the fields
#: of their type descriptions: (name, rosidl type id, nested type) — 145 is an unbounded
#: sequence of a nested type (rosidl's FIELD_TYPE_NESTED_TYPE_UNBOUNDED_SEQUENCE).
BUNDLED_MSG_TEXTS = {
    "tf2_msgs/msg/TFMessage": "geometry_msgs/TransformStamped[] transforms\n",
}
_BUNDLED_FIELDS = {
    "tf2_msgs/msg/TFMessage": (("transforms", 145, "geometry_msgs/msg/TransformStamped"),),
}


class SchemaError(LookupError):
    """A message definition that cannot be found or parsed."""


def _split(type_name: str) -> tuple[str, str, str]:
    """``pkg/msg/Type`` or ``pkg/Type`` -> (pkg, 'msg', Type)."""
    parts = type_name.split("/")
    if len(parts) == 2:
        return parts[0], "msg", parts[1]
    if len(parts) == 3:
        return parts[0], parts[1], parts[2]
    raise SchemaError(f"not a ROS message type name: {type_name!r} (expected pkg/msg/Type)")


@functools.cache
def share_dirs() -> tuple[Path, ...]:
    """Prefixes' ``share`` directories to search: AMENT_PREFIX_PATH, the venv, the interpreter."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes += [sys.prefix, sys.base_prefix]
    try:  # the prefix the message packages were installed into (site-packages/../../..)
        import std_msgs

        prefixes.append(str(Path(std_msgs.__file__).resolve().parents[4]))
    except Exception:  # pragma: no cover - std_msgs is a dependency of rclpy
        pass
    out: list[Path] = []
    for p in prefixes:
        share = Path(p) / "share"
        if share.is_dir() and share not in out:
            out.append(share)
    return tuple(out)


def _find(pkg: str, ns: str, name: str, ext: str) -> Path:
    for share in share_dirs():
        path = share / pkg / ns / f"{name}{ext}"
        if path.is_file():
            return path
    searched = ", ".join(str(s) for s in share_dirs())
    raise SchemaError(f"no {pkg}/{ns}/{name}{ext} under {searched}")


@functools.cache
def msg_file_text(type_name: str) -> str:
    """The text of the ``.msg`` file of ``type_name`` (``pkg/msg/Type`` or ``pkg/Type``)."""
    pkg, ns, name = _split(type_name)
    try:
        return _find(pkg, ns, name, ".msg").read_text(encoding="utf-8")
    except SchemaError:
        bundled = BUNDLED_MSG_TEXTS.get(f"{pkg}/{ns}/{name}")
        if bundled is None:
            raise
        return bundled


def dependencies(text: str, package: str) -> list[str]:
    """Nested types named in a ``.msg`` text, as sorted ``pkg/Type`` names (rosbag2's rule)."""
    deps = set()
    for m in _FIELD_TYPE.finditer(text):
        t = m.group(1)
        if t in _PRIMITIVES:
            continue
        deps.add(t if "/" in t else f"{package}/{t}")
    return sorted(deps)


@functools.cache
def msg_definition(type_name: str) -> str:
    """The concatenated ros2msg definition of ``type_name``, as rosbag2 writes it in MCAP."""
    seen: set[str] = set()

    def append(name: str, depth: int) -> str:
        if depth <= 0:
            raise SchemaError(f"recursion too deep resolving {type_name}")
        text = msg_file_text(name)
        out = text
        for dep in dependencies(text, _split(name)[0]):
            if dep not in seen:
                seen.add(dep)
                out += "\n" + SEPARATOR + f"MSG: {dep}\n" + append(dep, depth - 1)
        return out

    return append(type_name, _MAX_DEPTH)


@functools.cache
def type_hash(type_name: str) -> str:
    """The RIHS01 type hash of ``type_name`` (rosidl's ``<Type>.json``), or '' if not shipped."""
    pkg, ns, name = _split(type_name)
    full = f"{pkg}/{ns}/{name}"
    try:
        path = _find(pkg, ns, name, ".json")
    except SchemaError:
        return _bundled_type_hash(full) if full in _BUNDLED_FIELDS else ""
    data = json.loads(path.read_text(encoding="utf-8"))
    for entry in data.get("type_hashes", []):
        if entry.get("type_name") == full:
            return str(entry.get("hash_string", ""))
    return ""


def rihs01(type_description_msg: dict) -> str:
    """RIHS01 hash of a ``type_description_msg`` (rosidl_generator_type_description's
    ``calculate_type_hash``: the JSON without the fields' default values, sha256)."""
    hashable = copy.deepcopy(type_description_msg)
    for t in [hashable["type_description"], *hashable["referenced_type_descriptions"]]:
        for f in t["fields"]:
            f.pop("default_value", None)
    text = json.dumps(
        hashable,
        skipkeys=False,
        ensure_ascii=True,
        check_circular=True,
        allow_nan=False,
        indent=None,
        separators=(", ", ": "),
        sort_keys=False,
    )
    return "RIHS01_" + hashlib.sha256(text.encode("utf-8")).hexdigest()


def _bundled_type_hash(full: str) -> str:
    """The hash of a bundled type, its nested types' descriptions from their ``.json``."""
    fields, referenced = [], {}
    for fname, type_id, nested in _BUNDLED_FIELDS[full]:
        field_type = {"type_id": type_id, "capacity": 0, "string_capacity": 0}
        fields.append({"name": fname, "type": {**field_type, "nested_type_name": nested}})
        if nested:
            pkg, ns, name = _split(nested)
            data = json.loads(_find(pkg, ns, name, ".json").read_text(encoding="utf-8"))
            desc = data["type_description_msg"]
            for t in [desc["type_description"], *desc["referenced_type_descriptions"]]:
                referenced[t["type_name"]] = t
    msg = {
        "type_description": {"type_name": full, "fields": fields},
        "referenced_type_descriptions": [referenced[k] for k in sorted(referenced)],
    }
    return rihs01(msg)


@functools.cache
def msg_class(type_name: str) -> type:
    """The rclpy message class of ``type_name`` (e.g. ``sensor_msgs/msg/JointState``)."""
    pkg, ns, name = _split(type_name)
    try:
        module = importlib.import_module(f"{pkg}.{ns}")
        return getattr(module, name)
    except (ImportError, AttributeError) as exc:
        raise SchemaError(f"no Python message class for {type_name!r}: {exc}") from None
