"""Identification of the bit-rock uncertainty level δ (Sections 4.5-4.6, Eqs. 4-20 to 4-34)
for the axial-torsional model and the full 3D model (``model="full"``, as in Section 4.6).

Pipeline: one resumable Monte Carlo store per candidate δ and the experiments
(:mod:`drillstring.identification.ensembles`); the observation (4-20), the modulus of the
Fourier transform of the bit speed over the window, on n_ω frequencies of the band (or of
several stored quantities, concatenated and scaled: :mod:`drillstring.identification.observation`);
per δ the PCA reduction (4-24 to 4-31) and the likelihood (4-33) of each experiment
(:mod:`drillstring.identification.likelihood`); the trial-method optimum (4-34), a bootstrap
band, a posterior over the grid tempered as calibrated on held-out ensemble members, and its
credible interval.  Experiments are synthetic (realisations of the model at a known δ_true
from a root seed independent of the ensembles') or measured
(:mod:`drillstring.identification.records`).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray
from threadpoolctl import threadpool_limits

from drillstring.config import Config, ConfigError
from drillstring.identification import likelihood as lk
from drillstring.identification.ensembles import (
    BAND,
    EPSILON,
    EXPERIMENT_SEED_OFFSET,
    N_OMEGA,
    Ensemble,
    Experiment,
    compute_stores,
    ensemble_store,
    experiment_store,
    frequency_grid,
    load_ensemble,
    observed_experiment,
    synthetic_experiments,
)
from drillstring.identification.observation import (
    DEFAULT_QUANTITIES,
    block_scales,
    observation_units,
)

__all__ = ["Identification", "identify", "required_samples", "run"]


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
             frequencies: NDArray | None = None, joint: bool = False) -> Identification:
    """Maximum likelihood (4-34) over the candidate grid for every experiment, with the
    bootstrap band, the calibrated posterior and its HPD credible interval.

    N_red = min(max_δ N_ε(δ), cap) for all δ (cap: :func:`likelihood.component_cap` of the
    smallest ensemble), unless ``n_red`` is given; L is also reported without the cap (N_ε,
    "uncapped") and as printed in the thesis (``log_likelihood_thesis``).  Runs with one BLAS
    thread (hundreds of small SVDs: threads only contend).

    ``joint``: the experiments are independent records of one well (:mod:`drillstring.
    identification.joint`): the headline estimate (``log_likelihood``, ``delta_opt``,
    ``posterior``, ``credible_interval``) is then their joint one, also under ``joint`` with
    its temperature τ_K; with one experiment it equals the single-record estimate exactly."""
    with threadpool_limits(limits=1):
        return _identify(ensembles, experiments, epsilon, n_red, cap, kind, bootstrap, folds,
                         level, refine, prior, seed, frequencies, joint)


def _joint(L, boot, L_cv_n, truth, grid, level, prior, seed, experiments, bootstrap) -> dict:
    """The joint estimate of the experiments (``summary["joint"]``)."""
    from drillstring.identification import joint as jt

    tau, cov, raw, groups = jt.joint_temperature(L_cv_n, truth, grid, level, len(experiments),
                                                 np.random.default_rng(seed + 1))
    est = jt.joint_estimate(L, grid, tau, level, prior, boot if bootstrap else None)
    truths = {x.delta_true for x in experiments}
    est.update({"labels": [x.label for x in experiments],
                "delta_true": truths.pop() if len(truths) == 1 else None,
                "calibration": {"groups": groups, "coverage": cov,
                                "coverage_untempered": raw}})
    return est


def _identify(ensembles, experiments, epsilon, n_red, cap, kind, bootstrap, folds, level,
              refine, prior, seed, frequencies, joint=False) -> Identification:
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
                              "cross-validation folds): more realisations per δ are needed")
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
                          "realisations): more realisations per δ or fewer components are "
                          "needed")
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
    both = _joint(L, boot, L_cv[:, :, n_use - 1], truth, grid, level, prior, seed,
                  experiments, bootstrap) if joint else None
    summary = {"model": "axial-torsional", "delta_grid": grid.tolist(),
               **{key: (per[0] if both is None else both)[key]
                  for key in ("log_likelihood", "delta_opt", "posterior", "credible_interval")},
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
    if both is not None:
        summary["joint"] = both
    f = np.array([]) if frequencies is None else np.asarray(frequencies)
    return Identification(summary, ensembles, experiments, reds, f, boot, L,
                          np.array(posts), {"L": L_cv, "truth": truth, "table": table})


def run(cfg: Config, deltas: list[float], samples: int, seed: int, directory: str | Path, *,
        synthetic_delta: float | None = None, experiments: int = 1,
        experiment_seed: int | None = None,
        observed: str | Path | Sequence[str | Path] | None = None,
        observed_window: tuple[float, float] | None = None, band: tuple[float, float] = BAND,
        n_omega: int = N_OMEGA, workers: int | None = None, scheduler: str | None = None,
        progress: Callable[[str, int, int], None] | None = None,
        model: str = "axial-torsional", observe: tuple[str, ...] = DEFAULT_QUANTITIES,
        warnings: Sequence[str] = (), **options) -> Identification:
    """End to end: the ensembles' stores under ``directory`` (created or resumed), the
    experiment(s), and :func:`identify` (``options``: its keyword arguments).  ``cfg`` already
    holds the run length and window (:func:`identification_config`; ``RUN_DEFAULTS[model]``
    are the defaults).  ``model``: 'axial-torsional' or 'full' (the ensembles and synthetic
    experiments are Monte Carlo stores of that model; a full 250 s realisation costs ~40-90 s
    on one core, see docs/identification.md).  ``observe``: the observed quantities
    (:mod:`drillstring.identification.observation`; default the bit speed alone, the thesis'
    choice).  ``observed``: one record or several (independent realisations of the random
    bit-rock law: their joint estimate, ``options["joint"]`` implied).  ``warnings``: the
    warnings of the checks before the run, recorded in every store (its ``warnings``
    attribute)."""
    observe = tuple(observe)
    paths = [] if observed is None else [observed] if isinstance(observed, str | Path) \
        else list(observed)
    if len(paths) > 1:
        options["joint"] = True
    grid = sorted({round(float(d), 12) for d in deltas})
    if len(grid) < 2 or grid[0] <= 0.0:
        raise ConfigError(f"deltas = {list(deltas)} holds fewer than two positive candidates",
                          parameter="deltas")
    if (synthetic_delta is None) == (not paths):
        raise ConfigError("identify: give exactly one of synthetic_delta (synthetic "
                          "experiments) and observed (a measured record)")
    from drillstring.identification.records import read_observed
    from drillstring.stochastic.random_matrices import dispersion_bound, valid_dispersion

    # every input error before the ensembles, which take minutes to hours: the dispersions of
    # the 2 x 2 germ (4-16) and the measured file
    for name, values in (("deltas", grid), ("synthetic_delta", [synthetic_delta])):
        bad = [d for d in values if d is not None and not valid_dispersion(d, 2)]
        if bad:
            what = f"deltas: {bad} lie" if name == "deltas" else f"synthetic_delta = {bad[0]} lies"
            raise ConfigError(f"{what} outside [0, {dispersion_bound(2):.4f}) (the SE+ germ of "
                              "the bit-rock law, dimension 2: delta < sqrt(3/7))",
                              parameter=name)
    records = [read_observed(p, observe) for p in paths]
    need = required_samples(int(options.get("folds", 5)))
    if samples < need:
        raise ConfigError(f"samples = {samples} realisations per δ; at least {need} per δ are "
                          f"needed (covariance (4-24) and KDE from >= {lk.MIN_SAMPLES} in each "
                          "cross-validation fold)", parameter="samples")
    f = frequency_grid(band, n_omega)
    jobs = [(d, samples, seed, ensemble_store(directory, d, samples, seed, model))
            for d in grid]
    if synthetic_delta is not None:
        es = seed + EXPERIMENT_SEED_OFFSET if experiment_seed is None else int(experiment_seed)
        if es == seed:
            raise ConfigError(f"experiment_seed = {es} is the ensembles' seed; the synthetic "
                              "experiments must be independent of the ensembles",
                              parameter="experiment_seed")
        jobs.append((float(synthetic_delta), experiments, es,
                     experiment_store(directory, synthetic_delta, experiments, es, model)))
    start = time.perf_counter()
    loaded: dict[int, Ensemble] = {}

    def store_done(k: int, _counts: dict) -> None:
        # each candidate's observations (4-20) as soon as its store is complete, while the
        # workers compute the next stores, not one after another once the pool is idle
        if k < len(grid):
            d, _, _, p = jobs[k]
            loaded[k] = load_ensemble(p, d, f, observe)

    compute_stores(cfg, jobs, workers, scheduler, progress, model, warnings, store_done)
    simulated = time.perf_counter() - start
    ens = [loaded[k] if k in loaded else load_ensemble(p, d, f, observe)
           for k, (d, _, _, p) in enumerate(jobs[: len(grid)])]
    if synthetic_delta is not None:
        exps = synthetic_experiments(jobs[-1][3], synthetic_delta, f, observe)
    else:
        exps = [observed_experiment(r, cfg, ens[0].time, f, observed_window, observe)
                for r in records]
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
