"""Figures (matplotlib, PNG), one module per analysis; every function writes its files into
the folder it is given and returns their paths."""

from drillstring.output.plots.full import (
    plot_full_comparison,
    plot_full_simulation,
    plot_radial_envelopes,
)
from drillstring.output.plots.identification import plot_identification
from drillstring.output.plots.modes import plot_mac, plot_mode_shapes, plot_prestress
from drillstring.output.plots.montecarlo import plot_montecarlo
from drillstring.output.plots.simulation import plot_optimization, plot_simulation
from drillstring.output.plots.studies import plot_convergence, plot_sweep
from drillstring.output.plots.torque_drag import plot_torque_drag

__all__ = ["plot_convergence", "plot_full_comparison", "plot_full_simulation",
           "plot_identification", "plot_mac", "plot_mode_shapes", "plot_montecarlo",
           "plot_optimization", "plot_prestress", "plot_radial_envelopes", "plot_simulation",
           "plot_sweep", "plot_torque_drag"]
