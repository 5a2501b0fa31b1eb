"""``calibrate``: a bit-rock law fitted to synthetic noisy records recovers its parameters."""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest

from drillstring.api.calibration import calibrate
from drillstring.config import BitRock, ConfigError, read_config
from drillstring.interactions.bit.laws import force_torque

N, RATE = 6000, 100.0     # 60 s at 100 Hz
NOISE_T = 40.0            # N m, torque noise (about 1 % of the thesis torque)


def _signals(seed: int = 1, stick: int = 500):
    rng = np.random.default_rng(seed)
    t = np.arange(N) / RATE
    w = 8.0 + 6.0 * np.sin(2 * np.pi * 0.3 * t) + rng.uniform(-1, 1, N)
    w[:stick] = rng.uniform(-0.1, 0.1, stick)     # a stick phase at the start
    wob = 100e3 + 15e3 * np.sin(2 * np.pi * 0.13 * t + 1.0)
    return rng, t, w, wob


def _write(path, t, w, torque, wob, rop=None):
    cols = {"time [s]": t, "bit_speed [rad/s]": w, "torque_on_bit [kN m]": torque / 1e3,
            "weight_on_bit [kN]": wob / 1e3}
    if rop is not None:
        cols["rop [m/h]"] = rop * 3600
    np.savetxt(path, np.column_stack(list(cols.values())), delimiter=",",
               header=",".join(cols), comments="")
    return path


def _recovered(cal, truth):
    for key, value in truth.items():
        se = cal.standard_errors[key]
        assert 0 < se < 0.1 * abs(value), (key, se)
        # a fit within 3.5 standard errors (the noise is Gaussian, the model exact)
        assert abs(cal.parameters[key] - value) < 3.5 * se, (key, cal.parameters[key], value, se)


def test_stribeck_recovered_from_a_noisy_record(tmp_path):
    rng, t, w, wob = _signals()
    mu_s, mu_k, w_s, c_v, r = 0.9, 0.4, 2.0, 30.0, 0.1
    e = BitRock().regularization
    torque = (wob * r * (mu_k + (mu_s - mu_k) * np.exp(-np.abs(w) / w_s))
              * w / np.sqrt(w**2 + e**2) + c_v * w) + rng.normal(0, NOISE_T, N)
    cal = calibrate(_write(tmp_path / "r.csv", t, w, torque, wob), "stribeck")
    assert cal.n_stick == 500 and cal.n_samples == N - 500 and cal.n_off_bottom == 0
    _recovered(cal, {"bitrock.stribeck.static_friction": mu_s,
                     "bitrock.stribeck.kinetic_friction": mu_k,
                     "bitrock.stribeck.stribeck_speed": w_s, "bitrock.stribeck.viscous": c_v})
    assert cal.rms_residual_n_m == pytest.approx(NOISE_T, rel=0.05)
    assert cal.r_squared > 0.95


def test_friction_3_33_recovered_within_a_window(tmp_path):
    rng, t, w, wob = _signals(2)
    mu, a1, a2 = 0.05, 0.6, 0.3
    torque = mu * wob * (np.tanh(w) + a1 * w / (1 + a2 * w**2)) + rng.normal(0, NOISE_T, N)
    cal = calibrate(_write(tmp_path / "r.csv", t, w, torque, wob), "friction-3-33",
                    window=(10.0, 60.0))
    assert cal.window_s == [10.0, 60.0] and cal.n_stick == 0
    assert cal.n_samples == np.count_nonzero(t >= 10.0)
    _recovered(cal, {"bitrock.friction_3_33.mu_bit": mu, "bitrock.friction_3_33.alpha1": a1,
                     "bitrock.friction_3_33.alpha2": a2})


