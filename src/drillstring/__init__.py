"""drillstring: nonlinear, stochastic dynamics of oil-well drill strings.

Implements the methodology of T. G. Ritto, R. Sampaio and C. Soize (2010), *Numerical analysis
of the nonlinear dynamics of a drill-string with uncertainty modeling*, PUC-Rio.
"""

from drillstring.config import Config, ConfigError, load_config
from drillstring.fem.fluid import FluidTerms
from drillstring.fem.linear_string import DrillString, Matrices
from drillstring.fem.modes import Modes, mac
from drillstring.fem.prestress import Prestress

__version__ = "0.1.0"
__all__ = ["Config", "ConfigError", "DrillString", "FluidTerms", "Matrices", "Modes",
           "Prestress", "__version__", "load_config", "mac"]
