"""Nonparametric model of the structural uncertainties (Section 4.1, Eqs. 4-1 to 4-7).

Random matrices [G] of the ensemble SE+ (Soize) are drawn with the generator of (4-5)-(4-7),
and the reduced matrices are replaced by [A] = [L_A]^T [G_A] [L_A] (4-2), where
[A] = [L_A]^T [L_A] (4-1).  A semi-definite [A] (the reduced stiffness, whose null space is the
rigid axial mode when the top rotation is prescribed: mu_rig = 1) gets a p x n factor,
p = n - mu_rig, so that every realisation keeps the deterministic null space.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Factors", "dispersion_bound", "factorize", "random_reduced_matrices",
           "random_reduced_samples", "rigid_dimension", "se_plus", "valid_dispersion"]

RTOL_NULL = 1e-9
"""Eigenvalues |lambda| <= RTOL_NULL * max(lambda) count as null (rigid) directions."""


def dispersion_bound(n: int) -> float:
    """Upper bound sqrt((n+1)/(n+5)) of the dispersion delta of SE+ for dimension n."""
    return float(np.sqrt((n + 1) / (n + 5)))


def valid_dispersion(delta: float, n: int) -> bool:
    """Whether SE+ of dimension n exists for this delta: finite, 0 <= delta < bound (4-7)."""
    return bool(np.isfinite(delta) and 0.0 <= delta < dispersion_bound(n))


def _check_delta(n: int, delta: float) -> None:
    bound = dispersion_bound(n)
    if not valid_dispersion(delta, n):
        raise ValueError(f"SE+ dispersion delta = {delta} is outside [0, sqrt((n+1)/(n+5))) "
                         f"= [0, {bound:.6g}) for n = {n}")


def _gamma_shapes(n: int, delta: float) -> np.ndarray:
    """Shapes (n+1)/(2 delta^2) + (1-j)/2 of V_j, j = 1..n (1-based, as in the thesis)."""
    j = np.arange(1, n + 1)
    return (n + 1) / (2.0 * delta**2) + (1.0 - j) / 2.0


def se_plus(n: int, delta: float, size: int, rng: np.random.Generator) -> np.ndarray:
    """Independent samples of a random matrix [G] in SE+ (Eqs. 4-5 to 4-7).

    [G] = [L]^T [L] with [L] upper triangular and independent entries:
    L_jj' = sigma V_jj' (j < j', V_jj' standard Gaussian), L_jj = sigma sqrt(2 V_j) with
    V_j ~ Gamma((n+1)/(2 delta^2) + (1-j)/2, 1), j = 1..n, and sigma = delta / sqrt(n+1).
    Then E{[G]} = [I] and the dispersion (4-7) equals delta.

    Parameters
    ----------
    n : int
        Dimension of [G] (n >= 1).
    delta : float
        Dispersion parameter (4-7), 0 <= delta < sqrt((n+1)/(n+5)).
    size : int
        Number of samples.
    rng : numpy.random.Generator
        Source of randomness (not used when delta = 0).

    Returns
    -------
    numpy.ndarray
        (size, n, n) symmetric positive-definite samples; exact identities if delta = 0.

    Raises
    ------
    ValueError
        If delta is negative, not finite or >= sqrt((n+1)/(n+5)), or n < 1, or size < 0.
    """
    if n < 1 or size < 0:
        raise ValueError(f"se_plus needs n >= 1 and size >= 0, got n = {n}, size = {size}")
    _check_delta(n, delta)
    if delta == 0.0:
        return np.broadcast_to(np.eye(n), (size, n, n)).copy()
    sigma = delta / np.sqrt(n + 1)
    L = sigma * np.triu(rng.standard_normal((size, n, n)), k=1)
    d = np.arange(n)
    L[:, d, d] = sigma * np.sqrt(2.0 * rng.gamma(_gamma_shapes(n, delta), 1.0, size=(size, n)))
    G = np.swapaxes(L, 1, 2) @ L
    return 0.5 * (G + np.swapaxes(G, 1, 2))


def _eigh_checked(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"expected a square matrix, got shape {A.shape}")
    scale = np.abs(A).max(initial=0.0)
    if scale == 0.0 or not np.allclose(A, A.T, rtol=0.0, atol=1e-10 * scale):
        raise ValueError("matrix must be symmetric and non-zero")
    return np.linalg.eigh(A)


def rigid_dimension(A: np.ndarray, rtol: float = RTOL_NULL) -> int:
    """Dimension mu_rig of the null space of a symmetric positive semi-definite [A].

    Eigenvalues with |lambda| <= rtol * max(lambda) are null; an eigenvalue below
    -rtol * max(lambda) raises ValueError (the matrix is not positive semi-definite).
    """
    lam = _eigh_checked(A)[0]
    tol = rtol * lam[-1]
    if lam[-1] <= 0.0 or lam[0] < -tol:
        raise ValueError(f"matrix is not positive semi-definite (eigenvalues {lam[0]:.3g} .. "
                         f"{lam[-1]:.3g}, tolerance {tol:.3g})")
    return int(np.count_nonzero(lam <= tol))


def factorize(A: np.ndarray, mu_rig: int | None = None, rtol: float = RTOL_NULL) -> np.ndarray:
    """Factor [L_A] (p x n, p = n - mu_rig) with [A] = [L_A]^T [L_A] (Eq. 4-1).

    mu_rig = 0: [L_A] is the upper-triangular Cholesky factor.  mu_rig > 0 (Cholesky fails):
    [L_A] = diag(sqrt(lambda_k)) [phi_k]^T over the p largest eigenpairs, whose rows span the
    range of [A], so [L_A] phi = 0 for every null vector phi.  The law of [L_A]^T [G] [L_A] does
    not depend on which factor is used, since SE+ is invariant under [G] -> [Q]^T [G] [Q].

    Parameters
    ----------
    A : numpy.ndarray
        Symmetric positive (semi-)definite (n, n) matrix.
    mu_rig : int, optional
        Null-space dimension; detected with :func:`rigid_dimension` (rtol) when None.
    rtol : float
        Relative eigenvalue tolerance for the detection.
    """
    A = np.asarray(A, dtype=float)
    mu = rigid_dimension(A, rtol) if mu_rig is None else int(mu_rig)
    n = A.shape[0]
    if not 0 <= mu < n:
        raise ValueError(f"mu_rig = {mu} must be in [0, {n})")
    if mu == 0:
        if mu_rig is not None and rigid_dimension(A, rtol) > 0:  # Cholesky may not notice
            raise ValueError(f"matrix is not positive definite (an eigenvalue is within "
                             f"rtol = {rtol:g} of 0); give mu_rig > 0 for a semi-definite one")
        try:
            return np.linalg.cholesky(A).T
        except np.linalg.LinAlgError as exc:
            raise ValueError("matrix is not positive definite (Cholesky failed); "
                             "give mu_rig > 0 for a semi-definite matrix") from exc
    lam, phi = _eigh_checked(A)
    if lam[mu] <= 0.0:
        raise ValueError(f"with mu_rig = {mu} the kept eigenvalue {lam[mu]:.3g} is not positive")
    return np.sqrt(lam[mu:])[:, None] * phi[:, mu:].T


def random_reduced_samples(A: np.ndarray, delta: float, size: int, rng: np.random.Generator,
                           mu_rig: int | None = None, rtol: float = RTOL_NULL, *,
                           factor: np.ndarray | None = None) -> np.ndarray:
    """Samples of the random reduced matrix [L_A]^T [G_A] [L_A] (Eq. 4-2).

    Parameters
    ----------
    A : numpy.ndarray
        Deterministic symmetric positive (semi-)definite reduced matrix (n, n).
    delta : float
        Dispersion of [G_A] in SE+ of dimension p = n - mu_rig (0 <= delta < bound(p)).
    size : int
        Number of samples.
    rng : numpy.random.Generator
        Source of randomness.
    mu_rig, rtol
        Null-space dimension and detection tolerance, see :func:`factorize`.
    factor : numpy.ndarray, optional
        [L_A] = ``factorize(A, mu_rig, rtol)`` when already computed (:class:`Factors`).

    Returns
    -------
    numpy.ndarray
        (size, n, n) symmetric samples with mean [A] and the null space of [A]; copies of [A]
        itself when delta = 0.
    """
    A = np.asarray(A, dtype=float)
    if delta == 0.0:   # nothing random: no factorisation (a Monte Carlo run pays it per sample)
        return np.broadcast_to(A, (size, *A.shape)).copy()
    LA = factorize(A, mu_rig, rtol) if factor is None else factor
    S = LA.T @ se_plus(LA.shape[0], delta, size, rng) @ LA
    return 0.5 * (S + np.swapaxes(S, 1, 2))


class Factors:
    """The factors [L_M], [L_C], [L_K] (4-1) of deterministic reduced matrices [M_r], [C_r]
    (positive definite) and [K_r] (null space of dimension ``mu_rig``, detected when None),
    each computed by :func:`factorize` when first asked for and kept: every realisation of a
    Monte Carlo run is drawn about the same matrices, and the factorisations (their checks
    included) are three quarters of the cost of drawing a 12 x 12 model's matrices."""

    def __init__(self, mass: np.ndarray, damping: np.ndarray, stiffness: np.ndarray,
                 mu_rig: int | None = None, rtol: float = RTOL_NULL):
        self.matrices = (mass, damping, stiffness)
        self._rigid = (0, 0, mu_rig)
        self.rtol = rtol
        self._factors: dict[int, np.ndarray] = {}

    def factor(self, i: int) -> np.ndarray:
        """[L_A] of matrix ``i`` (0: mass, 1: damping, 2: stiffness)."""
        if i not in self._factors:
            self._factors[i] = factorize(self.matrices[i], self._rigid[i], self.rtol)
        return self._factors[i]


