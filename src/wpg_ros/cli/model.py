"""``wpg model``: the NAO model table."""

from __future__ import annotations

import argparse


def run(args: argparse.Namespace) -> int:
    from wpg_core.model import NaoModel

    print(NaoModel(args.params).summary())
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("model", help="print the NAO model built from params/nao.yaml")
    p.add_argument("--params", default=None, help="model YAML (default params/nao.yaml)")
    p.set_defaults(func=run)
