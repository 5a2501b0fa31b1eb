"""The data of an identification (Sections 4.5-4.6): the candidate ensembles (one Monte Carlo
store per δ) and the experiments (synthetic realisations at a known δ_true, or a measured
record), each reduced to its observation (4-20).

Defaults: window [60, 160] s of a 160 s run (100 s, 10 001 samples at 0.01 s: the thesis'
window length and n_t = 10 000; resolution 0.01 Hz, against 0.025 Hz for the 40 s window of the
default 100 s run, which smears the harmonics of the 0.37 Hz stick-slip cycle), band [0, 1.5] Hz,
n_ω = 250, ε = 1e-4, δ ∈ {0.01, ..., 0.10}.  Full 3D model: the thesis' window [150, 250] s of
a 250 s run (5001 samples at 0.02 s), the same band, n_ω and grid (``RUN_DEFAULTS``); its
ensembles are the full-model Monte Carlo stores (``full_delta...zarr``), the observation the
same bit rotation speed.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from drillstring.config import Config, ConfigError, with_overrides
from drillstring.identification.observation import (
    DEFAULT_QUANTITIES,
    stacked_observations,
)
from drillstring.stochastic.store import DONE, FAILED, MEASURES_UNDEFINED, NOT_DRILLING

__all__ = ["DEFAULT_DELTAS", "EXPERIMENT_SEED_OFFSET", "RUN_DEFAULTS", "Ensemble", "Experiment",
           "compute_stores", "ensemble_store", "experiment_store", "frequency_grid",
           "identification_config", "load_ensemble", "observed_experiment",
           "synthetic_experiments"]

DEFAULT_DELTAS = tuple(round(0.01 * k, 12) for k in range(1, 11))
T_END, WINDOW, BAND, N_OMEGA, EPSILON = 160.0, (60.0, 160.0), (0.0, 1.5), 250, 1e-4
T_END_FULL, WINDOW_FULL = 250.0, (150.0, 250.0)   # Section 4.6 (full 3D model)
RUN_DEFAULTS = {"axial-torsional": (T_END, WINDOW), "full": (T_END_FULL, WINDOW_FULL)}
EXPERIMENT_SEED_OFFSET = 2**32  # experiment root seed = ensembles' seed + 2^32 by default
EXAMPLES = 4  # realisations of the bit speed an ensemble keeps for the figures (Fig. 4.14)


def identification_config(base: Config, t_end: float = T_END,
                          window: tuple[float, float] = WINDOW) -> Config:
    """``base`` with the simulated time and the observation window of the identification."""
    return with_overrides(base, [f"simulation.t_end={float(t_end)!r}",
                                 f"simulation.window=[{float(window[0])!r}, "
                                 f"{float(window[1])!r}]"])


def frequency_grid(band: tuple[float, float] = BAND, n_omega: int = N_OMEGA) -> NDArray:
    """ω_1 .. ω_nω sampling the band B, Hz, both ends included (Section 4.6)."""
    f0, f1 = (float(v) for v in band)
    if not (np.isfinite(f0) and np.isfinite(f1) and 0.0 <= f0 < f1):
        raise ConfigError(f"band = ({f0}, {f1}) Hz does not satisfy 0 <= f0 < f1",
                          parameter="band")
    if n_omega < 2:
        raise ConfigError(f"n_omega = {n_omega} is below 2 (at least two frequencies)",
                          parameter="n_omega")
    return np.linspace(f0, f1, int(n_omega))


def _prefix(model: str) -> str:
    return "" if model == "axial-torsional" else f"{model}_"


def ensemble_store(directory: str | Path, delta: float, samples: int, seed: int,
                   model: str = "axial-torsional") -> Path:
    """The Monte Carlo store of candidate δ (full model: prefixed ``full_``)."""
    return Path(directory) / f"{_prefix(model)}delta{delta:.6g}_n{samples}_seed{seed}.zarr"


def experiment_store(directory: str | Path, delta: float, count: int, seed: int,
                     model: str = "axial-torsional") -> Path:
    return Path(directory) / (f"{_prefix(model)}experiment_delta{delta:.6g}_n{count}"
                              f"_seed{seed}.zarr")


def compute_stores(cfg: Config, jobs: list[tuple[float, int, int, Path]],
                   workers: int | None = None, scheduler: str | None = None,
                   progress: Callable[[str, int, int], None] | None = None,
                   model: str = "axial-torsional",
                   warnings: Sequence[str] = (),
                   finished: Callable[[int, dict], None] | None = None) -> list[dict]:
    """Create or resume the stores (δ, samples, seed, path) of ``jobs`` on one Dask pool
    (Monte Carlo stores of ``model``, :func:`drillstring.stochastic.runner.run_stores`: the
    realisations of all the stores in one stream of tasks, so no worker waits for a store's
    tail).  They share one configuration, hence one deterministic response, computed once if
    a store does not exist yet; ``warnings`` are recorded in each store
    (:class:`~drillstring.stochastic.runner.StoreJob`); ``finished(k, counts)`` is called as
    soon as store k is complete, while the pool computes the next ones."""
    from drillstring.stochastic.adapters import make_adapter
    from drillstring.stochastic.runner import StoreJob, run_stores
    from drillstring.stochastic.uncertainty import Uncertainty

    det = None
    if any(not Path(path).exists() for _, _, _, path in jobs):
        det = make_adapter(model, cfg).simulate().dataset
    return run_stores([StoreJob(cfg, Uncertainty(bitrock=delta), samples, seed, Path(path),
                                model, det, None if progress is None else
                                (lambda k, n, _r, p=Path(path).name: progress(p, k, n)),
                                tuple(warnings))
                       for delta, samples, seed, path in jobs], workers, scheduler,
                      finished=finished)


def _usable(ds) -> NDArray:
    """Realisations whose records are complete: done, or failed only because the measures
    were undefined (MEASURES_UNDEFINED: the bit does not advance; the random law can make
    steady drilling stable and pull the bit back, the record itself is valid) or because the
    bit does not drill in the window (NOT_DRILLING: off the rock, stuck; a realisation of the
    model all the same; non-finite records are left out where they are read)."""
    status, code = ds["status"].values, ds["failure"].values
    return (status == DONE) | ((status == FAILED) & np.isin(code, (MEASURES_UNDEFINED,
                                                                  NOT_DRILLING)))


@dataclass
class Ensemble:
    """The observations (4-20) of one candidate δ's Monte Carlo store: per realisation the
    vectors of ``quantities``, concatenated (unscaled as loaded; :func:`run` divides each block
    by its scale, ``scales``)."""

    delta: float
    store: Path
    observations: NDArray  # (n, m n_ω)
    deterministic: NDArray  # (m n_ω,)
    time: NDArray  # the model's output times in the window, s
    conv: NDArray  # conv(n_s) (4-19)
    n_requested: int
    n_not_advancing: int  # failed with MEASURES_UNDEFINED or NOT_DRILLING but used
    quantities: tuple[str, ...] = DEFAULT_QUANTITIES
    scales: NDArray = field(default_factory=lambda: np.ones(1))
    #: the first realisations of the bit speed over the window, rad/s (n <= 4, n_t)
    bit_speed_examples: NDArray = field(default_factory=lambda: np.zeros((0, 0)))
    #: CoV of the bit speed at each instant of the window, std / |mean| over the realisations
    bit_speed_cov: NDArray = field(default_factory=lambda: np.zeros(0))


def _missing(ds, store, quantities) -> None:
    lost = [q for q in quantities if q not in ds.variables]
    if lost:
        raise ConfigError(f"observe: the store {store} holds no {', '.join(lost)} series",
                          parameter="observe")


def load_ensemble(store: str | Path, delta: float, frequencies: NDArray,
                  quantities: tuple[str, ...] = DEFAULT_QUANTITIES) -> Ensemble:
    from drillstring.stochastic.statistics import convergence
    from drillstring.stochastic.store import open_store

    ds = open_store(store)
    _missing(ds, store, quantities)
    window = tuple(json.loads(ds.attrs["window"]))
    t = ds["time"].values
    ok = _usable(ds)
    x = {q: ds[q].values[ok] for q in quantities}
    inside = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    finite = np.all([np.all(np.isfinite(v[:, inside]), axis=1) for v in x.values()], axis=0)
    W = stacked_observations(t, {q: v[finite] for q, v in x.items()}, quantities, window,
                             frequencies)
    det = stacked_observations(t, {q: ds[f"deterministic_{q}"].values for q in quantities},
                               quantities, window, frequencies)
    n_nonadv = int(((ds["status"].values == FAILED) & ok).sum())
    bit = (x["bit_speed"] if "bit_speed" in x else ds["bit_speed"].values[ok])[:, inside]
    bit = bit[np.all(np.isfinite(bit), axis=1)]
    with np.errstate(invalid="ignore", divide="ignore"):
        cov = bit.std(axis=0, ddof=1) / np.abs(bit.mean(axis=0)) if len(bit) > 1 \
            else np.full(bit.shape[1], np.nan)
    return Ensemble(float(delta), Path(store), W, det, t[inside], convergence(ds),
                    int(ds.sizes["sample"]), n_nonadv, tuple(quantities),
                    np.ones(len(quantities)), bit[:EXAMPLES], cov)


@dataclass
class Experiment:
    """One observed spectrum w_exp (n_ω,) with where it came from."""

    label: str
    observation: NDArray
    delta_true: float | None = None
    germ: NDArray | None = None
    info: dict = field(default_factory=dict)
    time: NDArray | None = None
    bit_speed: NDArray | None = None


def synthetic_experiments(store: str | Path, delta_true: float, frequencies: NDArray,
                          quantities: tuple[str, ...] = DEFAULT_QUANTITIES
                          ) -> list[Experiment]:
    """The usable realisations of an experiment store (model at δ_true, its own root seed);
    observations unscaled, as :func:`load_ensemble`."""
    from drillstring.stochastic.store import open_store

    ds = open_store(store)
    _missing(ds, store, quantities)
    window = tuple(json.loads(ds.attrs["window"]))
    t = ds["time"].values
    inside = (t >= window[0] - 1e-9) & (t <= window[1] + 1e-9)
    series = {q: ds[q].values for q in quantities}
    bit = ds["bit_speed"].values
    out = []
    for i in np.flatnonzero(_usable(ds)):
        x = {q: v[i] for q, v in series.items()}
        if all(np.all(np.isfinite(v[inside])) for v in x.values()):
            out.append(Experiment(f"synthetic {i}", stacked_observations(
                t, x, quantities, window, frequencies), float(delta_true),
                ds["bitrock_germ"].values[i], {"store": str(store), "index": int(i),
                                               "seed": int(ds.attrs["seed"])},
                t[inside], bit[i][inside]))
    if not out:
        raise ConfigError(f"{store}: no usable synthetic experiment (every realisation failed)")
    return out


def observed_experiment(rec, cfg: Config, t_model: NDArray,
                        frequencies: NDArray, window: tuple[float, float] | None = None,
                        quantities: tuple[str, ...] = DEFAULT_QUANTITIES) -> Experiment:
    """A measured record (:func:`drillstring.identification.records.read_observed`: CSV/NetCDF,
    units
    checked, a column per observed quantity) as an experiment: cut to ``window`` of the
    record's time (default: the model's window) whose length must equal the model's,
    resampled onto the model's output times ``t_model`` (the window's samples) and transformed
    by (4-20) with the same quadrature as the ensembles; unscaled, as :func:`load_ensemble`."""
    from drillstring.identification.records import check_mean_speed, on_model_grid

    length = float(t_model[-1] - t_model[0])
    a, b = (float(t_model[0]), float(t_model[-1])) if window is None else window
    if abs((b - a) - length) > 1e-6 * length + 1e-9:
        raise ConfigError(f"observed_window = ({a:g}, {b:g}) s lasts {b - a:g} s; the model's "
                          f"window lasts {length:g} s and the spectra (4-20) scale with it",
                          parameter="observed_window")
    x = {q: on_model_grid(rec, t_model - t_model[0] + a, float(frequencies.max()), q)
         for q in quantities}
    info = {"file": rec.source, "units": rec.units, "assumed_units": rec.assumed_units,
            "record_window_s": [a, b]}
    if "bit_speed" in x:
        info["mean_speed_over_top_speed"] = check_mean_speed(
            x["bit_speed"], 2 * np.pi * cfg.operation.top_speed_hz)
    w = stacked_observations(t_model, x, quantities, (t_model[0], t_model[-1]), frequencies)
    return Experiment(f"observed {Path(rec.source).name}", w, info=info,
                      time=t_model - t_model[0] + a, bit_speed=x.get("bit_speed"))
