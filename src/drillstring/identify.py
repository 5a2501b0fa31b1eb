"""Identification of the bit-rock uncertainty level δ (Sections 4.5-4.6, Eqs. 4-20 to 4-34)
for the axial-torsional model and the full 3D model (``model="full"``, as in Section 4.6).

Pipeline: one resumable Monte Carlo store per candidate δ (:mod:`drillstring.montecarlo`);
the observation (4-20), the modulus of the Fourier transform of the bit speed over the window,
on n_ω frequencies of the band (or of several stored quantities, concatenated and scaled:
:mod:`drillstring.observation`); per δ the PCA reduction (4-24 to 4-31) and the likelihood
(4-33) of each experiment (:mod:`drillstring.likelihood`); the trial-method optimum (4-34), a
bootstrap band, a posterior over the grid tempered as calibrated on held-out ensemble members,
and its credible interval.  Experiments are synthetic (realisations of the model at a known
δ_true from a root seed independent of the ensembles') or measured (:mod:`drillstring.observed`).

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
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray
from threadpoolctl import threadpool_limits

from drillstring import likelihood as lk
from drillstring.config import Config, ConfigError, with_overrides
from drillstring.observation import (
    DEFAULT_QUANTITIES,
    block_scales,
    observation_units,
    observations,
    stacked_observations,
)

__all__ = ["DEFAULT_DELTAS", "EXPERIMENT_SEED_OFFSET", "RUN_DEFAULTS", "Ensemble", "Experiment",
           "Identification", "compute_stores", "ensemble_store", "experiment_store",
           "frequency_grid", "identification_config", "identify", "load_ensemble",
           "observations", "observed_experiment", "run", "synthetic_experiments"]

DEFAULT_DELTAS = tuple(round(0.01 * k, 12) for k in range(1, 11))
T_END, WINDOW, BAND, N_OMEGA, EPSILON = 160.0, (60.0, 160.0), (0.0, 1.5), 250, 1e-4
T_END_FULL, WINDOW_FULL = 250.0, (150.0, 250.0)   # Section 4.6 (full 3D model)
RUN_DEFAULTS = {"axial-torsional": (T_END, WINDOW), "full": (T_END_FULL, WINDOW_FULL)}
EXPERIMENT_SEED_OFFSET = 2**32  # experiment root seed = ensembles' seed + 2^32 by default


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
        raise ConfigError(f"--band: need 0 <= f0 < f1 (Hz), got [{f0}, {f1}]")
    if n_omega < 2:
        raise ConfigError(f"--n-omega: need at least 2 frequencies, got {n_omega}")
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
                   model: str = "axial-torsional") -> list[dict]:
    """Create or resume the stores (δ, samples, seed, path) of ``jobs`` on one Dask client
    (Monte Carlo stores of ``model``, :func:`drillstring.montecarlo.run_montecarlo`).  They
    share one configuration, hence one deterministic response, computed once for the stores
    that do not exist yet."""
    from drillstring.montecarlo import Uncertainty, dask_client, run_montecarlo
    from drillstring.stochastic_models import make_adapter

    out = []
    det = None
    with dask_client(workers, scheduler) as client:
        for delta, samples, seed, path in jobs:
            if det is None and not Path(path).exists():
                det = make_adapter(model, cfg).simulate().dataset
            report = None if progress is None else (
                lambda k, n, _r, p=path.name: progress(p, k, n))
            out.append(run_montecarlo(cfg, Uncertainty(bitrock=delta), samples, seed, path,
                                      workers, scheduler, report, client=client, model=model,
                                      deterministic=det))
    return out


def _usable(ds) -> NDArray:
    """Realisations whose records are complete: done, or failed only because the
    measures were undefined (code 3: the bit does not advance; the random law can make steady
    drilling stable and pull the bit back, the record itself is valid)."""
    status, code = ds["status"].values, ds["failure"].values
    return (status == 1) | ((status == 2) & (code == 3))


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
    n_not_advancing: int  # failed with code 3 but used
    quantities: tuple[str, ...] = DEFAULT_QUANTITIES
    scales: NDArray = field(default_factory=lambda: np.ones(1))


def _missing(ds, store, quantities) -> None:
    lost = [q for q in quantities if q not in ds.variables]
    if lost:
        raise ConfigError(f"{store}: the store holds no {', '.join(lost)} series; --observe "
                          "needs them")


def load_ensemble(store: str | Path, delta: float, frequencies: NDArray,
                  quantities: tuple[str, ...] = DEFAULT_QUANTITIES) -> Ensemble:
    from drillstring.montecarlo import open_store
    from drillstring.statistics import convergence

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
    n_nonadv = int(((ds["status"].values == 2) & ok).sum())
    return Ensemble(float(delta), Path(store), W, det, t[inside], convergence(ds),
                    int(ds.sizes["sample"]), n_nonadv, tuple(quantities),
                    np.ones(len(quantities)))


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
    from drillstring.montecarlo import open_store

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
    """A measured record (:func:`drillstring.observed.read_observed`: CSV/NetCDF, units
    checked, a column per observed quantity) as an experiment: cut to ``window`` of the
    record's time (default: the model's window) whose length must equal the model's,
    resampled onto the model's output times ``t_model`` (the window's samples) and transformed
    by (4-20) with the same quadrature as the ensembles; unscaled, as :func:`load_ensemble`."""
    from drillstring.observed import check_mean_speed, on_model_grid

    length = float(t_model[-1] - t_model[0])
    a, b = (float(t_model[0]), float(t_model[-1])) if window is None else window
    if abs((b - a) - length) > 1e-6 * length + 1e-9:
        raise ConfigError(f"--observed-window: [{a:g}, {b:g}] s lasts {b - a:g} s; the model's "
                          f"window lasts {length:g} s and the spectra (4-20) scale with it")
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


@dataclass
class Identification:
    """Result: ``summary`` (JSON-ready) and the arrays the figures need."""

    summary: dict
    ensembles: list[Ensemble]
    experiments: list[Experiment]
    reductions: list[lk.Reduction]
    frequencies: NDArray
    bootstrap: NDArray  # (B, K, n_δ)
    log_likelihood: NDArray  # (K, n_δ)
    posteriors: NDArray  # (K, n_δ)
    cv: dict

    def to_json(self) -> str:
        return json.dumps(self.summary, indent=2)


def _cv_table(L_cv: NDArray, truth: NDArray, grid: NDArray, level: float) -> dict:
    """Effect of N_red on held-out pseudo-experiments: untempered coverage, calibrated τ, mean
    log10 posterior of the true δ (uniform: -log10 n_δ) and mean |δ_opt - δ_true|."""
    rows = {"n_red": [], "coverage_untempered": [], "temperature": [], "log_score": [],
            "mean_abs_error": []}
    for n in range(1, L_cv.shape[2] + 1):
        L = L_cv[:, :, n - 1]
        tau, _, raw = lk.calibrate_temperature(L, truth, grid, level)
        logp = L * (lk.LOG10 / tau)
        logp -= logp.max(axis=1, keepdims=True)
        log_post = (logp - np.log(np.exp(logp).sum(axis=1, keepdims=True))) / lk.LOG10
        rows["n_red"].append(n)
        rows["coverage_untempered"].append(raw)
        rows["temperature"].append(tau)
        rows["log_score"].append(float(log_post[np.arange(truth.size), truth].mean()))
        rows["mean_abs_error"].append(float(np.abs(grid[L.argmax(axis=1)] - grid[truth]).mean()))
    return rows


def required_samples(folds: int) -> int:
    """Usable realisations needed per δ: MIN_SAMPLES in each cross-validation training set."""
    return int(np.ceil(lk.MIN_SAMPLES * folds / (folds - 1)))


def identify(ensembles: list[Ensemble], experiments: list[Experiment], *,
             epsilon: float = EPSILON, n_red: int | None = None, cap: int | None = None,
             kind: str = "density", bootstrap: int = 100, folds: int = 5, level: float = 0.9,
             refine: bool = False, prior: ArrayLike | None = None, seed: int = 0,
             frequencies: NDArray | None = None) -> Identification:
    """Maximum likelihood (4-34) over the candidate grid for every experiment, with the
    bootstrap band, the calibrated posterior and its HPD credible interval.

    N_red = min(max_δ N_ε(δ), cap) for all δ (cap: :func:`likelihood.component_cap` of the
    smallest ensemble), unless ``n_red`` is given; L is also reported without the cap (N_ε,
    "uncapped") and as printed in the thesis (``log_likelihood_thesis``).  Runs with one BLAS
    thread (hundreds of small SVDs: threads only contend)."""
    with threadpool_limits(limits=1):
        return _identify(ensembles, experiments, epsilon, n_red, cap, kind, bootstrap, folds,
                         level, refine, prior, seed, frequencies)


def _identify(ensembles, experiments, epsilon, n_red, cap, kind, bootstrap, folds, level,
              refine, prior, seed, frequencies) -> Identification:
    start = time.perf_counter()
    if folds < 2 or bootstrap < 0:
        raise ConfigError(f"identification: need folds >= 2 and bootstrap >= 0, got {folds}, "
                          f"{bootstrap}")
    grid = np.array([e.delta for e in ensembles])
    Ws = [e.observations for e in ensembles]
    need = required_samples(folds)
    for e in ensembles:
        if len(e.observations) < need:
            raise ConfigError(f"identification: δ = {e.delta:g} has {len(e.observations)} usable "
                              f"realisations; at least {need} per δ are needed (covariance "
                              f"(4-24) and KDE from >= {lk.MIN_SAMPLES} in each of the {folds} "
                              "cross-validation folds): raise --samples")
    reds = [lk.reduce(W) for W in Ws]
    n_eps = [lk.n_red_for_accuracy(r, epsilon) for r in reds]
    rank = min(r.n_red for r in reds)
    n_min = min(len(W) for W in Ws)
    cap = lk.component_cap(n_min) if cap is None else int(cap)
    n_unc = min(max(n_eps), rank)
    n_use = min(max(n_eps), cap) if n_red is None else int(n_red)
    X = np.stack([x.observation for x in experiments])
    L = lk.grid_log_likelihood(Ws, X, n_use, kind)
    L_unc = lk.grid_log_likelihood(Ws, X, n_unc, kind)
    L_th = lk.grid_log_likelihood(Ws, X, n_use, "thesis")
    rng = np.random.default_rng(seed)
    boot = lk.bootstrap_log_likelihood(Ws, X, n_use, kind, bootstrap, rng) if bootstrap \
        else L[None]
    n_cv = min(n_unc, n_min - int(np.ceil(n_min / folds)) - 1)
    L_cv, truth = lk.cross_validated_terms(Ws, max(n_cv, n_use), kind, folds, rng)
    if L_cv.shape[2] < n_use:
        raise ConfigError(f"identification: N_red = {n_use} components, but a cross-validation "
                          f"fold's ensemble has rank {L_cv.shape[2]} (nearly identical "
                          "realisations): raise --samples or lower --n-red")
    n_cv = min(n_cv, L_cv.shape[2])
    tau, cov, cov_raw = lk.calibrate_temperature(L_cv[:, :, n_use - 1], truth, grid, level)
    tau_unc = lk.calibrate_temperature(L_cv[:, :, n_cv - 1], truth, grid, level)
    table = _cv_table(L_cv, truth, grid, level)
    per, posts = [], []
    for k, x in enumerate(experiments):
        post = lk.posterior(L[k] / tau, prior)
        lo, hi, mass = lk.credible_interval(grid, post, level)
        post_unc = lk.posterior(L_unc[k], prior)
        std = boot[:, k].std(axis=0, ddof=1) if bootstrap > 1 else np.zeros_like(grid)
        rec = {"label": x.label, "delta_true": x.delta_true, **x.info,
               "log_likelihood": L[k].tolist(), "log_likelihood_std": std.tolist(),
               "log_likelihood_p05": np.percentile(boot[:, k], 5, axis=0).tolist(),
               "log_likelihood_p95": np.percentile(boot[:, k], 95, axis=0).tolist(),
               "bootstrap_argmax_frequency": np.bincount(boot[:, k].argmax(axis=1),
                                                         minlength=grid.size)
               .astype(float).__truediv__(len(boot)).tolist(),
               "delta_opt": float(grid[np.argmax(L[k])]),
               "posterior": post.tolist(), "credible_interval": [lo, hi],
               "credible_mass": mass,
               "log_likelihood_uncapped": L_unc[k].tolist(),
               "delta_opt_uncapped": float(grid[np.argmax(L_unc[k])]),
               "credible_interval_uncapped_untempered":
                   list(lk.credible_interval(grid, post_unc, level)[:2]),
               "log_likelihood_thesis": L_th[k].tolist(),
               "delta_opt_thesis": float(grid[np.argmax(L_th[k])])}
        if refine:
            rec["delta_opt_refined"] = lk.refine_optimum(grid, L[k], 1.0 / np.maximum(
                std, 1e-6) if bootstrap > 1 else None)
        if x.germ is not None:  # what the germ itself, or its entry G_12 alone, allows
            rec["germ_oracle"] = {}
            for key, g in (("", lk.germ_log_likelihood(x.germ, grid)),
                           ("offdiagonal_", lk.germ_offdiagonal_log_likelihood(
                               float(x.germ[0, 1]), grid))):
                rec["germ_oracle"] |= {
                    f"{key}log_likelihood": g.tolist(),
                    f"{key}delta_opt": float(grid[np.argmax(g)]),
                    f"{key}credible_interval": list(lk.credible_interval(
                        grid, lk.posterior(g, prior), level)[:2])}
        per.append(rec)
        posts.append(post)
    summary = {"model": "axial-torsional", "delta_grid": grid.tolist(),
               **{key: per[0][key] for key in ("log_likelihood", "delta_opt", "posterior",
                                               "credible_interval")},
               "n_red": n_use, "n_red_epsilon": max(n_eps), "n_red_cap": cap,
               "n_red_uncapped": n_unc, "epsilon": epsilon, "likelihood": kind,
               "level": level, "credible_set": "highest posterior density on the grid",
               "prior": "uniform" if prior is None else "given",
               "temperature": tau, "bandwidth": "Silverman, Gaussian kernel, Cauchy tail "
                                                "weight 1/(n+1)",
               "calibration": {"folds": folds, "pseudo_experiments": int(truth.size),
                               "coverage": cov, "coverage_untempered": cov_raw,
                               "temperature_uncapped": tau_unc[0], "by_n_red": table},
               "bootstrap_replicates": int(bootstrap),
               "ensembles": [{"delta": e.delta, "store": str(e.store),
                              "n_requested": e.n_requested, "n_used": len(e.observations),
                              "n_not_advancing": e.n_not_advancing, "n_epsilon": ne,
                              "error_at_n_red": float(r.error()[n_use - 1])}
                             for e, ne, r in zip(ensembles, n_eps, reds, strict=True)],
               "experiments": per,
               "identification_time_s": time.perf_counter() - start}
    if len(per) > 1:
        lo_hi = [r["credible_interval"] for r in per]
        summary["over_experiments"] = {
            "delta_opt": [r["delta_opt"] for r in per],
            "contains_delta_true": int(sum(lo - 1e-9 <= r["delta_true"] <= hi + 1e-9
                                           for (lo, hi), r in zip(lo_hi, per, strict=True)
                                           if r["delta_true"] is not None)),
            "excludes_delta_le_0.02": int(sum(lo > 0.02 + 1e-9 for lo, _ in lo_hi)),
            "count": len(per)}
    f = np.array([]) if frequencies is None else np.asarray(frequencies)
    return Identification(summary, ensembles, experiments, reds, f, boot, L,
                          np.array(posts), {"L": L_cv, "truth": truth, "table": table})


def run(cfg: Config, deltas: list[float], samples: int, seed: int, directory: str | Path, *,
        synthetic_delta: float | None = None, experiments: int = 1,
        experiment_seed: int | None = None, observed: str | Path | None = None,
        observed_window: tuple[float, float] | None = None, band: tuple[float, float] = BAND,
        n_omega: int = N_OMEGA, workers: int | None = None, scheduler: str | None = None,
        progress: Callable[[str, int, int], None] | None = None,
        model: str = "axial-torsional", observe: tuple[str, ...] = DEFAULT_QUANTITIES,
        **options) -> Identification:
    """End to end: the ensembles' stores under ``directory`` (created or resumed), the
    experiment(s), and :func:`identify` (``options``: its keyword arguments).  ``cfg`` already
    holds the run length and window (:func:`identification_config`; ``RUN_DEFAULTS[model]``
    are the defaults).  ``model``: 'axial-torsional' or 'full' (the ensembles and synthetic
    experiments are Monte Carlo stores of that model; a full 250 s realisation costs ~40-90 s
    on one core, see docs/identification.md).  ``observe``: the observed quantities
    (:mod:`drillstring.observation`; default the bit speed alone, the thesis' choice)."""
    observe = tuple(observe)
    grid = sorted({round(float(d), 12) for d in deltas})
    if len(grid) < 2 or grid[0] <= 0.0:
        raise ConfigError(f"--deltas: need at least two positive candidates, got {deltas}")
    if (synthetic_delta is None) == (observed is None):
        raise ConfigError("identify: give exactly one of --synthetic-delta and --observed")
    from drillstring.observed import read_observed
    from drillstring.random_matrices import dispersion_bound, valid_dispersion

    # every input error before the ensembles, which take minutes to hours: the dispersions of
    # the 2 x 2 germ (4-16) and the measured file
    for name, values in (("--deltas", grid), ("--synthetic-delta", [synthetic_delta])):
        bad = [d for d in values if d is not None and not valid_dispersion(d, 2)]
        if bad:
            raise ConfigError(f"{name}: {bad} outside [0, {dispersion_bound(2):.4f}) (the SE+ "
                              "germ of the bit-rock law, dimension 2: delta < sqrt(3/7))")
    record = None if observed is None else read_observed(observed, observe)
    need = required_samples(int(options.get("folds", 5)))
    if samples < need:
        raise ConfigError(f"--samples: {samples} realisations per δ; at least {need} per δ are "
                          f"needed (covariance (4-24) and KDE from >= {lk.MIN_SAMPLES} in each "
                          "cross-validation fold)")
    f = frequency_grid(band, n_omega)
    jobs = [(d, samples, seed, ensemble_store(directory, d, samples, seed, model))
            for d in grid]
    if synthetic_delta is not None:
        es = seed + EXPERIMENT_SEED_OFFSET if experiment_seed is None else int(experiment_seed)
        if es == seed:
            raise ConfigError("--experiment-seed: must differ from --seed (independent "
                              "experiments)")
        jobs.append((float(synthetic_delta), experiments, es,
                     experiment_store(directory, synthetic_delta, experiments, es, model)))
    start = time.perf_counter()
    compute_stores(cfg, jobs, workers, scheduler, progress, model)
    simulated = time.perf_counter() - start
    ens = [load_ensemble(p, d, f, observe) for d, _, _, p in jobs[: len(grid)]]
    if synthetic_delta is not None:
        exps = synthetic_experiments(jobs[-1][3], synthetic_delta, f, observe)
    else:
        exps = [observed_experiment(record, cfg, ens[0].time, f, observed_window, observe)]
    scales = block_scales([e.observations for e in ens], len(observe))
    inverse = np.repeat(1.0 / scales, f.size)
    for e in ens:
        e.observations, e.deterministic, e.scales = (e.observations * inverse,
                                                     e.deterministic * inverse, scales)
    for x in exps:
        x.observation = x.observation * inverse
    ident = identify(ens, exps, frequencies=f, seed=seed, **options)
    sim = cfg.simulation
    ident.summary.update({
        "model": model,
        "observation": {"quantity": ",".join(observe), "quantities": list(observe),
                        "units": observation_units(observe),
                        "scales": None if len(observe) == 1 else dict(zip(
                            observe, scales.tolist(), strict=True)),
                        "scale_units": {q: observation_units((q,)) for q in observe},
                        "scale": "sqrt of the mean over the candidates of each quantity's "
                                 "total variance tr C_q" if len(observe) > 1 else "none",
                        "window_s": sim.window,
                        "t_end_s": sim.t_end, "sampling_s": sim.output_interval,
                        "band_hz": [float(f[0]), float(f[-1])], "n_omega": int(f.size),
                        "mean_removed": True},
        "samples": samples, "seed": seed,
        "experiment_seed": None if synthetic_delta is None else jobs[-1][2],
        "synthetic_delta": synthetic_delta, "simulation_time_s": simulated})
    return ident
