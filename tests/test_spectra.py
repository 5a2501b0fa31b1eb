"""Fourier-transform modulus (Eq. 4-20) and dominant frequency: sums of sinusoids."""

import sys

import numpy as np
import pytest

from drillstring.post.spectra import dominant_frequency, fourier_modulus, time_window

DT = 1e-3
T = np.linspace(0.0, 100.0, 100_001)
AMPS, FREQS = (3.0, 1.5, 0.5), (0.2, 0.6, 1.0)           # Hz; 8, 24, 40 periods in 40 s
SIGNAL = (7.0 + AMPS[0] * np.sin(2 * np.pi * FREQS[0] * T)
          + AMPS[1] * np.cos(2 * np.pi * FREQS[1] * T + 0.4)
          + AMPS[2] * np.sin(2 * np.pi * FREQS[2] * T))


def test_peaks_of_a_sum_of_sinusoids_on_a_given_grid():
    # Over whole periods the trapezoidal rule integrates trigonometric polynomials exactly
    # (sampling far above Nyquist): the peaks are A T / 2 = 60, 30, 10 and the other lines,
    # the image at -f and the constant vanish at these frequencies, to round-off (~1e-12).
    f, mod = fourier_modulus(T, SIGNAL, 60.0, 100.0, frequencies=[*FREQS, 0.4])
    assert f.tolist() == [*FREQS, 0.4]
    assert mod[:3] == pytest.approx([a * 40.0 / 2 for a in AMPS], rel=1e-9)
    assert mod[3] < 1e-9 * mod[0]
    # The constant: 7 x 40 s without mean removal, nothing with it.
    assert fourier_modulus(T, SIGNAL, 60.0, 100.0, [0.0])[1][0] == pytest.approx(280.0,
                                                                                 rel=1e-9)
    assert fourier_modulus(T, SIGNAL, 60.0, 100.0, [0.0], remove_mean=True)[1][0] < 1e-9


def test_fft_grid_peaks_and_agreement_with_direct_quadrature():
    # N = 40000 samples in [60, 100 - dt]: bin 1/(N dt) = 0.025 Hz, the lines fall on bins 8,
    # 24, 40. The trapezoid's half end weights change the peak by at most dt * max|x| = 1.2e-2
    # against 60, 30, 10: rel 2e-3 covers the smallest peak.
    f, mod = fourier_modulus(T, SIGNAL, 60.0, 100.0 - DT, remove_mean=True)
    assert f[1] == pytest.approx(0.025, rel=1e-9)
    peaks = np.sort(np.argsort(mod)[-3:])
    assert f[peaks] == pytest.approx(FREQS, rel=1e-9)
    assert mod[peaks] == pytest.approx([a * 40.0 / 2 for a in AMPS], rel=2e-3)
    # The FFT path and the direct sum are the same quadrature.
    _, direct = fourier_modulus(T, SIGNAL, 60.0, 100.0 - DT, f[:60], remove_mean=True)
    assert direct == pytest.approx(mod[:60], rel=1e-8, abs=1e-8 * mod.max())


def test_transform_of_a_decaying_transient_against_closed_form():
    # x = exp(-(t - 60)/tau) on [60, 100]: |X(f)| = |1 - exp(-40 (1/tau + i w))| / |1/tau + i w|.
    # Not periodic, so the quadrature rule shows: the trapezoid's error is ~dt^2 w^2 / 12 (1e-7
    # relative at 1 Hz), a rectangle rule's ~dt / (2 |X|) (6e-4); rel 1e-5 separates them.
    tau = 5.0
    x = np.exp(-(T - 60.0) / tau)
    f = np.array([0.0, 0.2, 1.0])
    s = 1 / tau + 2j * np.pi * f
    exact = np.abs((1 - np.exp(-40.0 * s)) / s)
    assert fourier_modulus(T, x, 60.0, 100.0, f)[1] == pytest.approx(exact, rel=1e-5)


