"""``wpg lola-sim --socket PATH``: a LoLA-speaking simulator (the MuJoCo NAO behind LoLA's
protocol, 12 ms cycle; :mod:`wpg_ros.hal.lola_sim`). ``wpg demo --backend lola --lola-socket
PATH`` (or ``wpg node nao_hal -- --ros-args -p backend:=lola -p lola_socket:=PATH``) walks
through it. Also ``python -m wpg_ros.cli.lola_sim``."""

from __future__ import annotations

import argparse
import sys

from wpg_ros.cli.errors import CliError


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser(
        "lola-sim",
        help="serve LoLA's socket protocol with the MuJoCo NAO behind it",
        description="A LoLA-speaking simulator: the MuJoCo NAO behind a unix socket that "
        "speaks LoLA's MessagePack protocol at its 12 ms cycle (sensor map out, Position + "
        "Stiffness in). Stops on Ctrl-C / SIGTERM.",
    )
    add_arguments(p)
    p.set_defaults(func=cmd_lola_sim)
    return p


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--socket", default="/tmp/robocup", help="unix socket path (/tmp/robocup)")
    p.add_argument("--physics", default=None, help="physics YAML (params/physics.yaml)")
    p.add_argument(
        "--truth", default=None, help="write the simulator's ground truth (JSON) to this file"
    )
    p.add_argument(
        "--lockstep",
        action="store_true",
        help="wait for each reply before the next cycle (deterministic; LoLA itself never waits)",
    )
    p.add_argument("--duration", type=float, default=None, help="stop after S s (wall time)")
    p.add_argument("--tip-at", type=float, default=None, help="push the robot over at S s")
    p.add_argument(
        "--speed",
        type=float,
        default=1.0,
        help="wall-clock pace: 1 = real time (12 ms a cycle); < 1 slower, for a loaded machine",
    )


def cmd_lola_sim(args) -> int:
    from wpg_ros.hal.lola_sim import run_lola_sim

    try:
        return run_lola_sim(
            args.socket,
            truth=args.truth,
            realtime=not args.lockstep,
            physics=args.physics,
            duration=args.duration,
            tip_at=args.tip_at,
            speed=args.speed,
        )
    except ValueError as exc:
        raise CliError(f"--speed {args.speed}: {exc}") from None
    except OSError as exc:
        raise CliError(f"--socket {args.socket}: {exc.strerror or exc}") from None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="wpg lola-sim")
    add_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return cmd_lola_sim(args)
    except CliError as exc:
        print(f"wpg lola-sim: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
