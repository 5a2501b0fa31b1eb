"""Identification of the bit-rock uncertainty level δ (Sections 4.5-4.6, Eqs. 4-20 to 4-34,
Appendix H) for the axial-torsional model.

The observation is the modulus of the Fourier transform of the bit speed over a window (4-20),
sampled at n_ω frequencies.  For each candidate δ a Monte Carlo ensemble (a resumable store of
:mod:`drillstring.montecarlo`) gives the mean and covariance of the observation (4-24), whose
principal components (4-25 to 4-28) reduce it to N_red uncorrelated coordinates Y_k; the
experiment's coordinates (4-31) are scored by kernel density estimates of the Y_k (4-33); the
optimum is found by the trial method over the grid (4-34).  Beyond the thesis: a Monte Carlo
(bootstrap) band of L(δ), a posterior over the grid and a credible interval.

Readings chosen here (docs/identification.md):

- (4-30) prints "arg max N such that 1 - Σλ/tr C <= ε"; the largest such N is always n_ω, so
  N_red is read as the *smallest* N that reaches the accuracy ε.
- N_red is one number for the whole grid (the largest N_ε(δ), capped by :func:`component_cap`
  of the ensemble size), so that every L(δ) is a density of the same dimension.
- ``likelihood="density"`` (default) scores the experiment by the density of its reduced
  coordinates η_k = <W - M, X_k> = √λ_k y_k, i.e. (4-33) plus -½ Σ log10 λ_k(δ), the Jacobian
  of (4-27): for one Gaussian component this is exactly the likelihood of Appendix H.
  ``likelihood="thesis"`` is (4-33) as printed, the density of the standardised y_k, which
  rewards a larger spread (as σ → ∞ in Appendix H's example) and is flat at large δ.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import logsumexp

from drillstring.config import ConfigError

__all__ = [
    "MIN_SAMPLES",
    "Reduction",
    "bootstrap_log_likelihood",
    "component_cap",
    "credible_interval",
    "frequency_grid",
    "gaussian_variance_mle",
    "kde_log10_density",
    "log_likelihood",
    "n_red_for_accuracy",
    "observations",
    "posterior",
    "reduce",
    "refine_optimum",
    "silverman_bandwidth",
]

MIN_SAMPLES = 10  # realisations per δ below which neither C(δ) (4-24) nor a KDE is meaningful
LOG10 = np.log(10.0)


def frequency_grid(band: tuple[float, float] = (0.0, 1.5), n_omega: int = 250) -> NDArray:
    """The frequency sampling ω_1 .. ω_nω of the band B (Section 4.6: [0, 1.5] Hz, 250), Hz,
    both ends included."""
    f0, f1 = (float(v) for v in band)
    if not (np.isfinite(f0) and np.isfinite(f1) and 0.0 <= f0 < f1):
        raise ConfigError(f"--band: need 0 <= f0 < f1 (Hz), got [{f0}, {f1}]")
    if n_omega < 2:
        raise ConfigError(f"--n-omega: need at least 2 frequencies, got {n_omega}")
    return np.linspace(f0, f1, int(n_omega))


def observations(t: ArrayLike, signals: ArrayLike, window: tuple[float, float],
                 frequencies: ArrayLike) -> NDArray:
    """Random spectrum Ŵ(ω_k) = |∫_{t_i}^{t_f} exp(-iωt) W(t) dt| (4-20) of every row.

    The same quadrature as :func:`drillstring.post.spectra.fourier_modulus` with
    ``remove_mean=True`` (trapezoidal rule on the samples inside the window; the window's time
    mean removed first, because the f = 0 line is the imposed mean speed, which carries no
    information on δ and whose side lobes would swamp the lowest frequencies), evaluated for
    all rows at once.

    Parameters
    ----------
    t : times, s, shape (n_t,), strictly increasing.
    signals : W(t) of each realisation, shape (n, n_t) or (n_t,), e.g. bit speed in rad/s.
    window : [t_i, t_f], s, inside the record.
    frequencies : f_k, Hz (ω = 2π f).

    Returns
    -------
    W : shape (n, n_ω) (or (n_ω,) for one signal), [signal] s.

    Raises
    ------
    ConfigError : the window is reversed or outside the record; non-finite samples.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(signals, dtype=float)
    single = x.ndim == 1
    x = np.atleast_2d(x)
    t_i, t_f = (float(v) for v in window)
    if x.shape[1] != t.size or t.size < 2 or np.any(np.diff(t) <= 0.0):
        raise ConfigError("observation: the times must be strictly increasing and match the "
                          "signals")
    tol = 1e-9 * (t[-1] - t[0])
    if not (t_i < t_f and t_i >= t[0] - tol and t_f <= t[-1] + tol):
        raise ConfigError(f"observation: window [{t_i:g}, {t_f:g}] s is outside the record "
                          f"[{t[0]:g}, {t[-1]:g}] s")
    inside = (t >= t_i - tol) & (t <= t_f + tol)
    tw, xw = t[inside], x[:, inside]
    if not np.all(np.isfinite(xw)):
        raise ConfigError("observation: the signal holds NaN or infinite values in the window")
    dt = np.diff(tw)
    w = np.zeros_like(tw)
    w[:-1] += dt / 2.0
    w[1:] += dt / 2.0
    xw = xw - (xw @ w)[:, None] / (tw[-1] - tw[0])
    f = np.asarray(frequencies, dtype=float).ravel()
    phase = np.exp(-2j * np.pi * np.outer(tw, f))
    out = np.abs((xw * w) @ phase)
    return out[0] if single else out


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

    def error(self, n: int | None = None) -> NDArray | float:
        """|||W - W_N|||² / |||W - M|||² = 1 - Σ_{k<=N} λ_k / tr[C] (4-29, 4-30), for N = n or
        for N = 1 .. len(eigenvalues) (n None)."""
        e = 1.0 - np.cumsum(self.eigenvalues) / self.trace
        return np.maximum(e, 0.0) if n is None else float(max(e[n - 1], 0.0))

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
                          f"the densities of the Y_k need at least {MIN_SAMPLES} (raise "
                          "--samples)")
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
                          f"{n_red + 1} realisations with a covariance of rank >= {n_red}; "
                          f"this ensemble has {n} (rank {positive})")
    return Reduction(mean, lam, vt[:n_red].T.copy(), trace, n)


