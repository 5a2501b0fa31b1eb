"""Helpers shared by the command modules: argument types, configuration loading, progress.

Building the parser must stay cheap (``drillstring --help`` imports only this, argparse and
the command modules): the configuration (pydantic), NumPy and the models are imported inside
the functions that run a command, never at the top of a command module.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import math
import sys
import time
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from drillstring.config import Config


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Appends "(default: X)" to the options whose help does not state its default."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        d = action.default
        if "default" in text or not action.option_strings or d is None or d is argparse.SUPPRESS \
                or isinstance(d, bool) or d == []:
            return text
        return text + " (default: %(default)s)"


class Parser(argparse.ArgumentParser):
    """One-line errors instead of usage + message; defaults shown in the help."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> None:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def add_output_args(p: argparse.ArgumentParser, top: bool = False) -> None:
    """``--quiet`` / ``--verbose``, accepted before or after the command name."""
    g = p.add_mutually_exclusive_group()
    kw: dict[str, Any] = {"default": False} if top else {"default": argparse.SUPPRESS}
    g.add_argument("-q", "--quiet", action="store_true",
                   help="no progress bars or summaries; only results and errors", **kw)
    g.add_argument("-v", "--verbose", action="store_true",
                   help="more detail: files written, timings, and the traceback of an error",
                   **kw)


def add_report_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--report", action="store_true",
                   help="also write report.html (one self-contained HTML page: provenance, "
                        "results, figures, configuration) into the run folder")


def info(args, message: str) -> None:
    """A line on stderr unless ``--quiet``."""
    if not getattr(args, "quiet", False):
        print(message, file=sys.stderr)


def debug(args, message: str) -> None:
    """A line on stderr with ``--verbose`` only."""
    if getattr(args, "verbose", False):
        print(message, file=sys.stderr)


def provenance(args):
    """The :class:`~drillstring.api.result.Provenance` of a command: its name, its command
    line, its start (``args.argv`` and ``args.started``, set by :func:`drillstring.cli.main`);
    the wall time runs until the run folder is written."""
    from drillstring.api.result import Provenance

    return Provenance(command=args.command, argv=list(getattr(args, "argv", [])),
                      started=getattr(args, "started", None) or time.time(),
                      warnings=list(getattr(args, "warnings", [])))


def warn(args, message: str) -> None:
    """A warning: one line on stderr (even with ``--quiet``), kept in ``args.warnings`` for
    the run's ``run.json``; each message once."""
    if not hasattr(args, "warnings"):
        args.warnings = []
    if message in args.warnings:
        return
    args.warnings.append(message)
    print(f"drillstring: warning: {message}", file=sys.stderr)


@contextlib.contextmanager
def implausible_warnings(args):
    """Within the block, every :class:`~drillstring.config.ImplausibleWarning` the library
    issues (an implausible input run with ``--allow-implausible``, a resolution warning)
    goes through :func:`warn`; any other warning (numerical: an overflow, a singular
    matrix...) is one line too, ``drillstring: warning: RuntimeWarning: ... (file:line)``, not
    recorded."""
    from drillstring.config import ImplausibleWarning
    from drillstring.stochastic.lock import StoreWarning

    with warnings.catch_warnings():
        warnings.simplefilter("always", ImplausibleWarning)

        def show(message, category, filename, lineno, file=None, line=None):
            if issubclass(category, ImplausibleWarning | StoreWarning):
                warn(args, str(message))
            else:
                text = " ".join(str(message).split())
                print(f"drillstring: warning: {category.__name__}: {text} "
                      f"({Path(filename).name}:{lineno})", file=sys.stderr)

        warnings.showwarning = show
        yield


def saved(args, written: list[Path]) -> None:
    """Say where the provenance (``--verbose``) and the report are, from the paths that a
    result's ``save`` (or :func:`finish`) wrote."""
    for path in written:
        if path.name == "run.json":
            debug(args, f"provenance: {path}")
        elif path.suffix == ".html":
            info(args, f"report: {path}")


def finish(args, out_dir: Path, *, model: str | None, defaults: str, config: Config | None,
           seed: int | None = None, results: list[str] | None = None,
           extra: dict[str, Any] | None = None) -> None:
    """Write ``run.json`` and ``config.toml`` into the run folder (see
    :mod:`drillstring.output.runfolder`) and, with ``--report``, the HTML report."""
    from drillstring.api.result import write_run_folder

    saved(args, write_run_folder(out_dir, provenance(args), model=model, defaults=defaults,
                                 config=config, seed=seed, results=results or [], extra=extra,
                                 report=getattr(args, "report", False)))


