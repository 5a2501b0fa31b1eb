"""``drillstring analyze`` and :func:`drillstring.analyze`: records with known answers (a sine,
a stick-slip wave of known stick fraction), a record written by ``simulate`` (the same
measures as its ``summary.json``), the reader's two unit notations and chunks, bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import drillstring
from drillstring.cli import main
from drillstring.config import ConfigError
from drillstring.post.records import read_record

RPM = 60.0 / (2 * np.pi)


def _csv(path, columns: dict[str, np.ndarray]) -> None:
    np.savetxt(path, np.column_stack(list(columns.values())), delimiter=",",
               header=",".join(columns), comments="")


@pytest.fixture(scope="module")
def sine(tmp_path_factory):
    """ω = ω0 + a sin(2π f0 t), 100 s at 100 Hz, in rpm with suffix units; TOB and WOB in kN m
    and kN in brackets in a second file of the same samples."""
    d = tmp_path_factory.mktemp("sine")
    t = np.arange(0.0, 100.0, 0.01)
    w = 10.0 + 3.0 * np.sin(2 * np.pi * 0.25 * t)
    tob = 5e3 + 1e3 * np.sin(2 * np.pi * 0.25 * t)
    wob = 1e5 + 2e4 * np.cos(2 * np.pi * 0.25 * t)
    _csv(d / "suffix.csv", {"time_s": t, "bit_speed_rpm": w * RPM, "top_speed_rpm": 100 + 0 * t,
                            "torque_on_bit_n_m": tob, "weight_on_bit_n": wob,
                            "rop_m_h": np.full_like(t, 18.0), "depth_m": t})
    _csv(d / "brackets.csv", {"time [s]": t, "bit_speed [rad/s]": w,
                              "torque_on_bit [kN m]": tob / 1e3, "weight_on_bit [kN]": wob / 1e3})
    return d


def test_a_sine_gives_its_known_measures(sine):
    a = drillstring.analyze(sine / "suffix.csv", window=(20.0, 80.0))
    assert a.window_s == [20.0, 80.0] and a.n_samples == 6001 and not a.resampled
    assert a.mean_bit_speed_rad_s == pytest.approx(10.0, abs=1e-3)
    assert a.mean_top_speed_rad_s == pytest.approx(100 / RPM, rel=1e-12)
    # both indices equal a/ω0 for a sinusoid (integrity.stick_slip_factor)
    assert a.stick_slip_field_index == pytest.approx(0.3, rel=1e-4)
    assert a.stick_slip_factor == pytest.approx(0.3, rel=1e-4)
    assert a.stick_fraction == 0.0 and a.stick_threshold_rad_s == 0.5
    assert a.fundamental_frequency_hz == pytest.approx(0.25, rel=1e-4)
    assert a.torque_on_bit.mean_n_m == pytest.approx(5e3, rel=1e-4)
    assert a.torque_on_bit.max_n_m == pytest.approx(6e3, rel=1e-6)
    assert a.torque_on_bit.std_n_m == pytest.approx(1e3 / math.sqrt(2), rel=1e-3)
    assert a.weight_on_bit.min_n == pytest.approx(8e4, rel=1e-6)
    assert a.mean_rop_m_h == pytest.approx(18.0, rel=1e-12)
    # 15 periods: 15 full cycles of range 2 kN m, plus the half cycles at the ends
    rf = a.torque_rainflow
    assert rf.max_range_n_m == pytest.approx(2e3, rel=1e-6)
    assert 15.0 <= rf.cycles <= 16.0 and rf.cycles_above_half_max_range >= 15.0
    assert sum(rf.range_counts) == pytest.approx(rf.cycles)
    # the spectrum's highest line is the fundamental, at the FFT resolution 1/60 Hz
    assert a.frequency_hz[np.argmax(a.spectrum)] == pytest.approx(0.25, abs=1 / 60)
    # the bracket notation, other units, gives the same measures
    b = drillstring.analyze(sine / "brackets.csv", window=(20.0, 80.0))
    for key in ("mean_bit_speed_rad_s", "stick_slip_field_index", "fundamental_frequency_hz"):
        assert getattr(b, key) == pytest.approx(getattr(a, key), rel=1e-9), key
    assert b.torque_on_bit.mean_n_m == pytest.approx(a.torque_on_bit.mean_n_m, rel=1e-9)
    assert b.mean_top_speed_rad_s is None and b.mean_rop_m_s is None


def test_a_stick_slip_wave_gives_its_stick_fraction(tmp_path):
    """Period T: stuck (ω = 0) for T_s, then ω = A sin²(π u), u = (τ − T_s)/(T − T_s).
    |ω| < ω_th also near the slip's ends: the stick fraction is
    (T_s + 2 (T − T_s) arcsin(sqrt(ω_th / A)) / π) / T; the field index (A − 0)/(2 ω_mean)
    with ω_mean = A (T − T_s)/(2T); the factor (4-57) is 1."""
    T, Ts, A, th = 4.0, 1.2, 25.0, 0.5
    t = np.arange(0.0, 200.0, 0.002)
    tau = np.mod(t, T)
    w = np.where(tau < Ts, 0.0, A * np.sin(np.pi * (tau - Ts) / (T - Ts)) ** 2)
    _csv(tmp_path / "ss.csv", {"time [s]": t, "bit_speed [rad/s]": w})
    a = drillstring.analyze(tmp_path / "ss.csv", window=(40.0, 200.0 - 0.002),
                            stick_threshold=th)
    expected = (Ts + 2 * (T - Ts) * math.asin(math.sqrt(th / A)) / math.pi) / T
    assert a.stick_fraction == pytest.approx(expected, abs=2e-3)
    assert a.stick_slip_field_index == pytest.approx(T / (T - Ts), rel=2e-3)
    assert a.stick_slip_factor == pytest.approx(1.0, rel=1e-9)
    assert a.fundamental_frequency_hz == pytest.approx(1 / T, rel=1e-3)
    higher = drillstring.analyze(tmp_path / "ss.csv", stick_threshold=5.0)
    assert higher.stick_fraction > a.stick_fraction


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    d = tmp_path_factory.mktemp("sim")
    r = drillstring.simulate(t_end=20.0)
    r.save(d, plot=False)
    return r, d


def test_a_simulated_response_gives_the_measures_of_its_summary(simulated):
    r, d = simulated
    s = json.loads((d / "summary.json").read_text())
    a = drillstring.analyze(d / "response.nc", window=r.window)
    assert a.mean_bit_speed_rad_s == pytest.approx(s["mean_bit_speed_rad_s"], rel=1e-12)
    assert a.stick_slip_field_index == pytest.approx(s["stick_slip_by_definition"]["field"],
                                                     rel=1e-12)
    assert a.stick_slip_factor == pytest.approx(s["stick_slip_by_definition"]["thesis"],
                                                rel=1e-12)
    assert a.fundamental_frequency_hz == pytest.approx(s["fundamental_frequency_hz"], rel=1e-12)
    assert a.mean_rop_m_s == pytest.approx(s["mean_rop_m_s"], rel=1e-12)
    assert a.weight_on_bit.mean_n == pytest.approx(s["mean_weight_on_bit_n"], rel=1e-12)
    # the top speed of a simulated response is its attribute
    assert a.mean_top_speed_rad_s == pytest.approx(2 * np.pi * s["rpm"] / 60, rel=1e-12)


def test_the_cli_writes_the_json_keys_and_the_figures(simulated, tmp_path, capsys):
    _, d = simulated
    out = tmp_path / "an"
    assert main(["analyze", str(d / "response.nc"), "--window", "12:20", "--json",
                 "--out", str(out)]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed == json.loads((out / "analysis.json").read_text())
    for key in ("mean_bit_speed_rad_s", "stick_slip_field_index", "stick_slip_factor",
                "stick_fraction", "fundamental_frequency_hz", "window_s"):
        assert key in printed, key
    assert printed["window_s"] == [12.0, 20.0]
    names = {p.name for p in out.iterdir()}
    assert {"record_series.png", "bit_speed_spectrum.png", "torque_speed.png", "wob_speed.png",
            "analysis.nc", "run.json"} <= names


def test_chunks_and_windows_read_the_same_samples(sine):
    whole = read_record(sine / "suffix.csv", ("bit_speed",), ("torque_on_bit", "rop"))
    small = read_record(sine / "suffix.csv", ("bit_speed",), ("torque_on_bit", "rop"),
                        chunk_rows=333)
    assert np.array_equal(whole.time, small.time)
    assert all(np.array_equal(whole.series[q], small.series[q]) for q in whole.series)
    part = read_record(sine / "suffix.csv", window=(30.0, 31.0), chunk_rows=50)
    assert part.time[0] == pytest.approx(30.0) and part.time[-1] == pytest.approx(31.0)
    assert part.time.size == 101 and part.span == (0.0, pytest.approx(99.99))
    assert whole.units["bit_speed"] == "rpm" and whole.units["rop"] == "m/h"


def test_the_checks_hold_across_blocks(tmp_path):
    path = tmp_path / "b.csv"
    path.write_text("time [s],bit_speed [rpm]\n0,1\n1,2\n# pause\n1,3\n2,4\n")
    with pytest.raises(ConfigError, match="strictly increasing"):
        read_record(path, chunk_rows=2)       # the repeated time is the next block's first
    path.write_text("time [s],bit_speed [rpm]\n0,1\n1,2\n2,x\n")
    with pytest.raises(ConfigError, match="unreadable data row 3"):
        read_record(path, chunk_rows=2)       # row numbers count across blocks


def test_an_unevenly_sampled_record_is_resampled(tmp_path):
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.005, 0.015, 8000))
    _csv(tmp_path / "u.csv", {"time [s]": t, "bit_speed [rad/s]": 8 + np.sin(2 * np.pi * t)})
    a = drillstring.analyze(tmp_path / "u.csv")
    assert a.resampled and a.fundamental_frequency_hz == pytest.approx(1.0, rel=1e-3)


@pytest.mark.parametrize("body, window, message", [
    ("time_s,rpm\n0,1\n1,2\n", None, "missing column(s) bit_speed; the header must name "
                                     "'time [s]', 'bit_speed [rad/s or ...]' (found: time_s, rpm)"),
    ("time_s,bit_speed_furlong_s\n0,1\n1,2\n", None, "unknown bit-speed unit 'furlong_s'"),
    ("time [s],bit_speed [rpm],torque_on_bit [N cubit]\n0,1,2\n1,2,3\n", None,
     "unknown torque-on-bit unit 'N cubit'"),
    ("time [s],bit_speed [rpm]\n0,1\n2,2\n1,3\n", None, "the times must be strictly increasing"),
    ("time [s],bit_speed [rpm]\n0,1\n1,2\n2,3\n", "1:5", "--window: [1, 5] s is outside the "
                                                         "record [0, 2] s"),
])
def test_bad_records_are_one_line_and_exit_2(tmp_path, capsys, body, window, message):
    path = tmp_path / "bad.csv"
    path.write_text(body)
    argv = ["analyze", str(path), "--out", str(tmp_path / "o")]
    assert main(argv + (["--window", window] if window else [])) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err and message in err, err
    with pytest.raises(ConfigError):
        drillstring.analyze(path, window=None if window is None else (1.0, 5.0))
