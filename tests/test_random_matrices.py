"""SE+ generator and random reduced matrices (Section 4.1, Eqs. 4-1 to 4-7).

Statistical tolerances are Z_TOL Monte Carlo standard errors (SE) with fixed seeds: for a
Gaussian estimator |z| > 5 has probability 6e-7 (3e-5 for the max over ~55 distinct entries),
so a correct generator passes under any seed while a bias of a few SE fails.
"""

from __future__ import annotations

import numpy as np
import pytest

from drillstring.stochastic.random_matrices import (
    Factors,
    dispersion_bound,
    factorize,
    random_reduced_matrices,
    random_reduced_samples,
    rigid_dimension,
    se_plus,
)

Z_TOL = 5.0


def _max_z(samples: np.ndarray, expected: np.ndarray) -> float:
    """Largest |sample mean - expected| in units of the entrywise SE (0/0 entries give 0)."""
    err = np.abs(samples.mean(axis=0) - expected)
    se = samples.std(axis=0, ddof=1) / np.sqrt(samples.shape[0])
    return float(np.max(np.where(err == 0.0, 0.0, err / np.where(se > 0, se, np.inf))))


@pytest.mark.parametrize("delta", [0.1, 0.3])
def test_mean_identity_and_dispersion(delta):
    n, size = 10, 20000
    G = se_plus(n, delta, size, np.random.default_rng(20100))
    assert G.shape == (size, n, n)
    assert _max_z(G, np.eye(n)) < Z_TOL  # E{G} = I entrywise
    # (4-7): delta^2 = E{||G - I||_F^2} / n; SE of the sample mean of ||G - I||_F^2 / n,
    # carried to delta_hat = sqrt(.) by the delta method (SE_delta = SE / (2 delta)).
    e = np.sum((G - np.eye(n)) ** 2, axis=(1, 2)) / n
    se = e.std(ddof=1) / np.sqrt(size) / (2 * delta)
    assert abs(np.sqrt(e.mean()) - delta) < Z_TOL * se


def test_diagonal_mean_has_no_index_bias():
    # A 0-based j in the gamma shape adds delta^2/(n+1) to every E{G_jj} (0.09 here).
    # tr(G) = sigma^2 chi^2 with n(n+1)/delta^2 degrees of freedom, so tr(G)/n has exact
    # SE delta sqrt(2/(n(n+1)N)) = 1.1e-3: the bias is ~80 SE, the tolerance 5 SE.
    n, delta, size = 3, 0.6, 50000
    G = se_plus(n, delta, size, np.random.default_rng(7))
    diag = np.diagonal(G, axis1=1, axis2=2)
    se_trace = delta * np.sqrt(2.0 / (n * (n + 1) * size))
    assert abs(diag.mean() - 1.0) < Z_TOL * se_trace
    assert _max_z(diag, np.ones(n)) < Z_TOL  # each E{G_jj} = 1 (bias ~ 45 SE per entry)


@pytest.mark.parametrize("n", [1, 2, 10])
def test_positive_definite_near_bound(n):
    # At the bound the smallest gamma shape is 3, so L_jj stays far from 0 and round-off
    # cannot produce a non-positive eigenvalue: the check is a strict > 0.
    G = se_plus(n, 0.999 * dispersion_bound(n), 5000, np.random.default_rng(n))
    assert np.all(np.linalg.eigvalsh(G)[:, 0] > 0.0)
    np.testing.assert_array_equal(G, np.swapaxes(G, 1, 2))


def test_small_delta_tends_to_identity():
    n = 10
    G0 = se_plus(n, 0.0, 3, np.random.default_rng(0))
    np.testing.assert_array_equal(G0, np.broadcast_to(np.eye(n), (3, n, n)))
    # |G - I| ~ delta |Z| with |Z| <~ 5 over 1000 x 100 entries: 1e-5 = 10 delta.
    G = se_plus(n, 1e-6, 1000, np.random.default_rng(0))
    assert np.abs(G - np.eye(n)).max() < 1e-5
    assert not np.array_equal(G[0], np.eye(n))


@pytest.mark.parametrize("n", [1, 5, 10])
def test_bound_check(n):
    bound = np.sqrt((n + 1) / (n + 5))
    for bad in (bound, bound + 0.01, -1e-3, np.nan, np.inf):
        with pytest.raises(ValueError, match=r"delta = .* n = "):
            se_plus(n, bad, 2, np.random.default_rng(0))
    se_plus(n, np.nextafter(bound, 0.0), 2, np.random.default_rng(0))


