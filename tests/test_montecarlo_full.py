"""Monte Carlo of the full 3D model (issue 5): a tiny ensemble (20 lateral + 2 torsional +
2 axial modes, 4 s simulated, window 2-4 s; ~0.2 s a realisation) through the same driver as
the axial-torsional model: reproducible with 1 and 2 workers, resumable, failures recorded,
statistics and figures of the radial displacement."""

import json

import numpy as np
import pytest
import zarr

from drillstring.config import Config, ConfigError, with_overrides
from drillstring.dynamics.integrate import IntegrationError
from drillstring.stochastic.adapters import FULL
from drillstring.stochastic.runner import run_montecarlo
from drillstring.stochastic.store import FAILED, INTEGRATION_FAILED, PENDING, open_store
from drillstring.stochastic.uncertainty import Uncertainty
from helpers import assert_same_store, run_drillstring

TINY = ["simulation.modes.lateral=20", "simulation.modes.torsional=2",
        "simulation.modes.axial=2", "simulation.t_end=4.0", "simulation.window=[2.0, 4.0]"]
UNC = Uncertainty(bitrock=0.05, mass=0.01, damping=0.01, stiffness=0.01)


@pytest.fixture(scope="module")
def cfg():
    return with_overrides(Config(), TINY)


@pytest.fixture(scope="module")
def reference(cfg, tmp_path_factory):
    store = tmp_path_factory.mktemp("full") / "ref.zarr"
    counts = run_montecarlo(cfg, UNC, 3, 5, store, workers=1, model="full")
    assert counts == {"requested": 3, "done": 3, "failed": 0, "computed_now": 3}
    return store


def test_layout_of_a_full_store(reference):
    ds = open_store(reference)
    assert ds.attrs["model"] == "full"
    n_pos = len(Config().full_model.positions)
    for q in FULL.series:
        assert ds[q].dims == ("sample", "time")
    assert ds["radial"].dims == ("sample", "time", "position")
    assert ds["radial"].shape == (3, ds.sizes["time"], n_pos)
    assert ds["deterministic_radial"].dims == ("time", "position")
    assert ds["radial_max_steady_m"].dims == ("sample", "position")
    np.testing.assert_array_equal(ds["position"].values, Config().full_model.positions)
    assert np.all(ds["clearance"].values > 0)
    for s in ("mean_rop_m_s", "fundamental_frequency_hz", "stick_slip_field_index"):
        assert np.all(np.isfinite(ds[s].values))
    # the max radial measure is the max of the stored series over the window
    t = ds["time"].values
    w = (t >= 2.0) & (t <= 4.0)
    np.testing.assert_allclose(ds["radial_max_steady_m"].values,
                               ds["radial"].values[:, w, :].max(axis=1))
    # realisations differ (seeds spawned per index)
    assert np.unique(ds["mean_rop_m_s"].values).size == 3


def test_zero_dispersion_reproduces_the_deterministic_full_response(cfg, tmp_path):
    store = tmp_path / "d0.zarr"
    run_montecarlo(cfg, Uncertainty(), 1, 0, store, workers=1, model="full")
    ds = open_store(store)
    for q in (*FULL.series, *FULL.fields):
        np.testing.assert_array_equal(ds[q].values[0], ds[f"deterministic_{q}"].values)


def test_same_store_with_one_and_two_workers(cfg, reference, tmp_path):
    store = tmp_path / "two.zarr"
    run_montecarlo(cfg, UNC, 3, 5, store, workers=2, model="full")
    assert_same_store(reference, store)


def test_resume_computes_only_the_missing_rows(cfg, reference, tmp_path):
    import shutil

    store = tmp_path / "resumed.zarr"
    shutil.copytree(reference, store)
    # as after a kill: row 1 written but its status flag (written last) not yet
    zarr.open_group(str(store), mode="r+")["status"][1] = PENDING
    counts = run_montecarlo(cfg, UNC, 3, 5, store, workers=1, model="full")
    assert counts["computed_now"] == 1 and counts["done"] == 3
    assert_same_store(reference, store)
    assert run_montecarlo(cfg, UNC, 3, 5, store, workers=1, model="full")["computed_now"] == 0


