"""A Monte Carlo of a rotation off bottom in a deviated well with random friction along the
string (issue 17, item 4): the store's own layout and measures, the friction factor of each
realisation in the store, and a realisation against a deterministic rerun of
``drillstring.simulate`` with the same friction coefficients."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import drillstring as dst
from drillstring.cli import main
from drillstring.config import load_config, with_overrides
from drillstring.stochastic.adapters import AXIAL_TORSIONAL, AXIAL_TORSIONAL_OFF_BOTTOM
from drillstring.stochastic.store import DONE, open_store

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
S_WELL = load_config(EXAMPLES / "s_shaped_well.toml")
OFF_BOTTOM = with_overrides(S_WELL, ["operation.off_bottom=true",
                                     'operation.initial_rotation="steady"',
                                     "simulation.t_end=0.6", "simulation.window=[0.3, 0.6]"])
DELTA, SEED = 0.3, 4


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("offbottom") / "mc.zarr"
    mc = dst.monte_carlo(OFF_BOTTOM, samples=2, delta_friction=DELTA, out=path, workers=1,
                         seed=SEED)
    assert mc.done == 2, dst.statistics(mc).failure_reasons
    return path


def _scaled(cfg, factor: float):
    """``cfg`` with every friction coefficient along the string times ``factor``."""
    t = cfg.trajectory
    keys = [f"trajectory.friction_coefficient={t.friction_coefficient * factor!r}",
            f"trajectory.static_friction_coefficient={t.static_friction_coefficient * factor!r}"]
    for i, iv in enumerate(t.friction_intervals):
        keys += [f"trajectory.friction_intervals.{i}.friction_coefficient="
                 f"{iv.friction_coefficient * factor!r}",
                 f"trajectory.friction_intervals.{i}.static_friction_coefficient="
                 f"{iv.static_friction_coefficient * factor!r}"]
    return with_overrides(cfg, keys)


def test_an_off_bottom_store_holds_the_off_bottom_layout(store):
    ds = open_store(store)
    assert ds.attrs["operation"] == "off-bottom"
    assert set(AXIAL_TORSIONAL_OFF_BOTTOM.series) == {"bit_speed", "surface_torque"}
    for q, units in AXIAL_TORSIONAL_OFF_BOTTOM.series.items():
        assert q in ds and np.isfinite(ds[q].values).all()
        assert ds[q].attrs["units"] == units
    for key, units in AXIAL_TORSIONAL_OFF_BOTTOM.summary.items():
        assert ds[key].attrs["units"] == units
    # nothing of the rock: no ROP, no weight or torque on bit, no damage per metre drilled
    assert not {"rop", "weight_on_bit", "mean_rop_m_s", "fatigue_damage"} & set(ds.variables)
    assert (ds["status"].values == DONE).all()
    ff = ds["friction_factor"]
    assert ff.attrs["units"] == "1" and ff.attrs["delta_f"] == DELTA
    assert "Gamma" in ff.attrs["distribution"] and "mean 1" in ff.attrs["distribution"]


def test_a_realisation_is_the_deterministic_run_with_its_friction_factor(store):
    ds = open_store(store)
    factor = float(ds["friction_factor"].values[0])
    assert abs(factor - 1.0) > 0.05      # a realisation whose friction differs
    r = dst.simulate(_scaled(OFF_BOTTOM, factor))
    s = r.summary
    assert r.status == "ok"
    np.testing.assert_allclose(ds["surface_torque"].values[0], r.dataset["surface_torque"],
                               rtol=1e-7)
    np.testing.assert_allclose(ds["bit_speed"].values[0], r.dataset["bit_speed"], rtol=1e-7)
    # the same to round-off (the swing and the stick-slip of a steady rotation are round-off)
    torque = s["surface_torque_mean_n_m"]
    for key, scale in (("surface_torque_mean_n_m", torque), ("surface_torque_max_n_m", torque),
                       ("surface_torque_min_n_m", torque), ("surface_torque_swing_n_m", torque),
                       ("torque_drag_surface_torque_n_m", torque),
                       ("break_off_torque_n_m", torque),
                       ("mean_bit_speed_rad_s", s["mean_bit_speed_rad_s"]),
                       ("stick_slip_factor", 1.0), ("stuck_fraction", 1.0)):
        assert float(ds[key].values[0]) == pytest.approx(s[key], abs=1e-8 * scale), key
    # a steady rotation: the mean surface torque is the soft string's rotating torque with
    # the realisation's friction (+0.2 %: the damping of the rigid rotation), the independent
    # torque-and-drag solution of the scaled friction coefficients
    td = dst.torque_drag(_scaled(S_WELL, factor))
    assert float(ds["torque_drag_surface_torque_n_m"].values[0]) == pytest.approx(
        td.rotating_surface_torque_n_m, rel=1e-9)
    assert float(ds["surface_torque_mean_n_m"].values[0]) == pytest.approx(
        td.rotating_surface_torque_n_m, rel=5e-3)


def test_the_stored_friction_factors_follow_the_stated_distribution(store):
    from drillstring.stochastic.adapters import make_adapter
    from drillstring.stochastic.uncertainty import Uncertainty, draws

    ds = open_store(store)
    unc = Uncertainty(**json.loads(ds.attrs["uncertainty"]))
    adapter = make_adapter("axial-torsional", OFF_BOTTOM)
    # the stored factors are the draws of the seed rule (nothing integrated) ...
    for i in range(2):
        assert draws(adapter, unc, SEED, i)[2] == ds["friction_factor"].values[i]
    # ... of the stated law: mean 1, coefficient of variation delta_f
    x = np.array([draws(adapter, unc, SEED, i)[2] for i in range(4000)])
    delta = ds["friction_factor"].attrs["delta_f"]
    assert x.min() > 0.0 and x.mean() == pytest.approx(1.0, abs=4 * delta / np.sqrt(x.size))
    assert x.std() / x.mean() == pytest.approx(delta, rel=0.05)


def test_the_statistics_of_an_off_bottom_store(store, tmp_path, capsys):
    st = dst.statistics(store)
    assert st.operation == "off-bottom" and st.n_done == 2 and st.n_lifted_off_kept == 0
    assert set(st.measures) == {*AXIAL_TORSIONAL_OFF_BOTTOM.summary, "friction_factor"} - {
        "fundamental_frequency_hz"}      # a steady rotation: no fundamental (undefined)
    ff = open_store(store)["friction_factor"].values
    assert st.measures["friction_factor"].mean == pytest.approx(ff.mean())
    names = {p.name for p in st.plot(tmp_path / "fig")}
    assert {"envelope_bit_speed.png", "envelope_surface_torque.png"} <= names
    assert not any("rop" in n or "weight_on_bit" in n for n in names)
    rc = main(["-q", "stats", str(store)])
    out = capsys.readouterr().out
    assert rc == 0 and "off bottom" in out and "surface_torque_swing_n_m" in out
    assert "n_lifted_off_kept" not in out


def test_an_on_bottom_store_keeps_its_layout(tmp_path):
    """A drilling store without random friction has the layout of the stores written before
    the off-bottom one (no ``operation`` attribute, no ``friction_factor``); with random
    friction it adds the factor, and nothing else."""
    import xarray as xr

    from drillstring.stochastic.store import _create_store
    from drillstring.stochastic.uncertainty import Uncertainty

    t = np.linspace(0.0, 1.0, 11)
    det = xr.Dataset({q: ("time", np.zeros(t.size)) for q in AXIAL_TORSIONAL.series},
                     coords={"time": t})
    cfg = dst.axial_torsional_config()
    _create_store(tmp_path / "a.zarr", cfg, Uncertainty(bitrock=0.1), 0, 3, det)
    _create_store(tmp_path / "b.zarr", cfg, Uncertainty(friction=0.2), 0, 3, det)
    a, b = open_store(tmp_path / "a.zarr"), open_store(tmp_path / "b.zarr")
    assert "operation" not in a.attrs and "friction_factor" not in a
    assert set(b.variables) - set(a.variables) == {"friction_factor"}
    assert np.isnan(b["friction_factor"].values).all()    # pending: not yet drawn
    assert dst.statistics(a).operation == "drilling"


def test_off_bottom_on_the_command_line_and_the_full_model_refuses_it(tmp_path, capsys):
    rc = main(["-q", "montecarlo", "--model", "full", "--off-bottom", "--samples", "1",
               "--out", str(tmp_path / "f.zarr")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "--off-bottom" in err


def test_an_off_bottom_ensemble_with_a_top_drive(store, tmp_path):
    mc = dst.monte_carlo(OFF_BOTTOM, samples=1, delta_friction=DELTA, out=tmp_path / "td.zarr",
                         workers=1, seed=SEED, top_drive="soft-torque")
    ds = open_store(mc.store)
    assert mc.done == 1, dst.statistics(mc).failure_reasons
    # the top drive holds the set point: the surface torque is the soft string's torque of the
    # realisation's friction (the integrator's tau_top), as for the imposed speed
    assert float(ds["surface_torque_mean_n_m"].values[0]) == pytest.approx(
        float(ds["torque_drag_surface_torque_n_m"].values[0]), rel=5e-3)
    # the same seed, the same draws: the top drive changes none
    assert ds["friction_factor"].values[0] == open_store(store)["friction_factor"].values[0]


@pytest.mark.slow
def test_off_bottom_stick_slip_of_each_realisation_against_aarsnes_and_shor(tmp_path):
    """30 RPM from rest, 40 s: each realisation's stick-slip against the estimates of its own
    friction (as test_along_string's deterministic one): the mean surface torque is the soft
    string's rotating torque (the stick-slip only redistributes it in time), and the swing
    lies between 0.4 and 1.05 times 2 (tau_max - tau_k)."""
    cfg = with_overrides(S_WELL, ["operation.off_bottom=true",
                                  'operation.initial_rotation="rest"', "simulation.t_end=40.0",
                                  "simulation.window=[20.0, 40.0]"])
    mc = dst.monte_carlo(cfg, rpm=30.0, samples=6, delta_friction=0.2, out=tmp_path / "s.zarr",
                         workers=1, seed=1)
    assert mc.done == 6
    ds = open_store(mc.store)
    tau_k = ds["torque_drag_surface_torque_n_m"].values
    tau_s = ds["break_off_torque_n_m"].values
    np.testing.assert_allclose(tau_k / ds["friction_factor"].values, tau_k[0] / ds[
        "friction_factor"].values[0], rtol=1e-9)       # the soft string's torque scales with F
    np.testing.assert_allclose(ds["surface_torque_mean_n_m"].values, tau_k, rtol=1e-2)
    swing = ds["surface_torque_swing_n_m"].values / (2 * (tau_s - tau_k))
    assert np.all((swing > 0.4) & (swing < 1.05)), swing
    assert np.all(ds["stick_slip_factor"].values > 0.5)
