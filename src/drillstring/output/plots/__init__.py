"""Figures (matplotlib, PNG), one module per analysis; every function writes its files into
the folder it is given and returns their paths.

The modules are imported when one of their functions is first asked for (PEP 562): a
command imports the figures it draws, not the others (nor pyplot, which most of them use)."""

import importlib

_MODULES = {"plot_full_comparison": "full", "plot_full_simulation": "full",
            "plot_radial_envelopes": "full", "plot_identification": "identification",
            "plot_mac": "modes", "plot_mode_shapes": "modes", "plot_prestress": "modes",
            "plot_montecarlo": "montecarlo", "plot_optimization": "simulation",
            "plot_simulation": "simulation", "plot_convergence": "studies",
            "plot_sweep": "studies", "plot_torque_drag": "torque_drag"}

__all__ = sorted(_MODULES)


def __getattr__(name: str):
    if name in _MODULES:
        return getattr(importlib.import_module(f"{__name__}.{_MODULES[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_MODULES])
