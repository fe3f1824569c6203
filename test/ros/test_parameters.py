"""Node parameters: declared from params/*.yaml with descriptors, refused out of range."""

from __future__ import annotations

import pytest
import rclpy
from rclpy.context import Context
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.parameter import Parameter

from wpg_ros.runtime import env as wenv
from wpg_ros.runtime.launch import NODES
from wpg_ros.runtime.node_base import WpgNode
from wpg_ros.runtime.parameters import (
    DESCRIPTORS,
    HAL_PARAMS,
    NODES_PARAMS,
    load_descriptors,
    load_params_section,
)

NOT_NODES = (DESCRIPTORS, "wpg_demo")


def _sections(path):
    import yaml

    with open(path, encoding="utf-8") as f:
        return [s for s in yaml.safe_load(f) if s not in NOT_NODES]


@pytest.mark.parametrize("path", [NODES_PARAMS, HAL_PARAMS], ids=lambda p: p.name)
def test_every_parameter_has_a_descriptor_its_default_obeys(path):
    specs = load_descriptors(path)
    sections = _sections(path)
    assert set(sections) <= {*NODES, "foxglove_bridge"}  # one per node (the bridge: optional)
    for section in sections:
        for name, default in load_params_section(path, section).items():
            if name == "use_sim_time":  # rclpy's own
                continue
            spec = specs[name]
            assert spec["description"], name
            if "range" in spec:
                lo, hi = spec["range"]
                assert lo <= default <= hi, (section, name, default, spec["range"])
            if "choices" in spec:
                assert default in spec["choices"], (section, name, default)


@pytest.fixture
def context():
    with wenv.ros_environment(force=True) as env:
        ctx = Context()
        rclpy.init(context=ctx, domain_id=int(env["ROS_DOMAIN_ID"]))
        try:
            yield ctx
        finally:
            ctx.try_shutdown()


def _hal(ctx, **overrides):
    return WpgNode(
        "nao_hal",
        params_file=HAL_PARAMS,
        context=ctx,
        parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()],
    )


def test_declared_read_only_with_description_and_range(context):
    node = _hal(context)
    d = node.describe_parameter("watchdog_periods")
    assert d.read_only and "periods" in d.description
    assert (d.integer_range[0].from_value, d.integer_range[0].to_value) == (1, 100000)
    assert "lockstep, realtime" in node.describe_parameter("mode").additional_constraints
    node.destroy_node()


@pytest.mark.parametrize(
    "overrides, error, text",
    [
        ({"watchdog_periods": 0}, InvalidParameterValueException, "watchdog_periods"),
        ({"period": -0.01}, InvalidParameterValueException, "period"),
        (
            {"mode": "fast"},
            InvalidParameterValueException,
            "mode must be one of lockstep, realtime",
        ),
        ({"period": "abc"}, InvalidParameterTypeException, "period"),
    ],
)
def test_a_bad_value_is_refused_naming_the_parameter(context, overrides, error, text):
    with pytest.raises(error, match=text) as info:
        _hal(context, **overrides)
    assert "\n" not in str(info.value)


def test_every_node_declares_sched_priority_read_only_in_range(context):
    from wpg_ros.nodes.head_tracker import HeadTrackerNode

    node = HeadTrackerNode(context=context)
    d = node.describe_parameter("sched_priority")
    assert d.read_only and (d.integer_range[0].from_value, d.integer_range[0].to_value) == (0, 99)
    node.destroy_node()
    with pytest.raises(InvalidParameterValueException, match="sched_priority"):
        HeadTrackerNode(
            context=context, parameter_overrides=[Parameter("sched_priority", value=200)]
        )
