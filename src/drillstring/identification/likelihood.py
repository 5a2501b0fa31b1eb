"""Statistical reduction and likelihood of the identification (Sections 4.5.1-4.5.2,
Eqs. 4-24 to 4-34, Appendix H): pure functions on arrays of observations.

Readings chosen here (docs/identification.md):

- (4-30) prints "arg max N such that 1 - Σλ/tr C <= ε"; the largest such N is always n_ω, so
  N_red is read as the *smallest* N that reaches the accuracy ε.
- ``kind="density"`` (default) scores the experiment by the density of its reduced coordinates
  η_k = <W - M, X_k> = √λ_k y_k, i.e. (4-33) plus -½ Σ log10 λ_k(δ), the Jacobian of (4-27):
  for one Gaussian component this is the likelihood of Appendix H, maximal at σ² = x².
  ``kind="thesis"`` is (4-33) as printed, the density of the standardised y_k; like a
  Gaussian's density of x/σ it grows as the spread grows and is biased towards large δ.
- The product (4-33) treats dependent coordinates as independent (a composite likelihood) and
  its posterior is too narrow; :func:`calibrate_temperature` finds the tempering 10^(L/τ) that
  gives the credible sets their nominal coverage on held-out ensemble members.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import logsumexp

from drillstring.config import ConfigError

__all__ = [
    "MIN_SAMPLES",
    "Reduction",
    "bootstrap_log_likelihood",
    "calibrate_temperature",
    "component_cap",
    "component_terms",
    "credible_interval",
    "cross_validated_terms",
    "gaussian_variance_mle",
    "germ_log_likelihood",
    "germ_offdiagonal_log_likelihood",
    "grid_log_likelihood",
    "hpd_coverage",
    "kde_log10_density",
    "n_red_for_accuracy",
    "posterior",
    "reduce",
    "refine_optimum",
    "silverman_bandwidth",
]

MIN_SAMPLES = 10  # realisations per δ below which neither C(δ) (4-24) nor a KDE is meaningful
PER_COMPONENT = 20  # realisations per retained component (component_cap)
LOG10 = np.log(10.0)
TEMPERATURES = (1.0, 1.25, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0, 15.0, 20.0,
                25.0, 30.0, 40.0, 50.0, 70.0, 100.0)


@dataclass(frozen=True)
class Reduction:
    """Principal component analysis of an ensemble of observations (4-24 to 4-28).

    Attributes
    ----------
    mean : M(δ), shape (n_ω,).
    eigenvalues : every eigenvalue of the sample covariance [C(δ)] (4-24, divisor n - 1), in
        decreasing order, shape (min(n, n_ω),); at most n - 1 of them are non-zero.
    vectors : X_1 .. X_Nred (4-25), orthonormal columns, shape (n_ω, N_red).
    trace : tr[C(δ)].
    n_samples : n, the realisations used.
    """

    mean: NDArray
    eigenvalues: NDArray
    vectors: NDArray
    trace: float
    n_samples: int

    @property
    def n_red(self) -> int:
        return self.vectors.shape[1]

    def error(self) -> NDArray:
        """1 - Σ_{k<=N} λ_k / tr[C] = |||W - W_N|||² / |||W - M|||² (4-29, 4-30) for
        N = 1 .. len(eigenvalues)."""
        return np.maximum(1.0 - np.cumsum(self.eigenvalues) / self.trace, 0.0)

    def project(self, w: ArrayLike) -> NDArray:
        """y_k = <w - M, X_k> / √λ_k (4-27 for the ensemble, 4-31 for an experiment)."""
        lam = self.eigenvalues[: self.n_red]
        return ((np.asarray(w, dtype=float) - self.mean) @ self.vectors) / np.sqrt(lam)


def reduce(W: ArrayLike, n_red: int | None = None) -> Reduction:
    """Mean, covariance (4-24) and eigen-decomposition (4-25) of the rows of ``W`` (n, n_ω),
    keeping ``n_red`` components (default: every strictly positive one).  By the SVD of the
    centred data, (W - M)/√(n - 1) = U S Vᵀ: λ = S², X = V.

    Raises
    ------
    ConfigError : fewer than MIN_SAMPLES rows, no dispersion, or n_red beyond the rank.
    """
    W = np.asarray(W, dtype=float)
    n = W.shape[0]
    if n < MIN_SAMPLES:
        raise ConfigError(f"identification: {n} usable realisations; the covariance (4-24) and "
                          f"the densities of the Y_k need at least {MIN_SAMPLES} per δ")
    mean = W.mean(axis=0)
    _, s, vt = np.linalg.svd((W - mean) / np.sqrt(n - 1), full_matrices=False)
    lam = s**2
    trace = float(lam.sum())
    positive = int(np.sum(lam > 1e-12 * lam[0])) if trace > 0 else 0
    if positive == 0:
        raise ConfigError("identification: the ensemble has no dispersion (δ = 0?)")
    n_red = positive if n_red is None else int(n_red)
    if not 1 <= n_red <= positive:
        raise ConfigError(f"identification: N_red = {n_red} components need at least "
                          f"{n_red + 1} realisations (a covariance of rank >= {n_red}); this "
                          f"ensemble has {n}, rank {positive}")
    return Reduction(mean, lam, vt[:n_red].T.copy(), trace, n)


def n_red_for_accuracy(red: Reduction, epsilon: float) -> int:
    """Smallest N with 1 - Σ_{k<=N} λ_k / tr[C] <= ε (4-30; printed as an arg max, whose largest
    admissible N would always be n_ω)."""
    if not 0.0 < epsilon < 1.0:
        raise ConfigError(f"epsilon = {epsilon} is outside (0, 1)", parameter="epsilon")
    return int(np.argmax(red.error() <= epsilon)) + 1


def component_cap(n_samples: int) -> int:
    """Largest N_red trusted from n realisations: n // 20, at least 1 (20 realisations per
    retained component).  Beyond it the sample eigenvectors are noisy (their held-out
    projections no longer have unit variance) and each extra factor of the product (4-33) adds
    noise, not information; docs/identification.md shows the effect of the cap."""
    return max(1, int(n_samples) // PER_COMPONENT)


def silverman_bandwidth(sample: ArrayLike, std: float | None = None) -> float:
    """Silverman's rule of thumb h = 0.9 min(s, IQR/1.349) n^(-1/5) for a Gaussian kernel
    (s: sample standard deviation, ``std`` when the caller has it; s alone when the IQR
    vanishes)."""
    x = np.asarray(sample, dtype=float)
    s = float(x.std(ddof=1)) if std is None else float(std)
    q75, q25 = np.percentile(x, [75, 25])
    spread = min(s, (q75 - q25) / 1.349) if q75 > q25 else s
    if not spread > 0.0:
        raise ConfigError("identification: a principal coordinate has no spread")
    return 0.9 * spread * x.size ** (-0.2)


def kde_log10_density(sample: ArrayLike, y: ArrayLike, tail_weight: float | None = None
                      ) -> NDArray | float:
    """log10 of the density of a scalar random variable at y, estimated from its sample.

    p(y) = (1 - η) p_KDE(y) + η p_tail(y): a Gaussian-kernel density estimate (bandwidth
    :func:`silverman_bandwidth`) mixed with a Cauchy density of the sample's standard deviation
    (centred on its median), with weight η = 1/(n + 1) by default (the order of the probability
    of falling outside the sample's range).  The Gaussian tails of the KDE alone give a far-out
    y a log-density of order -y²/(2h²) that would swamp every other term of (4-33); with the
    Cauchy part one such y costs only a few decades.
    """
    x = np.asarray(sample, dtype=float)
    yv = np.asarray(y, dtype=float)
    n = x.size
    eta = 1.0 / (n + 1) if tail_weight is None else float(tail_weight)
    scale = float(x.std(ddof=1))
    h = silverman_bandwidth(x, scale)
    z = (yv[..., None] - x) / h
    log_kde = logsumexp(-0.5 * z**2, axis=-1) - np.log(n * h * np.sqrt(2.0 * np.pi))
    log_tail = -np.log(np.pi * scale * (1.0 + ((yv - np.median(x)) / scale) ** 2))
    out = np.logaddexp(np.log1p(-eta) + log_kde, np.log(eta) + log_tail) / LOG10
    return float(out) if out.ndim == 0 else out


def component_terms(red: Reduction, W_ensemble: NDArray, w_exp: ArrayLike,
                    kind: str = "density") -> NDArray:
    """The terms of L_red(δ) (4-33), log10 p_Yk(y_k^exp(δ); δ), k = 1 .. N_red, for one or
    several experiments (rows of ``w_exp``), with the KDE of each Y_k from its ensemble
    projections (4-27) and the experiment's projections (4-31).  ``kind="density"`` subtracts
    ½ log10 λ_k (see the module docstring).  Shape (..., N_red); L is their sum."""
    if kind not in ("density", "thesis"):
        raise ConfigError(f"kind = {kind!r} is neither 'density' nor 'thesis'",
                          parameter="kind")
    y_ens, y = red.project(W_ensemble), red.project(w_exp)
    terms = np.stack([np.asarray(kde_log10_density(y_ens[:, k], y[..., k]))
                      for k in range(red.n_red)], axis=-1)
    if kind == "density":
        terms = terms - 0.5 * np.log10(red.eigenvalues[: red.n_red])
    return terms


def grid_log_likelihood(ensembles: list[NDArray], w_exp: ArrayLike, n_red: int,
                        kind: str = "density") -> NDArray:
    """L_red(δ_j) (4-33) for every ensemble of the grid; shape (..., n_δ) for experiments
    w_exp of shape (..., n_ω)."""
    return np.stack([component_terms(reduce(W, n_red), W, w_exp, kind).sum(axis=-1)
                     for W in ensembles], axis=-1)


def bootstrap_log_likelihood(ensembles: list[NDArray], w_exp: ArrayLike, n_red: int,
                             kind: str = "density", replicates: int = 100,
                             rng: np.random.Generator | None = None) -> NDArray:
    """L_red(δ_j) on ``replicates`` bootstrap resamples (with replacement) of the realisations
    of every ensemble, mean, covariance, PCA and KDE all re-estimated: the Monte Carlo
    uncertainty of L from the finite ensembles.  Shape (replicates, ..., n_δ)."""
    rng = np.random.default_rng(0) if rng is None else rng
    return np.stack([grid_log_likelihood([W[rng.integers(0, len(W), len(W))]
                                          for W in ensembles], w_exp, n_red, kind)
                     for _ in range(replicates)])


def cross_validated_terms(ensembles: list[NDArray], n_max: int, kind: str = "density",
                          folds: int = 5, rng: np.random.Generator | None = None
                          ) -> tuple[NDArray, NDArray]:
    """Pseudo-experiments with a known δ: every ensemble member is scored, as an experiment,
    against ensembles built without its fold (``folds``-fold cross-validation over the members
    of every δ at once).

    Returns
    -------
    (L, truth) : L[i, j, N-1] = L_red(δ_j) of held-out member i with N components
        (N = 1 .. n), shape (m, n_δ, n); truth[i] = index of member i's own δ.  n is n_max,
        or less when a training fold has fewer non-zero eigenvalues (nearly identical
        realisations at small δ make the numerical rank smaller than the fold's size).
    """
    rng = np.random.default_rng(1) if rng is None else rng
    split = [np.array_split(rng.permutation(len(W)), folds) for W in ensembles]
    trains = [[W[np.setdiff1d(np.arange(len(W)), s[k])] for W, s in
               zip(ensembles, split, strict=True)] for k in range(folds)]
    reds = [[reduce(train) for train in fold] for fold in trains]
    n = min(n_max, *(r.n_red for fold in reds for r in fold))
    L_parts, truth = [], []
    for k in range(folds):
        test = np.vstack([W[s[k]] for W, s in zip(ensembles, split, strict=True)])
        truth += [j for j, s in enumerate(split) for _ in s[k]]
        cols = [np.cumsum(component_terms(dataclasses.replace(red, vectors=red.vectors[:, :n]),
                                          train, test, kind), axis=-1)
                for red, train in zip(reds[k], trains[k], strict=True)]
        L_parts.append(np.stack(cols, axis=1))
    return np.concatenate(L_parts), np.asarray(truth)


def hpd_coverage(L: NDArray, truth: NDArray, grid: ArrayLike, level: float,
                 tau: float = 1.0) -> float:
    """Fraction of the pseudo-experiments (rows of L, shape (m, n_δ), log10 likelihoods) whose
    level-HPD interval (:func:`credible_interval`) of the tempered posterior ∝ 10^(L/τ) (uniform
    prior) contains their own δ, grid[truth[i]]."""
    g = np.asarray(grid, dtype=float)
    logp = np.asarray(L, dtype=float) * (LOG10 / tau)
    p = np.exp(logp - logp.max(axis=1, keepdims=True))
    p /= p.sum(axis=1, keepdims=True)
    order = np.argsort(-p, axis=1, kind="stable")
    cum = np.cumsum(np.take_along_axis(p, order, axis=1), axis=1)
    k = np.minimum((cum < level - 1e-12).sum(axis=1) + 1, g.size)
    chosen = np.zeros_like(p, dtype=bool)
    np.put_along_axis(chosen, order, np.arange(g.size)[None, :] < k[:, None], axis=1)
    lo = np.where(chosen, g, np.inf).min(axis=1)
    hi = np.where(chosen, g, -np.inf).max(axis=1)
    t = g[np.asarray(truth)]
    return float(np.mean((lo - 1e-12 <= t) & (t <= hi + 1e-12)))


def calibrate_temperature(L: NDArray, truth: NDArray, grid: ArrayLike, level: float
                          ) -> tuple[float, float, float]:
    """Smallest τ of TEMPERATURES for which the level-HPD intervals of the tempered posteriors
    ∝ 10^(L/τ) of the pseudo-experiments (rows of L) contain their own δ at least ``level`` of
    the time.  Returns (τ, coverage at τ, coverage at τ = 1)."""
    raw = hpd_coverage(L, truth, grid, level, 1.0)
    c = raw
    for tau in TEMPERATURES:
        c = raw if tau == 1.0 else hpd_coverage(L, truth, grid, level, tau)
        if c >= level:
            return tau, c, raw
    return TEMPERATURES[-1], c, raw


def posterior(log10_likelihood: ArrayLike, prior: ArrayLike | None = None) -> NDArray:
    """p(δ_j | w_exp) ∝ prior(δ_j) 10^L(δ_j) on the grid (uniform prior by default)."""
    L = np.asarray(log10_likelihood, dtype=float)
    prior = np.ones_like(L) if prior is None else np.asarray(prior, dtype=float)
    if prior.shape != L.shape or np.any(prior < 0) or not prior.sum() > 0:
        raise ConfigError("prior: needs one non-negative weight per candidate δ, not all zero")
    with np.errstate(divide="ignore"):
        logp = L * LOG10 + np.log(prior)
    p = np.exp(logp - logp.max())
    return p / p.sum()


def credible_interval(grid: ArrayLike, post: ArrayLike, level: float = 0.9
                      ) -> tuple[float, float, float]:
    """Highest-posterior-density set on the grid: the fewest candidates whose posterior mass
    reaches ``level``.  Returns (lo, hi, mass), [lo, hi] the hull of that set."""
    if not 0.0 < level < 1.0:
        raise ConfigError(f"level = {level} is outside (0, 1)", parameter="level")
    g, p = np.asarray(grid, dtype=float), np.asarray(post, dtype=float)
    order = np.argsort(-p, kind="stable")
    k = min(int(np.searchsorted(np.cumsum(p[order]), level - 1e-12)) + 1, g.size)
    chosen = order[:k]
    return float(g[chosen].min()), float(g[chosen].max()), float(p[chosen].sum())


def refine_optimum(grid: ArrayLike, L: ArrayLike, weights: ArrayLike | None = None) -> float:
    """1-D refinement of the trial-method optimum: a weighted least-squares parabola through the
    grid maximum and up to two neighbours on each side (a local smoothing of the noisy L),
    maximised over the two grid cells next to the grid optimum, [δ_(k-1), δ_(k+1)]; the grid
    optimum when the parabola is not concave or the maximum lies on the edge of the grid."""
    g, y = np.asarray(grid, dtype=float), np.asarray(L, dtype=float)
    k = int(np.argmax(y))
    if g.size < 3 or k in (0, g.size - 1):
        return float(g[k])
    sl = slice(max(0, k - 2), min(g.size, k + 3))
    w = None if weights is None else np.asarray(weights, dtype=float)[sl]
    a, b, _ = np.polyfit(g[sl], y[sl], 2, w=w)
    if not a < 0.0:
        return float(g[k])
    return float(np.clip(-b / (2.0 * a), g[k - 1], g[k + 1]))


def gaussian_variance_mle(x: ArrayLike, mean: float | None = None) -> float:
    """Appendix H: maximum-likelihood variance of a Normal sample, Σ (x_i - μ)² / n with the mean
    μ known (H-10), or Σ (x_i - x̄)² / (n - 1) with the estimated mean (H-11, the thesis'
    bias-corrected version)."""
    x = np.asarray(x, dtype=float)
    if mean is not None:
        return float(np.mean((x - mean) ** 2))
    if x.size < 2:
        raise ConfigError("Appendix H: the variance with an estimated mean needs two samples")
    return float(np.sum((x - x.mean()) ** 2) / (x.size - 1))


def germ_log_likelihood(germ: ArrayLike, deltas: ArrayLike) -> NDArray:
    """log10 p_[G](G; δ) of a known random germ [G] of dimension n (4-5, 4-6) for each δ.

    SE+ with E{G} = I and dispersion δ is the Wishart law of ν = (n + 1)/δ² degrees of freedom
    and scale I δ²/(n + 1) (its density ∝ det(G)^((n+1)(1-δ²)/(2δ²)) exp(-(n+1) tr G/(2δ²)));
    se_plus draws it by the Bartlett decomposition.  Applied to the germ [G_b] of a synthetic
    experiment, it is the best identification any observation of that experiment allows.
    """
    from scipy.stats import wishart

    G = np.asarray(germ, dtype=float)
    n = G.shape[0]
    return np.array([wishart(df=(n + 1) / d**2, scale=np.eye(n) * d**2 / (n + 1)).logpdf(G)
                     for d in np.asarray(deltas, dtype=float)]) / LOG10


def germ_offdiagonal_log_likelihood(g12: float, deltas: ArrayLike, n: int = 2) -> NDArray:
    """log10 p(G_12; δ) of the off-diagonal entry of an SE+ germ alone, for each δ.

    G_12 = L_11 L_12 with L_11 = σ √(2 V_1), V_1 ~ Γ((n+1)/(2δ²)), L_12 = σ V_12 Gaussian and
    σ = δ/√(n+1): given V_1 it is centred Gaussian of variance 2 σ⁴ V_1; the density is that
    mixture, integrated over V_1 by adaptive quadrature.  The bit-speed spectrum of the
    axial-torsional model carries G_12 only (docs/identification.md), so this is the best
    identification one such observation allows: Appendix H with a single sample.
    """
    from scipy.integrate import quad
    from scipy.stats import gamma

    out = []
    for d in np.asarray(deltas, dtype=float):
        a, s2 = (n + 1) / (2.0 * d**2), d**2 / (n + 1)
        law = gamma(a)
        lo, hi = law.ppf(1e-12), law.ppf(1 - 1e-12)

        def integrand(v, a=a, s2=s2, law=law):
            var = 2.0 * s2**2 * v
            return law.pdf(v) * np.exp(-0.5 * g12**2 / var) / np.sqrt(2 * np.pi * var)

        out.append(np.log10(quad(integrand, lo, hi, limit=200)[0]))
    return np.array(out)
