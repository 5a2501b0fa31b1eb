"""Command line: ``drillstring COMMAND ...``.

One module per command family; each exposes ``add_parser(sub)``, which registers its
sub-command(s) and sets ``func`` (the function ``run(args) -> int`` that executes it). To add
a command, write a module that follows this pattern and list it in ``COMMAND_MODULES``; it
gets ``--quiet``/``--verbose`` (``args.quiet``, ``args.verbose``), ``args.argv`` and
``args.started`` for free. An analysis command parses, calls the API (:mod:`drillstring.api`),
prints, and writes its run folder with the result's ``save`` (``provenance=common.provenance(
args)``, ``report=args.report``) or, without one, :func:`drillstring.cli.common.finish`
(``run.json``, ``config.toml``, ``--report``; see :mod:`drillstring.output.runfolder`).

Building the parser imports only argparse and the command modules, whose top level imports
nothing heavier (NumPy, pydantic, the models, Dask, Zarr, xarray, matplotlib are imported by
the functions that run a command), so ``drillstring --help`` and ``drillstring COMMAND --help``
start fast; ``tests/test_startup.py`` checks it.

Errors are one line on stderr with exit status 2 (bad input) or 1 (a failed computation),
ending with a hint; never a traceback, unless ``--verbose``.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
import traceback
import warnings
from typing import Any

from drillstring import __version__
from drillstring.cli import (
    analyze,
    calibrate,
    config,
    convergence,
    identify,
    modes,
    montecarlo,
    optimize,
    report,
    simulate,
    sweep,
    top_drive_map,
    torque_drag,
    verify,
)
from drillstring.cli.common import Parser, add_output_args

# The errors that main() reports in one line, imported by _import_error_types() once the
# arguments are parsed (not to pay for NumPy, pydantic and the models in `--help`).
np: Any = None
ConfigError: Any = None
IntegrationError: Any = None

# In the order of ``drillstring --help``.
COMMAND_MODULES = [config, modes, simulate, sweep, convergence, optimize, montecarlo, verify,
                   identify, torque_drag, top_drive_map, analyze, calibrate, report]

EPILOG = ("All quantities are SI (m, kg, s, N, Pa, rad) unless an option says otherwise "
          "(RPM, kN). Every command takes --config FILE and --set KEY=VALUE where it uses a "
          "configuration; `drillstring config` prints every setting. Run `drillstring COMMAND "
          "--help` for the options, their units and defaults.")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="drillstring", epilog=EPILOG, description=(
        "Nonlinear stochastic drill-string dynamics (Ritto, Sampaio & Soize 2010). "
        "All quantities in SI units."))
    parser.add_argument("--version", action="version", version=f"drillstring {__version__}")
    add_output_args(parser, top=True)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser,
                                metavar="COMMAND")
    for module in COMMAND_MODULES:
        module.add_parser(sub)
    for p in sub.choices.values():
        add_output_args(p)
    return parser


def _import_error_types() -> None:
    global np, ConfigError, IntegrationError
    import numpy as np

    from drillstring.config import ConfigError
    from drillstring.dynamics.integrate import IntegrationError


def _hint(err: Exception, command: str | None) -> str:
    text = str(err)
    if getattr(err, "hint", None):   # a store's or run folder's error says what to do
        return err.hint
    if isinstance(err, ConfigError):
        if text.startswith("config:"):
            return "`drillstring config` prints every setting; see the configuration reference"
        return f"see `drillstring {command} --help`" if command else "see `drillstring --help`"
    if isinstance(err, IntegrationError):
        return "try a smaller --dt, --scheme newton, or a larger simulation.max_iterations"
    if isinstance(err, OSError):
        return "check the path and that the folder is writable"
    return "rerun with --verbose for the traceback"


@contextlib.contextmanager
def _store_warnings(args):
    """A :class:`~drillstring.stochastic.lock.StoreWarning` (a stale lock taken over, damaged
    realisations recomputed) is one line on stderr and goes into the run's ``run.json``; other
    warnings are shown as before."""
    from drillstring.cli.common import warn
    from drillstring.stochastic.lock import StoreWarning

    with warnings.catch_warnings():
        warnings.simplefilter("always", StoreWarning)
        previous = warnings.showwarning

        def show(message, category, *rest, **kw):
            if issubclass(category, StoreWarning):
                warn(args, str(message))
            else:
                previous(message, category, *rest, **kw)

        warnings.showwarning = show
        yield


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv, args.started = ["drillstring", *argv], time.time()
    _import_error_types()
    from drillstring.stochastic.lock import interrupt_ends_process

    try:
        with _store_warnings(args), interrupt_ends_process():
            return args.func(args)
    except (ConfigError, IntegrationError, OSError, ValueError, np.linalg.LinAlgError) as err:
        from drillstring.cli.errors import message

        if args.verbose:
            traceback.print_exc()
        name = "" if isinstance(err, ConfigError | IntegrationError) \
            else f"{type(err).__name__}: "
        # the library names the parameter (err.parameter); the command line names its flag
        text = message(err, parser, args.command)
        print(f"drillstring: error: {name}{text} (hint: {_hint(err, args.command)})",
              file=sys.stderr)
        return 2 if isinstance(err, ConfigError) else 1


def console() -> None:
    """The ``drillstring`` command (and ``python -m drillstring``): :func:`main`, with the
    garbage collector set for a process that imports much and then computes.

    - The youngest generation is collected every 10 000 allocations, not every 700: with the
      default, importing NumPy, numba, xarray, pandas and matplotlib triggers four full
      collections of the growing heap (0.2 s of a 2.9 s ``simulate``); cyclic garbage is
      still collected young, so memory does not grow.
    - Before the interpreter ends, every object is moved out of the collector's reach
      (``gc.freeze``): the collections of its final teardown would otherwise walk the whole
      heap once more (0.4-0.5 s).  Exit handlers and the modules' own cleanup still run; only
      the memory of reference cycles is left to the operating system.

    ``bench/startup.py`` measures both.  Not done in :func:`main`, which tests and scripts
    call in their own process."""
    import gc

    gc.set_threshold(10_000, *gc.get_threshold()[1:])
    status = main()
    gc.freeze()
    sys.exit(status)


if __name__ == "__main__":
    console()