def test_fourier_modulus_refuses_bad_input():
    with pytest.raises(ValueError, match="uniform"):
        fourier_modulus(np.sort(np.r_[T[:10], 9.5e-3]), np.ones(11), 0.0, 0.0095)
    with pytest.raises(ValueError, match=">= 0"):
        fourier_modulus(T, SIGNAL, 60.0, 100.0, [-0.1])
    with pytest.raises(ValueError, match="outside"):
        fourier_modulus(T, SIGNAL, 60.0, 101.0)


def test_dominant_frequency_within_a_fraction_of_a_bin():
    # Stick-slip-like: fundamental 0.2075 Hz (8.3 bins of 0.025 Hz in 40 s) with two harmonics.
    # The plain FFT peak is 0.3 bin off; the interpolated one was measured within 3e-4 bin over
    # f0 in [0.2, 0.25] Hz: 0.01 bin (2.5e-4 Hz) fails if the interpolation is dropped.
    f0, phi = 0.2075, 2 * np.pi * 0.2075 * T
    x = 5.0 + np.sin(phi) + 0.4 * np.sin(2 * phi + 1.0) + 0.2 * np.sin(3 * phi + 2.0)
    bin_hz = 1 / 40.0
    assert abs(dominant_frequency(T, x, 60.0, 100.0) - f0) < 0.01 * bin_hz
    assert abs(dominant_frequency(T, x, 60.0, 100.0, f_min=0.3) - 2 * f0) < 0.01 * bin_hz
    # Without zero padding the log-parabola keeps a bias of up to ~0.02 bin.
    assert abs(dominant_frequency(T, x, 60.0, 100.0, zero_padding=1) - f0) < 0.05 * bin_hz


def test_dominant_frequency_refuses_bad_input():
    x = np.sin(2 * np.pi * 0.2 * T)
    with pytest.raises(ValueError, match="constant"):
        dominant_frequency(T, np.ones_like(T), 60.0, 100.0)
    # 0.21 Hz lies inside the main lobe of the 0.2 Hz line (half width 2 bins = 0.05 Hz).
    with pytest.raises(ValueError, match="edge"):
        dominant_frequency(T, x, 60.0, 100.0, f_min=0.21, f_max=1.0)
    with pytest.raises(ValueError, match="f_min"):
        dominant_frequency(T, x, 60.0, 100.0, f_min=2.0, f_max=1.0)
    with pytest.raises(ValueError, match="zero_padding"):
        dominant_frequency(T, x, 60.0, 100.0, zero_padding=0)


def test_time_window_interpolates_or_snaps_the_ends():
    t = np.arange(11.0)
    tw, xw = time_window(t, 2 * t, 2.5, 7.0)
    assert tw.tolist() == [2.5, 3, 4, 5, 6, 7] and xw.tolist() == [5, 6, 8, 10, 12, 14]
    tw, _ = time_window(t, 2 * t, 2.5, 7.0, interpolate_ends=False)
    assert tw.tolist() == [3, 4, 5, 6, 7]
    with pytest.raises(ValueError, match="fewer than two"):
        time_window(t, t, 2.2, 2.8, interpolate_ends=False)


def test_dominant_frequency_is_the_same_with_scipy_fft_imported_or_not(monkeypatch):
    # The transform goes through scipy.fft where a process has imported it (it keeps its
    # plans): the same pocketfft, so the same numbers bit for bit, on the prime-length
    # window of a realisation (60-100 s at 0.01 s: 4001 samples) as on a composite one.
    import scipy.fft

    noisy = SIGNAL + 0.3 * np.random.default_rng(2).standard_normal(T.size)
    for t, x in ((T, noisy), (T[::10], noisy[::10])):
        with_scipy = dominant_frequency(t, x, 60.0, 100.0, f_min=0.02)
        monkeypatch.delitem(sys.modules, "scipy.fft")
        assert dominant_frequency(t, x, 60.0, 100.0, f_min=0.02) == with_scipy
        monkeypatch.setitem(sys.modules, "scipy.fft", scipy.fft)
    w = noisy[::10][6000:]
    assert w.size == 4001
    assert np.fft.rfft(w, n=4 * w.size).tobytes() == scipy.fft.rfft(w, n=4 * w.size).tobytes()
