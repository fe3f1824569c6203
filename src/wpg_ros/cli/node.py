"""``wpg node NAME``: one node of the suite alone, with its parameters (a distributed graph)."""

from __future__ import annotations

import importlib
from pathlib import Path

from wpg_ros.cli.errors import CliError


def run(args) -> int:
    from wpg_ros.runtime.launch import NODES

    if args.name not in NODES:
        raise CliError(f"node {args.name!r}: choose one of {', '.join(NODES)}")
    module, _cls, argv = NODES[args.name]
    ros = ["wpg-node", *argv, "--ros-args", "-r", f"__node:={args.name}"]
    if args.params:
        if not Path(args.params).is_file():
            raise CliError(f"--params {args.params}: no such file")
        ros += ["--params-file", args.params]
    extra = list(args.ros_args)
    if extra and extra[0] == "--ros-args":
        extra = extra[1:]
    ros += extra
    return int(importlib.import_module(module).main(ros))


def add_parser(sub) -> None:
    n = sub.add_parser("node", help="start one node of the suite alone (for a distributed graph)")
    n.add_argument(
        "name",
        help="nao_hal, footstep_planner, preview_controller, pik_stage1, "
        "pik_stage2, zmp_estimator or head_tracker",
    )
    n.add_argument(
        "--params", help="nodes YAML (default params/nodes.yaml; nao_hal: params/nao_hal.yaml)"
    )
    n.add_argument("ros_args", nargs="*", help="--ros-args ... (after --)")
    n.set_defaults(func=run)