def test_detournay_and_thesis_recovered_with_rop(tmp_path):
    rng, t, w, _ = _signals(3, stick=0)
    rop = 3e-3 + 1e-3 * np.sin(2 * np.pi * 0.21 * t)
    truth = {"specific_energy": 1.5e8, "force_ratio": 0.8, "contact_strength": 5e7,
             "friction": 0.4}
    br = BitRock.model_validate(BitRock().model_dump() | {"law": "detournay", "detournay":
                                BitRock().detournay.model_dump() | truth})
    f, tb = force_torque(rop, w, br)
    torque, wob = -tb + rng.normal(0, NOISE_T, N), -f + rng.normal(0, 500.0, N)
    cal = calibrate(_write(tmp_path / "d.csv", t, w, torque, wob, rop), "detournay")
    assert cal.fitted_quantities == ["torque", "wob"]
    _recovered(cal, {f"bitrock.detournay.{k}": v for k, v in truth.items()})
    # the thesis law: torque from the measured ROP, ROP from (3-30)
    th = BitRock(a4=7e6, a5=2000.0)
    wob = 100e3 + 15e3 * np.sin(2 * np.pi * 0.13 * t + 1.0)
    from drillstring.interactions.bit.thesis import rate_of_penetration
    rop = rate_of_penetration(-wob, w, th) + rng.normal(0, 2e-5, N)
    torque = -force_torque(rop, w, th)[1] + rng.normal(0, NOISE_T, N)
    cal = calibrate(_write(tmp_path / "t.csv", t, w, torque, wob, rop), "thesis")
    assert cal.fitted_quantities == ["torque", "rop"]
    _recovered(cal, {"bitrock.a4": 7e6, "bitrock.a5": 2000.0, "bitrock.a1": th.a1,
                     "bitrock.a2": th.a2, "bitrock.a3": th.a3})


def test_command_writes_json_and_a_fragment_simulate_takes(tmp_path, capsys):
    from drillstring.cli import main
    rng, t, w, wob = _signals(4)
    torque = 0.045 * wob * (np.tanh(w) + w / (1 + w**2)) + rng.normal(0, NOISE_T, N)
    rec = _write(tmp_path / "r.csv", t, w, torque, wob)
    out = tmp_path / "cal"
    assert main(["calibrate", str(rec), "--law", "friction-3-33", "--json", "--window",
                 "5:60", "--out", str(out)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert {"law", "parameters", "standard_errors", "r_squared", "rms_residual_n_m",
            "n_samples", "window_s"} <= set(doc)
    assert doc["law"] == "friction-3-33" and doc["window_s"] == [5.0, 60.0]
    fragment = tomllib.loads((out / "bit_law.toml").read_text())
    assert fragment["bitrock"]["law"] == "friction-3-33"
    cfg = read_config(out / "bit_law.toml")
    assert cfg.bitrock.friction_3_33.mu_bit == pytest.approx(
        doc["parameters"]["bitrock.friction_3_33.mu_bit"], rel=1e-15)
    assert math.isclose(cfg.bitrock.friction_3_33.mu_bit, 0.045, rel_tol=0.02)
    assert read_config(out / "fitted_config.toml").bitrock == cfg.bitrock
    assert (out / "calibration.png").stat().st_size > 0


@pytest.mark.parametrize("argv, expected", [
    (["--law", "coulomb"], "invalid choice: 'coulomb'"),
    (["--law", "stribeck", "--window", "100:200"], "--window: 100:200 s is outside the record"),
    (["--law", "stribeck", "--set", "bitrock.stribeck.stribeck_speed=500.0",
      "--allow-implausible"], "bitrock.stribeck.stribeck_speed = 500 is outside the bounds"),
])
def test_bad_input_is_one_line_exit_2(tmp_path, capsys, argv, expected):
    from drillstring.cli import main
    _, t, w, wob = _signals(5)
    rec = _write(tmp_path / "r.csv", t, w, 0.04 * wob, wob)
    try:
        code = main(["calibrate", str(rec), *argv, "--out", str(tmp_path / "o")])
    except SystemExit as exc:     # argparse's own errors
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert expected in err and len(err.splitlines()) == 1, err


def test_unknown_law_in_the_api_names_it():
    with pytest.raises(ConfigError, match=r"^law = 'coulomb' is not a bit-rock law"):
        calibrate("missing.csv", "coulomb")


def test_record_written_by_simulate_gives_back_the_thesis_constants(tmp_path):
    # the response of the thesis law is a noise-free record of (3-30)-(3-31): the fit of a
    # NetCDF record (response.nc) returns the Appendix F constants it was simulated with
    import drillstring
    r = drillstring.simulate(t_end=10.0)
    r.dataset.to_netcdf(tmp_path / "response.nc")
    cal = calibrate(tmp_path / "response.nc", "thesis",
                    config=drillstring.axial_torsional_config().model_copy(
                        update={"bitrock": BitRock(a1=3e-3, a2=5e-8, a3=1.2e-4, a4=8e6,
                                                   a5=1300.0)}))
    truth = BitRock()
    for key in ("a1", "a2", "a3", "a4", "a5"):
        assert cal.parameters[f"bitrock.{key}"] == pytest.approx(getattr(truth, key),
                                                                 rel=1e-6), key
    assert cal.rms_residual_n_m < 1e-3 and cal.fitted_quantities == ["torque", "rop"]