def n_red_for_accuracy(red: Reduction, epsilon: float) -> int:
    """Smallest N with 1 - Σ_{k<=N} λ_k / tr[C] <= ε (4-30; printed as an arg max, whose largest
    admissible N would always be n_ω)."""
    if not 0.0 < epsilon < 1.0:
        raise ConfigError(f"--epsilon: must lie in (0, 1), got {epsilon}")
    return int(np.argmax(red.error() <= epsilon)) + 1


def component_cap(n_samples: int) -> int:
    """Largest N_red trusted from n realisations: n // 10 (at least 1).

    The k-th sample eigenvector is a stable estimate only while λ_k stands clear of the sampling
    noise of [C], whose relative size is about √(2/n) per eigenvalue; beyond ~n/10 components
    of a 150-realisation ensemble the held-out projections no longer have unit variance (see
    docs/identification.md), and one such component's far-out y_k dominates L.
    """
    return max(1, int(n_samples) // 10)


def silverman_bandwidth(sample: ArrayLike) -> float:
    """Silverman's rule of thumb h = 0.9 min(s, IQR/1.349) n^(-1/5) for a Gaussian kernel
    (s: sample standard deviation; falls back to s when the IQR vanishes)."""
    x = np.asarray(sample, dtype=float)
    s = float(x.std(ddof=1))
    q75, q25 = np.percentile(x, [75, 25])
    spread = min(s, (q75 - q25) / 1.349) if q75 > q25 else s
    if not spread > 0.0:
        raise ConfigError("identification: a principal coordinate has no spread")
    return 0.9 * spread * x.size ** (-0.2)


def kde_log10_density(sample: ArrayLike, y: ArrayLike, tail_weight: float | None = None
                      ) -> NDArray | float:
    """log10 of the density of a scalar random variable at y, estimated from its sample.

    p(y) = (1 - η) p_KDE(y) + η p_tail(y): a Gaussian-kernel density estimate (bandwidth
    :func:`silverman_bandwidth`) mixed with a Cauchy density of the sample's scale (centre: the
    sample median), with weight η = 1/(n + 1) by default (the probability of falling outside the
    sample's range is of that order).  The Gaussian tails of the KDE alone give a far-out y a
    log-density of order -y²/(2h²), which would swamp every other term of (4-33); with the
    Cauchy part one such y costs only a few decades.
    """
    x = np.asarray(sample, dtype=float)
    yv = np.asarray(y, dtype=float)
    n = x.size
    eta = 1.0 / (n + 1) if tail_weight is None else float(tail_weight)
    h = silverman_bandwidth(x)
    z = (yv[..., None] - x) / h
    log_kde = logsumexp(-0.5 * z**2, axis=-1) - np.log(n * h * np.sqrt(2.0 * np.pi))
    scale = float(x.std(ddof=1))
    u = (yv - np.median(x)) / scale
    log_tail = -np.log(np.pi * scale * (1.0 + u**2))
    out = np.logaddexp(np.log1p(-eta) + log_kde, np.log(eta) + log_tail) / LOG10
    return float(out) if out.ndim == 0 else out


def log_likelihood(red: Reduction, y_ensemble: NDArray, w_exp: ArrayLike,
                   kind: str = "density") -> tuple[float, NDArray]:
    """L_red(δ) = Σ_k log10 p_Yk(y_k^exp(δ); δ) (4-33) with the Y_k assumed independent.

    Parameters
    ----------
    red : the reduction at δ; y_ensemble : its ensemble's projections (n, N_red) (4-27).
    w_exp : the experiment's observation, shape (n_ω,); projected by (4-31).
    kind : "density" adds -½ log10 λ_k per component (the density of η_k = √λ_k y_k, the
        coordinates of W itself: Appendix H); "thesis" is (4-33) as printed.

    Returns
    -------
    (L, terms) : L in log10 units and its N_red terms.
    """
    if kind not in ("density", "thesis"):
        raise ConfigError(f"--likelihood: expected 'density' or 'thesis', got {kind!r}")
    y = red.project(w_exp)
    terms = np.array([kde_log10_density(y_ensemble[:, k], y[k]) for k in range(red.n_red)])
    if kind == "density":
        terms = terms - 0.5 * np.log10(red.eigenvalues[: red.n_red])
    return float(terms.sum()), terms


def _grid_log_likelihood(ensembles: list[NDArray], w_exp: NDArray, n_red: int, kind: str
                         ) -> NDArray:
    out = np.empty(len(ensembles))
    for j, W in enumerate(ensembles):
        red = reduce(W, n_red)
        out[j] = log_likelihood(red, red.project(W), w_exp, kind)[0]
    return out


def bootstrap_log_likelihood(ensembles: list[NDArray], w_exp: NDArray, n_red: int,
                             kind: str = "density", replicates: int = 100,
                             rng: np.random.Generator | None = None) -> NDArray:
    """L_red(δ_j) recomputed on ``replicates`` bootstrap resamples (with replacement) of the
    realisations of every ensemble: mean, covariance, PCA and KDE all re-estimated.  Their
    spread is the Monte Carlo uncertainty of L (finite ensembles).  Shape (replicates, n_δ)."""
    rng = np.random.default_rng(0) if rng is None else rng
    out = np.empty((replicates, len(ensembles)))
    for b in range(replicates):
        resampled = [W[rng.integers(0, W.shape[0], W.shape[0])] for W in ensembles]
        out[b] = _grid_log_likelihood(resampled, w_exp, n_red, kind)
    return out


def posterior(log10_likelihood: ArrayLike, prior: ArrayLike | None = None) -> NDArray:
    """p(δ_j | w_exp) ∝ prior(δ_j) 10^L(δ_j) on the grid (uniform prior by default)."""
    L = np.asarray(log10_likelihood, dtype=float)
    prior = np.ones_like(L) if prior is None else np.asarray(prior, dtype=float)
    if prior.shape != L.shape or np.any(prior < 0) or not prior.sum() > 0:
        raise ConfigError("prior: needs one non-negative weight per candidate δ, not all zero")
    logp = np.where(prior > 0, L * LOG10 + np.log(np.where(prior > 0, prior, 1.0)), -np.inf)
    p = np.exp(logp - logp.max())
    return p / p.sum()


def credible_interval(grid: ArrayLike, post: ArrayLike, level: float = 0.9
                      ) -> tuple[float, float, float]:
    """Highest-posterior-density set on the grid: the fewest candidates whose posterior mass
    reaches ``level``.  Returns (lo, hi, mass) with [lo, hi] the hull of that set."""
    if not 0.0 < level < 1.0:
        raise ConfigError(f"--level: must lie in (0, 1), got {level}")
    g, p = np.asarray(grid, dtype=float), np.asarray(post, dtype=float)
    order = np.argsort(-p, kind="stable")
    k = int(np.searchsorted(np.cumsum(p[order]), level - 1e-12)) + 1
    chosen = order[:k]
    return float(g[chosen].min()), float(g[chosen].max()), float(p[chosen].sum())


def refine_optimum(grid: ArrayLike, L: ArrayLike, weights: ArrayLike | None = None) -> float:
    """1-D refinement of the trial-method optimum: a weighted least-squares parabola through the
    grid maximum and up to two neighbours on each side (a local smoothing of the noisy L), its
    vertex kept inside the fitted points; the grid optimum when L is not concave there or the
    maximum lies on the edge of the grid."""
    g, y = np.asarray(grid, dtype=float), np.asarray(L, dtype=float)
    k = int(np.argmax(y))
    if k in (0, g.size - 1) or g.size < 3:
        return float(g[k])
    sl = slice(max(0, k - 2), min(g.size, k + 3))
    w = None if weights is None else np.asarray(weights, dtype=float)[sl]
    a, b, _ = np.polyfit(g[sl], y[sl], 2, w=w)
    if not a < 0.0:
        return float(g[k])
    return float(np.clip(-b / (2.0 * a), g[sl][0], g[sl][-1]))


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
