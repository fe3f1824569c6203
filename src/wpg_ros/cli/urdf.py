"""``wpg urdf``: the NAO's URDF generated from params/nao.yaml (wpg_core.urdf) on stdout."""

from __future__ import annotations

import argparse


def run(args: argparse.Namespace) -> int:
    from wpg_core.urdf import nao_urdf

    print(nao_urdf(args.params), end="")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("urdf", help="print the NAO's URDF (from params/nao.yaml)")
    p.add_argument("--params", default=None, help="model YAML (default params/nao.yaml)")
    p.set_defaults(func=run)
