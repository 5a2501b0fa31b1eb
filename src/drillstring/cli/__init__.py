"""Command line: ``drillstring COMMAND ...``.

One module per command family; each exposes ``add_parser(sub)``, which registers its
sub-command(s) and sets ``func`` (the function ``run(args) -> int`` that executes it). To add
a command, write a module that follows this pattern and list it in ``COMMAND_MODULES``.

Errors are one line on stderr with exit status 2 (bad input) or 1 (a failed computation);
never a traceback.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from drillstring import __version__
from drillstring.cli import config, identify, modes, montecarlo, optimize, simulate
from drillstring.cli.common import Parser
from drillstring.config import ConfigError
from drillstring.integrate import IntegrationError

# In the order of ``drillstring --help``.
COMMAND_MODULES = [config, modes, simulate, optimize, montecarlo, identify]


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="drillstring", description=(
        "Nonlinear stochastic drill-string dynamics (Ritto, Sampaio & Soize 2010). "
        "All quantities in SI units."))
    parser.add_argument("--version", action="version", version=f"drillstring {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for module in COMMAND_MODULES:
        module.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except ConfigError as err:
        print(f"drillstring: error: {err}", file=sys.stderr)
        return 2
    except IntegrationError as err:
        print(f"drillstring: error: {err}", file=sys.stderr)
        return 1
    except (OSError, ValueError, np.linalg.LinAlgError) as err:
        print(f"drillstring: error: {type(err).__name__}: {err}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