@contextlib.contextmanager
def log_to_stderr(args):
    """Within the block, the INFO messages of the ``drillstring`` logger (what the analysis
    is doing) go to stderr as plain lines, unless ``--quiet``."""
    logger = logging.getLogger("drillstring")
    if getattr(args, "quiet", False):
        yield
        return
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(message)s"))
    level = logger.level
    logger.addHandler(handler)
    logger.setLevel(logging.INFO)
    try:
        yield
    finally:
        logger.removeHandler(handler)
        logger.setLevel(level)


def progress_bar(args, desc: str, total: int | None = None, unit: str = "it"):
    """A tqdm progress bar on stderr, hidden with ``--quiet``."""
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit=unit, disable=getattr(args, "quiet", False),
                file=sys.stderr, dynamic_ncols=True)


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
    if not math.isfinite(x) or x <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text}")
    return x


def add_config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE", type=Path,
                   help="TOML configuration (default: the thesis case, Appendix F)")
    p.add_argument("--set", metavar="KEY=VALUE", action="append", default=[], dest="overrides",
                   help="override one setting, e.g. --set fluid.inlet_flow_velocity=10.0 "
                        "(SI units; repeatable)")
    add_allow_implausible_arg(p)


def add_allow_implausible_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--allow-implausible", action="store_true",
                   help="run values outside the plausible ranges of the configuration "
                        "reference, and time steps that cannot resolve the model, anyway: a "
                        "warning on stderr and in run.json (and the stores) instead of the "
                        "error")


def add_operating_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--rpm", type=positive_float, metavar="R",
                   help="top speed, RPM (default 100 for the axial-torsional case)")
    p.add_argument("--fc", type=positive_float, metavar="N",
                   help="static reaction at the bit f_c, N (default 100e3)")


#: drillstring.config.BIT_LAWS, not imported: --help stays cheap (tests/test_bit_laws.py)
BIT_LAWS = ("thesis", "friction-3-33", "detournay", "stribeck", "rgd")


def add_bit_law_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--bit-law", choices=BIT_LAWS, metavar="LAW",
                   help="bit-rock law: " + ", ".join(BIT_LAWS) + " (default: the "
                        "configuration's bitrock.law, thesis (3-31); docs/bit-rock-laws.md)")


#: drillstring.config.TOP_DRIVE_CONTROLLERS, not imported: --help stays cheap
#: (tests/test_top_drive.py)
TOP_DRIVES = ("imposed", "stiff-pi", "soft-torque", "z-torque")


def add_top_drive_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--top-drive", choices=TOP_DRIVES,
                   help="top boundary: the imposed top speed of the "
                        "thesis (default) or a top drive with that speed controller "
                        "(top_drive.controller; docs/top-drive.md)")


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


def load(args, default: Config | None = None, *, check: bool = True) -> Config:
    """The configuration of a command: ``--config`` (or ``default``, or the thesis case) with
    the ``--set`` overrides.

    With ``check``, the configuration the command runs (with ``--rpm`` and ``--fc``, where
    the command has them) must be plausible (:func:`drillstring.config.check_plausible`):
    an implausible value is refused, or with ``--allow-implausible`` a warning (see
    :func:`warn`).  Commands whose analysis function checks its configuration itself
    (``simulate``, ``modes``) pass ``check=False``.
    """
    from drillstring.config import check_plausible, read_config, with_overrides

    base = read_config(args.config) if args.config or default is None else default
    cfg = with_overrides(base, args.overrides)
    if check:
        point = operating_overrides(args) if _numeric_operating_point(args) else []
        run = with_overrides(cfg, point) if point else cfg
        for message in check_plausible(run, allow_implausible=getattr(
                args, "allow_implausible", False)):
            warn(args, message)
    return cfg


def _numeric_operating_point(args) -> bool:
    """Whether ``--rpm`` and ``--fc`` are one number each (not the grids of optimize)."""
    return all(isinstance(getattr(args, k, None), float | int | type(None))
               for k in ("rpm", "fc"))


def progress(args, what: str, unit: str = "it"):
    """A ``(k, n)`` callback that drives a progress bar ``what`` (closed when k = n)."""
    bar = None

    def report(k, n):
        nonlocal bar
        if bar is None or bar.total != n:
            if bar is not None:
                bar.close()
            bar = progress_bar(args, what, n, unit)
        bar.n = k
        bar.refresh()
        if k >= n:
            bar.close()
    return report


def pair(text: str, name: str) -> tuple[float, float]:
    from drillstring.config import ConfigError

    try:
        a, b = (float(v) for v in text.split(":"))
    except ValueError:
        raise ConfigError(f"--{name}: expected A:B, got {text!r}") from None
    if not (math.isfinite(a) and math.isfinite(b) and a < b):
        raise ConfigError(f"--{name}: need A < B, got {text!r}")
    return a, b
