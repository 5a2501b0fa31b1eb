"""fourier_moduli: the spectra (4-20) of many signals at once, bit for bit those of
fourier_modulus one signal at a time."""

import numpy as np
import pytest

from drillstring.post.spectra import fourier_moduli, fourier_modulus


@pytest.mark.parametrize("remove_mean", [False, True])
def test_rows_are_bit_for_bit_one_call_each(remove_mean, monkeypatch):
    import drillstring.post.spectra as spectra

    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 20.0, 801)
    signals = np.sin(2 * np.pi * 0.22 * t) + 0.3 * rng.standard_normal((5, t.size)) + 2.0
    f = np.linspace(0.0, 3.0, 61)
    monkeypatch.setattr(spectra, "_CHUNK", 7 * 330)   # several chunks of frequencies
    got_f, got = fourier_moduli(t, signals, 4.0, 18.0, f, remove_mean=remove_mean)
    assert got.shape == (5, 61) and np.array_equal(got_f, f)
    for row, x in zip(got, signals, strict=True):
        np.testing.assert_array_equal(row, fourier_modulus(t, x, 4.0, 18.0, f,
                                                           remove_mean=remove_mean)[1])
    # a sinusoid over whole periods: the peak A T / 2 at its frequency (the quadrature is exact)
    f0, period = 0.25, 4.0
    tt = np.linspace(0.0, 3 * period, 1201)
    peak = fourier_moduli(tt, np.sin(2 * np.pi * f0 * tt)[None], 0.0, 3 * period, [f0])[1]
    assert peak[0, 0] == pytest.approx(3 * period / 2, rel=1e-12)


def test_no_rows_and_bad_shapes():
    t = np.linspace(0.0, 1.0, 11)
    assert fourier_moduli(t, np.empty((0, 11)), 0.0, 1.0, [0.5, 1.0])[1].shape == (0, 2)
    with pytest.raises(ValueError, match="2-D"):
        fourier_moduli(t, np.ones(11), 0.0, 1.0, [0.5])
    with pytest.raises(ValueError, match="frequencies"):
        fourier_moduli(t, np.ones((1, 11)), 0.0, 1.0, [-1.0])
