"""Identification of the bit-rock uncertainty level δ by maximum likelihood (Sections 4.5-4.6,
Eqs. 4-20 to 4-34): ``drillstring identify``.

One resumable Monte Carlo store per candidate δ (and one for synthetic experiments), the
observation (4-20), the PCA reduction (4-24 to 4-31), the likelihood (4-33) and its optimum
(4-34), a bootstrap band, and a posterior over the grid tempered as calibrated on held-out
ensemble members; see :mod:`drillstring.identification.estimator`.

>>> import tempfile
>>> import drillstring as dst
>>> ident = dst.identify(synthetic_delta=0.06, deltas=[0.03, 0.09], samples=13, t_end=6.0,
...                      window=(2.0, 6.0), bootstrap=3, workers=1,
...                      ensembles=tempfile.mkdtemp())
>>> ident.delta_opt in ident.delta_grid, ident.experiments[0].delta_true
(True, 0.06)
>>> lo, hi = ident.credible_interval
>>> 0.03 <= lo <= hi <= 0.09, ident.n_red, ident.calibration.by_n_red.n_red[:3].tolist()
(True, 1, [1, 2, 3])
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray

from drillstring.api.identification_records import (
    Calibration,
    EnsembleSummary,
    ExperimentResult,
    IdentificationData,
    JointEstimate,
    Observation,
    OverExperiments,
)
from drillstring.api.records import Record, call_text, write_folder
from drillstring.api.result import Provenance
from drillstring.api.stochastic import default_config, operating_point
from drillstring.config import Config, ConfigError

__all__ = ["IdentificationResult", "identify"]

PRIORS = ("uniform", "log-uniform")


class IdentificationResult(Record):
    """The identification of δ (:func:`identify`).

    Attributes
    ----------
    model : 'axial-torsional' or 'full'.
    delta_grid : the candidates δ.
    log_likelihood, delta_opt, posterior, credible_interval : those of the first experiment
        (``experiments[0]``).
    n_red : components used for every δ; ``n_red_epsilon``: max_δ N_ε(δ); ``n_red_cap``: the
        cap; ``n_red_uncapped``: min(N_ε, rank).
    epsilon : accuracy of the reduction (4-30).
    likelihood : 'density' or 'thesis' (4-33 as printed).
    level : probability of the credible sets; ``credible_set`` how they are chosen.
    prior : 'uniform' or 'log-uniform'.
    temperature : the calibrated tempering τ of the posterior 10^(L/τ).
    bandwidth : the kernel density estimate's bandwidth rule.
    calibration : :class:`Calibration`.
    bootstrap_replicates : B.
    ensembles : :class:`EnsembleSummary` per candidate.
    experiments : :class:`ExperimentResult` per experiment.
    identification_time_s : wall time of the statistics, s.
    over_experiments : :class:`OverExperiments` (several experiments; else None).
    joint : :class:`JointEstimate` (``joint=True`` or several records; else None); the
        headline ``log_likelihood``, ``delta_opt``, ``posterior`` and ``credible_interval``
        are then its own.
    observation : :class:`Observation`.
    samples, seed : realisations per candidate and the ensembles' root seed.
    experiment_seed, synthetic_delta : the synthetic experiments' root seed and δ_true (None
        for a measured record).
    simulation_time_s : wall time of the Monte Carlo stores, s.
    config : the configuration (with the run length and window of the identification).
    data : :class:`IdentificationData`, the arrays of the figures.

    ``to_json()`` is ``identification.json`` (what ``drillstring identify --json`` prints);
    ``plot(out_dir)`` writes the command's figures, ``save(out_dir)`` its run folder.
    """

    model: str
    delta_grid: NDArray
    log_likelihood: NDArray
    delta_opt: float
    posterior: NDArray
    credible_interval: list[float]
    n_red: int
    n_red_epsilon: int
    n_red_cap: int
    n_red_uncapped: int
    epsilon: float
    likelihood: str
    level: float
    credible_set: str
    prior: str
    temperature: float
    bandwidth: str
    calibration: Calibration
    bootstrap_replicates: int
    ensembles: list[EnsembleSummary]
    experiments: list[ExperimentResult]
    identification_time_s: float
    over_experiments: OverExperiments | None = None
    joint: JointEstimate | None = None
    observation: Observation
    samples: int
    seed: int
    experiment_seed: int | None
    synthetic_delta: float | None
    simulation_time_s: float
    config: Config
    data: IdentificationData
    _records: ClassVar = {"calibration": Calibration, "ensembles": EnsembleSummary,
                          "experiments": ExperimentResult, "over_experiments": OverExperiments,
                          "joint": JointEstimate,
                          "observation": Observation}
    _arrays = frozenset({"delta_grid", "log_likelihood", "posterior"})
    _extra = frozenset({"config", "data"})
    _shown = ("model", "delta_grid", "delta_opt", "credible_interval", "n_red", "temperature")

    def plot(self, out_dir: str | Path) -> list[Path]:
        """Figures of Section 4.6 (Figs 4.13-4.15) into ``out_dir``: convergence and PCA
        error per δ, the effect of N_red, L(δ) with its bootstrap band and the posterior, the
        intervals per experiment (several), realisations and CoV at δ_opt, and the spectrum
        envelope at δ_opt (:func:`drillstring.output.plots.plot_identification`)."""
        from drillstring.output.plots import plot_identification

        return plot_identification(self, out_dir)

    def save(self, out_dir: str | Path, *, plot: bool = True, report: bool = False,
             provenance: Provenance | None = None) -> list[Path]:
        """Write the run folder of ``drillstring identify --out DIR``: ``identification.json``,
        the figures, ``run.json`` and ``config.toml``, and with ``report`` ``report.html``;
        returns the paths written."""
        return write_folder(self, out_dir, "identification.json", plot=plot, report=report,
                            provenance=provenance, model=self.model,
                            defaults="thesis" if self.model == "full" else "axial-torsional",
                            seed=self.seed, extra=self._run_extra)


def _grid(deltas: str | Sequence[float]) -> list[float]:
    from drillstring.studies.optimize import parse_grid

    values = parse_grid(deltas, "deltas") if isinstance(deltas, str) else list(deltas)
    return sorted({round(float(d), 12) for d in values})


def identify(config: Config | None = None, *, ensembles: str | Path,
             model: str = "axial-torsional", rpm: float | None = None, fc: float | None = None,
             synthetic_delta: float | None = None,
             observed: str | Path | Sequence[str | Path] | None = None,
             observe: str | Sequence[str] = "bit_speed",
             observed_window: tuple[float, float] | None = None,
             deltas: str | Sequence[float] = "0.01:0.10:0.01", samples: int = 150,
             experiments: int = 1, seed: int = 0, experiment_seed: int | None = None,
             t_end: float | None = None, window: tuple[float, float] | None = None,
             band: tuple[float, float] = (0.0, 1.5), n_omega: int = 250, epsilon: float = 1e-4,
             n_red: int | None = None, n_red_cap: int | None = None,
             likelihood: str = "density", bootstrap: int = 100, level: float = 0.9,
             prior: str = "uniform", refine: bool = False, joint: bool = False,
             workers: int | None = None,
             scheduler: str | None = None,
             progress: Callable[[str, int, int], None] | None = None) -> IdentificationResult:
    """Identify the dispersion δ of the bit-rock law (4-16) by maximum likelihood (4-34) from
    synthetic experiments (``synthetic_delta``) or a measured record (``observed``).

    Parameters
    ----------
    config : the deterministic case (default: Table 4.1 for the axial-torsional model, the
        thesis case for ``model="full"``); its run length and window are replaced by
        ``t_end`` and ``window``.
    ensembles : folder of the per-δ Monte Carlo stores (created, or reused and resumed).
    model : 'axial-torsional' or 'full' (Section 4.6).
    rpm, fc : top speed (RPM) and static bit force f_c (N), if not the configuration's.
    synthetic_delta : δ_true of synthetic experiments (realisations of the model from a seed
        independent of the ensembles').
    observed : a measured record instead, or several: CSV (``time [s],bit_speed [rpm]``, a
        column per observed quantity) or NetCDF (:mod:`drillstring.post.records`).  Several
        records are independent realisations of the random bit-rock law: one joint
        posterior (``joint`` implied).
    observe : observed quantities among bit_speed, rop, weight_on_bit, torque_on_bit
        ("a,b" or a sequence; default the bit speed, the thesis' choice).
    observed_window : (t0, t1) of the record to use, s (default the model's window; it must
        last as long).
    deltas : candidates: 'START:STOP:STEP', 'a,b,c' or a sequence.
    samples : realisations per candidate.
    experiments : number of synthetic experiments.
    seed : root seed of the ensembles and of the bootstrap.
    experiment_seed : root seed of the synthetic experiments (default seed + 2**32).
    t_end, window : simulated time and observation window (t_i, t_f), s (default 160 and
        (60, 160); 250 and (150, 250) for the full model).
    band, n_omega : frequency band (Hz) and number of frequencies in it.
    epsilon : accuracy of the reduction (4-30).
    n_red : components for every δ (default min(N_ε, n_red_cap)).
    n_red_cap : cap of N_red (default samples // 20).
    likelihood : 'density' (of the reduced coordinates) or 'thesis' (4-33 as printed).
    bootstrap : bootstrap replicates of L (0: none).
    level : probability of the HPD credible interval.
    prior : 'uniform' or 'log-uniform' over the candidates.
    refine : refine δ_opt by a local parabola through the grid optimum.
    joint : the experiments (synthetic or observed) are independent records of one δ: the
        headline estimate is their joint one (product of their likelihoods, tempering τ_K
        calibrated on groups of K held-out realisations; ``IdentificationResult.joint``).
        With one experiment it equals the single-record estimate exactly.
    workers, scheduler : local worker processes (default one per core; 1: in this process) or
        an existing Dask scheduler.
    progress : called as ``progress(store_name, done, total)`` while the stores fill.

    Returns
    -------
    IdentificationResult
    """
    from drillstring.identification import ensembles as ens
    from drillstring.identification import estimator
    from drillstring.identification.observation import parse_quantities

    values, started = dict(locals()), time.time()
    paths = [] if observed is None else [observed] if isinstance(observed, str | Path) \
        else list(observed)
    if paths and experiments != 1:
        raise ConfigError(f"experiments = {experiments} needs synthetic experiments: a "
                          "measured record is one experiment", parameter="experiments")
    if prior not in PRIORS:
        raise ConfigError(f"prior = {prior!r} is not one of {', '.join(PRIORS)}",
                          parameter="prior")
    quantities = parse_quantities(observe)
    default_t_end, default_window = ens.RUN_DEFAULTS[model] if model in ens.RUN_DEFAULTS \
        else (None, None)
    base = operating_point(default_config(model) if config is None else config, rpm, fc)
    cfg = ens.identification_config(base, default_t_end if t_end is None else t_end,
                                    default_window if window is None else window)
    grid = _grid(deltas)
    ident = estimator.run(
        cfg, grid, samples, seed, ensembles, synthetic_delta=synthetic_delta,
        experiments=experiments, experiment_seed=experiment_seed, observed=paths or None,
        observed_window=observed_window, band=band, n_omega=n_omega, workers=workers,
        scheduler=scheduler, progress=progress, epsilon=epsilon, n_red=n_red, cap=n_red_cap,
        kind=likelihood, bootstrap=bootstrap, level=level, refine=refine, joint=joint,
        prior=None if prior == "uniform" else 1.0 / np.array(grid), model=model,
        observe=quantities)
    summary = {**ident.summary, "prior": prior}
    data = IdentificationData(ident.frequencies, ident.ensembles, ident.experiments,
                              ident.reductions, ident.bootstrap, ident.log_likelihood,
                              ident.posteriors, {"L": ident.cv["L"], "truth": ident.cv["truth"]})
    extra = {"synthetic_delta": synthetic_delta, "experiment_seed": experiment_seed,
             "observed": None if not paths else str(paths[0]) if len(paths) == 1
             else [str(p) for p in paths], "samples": samples,
             "deltas": grid, "observe": list(quantities)}
    return IdentificationResult.from_dict(
        summary, config=cfg, data=data, _run_extra=extra, _provenance=Provenance.of_call(
            "identify", call_text(identify, config is not None, values), started))
