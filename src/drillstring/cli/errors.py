"""Library errors in the words of the command line.

The library's :class:`~drillstring.config.ConfigError` names the Python parameter at fault
(``err.parameter``: ``"samples"``, ``"uncertainty.bitrock"``, ``"simulation.time_step"``) and
its message starts with it (``samples = 0 is below 1 ...``).  The command line names the flag
that sets that parameter for the running command instead (``--samples: 0 is below 1 ...``):
the option whose ``dest`` is the parameter, or, where the names differ, the one that
:data:`PARAMETER_DESTS` gives.  A parameter that the command has no flag for (set in the
configuration file, with ``--set``, or by the command itself) and every configuration key
(``config: simulation.time_step: ...``) keep their name.  An implausible input
(:class:`~drillstring.config.ImplausibleError`) ends with the flag that runs it anyway,
``--allow-implausible``, in place of the Python keyword.
"""

from __future__ import annotations

import argparse

from drillstring.config import ALLOW_HINT, ConfigError, ImplausibleError

__all__ = ["PARAMETER_DESTS", "command_parser", "flag_for", "message"]

#: library parameter -> ``dest`` of the flag that sets it, where the two names differ
PARAMETER_DESTS = {
    # Uncertainty attributes (montecarlo, optimize --robust)
    "uncertainty.bitrock": "delta_bitrock",
    "uncertainty.mass": "delta_mass",
    "uncertainty.damping": "delta_damping",
    "uncertainty.stiffness": "delta_stiffness",
    "uncertainty.friction": "delta_friction",
    # identification.likelihood: kind='density' | 'thesis' (identify --likelihood)
    "kind": "likelihood",
    # studies.convergence.mesh_variants / mode_variants (convergence --elements / --modes)
    "meshes": "elements",
    "counts": "modes",
}


def command_parser(parser: argparse.ArgumentParser, command: str | None
                   ) -> argparse.ArgumentParser | None:
    """The sub-parser of ``command`` (None if the parser has no such command)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices.get(command)
    return None


def flag_for(parser: argparse.ArgumentParser, parameter: str) -> str | None:
    """The long option of ``parser`` that sets ``parameter`` (None: no option sets it)."""
    dest = PARAMETER_DESTS.get(parameter, parameter)
    for action in parser._actions:
        if action.dest == dest and action.option_strings:
            return max(action.option_strings, key=len)
    return None


def message(err: BaseException, parser: argparse.ArgumentParser, command: str | None) -> str:
    """The text of ``err`` with the flag of ``command`` in place of the parameter it names,
    e.g. ``uncertainty.bitrock = 0.9 is outside ...`` -> ``--delta-bitrock: 0.9 is outside
    ...``; unchanged for other errors, configuration keys and parameters without a flag."""
    text = str(err)
    if isinstance(err, ImplausibleError):
        text = text.replace(ALLOW_HINT, "--allow-implausible runs it anyway")
    parameter = getattr(err, "parameter", None)
    if not isinstance(err, ConfigError) or not parameter or text.startswith("config:"):
        return text
    sub = command_parser(parser, command)
    flag = None if sub is None else flag_for(sub, parameter)
    if flag is None:
        return text
    for sep in (" = ", ": "):
        if text.startswith(parameter + sep):
            return f"{flag}: {text[len(parameter) + len(sep):]}"
    return f"{flag}: {text}"
