"""Validated configuration of a drill-string model, loaded from and saved to TOML.

Every default is the thesis data: Appendix F for the full model (Chapters 3 and 4.4).
All quantities are SI (m, kg, s, N, Pa, rad); the unit of each field is in its description.
The x axis points down the well from the top (x = 0) to the bit (x = L).

One module per part of the configuration: ``errors`` (ConfigError and the implausible-input
error and warning), ``base`` (the strict base model, the plausible-range marker),
``string`` (sections, material, stabilizers, fluid, wall contact), ``bitrock`` (the bit-rock
laws), ``top_drive``, ``trajectory`` (deviated wells), ``simulation`` (operating point,
damping, reduced basis, time integration, full-model options), ``integrity``, ``plausible``
(plausible ranges and their check), ``model`` (``Config``, TOML, loading, overrides) and
``cases`` (the thesis' two cases).  Import the names from ``drillstring.config``.
"""

from __future__ import annotations

from drillstring.config.base import NonNegative as NonNegative
from drillstring.config.base import Positive as Positive
from drillstring.config.bitrock import BIT_LAWS as BIT_LAWS
from drillstring.config.bitrock import BitRock as BitRock
from drillstring.config.bitrock import Detournay as Detournay
from drillstring.config.bitrock import Friction333 as Friction333
from drillstring.config.bitrock import Rgd as Rgd
from drillstring.config.bitrock import Stribeck as Stribeck
from drillstring.config.cases import axial_torsional_config, thesis_config
from drillstring.config.errors import ALLOW_HINT as ALLOW_HINT
from drillstring.config.errors import ConfigError, ImplausibleError, ImplausibleWarning
from drillstring.config.integrity import Integrity as Integrity
from drillstring.config.model import Config, load_config, read_config, with_overrides
from drillstring.config.plausible import (
    Finding,
    check_plausible,
    enforce,
    implausible_values,
    plausible_range,
    split_unit,
)
from drillstring.config.simulation import Damping as Damping
from drillstring.config.simulation import FullModelOptions as FullModelOptions
from drillstring.config.simulation import Operation as Operation
from drillstring.config.simulation import ReducedBasis as ReducedBasis
from drillstring.config.simulation import Simulation as Simulation
from drillstring.config.string import MATERIAL_PRESETS
from drillstring.config.string import Contact as Contact
from drillstring.config.string import Fluid as Fluid
from drillstring.config.string import Material as Material
from drillstring.config.string import Section as Section
from drillstring.config.string import Stabilizer as Stabilizer
from drillstring.config.top_drive import TOP_DRIVE_CONTROLLERS as TOP_DRIVE_CONTROLLERS
from drillstring.config.top_drive import TopDrive as TopDrive
from drillstring.config.trajectory import FrictionInterval as FrictionInterval
from drillstring.config.trajectory import SurveyStation as SurveyStation
from drillstring.config.trajectory import Trajectory as Trajectory

__all__ = [
    "MATERIAL_PRESETS",
    "Config",
    "ConfigError",
    "Finding",
    "ImplausibleError",
    "ImplausibleWarning",
    "axial_torsional_config",
    "check_plausible",
    "enforce",
    "implausible_values",
    "load_config",
    "plausible_range",
    "read_config",
    "split_unit",
    "thesis_config",
    "with_overrides",
]
