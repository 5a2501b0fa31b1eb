"""Identification of the bit-rock uncertainty level (Sections 4.5-4.6, Appendix H): the
statistics on known distributions, bad input, a small end-to-end CLI run, and (slow) the
statistical study at delta_true = 0.06 on the axial-torsional model."""

import json
import os
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from drillstring.config import ConfigError
from drillstring.identification import likelihood as lk
from drillstring.identification.ensembles import Ensemble, Experiment
from drillstring.identification.estimator import identify
from drillstring.identification.observation import observations
from drillstring.identification.records import check_mean_speed, on_model_grid, read_observed
from drillstring.post.spectra import fourier_modulus
from drillstring.stochastic.random_matrices import se_plus
from helpers import run_identify

GRID = [0.02, 0.04, 0.06, 0.08, 0.10]


def test_appendix_h_gaussian_variance_mle_on_a_known_sample():
    # the thesis' example: mu = 0, x_exp = -2 -> sigma^2 = 4 (H-10)
    assert lk.gaussian_variance_mle([-2.0], mean=0.0) == 4.0
    x = np.array([1.0, -2.0, 4.0, 0.5, -1.5])
    assert lk.gaussian_variance_mle(x, mean=0.0) == pytest.approx(np.mean(x**2), rel=1e-15)
    assert lk.gaussian_variance_mle(x) == pytest.approx(np.var(x, ddof=1), rel=1e-15)  # (H-11)
    # the maximiser of the Normal log-likelihood (H-3) over sigma is sqrt(H-10)
    sig = np.linspace(0.5, 5.0, 4501)
    loglik = [-x.size * np.log(s) - np.sum(x**2) / (2 * s * s) for s in sig]
    assert sig[np.argmax(loglik)] == pytest.approx(np.sqrt(np.mean(x**2)), abs=1e-3)
    with pytest.raises(ConfigError, match="two samples"):
        lk.gaussian_variance_mle([1.0])


def test_density_likelihood_recovers_appendix_h_and_the_printed_one_grows_with_spread():
    # one experiment x = -2 of W = sigma Z, ensembles with common Z (n = 4000): the density of
    # the reduced coordinate peaks at sigma = |x| (Appendix H); (4-33) as printed only grows.
    z = np.random.default_rng(3).standard_normal(4000)[:, None]
    sigmas = np.arange(0.5, 6.01, 0.25)
    dens = [lk.component_terms(lk.reduce(s * z, 1), s * z, [-2.0]).sum() for s in sigmas]
    thesis = [lk.component_terms(lk.reduce(s * z, 1), s * z, [-2.0], "thesis").sum()
              for s in sigmas]
    # L(sigma) ~ L* - (sigma - 2)^2/4 nat near the top: a 1 % KDE error moves it < 0.25
    assert sigmas[np.argmax(dens)] == pytest.approx(2.0, abs=0.5)
    assert np.all(np.diff(thesis) > -1e-3) and np.argmax(thesis) >= sigmas.size - 2


def test_pca_reconstruction_error_and_uncorrelated_unit_projections():
    rng = np.random.default_rng(0)
    A = rng.standard_normal((12, 30)) * np.logspace(0, -3, 12)[:, None]
    W = 5.0 + rng.standard_normal((200, 12)) @ A
    red = lk.reduce(W)
    centred = W - red.mean
    total = np.sum(centred**2) / (len(W) - 1)
    assert red.trace == pytest.approx(total, rel=1e-12)
    for n in (1, 3, 7, 11):
        part = lk.reduce(W, n)
        y = part.project(W)
        approx = part.mean + (y * np.sqrt(part.eigenvalues[:n])) @ part.vectors.T  # (4-26)
        err = np.sum((W - approx) ** 2) / (len(W) - 1) / total  # |||W - W_N|||^2 / |||W|||^2
        assert err == pytest.approx(1 - part.eigenvalues[:n].sum() / part.trace, abs=1e-12)
        assert err == pytest.approx(red.error()[n - 1], abs=1e-12)
        np.testing.assert_allclose(y.mean(axis=0), 0.0, atol=1e-12)  # (4-28)
        np.testing.assert_allclose(np.cov(y.T).reshape(n, n), np.eye(n), atol=1e-10)
    for eps in (1e-2, 1e-4, 1e-6):
        n = lk.n_red_for_accuracy(red, eps)  # the smallest N reaching eps (4-30)
        assert red.error()[n - 1] <= eps and (n == 1 or red.error()[n - 2] > eps)
    assert lk.component_cap(150) == 7 and lk.component_cap(5) == 1


