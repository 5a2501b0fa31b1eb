"""Helpers shared by the command modules: argument types, configuration loading, progress."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from drillstring.config import Config, ConfigError, load_config, with_overrides


class Parser(argparse.ArgumentParser):
    """One-line errors instead of usage + message."""

    def error(self, message: str) -> None:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {n}")
    return n


def positive_float(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not np.isfinite(x) or x <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text}")
    return x


def add_config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE", type=Path,
                   help="TOML configuration (default: the thesis case, Appendix F)")
    p.add_argument("--set", metavar="KEY=VALUE", action="append", default=[], dest="overrides",
                   help="override one setting, e.g. --set fluid.inlet_flow_velocity=10.0 "
                        "(SI units; repeatable)")


def add_operating_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--rpm", type=positive_float, metavar="R",
                   help="top speed, RPM (default 100 for the axial-torsional case)")
    p.add_argument("--fc", type=positive_float, metavar="N",
                   help="static reaction at the bit f_c, N (default 100e3)")


def add_workers_args(p: argparse.ArgumentParser,
                     workers_help: str = "local worker processes (default: one per core; 1: "
                                         "in-process)",
                     scheduler_help: str = "existing Dask scheduler, e.g. tcp://10.0.0.5:8786",
                     ) -> None:
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=positive_int, metavar="N", help=workers_help)
    where.add_argument("--scheduler", metavar="ADDRESS", help=scheduler_help)


def operating_overrides(args) -> list[str]:
    out = []
    if getattr(args, "rpm", None) is not None:
        out.append(f"operation.top_speed_hz={args.rpm / 60.0!r}")
    if getattr(args, "fc", None) is not None:
        out.append(f"operation.static_bit_force={args.fc!r}")
    return out


def load(args, default: Config | None = None) -> Config:
    """The configuration of a command: ``--config`` (or ``default``, or the thesis case) with
    the ``--set`` overrides."""
    base = load_config(args.config) if args.config or default is None else default
    return with_overrides(base, args.overrides)


def progress(args, what: str):
    """A ``(k, n)`` callback that prints ``what k/n`` on stderr unless ``--quiet``."""
    def report(k, n):
        if not args.quiet:
            print(f"\r{what} {k}/{n}", end="" if k < n else "\n", file=sys.stderr, flush=True)
    return report


def pair(text: str, name: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in text.split(":"))
    except ValueError:
        raise ConfigError(f"--{name}: expected A:B, got {text!r}") from None
    if not (np.isfinite(a) and np.isfinite(b) and a < b):
        raise ConfigError(f"--{name}: need A < B, got {text!r}")
    return a, b
