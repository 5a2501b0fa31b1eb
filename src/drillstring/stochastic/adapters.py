"""The models of the stochastic layer: what one realisation simulates and stores (4.1-4.4).

The Monte Carlo driver (:mod:`drillstring.stochastic.runner`) is model-generic: a realisation draws
the random germ [G_b] of the bit-rock law (4-15) and the random reduced matrices M, C, K (4-2)
from its own generator, and hands them to an *adapter* of the deterministic model, which runs
that model's own solver (never a fork of it) and returns the rows to store.

``SPECS`` describes each model's store layout by name only (no model is built), so that
:mod:`drillstring.stochastic.statistics` and the figures can read any store:

axial-torsional (Sections 4.7-4.8,
:class:`drillstring.dynamics.axial_torsional.AxialTorsionalString`)
    series (sample, time): rop, bit_speed, weight_on_bit, torque_on_bit; the 11 summary
    measures of :func:`drillstring.post.measures.summarize` (sample).
full (Sections 3.7 and 4.6, :class:`drillstring.dynamics.full.FullString`)
    the same four series, the radial displacement r = sqrt(v^2 + w^2) at each output position
    (sample, time, position), scalar measures of
    :func:`drillstring.post.full_summary.summarize_full` (sample) and the lateral ones at each
    position (sample, position).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import xarray as xr
from threadpoolctl import threadpool_limits

from drillstring.config import Config, ConfigError

__all__ = ["MODELS", "SPECS", "AxialTorsionalAdapter", "FullAdapter", "StoreSpec",
           "adapter_for", "make_adapter", "spec_of"]

SERIES = {"rop": "m/s", "bit_speed": "rad/s", "weight_on_bit": "N", "torque_on_bit": "N m"}


@dataclass(frozen=True)
class StoreSpec:
    """What a model's store holds: name -> units of each kind of variable.

    series : (sample, time); fields : (sample, time, position); summary : (sample);
    summary_fields : (sample, position).
    """

    name: str
    series: dict[str, str]
    summary: dict[str, str]
    fields: dict[str, str] = field(default_factory=dict)
    summary_fields: dict[str, str] = field(default_factory=dict)

    def units(self, name: str) -> str:
        for d in (self.series, self.fields, self.summary, self.summary_fields):
            if name in d:
                return d[name]
        return ""


AXIAL_TORSIONAL = StoreSpec(
    "axial-torsional", SERIES,
    {"mean_rop_m_s": "m/s", "stick_slip_factor": "1", "max_von_mises_pa": "Pa",
     "fatigue_damage": "1", "fundamental_frequency_hz": "Hz", "lift_off_count": "1",
     "stick_slip_thesis": "1", "stick_slip_field": "1", "fatigue_damage_rainflow": "1",
     "fatigue_damage_revolutions": "1", "fatigue_damage_oscillations": "1"})
FULL = StoreSpec(
    "full", SERIES,
    {"mean_rop_m_s": "m/s", "fundamental_frequency_hz": "Hz", "stick_slip_field_index": "1",
     "mean_weight_on_bit_n": "N", "mean_torque_on_bit_n_m": "N m",
     "bit_speed_min_rad_s": "rad/s", "bit_speed_max_rad_s": "rad/s", "lift_off_count": "1",
     "max_nodes_on_wall": "1", "max_wall_force_n": "N", "steps_with_wall_contact": "1"},
    fields={"radial": "m"},
    summary_fields={"radial_max_steady_m": "m", "radial_rms_steady_m": "m",
                    "wall_contact_fraction": "1", "rotation_speed_frequency_hz": "Hz",
                    "v_frequency_hz": "Hz"})
SPECS = {s.name: s for s in (AXIAL_TORSIONAL, FULL)}
MODELS = tuple(SPECS)


def spec_of(ds: xr.Dataset) -> StoreSpec:
    """The layout of a store (stores written before the ``model`` attribute existed are
    axial-torsional)."""
    name = ds.attrs.get("model", "axial-torsional")
    if name not in SPECS:
        raise ConfigError(f"store of an unknown model {name!r}; expected one of "
                          f"{', '.join(MODELS)}")
    return SPECS[name]


class AxialTorsionalAdapter:
    """Realisations of the axial-torsional model:
    :meth:`drillstring.dynamics.axial_torsional.AxialTorsionalString.simulate` on the random
    reduced model, measures of :func:`drillstring.post.measures.summarize` (the
    stress uses the deterministic basis with the random coordinates, U = [Phi] Q)."""

    spec = AXIAL_TORSIONAL
    single_blas_thread = False   # 12 x 12 matrices: BLAS does not thread them

    def __init__(self, model):
        self.model = model

    @property
    def config(self) -> Config:
        return self.model.config

    @property
    def n_modes(self) -> int:
        return self.model.reduced().size

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        red = self.model.reduced()
        return red.mass, red.damping, red.stiffness

    def simulate(self, germ=None, matrices=None, friction_factor: float = 1.0):
        model = (self.model if friction_factor == 1.0
                 else self.model.with_friction_factor(friction_factor))
        return model.simulate(bitrock_germ=germ, matrices=matrices)

    def positions(self) -> np.ndarray | None:
        return None

    def summarize(self, response) -> dict:
        """The summary measures (raises ValueError when undefined in the window)."""
        from drillstring.post.measures import summarize

        cfg = self.config
        s = summarize(self.model, response, cfg.integrity, tuple(cfg.simulation.window))
        s |= {f"stick_slip_{d}": v for d, v in s["stick_slip_by_definition"].items()}
        s |= {f"fatigue_damage_{c}": v for c, v in s["fatigue_damage_by_cycles"].items()}
        # a steady rotation has no fundamental frequency (None): NaN, "undefined" in the stats
        return {key: _number(s[key]) for key in self.spec.summary}


def _number(x) -> float:
    return np.nan if x is None else float(x)


class FullAdapter:
    """Realisations of the full 3D model: :meth:`drillstring.dynamics.full.FullString.simulate`
    with the random germ and matrices, measures of
    :func:`drillstring.post.full_summary.summarize_full` (a frequency without a clear peak is
    NaN).  Runs with one BLAS thread, so the numbers do not depend on where they run."""

    spec = FULL
    single_blas_thread = True    # sampling of the 166 x 166 matrices too (montecarlo)

    def __init__(self, model):
        self.model = model

    @property
    def config(self) -> Config:
        return self.model.config

    @property
    def n_modes(self) -> int:
        return self.model.reduced_model.reduced.size

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        red = self.model.reduced_model.reduced
        return red.mass, red.damping, red.stiffness

    def simulate(self, germ=None, matrices=None, friction_factor: float = 1.0):
        # the full model runs a vertical well: no friction along the string (factor unused)
        with threadpool_limits(limits=1):
            return self.model.simulate(progress=False, bitrock_germ=germ, matrices=matrices)

    def positions(self) -> np.ndarray:
        return np.asarray(self.model.reduced_model.positions, dtype=float)

    def summarize(self, response) -> dict:
        from drillstring.post.full_summary import summarize_full

        s = summarize_full(response.dataset, tuple(self.config.simulation.window))
        s["lift_off_count"] = response.lift_off_count
        out = {key: _number(s[key]) for key in self.spec.summary}
        out |= {key: np.array([_number(p[key]) for p in s["positions"]])
                for key in self.spec.summary_fields}
        return out


_ADAPTERS = {"axial-torsional": AxialTorsionalAdapter, "full": FullAdapter}


def make_adapter(model: str, cfg: Config):
    """The adapter of ``model`` ('axial-torsional' or 'full') built on ``cfg``."""
    if model == "axial-torsional":
        from drillstring.dynamics.axial_torsional import AxialTorsionalString

        return AxialTorsionalAdapter(AxialTorsionalString(cfg))
    if model == "full":
        from drillstring.dynamics.full import FullString

        adapter = FullAdapter(FullString(cfg))
        adapter.n_modes  # noqa: B018  (build the reduced model once, before shipping it)
        return adapter
    raise ConfigError(f"model = {model!r} is not a model (expected one of "
                      f"{', '.join(MODELS)})", parameter="model")


def adapter_for(model):
    """An adapter for a deterministic model object (or the adapter itself)."""
    if isinstance(model, tuple(_ADAPTERS.values())):
        return model
    from drillstring.dynamics.axial_torsional import AxialTorsionalString
    from drillstring.dynamics.full import FullString

    if isinstance(model, AxialTorsionalString):
        return AxialTorsionalAdapter(model)
    if isinstance(model, FullString):
        return FullAdapter(model)
    raise TypeError(f"no Monte Carlo adapter for {type(model).__name__}")
