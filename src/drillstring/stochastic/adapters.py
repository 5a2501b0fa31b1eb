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
axial-torsional off bottom (``operation.off_bottom``, a rotation with no bit contact:
docs/deviated-dynamics.md; the store's attribute ``operation = "off-bottom"``)
    series: bit_speed and surface_torque; the measures of
    :func:`drillstring.post.off_bottom.off_bottom_measures` (surface torque mean, range and
    swing, bit speed, stick-slip factors, stuck fraction, fundamental frequency, largest
    stress) and the soft string's torques of the realisation's friction.  A rate of
    penetration, a weight or torque on bit and a fatigue damage per metre drilled (4-54) have
    no meaning without the rock: they are not stored.
full (Sections 3.7 and 4.6, :class:`drillstring.dynamics.full.FullString`)
    the same four series, the radial displacement r = sqrt(v^2 + w^2) at each output position
    (sample, time, position), scalar measures of
    :func:`drillstring.post.full_summary.summarize_full` (sample) and the lateral ones at each
    position (sample, position).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import xarray as xr
from threadpoolctl import threadpool_limits

from drillstring.config import Config, ConfigError
from drillstring.stochastic.random_matrices import Factors

__all__ = ["AXIAL_TORSIONAL_OFF_BOTTOM", "LAYOUTS", "MODELS", "SPECS", "AxialTorsionalAdapter",
           "FullAdapter", "StoreSpec", "adapter_for", "make_adapter", "spec_of"]

SERIES = {"rop": "m/s", "bit_speed": "rad/s", "weight_on_bit": "N", "torque_on_bit": "N m"}


@dataclass(frozen=True)
class StoreSpec:
    """What a model's store holds: name -> units of each kind of variable.

    series : (sample, time); fields : (sample, time, position); summary : (sample);
    summary_fields : (sample, position).  ``operation``: "drilling" (the bit on the rock)
    or "off-bottom" (the store's attribute ``operation``; absent: drilling).
    """

    name: str
    series: dict[str, str]
    summary: dict[str, str]
    fields: dict[str, str] = field(default_factory=dict)
    summary_fields: dict[str, str] = field(default_factory=dict)
    operation: str = "drilling"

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
AXIAL_TORSIONAL_OFF_BOTTOM = StoreSpec(
    "axial-torsional", {"bit_speed": "rad/s", "surface_torque": "N m"},
    {"surface_torque_mean_n_m": "N m", "surface_torque_min_n_m": "N m",
     "surface_torque_max_n_m": "N m", "surface_torque_swing_n_m": "N m",
     "torque_drag_surface_torque_n_m": "N m", "break_off_torque_n_m": "N m",
     "mean_bit_speed_rad_s": "rad/s", "bit_speed_min_rad_s": "rad/s",
     "bit_speed_max_rad_s": "rad/s", "stick_slip_factor": "1", "stick_slip_thesis": "1",
     "stick_slip_field": "1", "stuck_fraction": "1", "fundamental_frequency_hz": "Hz",
     "max_von_mises_pa": "Pa"},
    operation="off-bottom")
SPECS = {s.name: s for s in (AXIAL_TORSIONAL, FULL)}
MODELS = tuple(SPECS)
#: (model, operation) -> layout; operation "drilling" is the layout of ``SPECS``
LAYOUTS = {**{(s.name, s.operation): s for s in SPECS.values()},
           (AXIAL_TORSIONAL_OFF_BOTTOM.name, "off-bottom"): AXIAL_TORSIONAL_OFF_BOTTOM}


def spec_of(ds: xr.Dataset) -> StoreSpec:
    """The layout of a store (stores written before the ``model`` attribute existed are
    axial-torsional; those without an ``operation`` attribute drill)."""
    name = ds.attrs.get("model", "axial-torsional")
    if name not in SPECS:
        raise ConfigError(f"store of an unknown model {name!r}; expected one of "
                          f"{', '.join(MODELS)}")
    operation = ds.attrs.get("operation", "drilling")
    if (name, operation) not in LAYOUTS:
        raise ConfigError(f"store of the {name} model with an unknown operation "
                          f"{operation!r}; expected one of "
                          f"{', '.join(o for m, o in LAYOUTS if m == name)}")
    return LAYOUTS[name, operation]


class AxialTorsionalAdapter:
    """Realisations of the axial-torsional model:
    :meth:`drillstring.dynamics.axial_torsional.AxialTorsionalString.simulate` on the random
    reduced model, measures of :func:`drillstring.post.measures.summarize` (the
    stress uses the deterministic basis with the random coordinates, U = [Phi] Q); off
    bottom (``operation.off_bottom``) those of
    :func:`drillstring.post.off_bottom.off_bottom_measures` and the surface torque."""

    single_blas_thread = False   # 12 x 12 matrices: BLAS does not thread them

    def __init__(self, model):
        self.model = model

    @property
    def off_bottom(self) -> bool:
        return bool(self.config.operation.off_bottom)

    @property
    def spec(self) -> StoreSpec:
        return AXIAL_TORSIONAL_OFF_BOTTOM if self.off_bottom else AXIAL_TORSIONAL

    @property
    def config(self) -> Config:
        return self.model.config

    @property
    def n_modes(self) -> int:
        return self.model.reduced().size

    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        red = self.model.reduced()
        return red.mass, red.damping, red.stiffness

    @cached_property
    def factors(self) -> Factors:
        """The factors (4-1) of :meth:`matrices`, kept for all the realisations."""
        return Factors(*self.matrices())

    def simulate(self, germ=None, matrices=None, friction_factor: float = 1.0):
        """The response of the model with its friction coefficients along the string times
        ``friction_factor``; off bottom with the surface torque (``surface_torque``, the
        elastic torque of the top element, :func:`drillstring.post.top_drive.add_surface_torque`)
        and the factor in the attribute ``friction_factor``."""
        model = (self.model if friction_factor == 1.0
                 else self.model.with_friction_factor(friction_factor))
        response = model.simulate(bitrock_germ=germ, matrices=matrices)
        if self.off_bottom:
            from drillstring.post.top_drive import add_surface_torque

            add_surface_torque(model, response.dataset)
            response.dataset.attrs["friction_factor"] = float(friction_factor)
        return response

    def status(self, response) -> tuple[str, str | None]:
        """:func:`drillstring.post.status.response_status` of a realisation; off bottom
        :func:`drillstring.post.off_bottom.off_bottom_status` (no bit contact by design)."""
        from drillstring.post.status import response_status

        cfg = self.config
        if not self.off_bottom:
            return response_status(response, cfg)
        from drillstring.post.off_bottom import off_bottom_status

        return off_bottom_status(response.dataset, tuple(cfg.simulation.window),
                                 time_step=cfg.simulation.time_step,
                                 top_speed=2 * np.pi * cfg.operation.top_speed_hz,
                                 initial_rotation=cfg.operation.initial_rotation)

    def positions(self) -> np.ndarray | None:
        return None

    def summarize(self, response) -> dict:
        """The summary measures (raises ValueError when undefined in the window)."""
        import scipy.fft  # noqa: F401  (then the spectra's transform keeps its plans)

        from drillstring.post.measures import summarize

        cfg = self.config
        if self.off_bottom:
            return self._summarize_off_bottom(response)
        s = summarize(self.model, response, cfg.integrity, tuple(cfg.simulation.window))
        s |= {f"stick_slip_{d}": v for d, v in s["stick_slip_by_definition"].items()}
        s |= {f"fatigue_damage_{c}": v for c, v in s["fatigue_damage_by_cycles"].items()}
        # a steady rotation has no fundamental frequency (None): NaN, "undefined" in the stats
        return {key: _number(s[key]) for key in self.spec.summary}

    def _summarize_off_bottom(self, response) -> dict:
        """The off-bottom row: :func:`drillstring.post.off_bottom.off_bottom_measures` with
        the surface torque's mean and largest (:func:`drillstring.post.top_drive.top_measures`)
        and the soft string's rotating and break-off torques of the realisation's friction
        (``friction_factor`` of the response)."""
        from drillstring.post.measures import critical_stress
        from drillstring.post.off_bottom import off_bottom_measures
        from drillstring.post.top_drive import top_of_string

        cfg, ds = self.config, response.dataset
        t, window = ds["time"].values, tuple(cfg.simulation.window)
        if response.status != "ok" or t[-1] < window[1]:
            raise ValueError(f"the run ended at t = {t[-1]:.3f} s ({response.status}), before "
                             f"the end of the window {window} s")
        sigma = critical_stress(self.model, response, cfg.integrity)[0]
        s, _ = off_bottom_measures(ds, sigma, window, cfg.integrity.stick_slip_definition,
                                   response.n_steps, response.wall_time_s,
                                   top_speed=2 * np.pi * cfg.operation.top_speed_hz)
        s |= {f"stick_slip_{d}": v for d, v in s["stick_slip_by_definition"].items()}
        s |= top_of_string(self.model, ds, window)
        wall = self.model.with_friction_factor(ds.attrs.get("friction_factor",
                                                            1.0)).wall_contact
        s |= {"torque_drag_surface_torque_n_m": wall.surface_torque,
              "break_off_torque_n_m": wall.break_off_torque}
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

    @cached_property
    def factors(self) -> Factors:
        """The factors (4-1) of :meth:`matrices`, kept for all the realisations."""
        return Factors(*self.matrices())

    def simulate(self, germ=None, matrices=None, friction_factor: float = 1.0):
        # the full model runs a vertical well: no friction along the string (factor unused)
        with threadpool_limits(limits=1):
            return self.model.simulate(progress=False, bitrock_germ=germ, matrices=matrices)

    def status(self, response) -> tuple[str, str | None]:
        """:func:`drillstring.post.status.response_status` of a realisation."""
        from drillstring.post.status import response_status

        return response_status(response, self.config)

    def positions(self) -> np.ndarray:
        return np.asarray(self.model.reduced_model.positions, dtype=float)

    def summarize(self, response) -> dict:
        import scipy.fft  # noqa: F401  (then the spectra's transform keeps its plans)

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

        if cfg.operation.off_bottom:
            raise ConfigError("config: operation.off_bottom: a rotation off bottom runs in "
                              "the axial-torsional model only", parameter="operation.off_bottom")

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
