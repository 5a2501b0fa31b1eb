"""Identification from several records: one posterior of δ from K independent experiments.

Each record (bit run, stand, well) is an independent realisation of the random bit-rock law
(4-15): its germ G is drawn afresh, so the records' observations w_1 .. w_K are independent
given δ and the joint likelihood is the product of the per-record likelihoods (4-33),

    L_joint(δ) = log10 p(w_1, .., w_K | δ) = Σ_k L_k(δ),

with the same ensembles, reduction and kernel density for every record.  The posterior is
tempered as the single-record one (:func:`drillstring.identification.likelihood.
calibrate_temperature`), but with τ_K calibrated on *groups of K* held-out pseudo-experiments
of the same δ (their cross-validated L summed): the kernel density's overconfidence adds up
over the records, so τ_1 would not hold the coverage for K > 1.  With K = 1 every step is the
single-record one, exactly.

Pure functions on arrays (log10 likelihoods, shape (K, n_δ)).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from drillstring.config import ConfigError
from drillstring.identification import likelihood as lk

__all__ = ["disjoint_groups", "grouped_pseudo_experiments", "joint_estimate",
           "joint_temperature"]


def disjoint_groups(n: int, size: int) -> list[NDArray]:
    """Indices 0 .. n−1 in consecutive disjoint groups of ``size`` (the last partial group
    dropped): the repeated joint experiments of a study."""
    if size < 1:
        raise ConfigError(f"group size = {size} must be >= 1", parameter="experiments")
    return [np.arange(k, k + size) for k in range(0, n - size + 1, size)]


def grouped_pseudo_experiments(L_cv: NDArray, truth: NDArray, size: int,
                               rng: np.random.Generator) -> tuple[NDArray, NDArray]:
    """Held-out pseudo-experiments (rows of L_cv, shape (m, n_δ); truth[i] the index of row
    i's δ) summed in disjoint random groups of ``size`` rows of the same δ.  Returns
    (L, truth) of the groups; ``size`` = 1 returns the inputs unchanged."""
    if size == 1:
        return L_cv, truth
    rows, labels = [], []
    for j in np.unique(truth):
        members = rng.permutation(np.flatnonzero(truth == j))
        for group in disjoint_groups(members.size, size):
            rows.append(L_cv[members[group]].sum(axis=0))
            labels.append(j)
    if not rows:
        raise ConfigError(f"joint identification of {size} records: fewer held-out "
                          f"realisations per δ than {size}; more realisations per δ are "
                          "needed", parameter="experiments")
    return np.array(rows), np.array(labels)


def joint_temperature(L_cv: NDArray, truth: NDArray, grid: ArrayLike, level: float,
                      size: int, rng: np.random.Generator) -> tuple[float, float, float, int]:
    """τ_K: the smallest tempering for which the level-HPD sets of groups of ``size`` held-out
    pseudo-experiments contain their δ at least ``level`` of the time.  Returns (τ_K,
    coverage at τ_K, coverage at τ = 1, number of groups)."""
    L, t = grouped_pseudo_experiments(L_cv, truth, size, rng)
    tau, cov, raw = lk.calibrate_temperature(L, t, grid, level)
    return tau, cov, raw, int(t.size)


def joint_estimate(L: NDArray, grid: ArrayLike, tau: float, level: float,
                   prior: ArrayLike | None = None, bootstrap: NDArray | None = None) -> dict:
    """The joint estimate of the records L (shape (K, n_δ), log10): Σ_k L_k, δ_opt (4-34),
    the posterior ∝ prior 10^(Σ L_k / τ), its HPD interval and, given the bootstrap
    replicates (B, K, n_δ), the bootstrap std of Σ_k L_k."""
    g = np.asarray(grid, dtype=float)
    total = np.asarray(L, dtype=float).sum(axis=0)
    post = lk.posterior(total / tau, prior)
    lo, hi, mass = lk.credible_interval(g, post, level)
    std = (np.zeros_like(g) if bootstrap is None or len(bootstrap) < 2
           else bootstrap.sum(axis=1).std(axis=0, ddof=1))
    return {"records": int(np.shape(L)[0]), "log_likelihood": total.tolist(),
            "log_likelihood_std": std.tolist(), "delta_opt": float(g[np.argmax(total)]),
            "posterior": post.tolist(), "credible_interval": [lo, hi], "credible_mass": mass,
            "temperature": float(tau)}