def test_observation_is_the_fourier_modulus_of_4_20():
    t = np.arange(0.0, 40.0 + 1e-9, 0.01)
    rng = np.random.default_rng(1)
    x = 10.0 + 3.0 * np.sin(2 * np.pi * 0.375 * t) + 0.1 * rng.standard_normal((3, t.size))
    f = np.linspace(0.0, 1.5, 61)
    W = observations(t, x, (8.0, 40.0), f)
    for row, w in zip(x, W, strict=True):
        np.testing.assert_allclose(w, fourier_modulus(t, row, 8.0, 40.0, f,
                                                      remove_mean=True)[1], rtol=1e-10,
                                   atol=1e-10)
    # a sinusoid over a whole number of periods (12 of 0.375 Hz in 32 s) peaks at A T / 2
    k = int(np.argmin(np.abs(f - 0.375)))
    assert W[:, k] == pytest.approx(3.0 * 32.0 / 2, rel=0.01)
    with pytest.raises(ConfigError, match="outside the record"):
        observations(t, x, (8.0, 45.0), f)


def test_observations_reuse_the_exponentials_only_for_the_same_times_and_frequencies():
    """The window's e^(-2πi t f) is kept between calls: a call on other times or frequencies
    gives what a first call gives, and a repeated call the same numbers to the bit."""
    from drillstring.identification import observation as obs

    t = np.linspace(0.0, 10.0, 1001)
    x = np.sin(2 * np.pi * 0.7 * t) + 0.3 * np.cos(2 * np.pi * 1.3 * t)
    f1, f2 = np.linspace(0.0, 1.5, 40), np.linspace(0.1, 1.4, 40)
    obs._last_phase = None
    first = observations(t, x, (2.0, 10.0), f1)
    assert np.array_equal(observations(t, x, (2.0, 10.0), f1), first)
    other_window = observations(t, x, (1.0, 9.0), f1)
    other_freqs = observations(t, x, (2.0, 10.0), f2)
    for window, f, got in (((1.0, 9.0), f1, other_window), ((2.0, 10.0), f2, other_freqs)):
        obs._last_phase = None
        assert np.array_equal(observations(t, x, window, f), got)
    assert np.array_equal(observations(t, x, (2.0, 10.0), f1), first)


def test_kde_has_a_robust_tail_and_the_right_centre():
    x = np.random.default_rng(2).standard_normal(5000)
    assert 10 ** lk.kde_log10_density(x, 0.0) == pytest.approx(1 / np.sqrt(2 * np.pi),
                                                               rel=0.05)
    assert lk.silverman_bandwidth(x) == pytest.approx(0.9 * 5000 ** -0.2, rel=0.05)
    far = lk.kde_log10_density(x, 1e3)  # Gaussian tails alone: about -2e7 decades
    assert -12.0 < far < -8.0  # log10(1/(n+1)) + log10(1/(pi 1e6)) = -10.2


def test_posterior_credible_interval_and_tempering_calibration():
    L = np.log10([0.05, 0.1, 0.5, 0.3, 0.05])
    p = lk.posterior(L)
    np.testing.assert_allclose(p, [0.05, 0.1, 0.5, 0.3, 0.05], rtol=1e-12)
    assert lk.credible_interval(GRID, p, 0.9) == pytest.approx((0.04, 0.08, 0.9))
    assert lk.credible_interval(GRID, p, 0.5) == pytest.approx((0.06, 0.06, 0.5))
    p2 = lk.posterior(np.zeros(5), prior=1.0 / np.array(GRID))
    assert p2[0] / p2[-1] == pytest.approx(5.0)
    with pytest.raises(ConfigError, match="level"):
        lk.credible_interval(GRID, p, 1.5)
    # pseudo-experiments of a Gaussian location model whose log-likelihood is 4x too sharp:
    # the calibration must find a tau near 4 and reach the nominal coverage
    rng = np.random.default_rng(4)
    grid = np.linspace(0.0, 9.0, 10)
    truth = rng.integers(0, 10, 3000)
    x = grid[truth] + 1.5 * rng.standard_normal(3000)
    L = -4.0 * (x[:, None] - grid[None, :]) ** 2 / (2 * 1.5**2) / np.log(10)
    tau, cov, raw = lk.calibrate_temperature(L, truth, grid, 0.9)
    assert raw < 0.75 and cov >= 0.9 and 2.5 <= tau <= 5.0


