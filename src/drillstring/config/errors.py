"""The errors and warnings of invalid and implausible input (the whole package raises them)."""

from __future__ import annotations

__all__ = ["ALLOW_HINT", "ConfigError", "ImplausibleError", "ImplausibleWarning"]


class ConfigError(ValueError):
    """Invalid input: a configuration key or an argument of a library function.

    The message is one line naming the parameter and the reason, e.g. ``level = 1.5 is
    outside (0, 1)`` or ``config: simulation.time_step: Input should be greater than 0``.

    Attributes
    ----------
    parameter : the name of what is wrong, as a Python caller wrote it: a function's
        argument (``"level"``, ``"samples"``), an attribute (``"uncertainty.bitrock"``) or a
        configuration key (``"simulation.time_step"``); None when no single parameter is at
        fault.  The message starts with it (after ``config:`` for a configuration key).  The
        command line uses it to name its flag.
    """

    def __init__(self, message: str, parameter: str | None = None) -> None:
        super().__init__(message)
        self.parameter = parameter

    def __reduce__(self):   # keeps the parameter across processes (Dask workers)
        return type(self), (str(self), self.parameter)


class ImplausibleError(ConfigError):
    """A valid but physically implausible input: a value outside its plausible range (the
    configuration reference lists them) or a time step that cannot resolve the model.  The
    message names the key, the value and the range; ``allow_implausible=True`` runs it anyway
    (the command line: ``--allow-implausible``), with an :class:`ImplausibleWarning`."""


class ImplausibleWarning(UserWarning):
    """An implausible input run anyway (``allow_implausible=True``), or a time step that
    resolves the model poorly; the run's provenance (``run.json``) records it."""


#: the end of an ImplausibleError's message (the command line names its flag instead)
ALLOW_HINT = "allow_implausible=True runs it anyway"


# the public path (tracebacks, doctests, pickles): drillstring.config.ConfigError
for _cls in (ConfigError, ImplausibleError, ImplausibleWarning):
    _cls.__module__ = "drillstring.config"
del _cls
