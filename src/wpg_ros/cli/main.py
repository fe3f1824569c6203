"""``wpg``: the parser of the command line and its entry point (docs/interfaces.md)."""

from __future__ import annotations

import argparse
import sys

from wpg_ros.runtime.boot import quiet_signals

# a stop while the commands import (pinocchio, rclpy: 0.5-2.5 s) exits at once, quietly
with quiet_signals():
    from wpg_ros.cli import bag, demo, generate, lola_sim, model, node, plan, simulate, urdf
    from wpg_ros.cli.errors import CliError

#: one module per command, each with ``add_parser(subparsers)``
COMMANDS = (model, urdf, generate, simulate, demo, node, plan, bag, lola_sim)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="wpg",
        description="Walking pattern generator for NAO: footsteps -> ZMP preview control -> "
        "prioritized IK -> joint commands, offline or as a ROS 2 node suite.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for command in COMMANDS:
        command.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except CliError as exc:
        print(f"wpg: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("wpg: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