def _psd_with_null(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    lam = np.concatenate([[0.0], np.geomspace(1.0, 1e3, n - 1)])
    return (Q * lam) @ Q.T, Q[:, 0]


def test_semidefinite_keeps_null_space_and_mean():
    n, delta, size = 6, 0.3, 20000
    rng = np.random.default_rng(11)
    A, phi = _psd_with_null(n, rng)
    assert rigid_dimension(A) == 1
    LA = factorize(A)
    assert LA.shape == (n - 1, n)
    np.testing.assert_allclose(LA.T @ LA, A, rtol=0, atol=1e-12 * np.abs(A).max())
    S = random_reduced_samples(A, delta, size, rng)
    # round-off of L_A^T G L_A phi: ~ n eps ||A|| ||G||; 1e-11 ||A|| leaves a wide margin.
    assert np.abs(S @ phi).max() < 1e-11 * np.abs(A).max()
    assert _max_z(S, A) < Z_TOL
    np.testing.assert_array_equal(S, np.swapaxes(S, 1, 2))


def test_null_detection_tolerance_and_errors():
    A, _ = _psd_with_null(5, np.random.default_rng(3))
    # the reduced stiffness of the axial-torsional model has its rigid eigenvalue at
    # -2.6e-16 relative to the largest: inside RTOL_NULL = 1e-9 either sign.
    for eps in (-1e-13, 1e-13):
        assert rigid_dimension(A + eps * 1e3 * np.eye(5)) == 1
    assert rigid_dimension(A + 1e-3 * np.eye(5)) == 0
    with pytest.raises(ValueError, match="semi-definite"):
        rigid_dimension(A - 1e-3 * np.eye(5))
    with pytest.raises(ValueError, match="positive definite"):
        factorize(A, mu_rig=0)
    np.testing.assert_array_equal(factorize(A, mu_rig=1), factorize(A))


def test_definite_mean():
    n, delta, size = 6, 0.3, 20000
    rng = np.random.default_rng(5)
    X = rng.standard_normal((n, n))
    M = X @ X.T + n * np.eye(n)
    LM = factorize(M)
    assert LM.shape == (n, n)
    np.testing.assert_array_equal(LM, np.triu(LM))  # Cholesky, upper triangular
    np.testing.assert_allclose(LM.T @ LM, M, rtol=1e-13, atol=1e-13 * np.abs(M).max())
    assert _max_z(random_reduced_samples(M, delta, size, rng), M) < Z_TOL


def test_random_reduced_matrices():
    rng = np.random.default_rng(8)
    n = 5
    X = rng.standard_normal((n, n))
    M, C = X @ X.T + np.eye(n), 0.1 * np.eye(n) + 0.01 * X @ X.T
    K, phi = _psd_with_null(n, rng)
    out = random_reduced_matrices(M, C, K, (0.0, 0.0, 0.0), np.random.default_rng(1))
    for got, ref in zip(out, (M, C, K), strict=True):
        np.testing.assert_array_equal(got, ref)
    Mr, Cr, Kr = random_reduced_matrices(M, C, K, (0.0, 0.2, 0.2), np.random.default_rng(1))
    np.testing.assert_array_equal(Mr, M)
    assert not np.allclose(Cr, C) and not np.allclose(Kr, K)
    assert np.abs(Kr @ phi).max() < 1e-11 * np.abs(K).max()
    assert np.linalg.eigvalsh(Cr)[0] > 0


def test_reproducible():
    a = se_plus(7, 0.4, 50, np.random.default_rng(42))
    b = se_plus(7, 0.4, 50, np.random.default_rng(42))
    np.testing.assert_array_equal(a, b)
    A, _ = _psd_with_null(4, np.random.default_rng(0))
    r1 = random_reduced_matrices(np.eye(4), np.eye(4), A, (0.1, 0.2, 0.3),
                                 np.random.default_rng(9))
    r2 = random_reduced_matrices(np.eye(4), np.eye(4), A, (0.1, 0.2, 0.3),
                                 np.random.default_rng(9))
    for x, y in zip(r1, r2, strict=True):
        np.testing.assert_array_equal(x, y)


def test_kept_factors_draw_the_matrices_of_fresh_ones():
    # A Monte Carlo adapter keeps the factors (4-1) for all its realisations: each draw from
    # kept factors is bit for bit the draw that factorizes afresh, and nothing is factorized
    # for a matrix without dispersion (the damping here, which could not be).
    A, _ = _psd_with_null(4, np.random.default_rng(0))
    factors = Factors(np.eye(4) + 0.1, np.zeros((4, 4)), A)
    for seed in (3, 4):
        kept = random_reduced_matrices(*factors.matrices, (0.1, 0.0, 0.3),
                                       np.random.default_rng(seed), factors=factors)
        fresh = random_reduced_matrices(*factors.matrices, (0.1, 0.0, 0.3),
                                        np.random.default_rng(seed))
        for x, y in zip(kept, fresh, strict=True):
            np.testing.assert_array_equal(x, y)
    assert sorted(factors._factors) == [0, 2]
    np.testing.assert_array_equal(factors.factor(2), factorize(A))