def test_mixing_models_or_settings_is_refused(cfg, reference):
    from drillstring.config import axial_torsional_config

    with pytest.raises(ConfigError, match="holds the full model"):
        run_montecarlo(axial_torsional_config(), UNC, 3, 5, reference, workers=1)
    with pytest.raises(ConfigError, match="refusing to mix"):
        run_montecarlo(cfg, UNC, 3, 6, reference, workers=1, model="full")


def test_a_failed_realisation_is_recorded(cfg, tmp_path, monkeypatch):
    from drillstring.dynamics.full import FullString

    real = FullString.simulate

    def flaky(self, *a, bitrock_germ=None, **kw):
        if bitrock_germ is not None and bitrock_germ[0, 0] > 1.0:   # some realisations fail
            raise IntegrationError("time integration failed at t = 1 s (test)")
        return real(self, *a, bitrock_germ=bitrock_germ, **kw)

    monkeypatch.setattr(FullString, "simulate", flaky)
    store = tmp_path / "flaky.zarr"
    counts = run_montecarlo(cfg, Uncertainty(bitrock=0.1), 4, 1, store, workers=1, model="full")
    ds = open_store(store)
    failed = np.flatnonzero(ds["status"].values == FAILED)
    assert counts["failed"] == failed.size > 0 and counts["done"] + counts["failed"] == 4
    assert np.all(ds["bitrock_germ"].values[failed, 0, 0] > 1.0)
    assert np.all(ds["failure"].values[failed] == INTEGRATION_FAILED)
    assert np.isnan(ds["radial"].values[failed]).all()
    reasons = json.loads(ds.attrs["failures"])
    assert set(reasons) == {str(i) for i in failed} and "test" in next(iter(reasons.values()))


def test_statistics_and_cli_stats_of_a_full_store(reference, tmp_path):
    from drillstring.stochastic.statistics import envelopes, spectrum_envelopes, summary_statistics

    ds = open_store(reference)
    s = summary_statistics(ds)
    assert s["model"] == "full" and s["n_done"] == 3 and len(s["conv"]) == 3
    for x in (700, 1520, 1560):
        assert f"radial_max_steady_m@{x}m" in s["measures"]
    assert {"mean_rop_m_s", "fundamental_frequency_hz",
            "stick_slip_field_index"} <= set(s["measures"])
    env = envelopes(ds, "radial")
    assert env["mean"].dims == ("time", "position") and env["mean"].attrs["units"] == "m"
    assert np.all(env["lower"].values <= env["upper"].values)
    assert spectrum_envelopes(ds).attrs["n_realisations"] == 3
    out = run_drillstring("stats", str(reference), "--plot", str(tmp_path / "plots"),
                          timeout=120)
    assert out.returncode == 0, out.stderr
    assert "full model" in out.stdout and "n_lifted_off_kept: 0" in out.stdout
    assert "radial_max_steady_m@700m" in out.stdout
    for x in (700, 1520, 1560):
        assert (tmp_path / "plots" / f"envelope_radial_{x}m.png").stat().st_size > 0
    run = json.loads((tmp_path / "plots" / "run.json").read_text())
    assert run["model"] == "full"


def test_cli_montecarlo_model_full(tmp_path):
    store = tmp_path / "cli.zarr"
    sets = [a for s in TINY for a in ("--set", s)]
    out = run_drillstring("montecarlo", "--model", "full", "--samples", "2", "--delta-bitrock",
                          "0.05", "--workers", "1", "--quiet", "--out", str(store), *sets,
                          timeout=120)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == {"requested": 2, "done": 2, "failed": 0,
                                      "computed_now": 2}
    ds = open_store(store)
    assert ds.attrs["model"] == "full" and json.loads(ds.attrs["run"])["model"] == "full"
