"""The parts of an identification's result
(:class:`~drillstring.api.identification.IdentificationResult`): the records of its JSON
(the effect of N_red, the calibration of the tempering, each candidate's ensemble, each
experiment, the joint estimate, the observation) and the arrays its figures draw
(:class:`IdentificationData`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from numpy.typing import NDArray

from drillstring.api.records import Record

__all__ = ["Calibration", "CapEffect", "EnsembleSummary", "ExperimentResult", "GermOracle",
           "IdentificationData", "JointCalibration", "JointEstimate", "Observation",
           "OverExperiments"]


class CapEffect(Record):
    """The effect of N_red on held-out pseudo-experiments, one entry per N_red = 1, 2, ...

    Attributes
    ----------
    n_red : the numbers of components.
    coverage_untempered : coverage of the HPD interval without tempering (τ = 1).
    temperature : the calibrated tempering τ.
    log_score : mean log10 posterior of the true δ (a uniform prior gives -log10 n_δ).
    mean_abs_error : mean |δ_opt - δ_true|.
    """

    n_red: NDArray
    coverage_untempered: NDArray
    temperature: NDArray
    log_score: NDArray
    mean_abs_error: NDArray
    _arrays = frozenset({"n_red", "coverage_untempered", "temperature", "log_score",
                         "mean_abs_error"})


class Calibration(Record):
    """The calibration of the tempering on held-out ensemble members (cross-validation).

    Attributes
    ----------
    folds : cross-validation folds.
    pseudo_experiments : held-out realisations scored.
    coverage, coverage_untempered : coverage of the ``level`` HPD interval with the
        calibrated τ, and with τ = 1.
    temperature_uncapped : τ calibrated for the uncapped N_red.
    by_n_red : :class:`CapEffect`, the table against N_red.
    """

    folds: int
    pseudo_experiments: int
    coverage: float
    coverage_untempered: float
    temperature_uncapped: float
    by_n_red: CapEffect
    _records: ClassVar = {"by_n_red": CapEffect}


class EnsembleSummary(Record):
    """One candidate's ensemble.

    Attributes
    ----------
    delta : the candidate δ.
    store : its Monte Carlo store.
    n_requested, n_used : realisations asked for and used (complete records).
    n_not_advancing : used realisations recorded as failed only because the bit did not advance.
    n_epsilon : N_ε(δ), components reaching the accuracy ε (4-30).
    error_at_n_red : PCA reconstruction error at the N_red used.
    """

    delta: float
    store: str
    n_requested: int
    n_used: int
    n_not_advancing: int
    n_epsilon: int
    error_at_n_red: float


class GermOracle(Record):
    """What the experiment's own germ [G_b] allows (synthetic experiments): the likelihood of
    δ given the germ itself, and given its off-diagonal entry G_12 alone (the bound of what the
    spectrum can carry), each with its optimum and credible interval."""

    log_likelihood: list[float]
    delta_opt: float
    credible_interval: list[float]
    offdiagonal_log_likelihood: list[float]
    offdiagonal_delta_opt: float
    offdiagonal_credible_interval: list[float]


class ExperimentResult(Record):
    """The identification from one experiment.

    Attributes
    ----------
    label : 'synthetic <index>' or 'observed <file>'.
    delta_true : δ of a synthetic experiment (None for a measured record).
    store, index, seed : where a synthetic experiment comes from (else None).
    file, units, assumed_units, record_window_s, mean_speed_over_top_speed : a measured
        record: its file, the units of its columns, the units assumed where the header gave
        none, the part used (s), and its mean bit speed over the top speed (else None).
    log_likelihood : L_red(δ) on the grid (4-33, log10), with ``log_likelihood_std``,
        ``log_likelihood_p05`` and ``log_likelihood_p95`` over the bootstrap replicates and
        ``bootstrap_argmax_frequency`` (how often each δ is the bootstrap optimum).
    delta_opt : the optimum (4-34).
    posterior, credible_interval, credible_mass : the tempered posterior on the grid, its HPD
        set at ``level`` and that set's mass.
    log_likelihood_uncapped, delta_opt_uncapped, credible_interval_uncapped_untempered : the
        same with N_red = N_ε (no cap) and no tempering.
    log_likelihood_thesis, delta_opt_thesis : (4-33) as printed.
    delta_opt_refined : the optimum refined by a local parabola (with ``refine``).
    germ_oracle : :class:`GermOracle` (synthetic experiments).
    """

    label: str
    delta_true: float | None
    store: str | None = None
    index: int | None = None
    seed: int | None = None
    file: str | None = None
    units: dict[str, str] | None = None
    assumed_units: list[str] | None = None
    record_window_s: list[float] | None = None
    mean_speed_over_top_speed: float | None = None
    log_likelihood: NDArray
    log_likelihood_std: NDArray
    log_likelihood_p05: NDArray
    log_likelihood_p95: NDArray
    bootstrap_argmax_frequency: NDArray
    delta_opt: float
    posterior: NDArray
    credible_interval: list[float]
    credible_mass: float
    log_likelihood_uncapped: NDArray
    delta_opt_uncapped: float
    credible_interval_uncapped_untempered: list[float]
    log_likelihood_thesis: NDArray
    delta_opt_thesis: float
    delta_opt_refined: float | None = None
    germ_oracle: GermOracle | None = None
    _records: ClassVar = {"germ_oracle": GermOracle}
    _arrays = frozenset({"log_likelihood", "log_likelihood_std", "log_likelihood_p05",
                         "log_likelihood_p95", "bootstrap_argmax_frequency", "posterior",
                         "log_likelihood_uncapped", "log_likelihood_thesis"})
    _shown = ("label", "delta_true", "delta_opt", "credible_interval")


class OverExperiments(Record):
    """Over several experiments: each δ_opt, how many credible intervals contain δ_true and
    how many exclude δ <= 0.02, of ``count``."""

    delta_opt: list[float]
    contains_delta_true: int
    excludes_delta_le_0_02: int
    count: int
    _keys: ClassVar = {"excludes_delta_le_0_02": "excludes_delta_le_0.02"}


class JointCalibration(Record):
    """The tempering τ_K of a joint estimate: calibrated on ``groups`` disjoint groups of K
    held-out pseudo-experiments of the same δ; the coverage of their HPD sets at τ_K and at
    τ = 1."""

    groups: int
    coverage: float
    coverage_untempered: float


class JointEstimate(Record):
    """One estimate from K independent records (:mod:`drillstring.identification.joint`).

    Attributes
    ----------
    records : K.
    log_likelihood : Σ_k L_k(δ), log10, per candidate; ``log_likelihood_std`` its bootstrap
        std.
    delta_opt : its maximiser (4-34) on the grid.
    posterior, credible_interval, credible_mass : the posterior ∝ prior 10^(Σ L_k / τ_K) and
        its HPD interval.
    temperature : τ_K (``calibration``).
    labels : the records' labels; ``delta_true`` their common δ_true (synthetic).
    """

    records: int
    log_likelihood: NDArray
    log_likelihood_std: NDArray
    delta_opt: float
    posterior: NDArray
    credible_interval: list[float]
    credible_mass: float
    temperature: float
    labels: list[str]
    delta_true: float | None
    calibration: JointCalibration
    _records: ClassVar = {"calibration": JointCalibration}
    _arrays = frozenset({"log_likelihood", "log_likelihood_std", "posterior"})


class Observation(Record):
    """What was observed and how (4-20).

    Attributes
    ----------
    quantity : the observed quantities, comma-separated; ``quantities``: as a list.
    units : units of the observation vector.
    scales : quantity -> its scale s_q (several quantities; None for one), in ``scale_units``;
        ``scale`` says how it is chosen.
    window_s, t_end_s, sampling_s : the window, the simulated time and the output interval, s.
    band_hz, n_omega : the frequency band and the number of frequencies in it.
    mean_removed : the mean is removed before the transform.
    """

    quantity: str
    quantities: list[str]
    units: str
    scales: dict[str, float] | None
    scale_units: dict[str, str]
    scale: str
    window_s: list[float]
    t_end_s: float
    sampling_s: float
    band_hz: list[float]
    n_omega: int
    mean_removed: bool


@dataclass
class IdentificationData:
    """The arrays behind an identification (what the figures draw; not part of the JSON).

    Attributes
    ----------
    frequencies : ω_1 .. ω_nω, Hz.
    ensembles : the candidates' :class:`~drillstring.identification.ensembles.Ensemble`
        (observations (n, m n_ω), deterministic observation, conv(n_s), a few bit-speed
        realisations and the CoV of the bit speed over the window).
    experiments : the :class:`~drillstring.identification.ensembles.Experiment` s.
    reductions : the PCA :class:`~drillstring.identification.likelihood.Reduction` per δ.
    bootstrap : bootstrap replicates of L, (B, K, n_δ).
    log_likelihood, posteriors : L and the posterior of every experiment, (K, n_δ).
    cross_validation : the held-out terms ``L`` (pseudo-experiments, n_δ, N) and ``truth``
        (index of each pseudo-experiment's δ).
    """

    frequencies: NDArray
    ensembles: list
    experiments: list
    reductions: list
    bootstrap: NDArray
    log_likelihood: NDArray
    posteriors: NDArray
    cross_validation: dict