def random_reduced_matrices(mass: np.ndarray, damping: np.ndarray, stiffness: np.ndarray,
                            deltas: tuple[float, float, float], rng: np.random.Generator,
                            mu_rig: int | None = None, rtol: float = RTOL_NULL, *,
                            factors: Factors | None = None,
                            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One realisation ([M], [C], [K]) of the random reduced matrices (Eq. 4-2).

    [G_M], [G_C], [G_K] are independent (drawn from ``rng`` in that order); a zero delta
    returns the deterministic matrix exactly and draws nothing.

    Parameters
    ----------
    mass, damping, stiffness : numpy.ndarray
        Reduced matrices [M_r], [C_r] (positive definite) and [K_r] (semi-definite allowed).
    deltas : tuple of float
        (delta_M, delta_C, delta_K).
    rng : numpy.random.Generator
        Source of randomness.
    mu_rig : int, optional
        Null-space dimension of [K_r] (detected when None; 1 for the prescribed top rotation).
    rtol : float
        Relative eigenvalue tolerance of the null-space detection.
    factors : Factors, optional
        The factors of these three matrices (with this ``mu_rig`` and ``rtol``) kept from
        earlier draws; computed here when None.
    """
    if factors is None:
        factors = Factors(mass, damping, stiffness, mu_rig, rtol)
    return tuple(random_reduced_samples(A, d, 1, rng, factor=factors.factor(i) if d else None)[0]
                 for i, (A, d) in enumerate(zip((mass, damping, stiffness), deltas,
                                                strict=True)))
