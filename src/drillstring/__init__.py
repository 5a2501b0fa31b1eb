"""drillstring: nonlinear, stochastic dynamics of oil-well drill strings.

Implements the methodology of T. G. Ritto, R. Sampaio and C. Soize (2010), *Numerical analysis
of the nonlinear dynamics of a drill-string with uncertainty modeling*, PUC-Rio.

The public API (``import drillstring as dst``): configurations (:func:`thesis_config`,
:func:`axial_torsional_config`, :func:`load_config`, :func:`with_overrides`), one function per
analysis returning a typed result (:func:`modes`, :func:`simulate`, :func:`monte_carlo`,
:func:`statistics`, :func:`identify`, :func:`analyze`, :func:`optimize`,
:func:`convergence`, :func:`sweep`, :func:`torque_drag`), the linear string model
(:class:`DrillString`) and the well path (:class:`WellPath`).  Names are imported on first
use, so ``import drillstring`` (and the command line's start-up) stays cheap.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

# public name -> the module that defines it (imported on first access, PEP 562)
_EXPORTS = {
    "Config": "drillstring.config",
    "ConfigError": "drillstring.config",
    "ImplausibleError": "drillstring.config",
    "ImplausibleWarning": "drillstring.config",
    "axial_torsional_config": "drillstring.config",
    "load_config": "drillstring.config",
    "thesis_config": "drillstring.config",
    "with_overrides": "drillstring.config",
    "DrillString": "drillstring.fem.linear_string",
    "Matrices": "drillstring.fem.linear_string",
    "FluidTerms": "drillstring.fem.fluid",
    "Modes": "drillstring.fem.modes",
    "mac": "drillstring.fem.modes",
    "Prestress": "drillstring.fem.prestress",
    "ModalResult": "drillstring.api.modes",
    "modes": "drillstring.api.modes",
    "SimulationResult": "drillstring.api.simulation_result",
    "IntegrationError": "drillstring.dynamics.integrate",
    "ModalComparison": "drillstring.api.modes",
    "simulate": "drillstring.api.simulation",
    "Uncertainty": "drillstring.stochastic.uncertainty",
    "MonteCarloResult": "drillstring.api.stochastic",
    "StatisticsResult": "drillstring.api.stochastic",
    "monte_carlo": "drillstring.api.stochastic",
    "statistics": "drillstring.api.stochastic",
    "VerifyResult": "drillstring.api.stores",
    "verify_store": "drillstring.api.stores",
    "IdentificationResult": "drillstring.api.identification",
    "identify": "drillstring.api.identification",
    "RecordAnalysisResult": "drillstring.api.analysis",
    "analyze": "drillstring.api.analysis",
    "MeasuredRecord": "drillstring.post.records",
    "read_record": "drillstring.post.records",
    "OptimizationResult": "drillstring.api.optimization",
    "ConvergenceResult": "drillstring.api.studies",
    "SweepResult": "drillstring.api.studies",
    "optimize": "drillstring.api.optimization",
    "convergence": "drillstring.api.studies",
    "sweep": "drillstring.api.studies",
    "TopDriveMapResult": "drillstring.api.top_drive",
    "top_drive_map": "drillstring.api.top_drive",
    "TorqueDragResult": "drillstring.api.torque_drag",
    "torque_drag": "drillstring.api.torque_drag",
    "WellPath": "drillstring.fem.trajectory",
    "CalibrationResult": "drillstring.api.calibration",
    "calibrate": "drillstring.api.calibration",
}

__all__ = ["__version__", *sorted(_EXPORTS)]


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
        globals()[name] = value   # later lookups skip this function
        return value
    raise AttributeError(f"module 'drillstring' has no attribute {name!r}")


def __dir__() -> list[str]:
    return __all__

