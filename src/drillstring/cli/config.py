"""``drillstring config``: print the configuration as TOML."""

from __future__ import annotations

import sys

from drillstring.cli.common import add_config_args, load


def add_parser(sub) -> None:
    p = sub.add_parser("config", help="print the configuration (default: the thesis case) "
                                      "as TOML")
    add_config_args(p)
    p.set_defaults(func=run)


def run(args) -> int:
    sys.stdout.write(load(args).to_toml())
    return 0