def test_germ_likelihoods_recover_the_dispersion():
    rng = np.random.default_rng(5)
    germs = se_plus(2, 0.05, 400, rng)
    grid = [0.03, 0.04, 0.05, 0.06, 0.07]
    total = sum(lk.germ_log_likelihood(g, grid) for g in germs)
    assert grid[int(np.argmax(total))] == 0.05  # 400 germs: the MLE is within +-8 %
    from scipy.integrate import quad

    dens = lambda v: 10 ** lk.germ_offdiagonal_log_likelihood(v, [0.05])[0]  # noqa: E731
    assert quad(dens, -0.5, 0.5, points=[0.0])[0] == pytest.approx(1.0, abs=1e-6)
    # Var G_12 = E{L_11^2} sigma^2 = delta^2/(n+1)
    var = quad(lambda v: v * v * dens(v), -0.5, 0.5, points=[0.0])[0]
    assert var == pytest.approx(0.05**2 / 3, rel=1e-4)


def gaussian_family(n, deltas, seed):
    """Ensembles W = M + delta Z A of a linear Gaussian model (rank 20): one experiment holds
    20 Gaussian samples of delta, so delta_opt / delta_true ~ sqrt(chi2_20 / 20)."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((20, 40)) * np.linspace(1.0, 0.3, 20)[:, None]
    m = 50.0 + rng.standard_normal(40)
    return [Ensemble(d, Path("-"), m + d * rng.standard_normal((n, 20)) @ A, m, np.zeros(2),
                     np.zeros(n), n, 0) for d in deltas], (m, A, rng)


def test_identify_on_a_linear_gaussian_model():
    deltas = [0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09, 0.10]
    ens, (m, A, rng) = gaussian_family(400, deltas, 6)
    exps = [Experiment(f"g{k}", m + 0.06 * rng.standard_normal(20) @ A, 0.06)
            for k in range(10)]
    res = identify(ens, exps, bootstrap=10).summary
    assert res["n_red"] == 20 and res["n_red_cap"] == 20
    covered = 0
    for e in res["experiments"]:
        # 90 % of sqrt(chi2_20/20) lies in [0.74, 1.25]: delta_opt in [0.044, 0.075] -> +-0.02
        assert abs(e["delta_opt"] - 0.06) <= 0.02 + 1e-9
        lo, hi = e["credible_interval"]
        covered += lo <= 0.06 <= hi
        assert hi - lo <= 0.05 and sum(e["posterior"]) == pytest.approx(1.0)
        assert e["delta_opt_thesis"] >= 0.09  # the printed (4-33) rewards spread (KDE noise)
    assert covered >= 7  # 90 % intervals: P(fewer than 7 of 10) = 1.3 %
    assert res["calibration"]["coverage"] >= 0.9


def test_cross_validation_stops_at_the_rank_of_the_folds():
    """A candidate whose realisations span fewer dimensions than a fold holds (nearly
    identical responses at small δ) limits the held-out table to its rank instead of failing:
    40 realisations of rank 5 beside rank-20 ones, 10 components asked."""
    ens, (m, A, rng) = gaussian_family(40, [0.04, 0.08], 3)
    low = m + 0.02 * rng.standard_normal((40, 5)) @ A[:5]
    Ws = [low, *(e.observations for e in ens)]
    L, truth = lk.cross_validated_terms(Ws, 10, folds=5, rng=np.random.default_rng(0))
    assert L.shape == (120, 3, 5) and np.isfinite(L).all()
    np.testing.assert_array_equal(np.bincount(truth), [40, 40, 40])


def test_too_few_samples_say_how_many_are_needed():
    ens, (m, _, _) = gaussian_family(12, GRID, 7)
    with pytest.raises(ConfigError, match="at least 13 per δ"):
        identify(ens, [Experiment("x", m, 0.06)])
    with pytest.raises(ConfigError, match="need at least 10"):
        lk.reduce(ens[0].observations[:6])
    with pytest.raises(ConfigError, match="N_red = 15 components need at least 16"):
        lk.reduce(ens[0].observations, 15)


def test_observed_files_units_and_resampling(tmp_path):
    t = np.arange(0.0, 50.0 + 1e-9, 0.002)
    w = 10.472 + 4.0 * np.sin(2 * np.pi * 0.37 * t)  # rad/s
    csv = tmp_path / "rig.csv"
    csv.write_text("# bit speed at 500 Hz\ndepth [m],time [s],bit_speed [rpm]\n"
                   + "".join(f"1500,{a:.4f},{b * 60 / (2 * np.pi):.8f}\n" for a, b in zip(t, w,
                                                                                    strict=True)))
    nc = tmp_path / "rig.nc"
    xr.Dataset({"bit_speed": ("time", w, {"units": "rad/s"})},
               coords={"time": ("time", t * 1e3, {"units": "ms"})}).to_netcdf(nc)
    a, b = read_observed(csv), read_observed(nc)
    np.testing.assert_allclose(a.bit_speed, w, rtol=1e-8)
    np.testing.assert_allclose(b.time, t, rtol=1e-12)
    assert a.units == {"time": "s", "bit_speed": "rpm"} and not a.assumed_units
    grid = np.arange(10.0, 40.0 + 1e-9, 0.01)
    x = on_model_grid(a, grid, 1.5)  # box averages of 5 samples: a 0.37 Hz line is untouched
    np.testing.assert_allclose(x, 10.472 + 4.0 * np.sin(2 * np.pi * 0.37 * grid), atol=2e-3)
    assert check_mean_speed(x, 10.472) == pytest.approx(1.0, abs=0.01)  # 11.1 periods
    bad = tmp_path / "bad.csv"
    bad.write_text("time [s],omega [rpm]\n0,100\n1,100\n2,100\n")
    with pytest.raises(ConfigError, match=r"missing column.*bit_speed"):
        read_observed(bad)
    bad.write_text("time [s],bit_speed [furlongs]\n0,100\n1,100\n2,100\n")
    with pytest.raises(ConfigError, match="unknown bit-speed unit"):
        read_observed(bad)
    with pytest.raises(ConfigError, match="outside the record"):
        on_model_grid(a, grid + 20.0, 1.5)
    bad.write_text("time,bit_speed\n" + "".join(f"{k},100\n" for k in range(5)))
    rec = read_observed(bad)  # no units: SI assumed (said), and 100 "rad/s" is not 100 RPM
    assert rec.assumed_units == ["time in s", "bit_speed in rad/s"]
    with pytest.raises(ConfigError, match="too coarsely"):
        on_model_grid(rec, np.arange(0.0, 4.0, 0.01), 1.5)
    with pytest.raises(ConfigError, match="check the units"):
        check_mean_speed(np.full(10, 100.0), 10.472)
    nc2 = tmp_path / "nospeed.nc"
    xr.Dataset({"rpm": ("time", w)}, coords={"time": t}).to_netcdf(nc2)
    with pytest.raises(ConfigError, match="missing variable"):
        read_observed(nc2)


def test_identify_cli_end_to_end_synthetic_and_observed(tmp_path):
    # short runs: 30 s simulated, window [10, 30] s, 3 candidates x 20 + 2 experiments
    ens = tmp_path / "ens"
    common = ["--deltas", "0.02,0.06,0.1", "--samples", "20", "--t-end", "30", "--window",
              "10:30", "--ensembles", str(ens), "--workers", "1", "--bootstrap", "20"]
    r = run_identify("--synthetic-delta", "0.06", "--experiments", "2", "--json", "--out",
                     str(tmp_path / "syn"), *common)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["delta_grid"] == [0.02, 0.06, 0.1] and len(out["log_likelihood"]) == 3
    assert out["n_red"] == 1 and out["n_red_cap"] == 1 and out["n_red_epsilon"] >= 1
    assert out["delta_opt"] in out["delta_grid"]
    assert sum(out["posterior"]) == pytest.approx(1.0)
    lo, hi = out["credible_interval"]
    assert 0.02 <= lo <= hi <= 0.1 and len(out["experiments"]) == 2
    assert out["experiment_seed"] == 2**32 and out["observation"]["window_s"] == [10.0, 30.0]
    files = {p.name for p in (tmp_path / "syn").iterdir()}
    assert {"identification.json", "convergence.png", "cap_effect.png", "log_likelihood.png",
            "experiments.png", "realisations.png", "spectrum_envelope.png"} <= files
    # a measured record (one synthetic realisation, in rpm) against the same ensembles
    from drillstring.stochastic.store import open_store

    ds = open_store(next(ens.glob("experiment_*.zarr")))
    t, w = ds["time"].values, ds["bit_speed"].values[0]
    csv = tmp_path / "rig.csv"
    csv.write_text("time [s],bit_speed [rpm]\n" + "".join(
        f"{a + 100.0:.3f},{b * 60 / (2 * np.pi):.10f}\n" for a, b in zip(t, w, strict=True)))
    r = run_identify("--observed", str(csv), "--observed-window", "110:130", "--out",
                     str(tmp_path / "obs"), *common)
    assert r.returncode == 0, r.stderr
    obs = json.loads((tmp_path / "obs" / "identification.json").read_text())
    # the same record as synthetic experiment 0 gives the same likelihood (resampling exact)
    np.testing.assert_allclose(obs["log_likelihood"], out["experiments"][0]["log_likelihood"],
                               atol=1e-6)
    assert obs["experiments"][0]["units"]["bit_speed"] == "rpm"
    for args, msg in ((["--observed-window", "140:160"], "--observed-window: the window [140,"),
                      (["--observed-window", "110:120"], "--observed-window: (110, 120) s lasts")):
        r = run_identify("--observed", str(csv), "--out", str(tmp_path / "x"), *common, *args)
        assert r.returncode == 2 and msg in r.stderr and len(r.stderr.strip().splitlines()) == 1
    csv.write_text("time [s],speed [rpm]\n0,1\n1,2\n2,3\n")
    r = run_identify("--observed", str(csv), "--out", str(tmp_path / "x"), *common)
    assert r.returncode == 2 and "missing column(s) bit_speed" in r.stderr
    r = run_identify("--synthetic-delta", "0.06", "--out", str(tmp_path / "x"), *common[:-6],
                     "--samples", "8", "--ensembles", str(tmp_path / "few"), "--workers", "1")
    assert r.returncode == 2 and "at least 13 per δ" in r.stderr
    # input errors come before any ensemble is simulated (a fresh ensembles folder stays absent)
    for args, msg in ((["--observed", str(tmp_path / "none.csv")], "--observed: file not found"),
                      (["--synthetic-delta", "0.06", "--deltas", "0.02,0.9"], "--deltas: [0.9]"),
                      (["--synthetic-delta", "0.7"], "--synthetic-delta: 0.7 lies outside")):
        fresh = tmp_path / "fresh"
        r = run_identify(*args, "--samples", "20", "--t-end", "30", "--window", "10:30",
                         "--ensembles", str(fresh), "--workers", "1", "--out",
                         str(tmp_path / "x"), timeout=60)
        assert r.returncode == 2 and msg in r.stderr and len(r.stderr.strip().splitlines()) == 1
        assert not fresh.exists()


@pytest.mark.slow
def test_identification_study_at_delta_006():
    """10 synthetic experiments at delta_true = 0.06, 150 realisations per candidate
    (0.01 .. 0.10), default window and band.  Stores go to $DRILLSTRING_IDENTIFY_ENSEMBLES
    (reused when present) or a temporary folder; ~10 min on 2 busy cores."""
    import tempfile

    from drillstring.config import axial_torsional_config
    from drillstring.identification import ensembles as idn
    from drillstring.identification.estimator import run

    where = os.environ.get("DRILLSTRING_IDENTIFY_ENSEMBLES") or tempfile.mkdtemp()
    cfg = idn.identification_config(axial_torsional_config())
    ident = run(cfg, list(idn.DEFAULT_DELTAS), 150, 0, where, synthetic_delta=0.06,
                    experiments=10, workers=2)
    s = ident.summary
    rows = s["experiments"]
    print(f"\nN_red {s['n_red']} (N_eps {s['n_red_epsilon']}), tau {s['temperature']}")
    for e in rows:
        print(e["label"], e["delta_opt"], e["credible_interval"], "G12 bound",
              e["germ_oracle"]["offdiagonal_credible_interval"])
    inside = [lo <= 0.06 <= hi for lo, hi in (e["credible_interval"] for e in rows)]
    excl = sum(e["credible_interval"][0] > 0.02 + 1e-9 for e in rows)
    bound = sum(e["germ_oracle"]["offdiagonal_credible_interval"][0] > 0.02 + 1e-9
                for e in rows)
    # held-out coverage at delta = 0.06 is ~0.95: P(fewer than 7 of 10) < 2 %
    assert sum(inside) >= 7
    # G_12 alone (all the spectrum carries) excludes delta <= 0.02 in ~46 % of experiments;
    # the method ~34 %: P(none of 10) ~ 2 %, and it may not beat the bound by more than luck
    assert 1 <= excl <= bound + 3
    assert s["calibration"]["coverage"] >= 0.9 and len(rows) >= 9
