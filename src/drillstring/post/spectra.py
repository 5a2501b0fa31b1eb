"""Time windows, Fourier-transform modulus and dominant frequency of a sampled signal.

Pure functions on NumPy arrays. Frequencies are in Hz (f); the thesis writes the transform with
the angular frequency ω = 2π f (Eq. 4-20). A time t is in s and a transform modulus is in the
signal's unit times s.
"""

from __future__ import annotations

import sys

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["dominant_frequency", "fourier_moduli", "fourier_modulus", "time_window"]

_CHUNK = 2**22  # complex exponentials evaluated at once by fourier_modulus(i) (64 MiB)


def time_window(t: ArrayLike, signal: ArrayLike, t0: float, t1: float, *,
                interpolate_ends: bool = True) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Restrict a sampled signal to the time window [t0, t1].

    Parameters
    ----------
    t : times, s, shape (n,), strictly increasing.
    signal : samples x(t), shape (n,).
    t0, t1 : window, s, with t[0] <= t0 < t1 <= t[-1] (up to 1e-9 of the record length).
    interpolate_ends : if True, the values at t0 and t1 are interpolated linearly and added
        when they are not samples, so that the window is exactly [t0, t1]; if False, only the
        samples inside [t0, t1] are kept (the window snaps inwards to the sampling grid).

    Returns
    -------
    (t_w, x_w) : times and samples in the window (at least two).

    Raises
    ------
    ValueError : shapes differ, t is not strictly increasing, the window is empty, reversed or
        not inside the record, or it holds fewer than two samples.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(signal, dtype=float)
    if t.ndim != 1 or x.shape != t.shape:
        raise ValueError(f"t and signal must be 1-D of the same length, got {t.shape} and "
                         f"{x.shape}")
    if t.size < 2 or not np.all(t[1:] > t[:-1]):
        raise ValueError("t must hold at least two strictly increasing times")
    if not np.all(np.isfinite(x)):
        raise ValueError("signal holds NaN or infinite values")
    if not t0 < t1:
        raise ValueError(f"the window must satisfy t0 < t1, got ({t0}, {t1})")
    tol = 1e-9 * (t[-1] - t[0])
    if t0 < t[0] - tol or t1 > t[-1] + tol:
        raise ValueError(f"window ({t0}, {t1}) s lies outside the signal's time range "
                         f"[{t[0]}, {t[-1]}] s")
    t0, t1 = max(t0, t[0]), min(t1, t[-1])
    # t increases: the samples in [t0 - tol, t1 + tol] are a slice (copied: callers own them)
    inside = slice(np.searchsorted(t, t0 - tol, side="left"),
                   np.searchsorted(t, t1 + tol, side="right"))
    tw, xw = t[inside].copy(), x[inside].copy()
    if interpolate_ends:
        if tw.size == 0 or tw[0] > t0 + tol:
            tw, xw = np.concatenate([[t0], tw]), np.concatenate([[np.interp(t0, t, x)], xw])
        if tw[-1] < t1 - tol:
            tw, xw = np.concatenate([tw, [t1]]), np.concatenate([xw, [np.interp(t1, t, x)]])
    if tw.size < 2:
        raise ValueError(f"window ({t0}, {t1}) s holds fewer than two samples")
    return tw, xw


def _trapezoid_weights(t: NDArray[np.float64]) -> NDArray[np.float64]:
    """Weights w such that sum(w * x) is the trapezoidal integral of x over t."""
    dt = np.diff(t)
    w = np.zeros_like(t)
    w[:-1] += dt / 2.0
    w[1:] += dt / 2.0
    return w


def fourier_modulus(t: ArrayLike, signal: ArrayLike, t_i: float, t_f: float,
                    frequencies: ArrayLike | None = None, *,
                    remove_mean: bool = False) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Modulus of the Fourier transform of a signal over the window [t_i, t_f] (Eq. 4-20).

    ŵ(ω) = | ∫_{t_i}^{t_f} exp(-i ω t) w(t) dt |, with ω = 2π f, evaluated by the trapezoidal
    rule on the samples inside [t_i, t_f] (the window snaps inwards to the sampling grid).

    Parameters
    ----------
    t : times, s, shape (n,), strictly increasing.
    signal : samples w(t), shape (n,), any unit [w].
    t_i, t_f : window, s (t_i is after the transient, Section 4.5.1).
    frequencies : frequency grid f, Hz, any shape, >= 0. If None, the one-sided FFT grid
        f_k = k / (N Δt), k = 0 .. N//2, of the N samples in the window; this needs uniform
        sampling (relative spread of Δt below 1e-6).
    remove_mean : subtract the window's time mean (trapezoidal) before transforming, so that
        the f = 0 line does not leak onto the low frequencies.

    Returns
    -------
    (f, modulus) : frequency grid, Hz, and |ŵ|, [w] s, of the same shape.

    Raises
    ------
    ValueError : invalid window (see `time_window`), negative or non-finite frequencies, or
        non-uniform sampling with the FFT grid.

    Notes
    -----
    A sinusoid A sin(2π f_0 t) observed over a whole number of periods T has the peak A T / 2 at
    f_0; the trapezoidal rule is then exact (to round-off) for any sampling above Nyquist.
    """
    tw, wx = _weighted(t, signal, t_i, t_f, remove_mean)
    if frequencies is None:
        dt = np.diff(tw)
        if np.ptp(dt) > 1e-6 * np.mean(dt):
            raise ValueError("the FFT grid needs uniform sampling; pass `frequencies` instead")
        f = np.fft.rfftfreq(tw.size, d=float(np.mean(dt)))
        return f, np.abs(np.fft.rfft(wx))
    f = _frequencies(frequencies)
    return f, _moduli(tw, [wx], f)[0]


def fourier_moduli(t: ArrayLike, signals: ArrayLike, t_i: float, t_f: float,
                   frequencies: ArrayLike, *,
                   remove_mean: bool = False) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`fourier_modulus` of each row of ``signals`` (shape (m, n), sampled at the same
    times ``t``) on the grid ``frequencies`` (Eq. 4-20): the complex exponentials are
    evaluated once for all the rows, and each row's modulus is bit for bit that of
    :func:`fourier_modulus` (the same products, in the same order).  Returns (f, moduli of
    shape (m, *f.shape))."""
    f = _frequencies(frequencies)
    rows = np.asarray(signals, dtype=float)
    if rows.ndim != 2:
        raise ValueError(f"signals must be 2-D (rows of samples), got shape {rows.shape}")
    if rows.shape[0] == 0:
        return f, np.empty((0, *f.shape))
    weighted = []
    for x in rows:
        tw, wx = _weighted(t, x, t_i, t_f, remove_mean)
        weighted.append(wx)
    return f, _moduli(tw, weighted, f)


def _weighted(t: ArrayLike, signal: ArrayLike, t_i: float, t_f: float, remove_mean: bool
              ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The window's times and the signal times its trapezoidal weights (4-20), the
    window's time mean removed first if ``remove_mean``."""
    tw, xw = time_window(t, signal, t_i, t_f, interpolate_ends=False)
    w = _trapezoid_weights(tw)
    if remove_mean:
        xw = xw - np.sum(w * xw) / (tw[-1] - tw[0])
    return tw, w * xw


def _frequencies(frequencies: ArrayLike) -> NDArray[np.float64]:
    f = np.asarray(frequencies, dtype=float)
    if not np.all(np.isfinite(f)) or np.any(f < 0.0):
        raise ValueError("frequencies must be finite and >= 0 Hz")
    return f


def _moduli(tw: NDArray[np.float64], weighted: list[NDArray[np.float64]],
            f: NDArray[np.float64]) -> NDArray[np.float64]:
    """|sum_j exp(-2 pi i f t_j) (w x)_j| of each weighted signal (w x) at each frequency f:
    the trapezoidal quadrature of (4-20), the exponentials in chunks of _CHUNK."""
    flat = f.ravel()
    out = np.empty((len(weighted), flat.size))
    step = max(1, _CHUNK // tw.size)
    for k in range(0, flat.size, step):
        phase = np.exp(-2j * np.pi * np.outer(flat[k:k + step], tw))
        for row, wx in enumerate(weighted):
            out[row, k:k + step] = np.abs(phase @ wx)
    return out.reshape((len(weighted), *f.shape))


def _rfft(x: NDArray[np.float64], n: int) -> NDArray[np.complex128]:
    """``numpy.fft.rfft(x, n=n)``, through ``scipy.fft`` where a process has imported it: the
    same pocketfft transform, bit for bit (tests/test_spectra.py), but scipy keeps the plan of
    each length between calls where numpy rebuilds it at every call (on the 4001-sample window
    of a Monte Carlo realisation, a prime length, a Bluestein plan: 60 % of the transform's
    cost).  Not imported here: the import costs more than a single run saves (the Monte Carlo
    adapters import it)."""
    fft = sys.modules.get("scipy.fft")
    return np.fft.rfft(x, n=n) if fft is None else fft.rfft(x, n=n)


def dominant_frequency(t: ArrayLike, signal: ArrayLike, t_i: float, t_f: float, *,
                       f_min: float = 0.0, f_max: float | None = None,
                       zero_padding: int = 4) -> float:
    """Frequency of the highest spectral peak of a signal in [t_i, t_f], with sub-bin accuracy.

    For the self-excited drill-string response this is the fundamental frequency of the stick-
    slip oscillation (Section 3.7.2: 0.220 Hz; the harmonics are weaker). The mean is removed,
    a Hann window applied, the spectrum computed by a zero-padded FFT (`zero_padding` times
    the window's length), and the peak located by a parabola through the logarithm of the
    three largest neighbouring bins (Gaussian interpolation).

    Parameters
    ----------
    t, signal : times, s (uniformly sampled), and samples, shape (n,).
    t_i, t_f : window, s.
    f_min, f_max : band searched, Hz (default: every non-zero frequency up to Nyquist).
    zero_padding : integer >= 1; the FFT bin is 1 / (zero_padding N Δt).

    Returns
    -------
    f_peak : Hz.

    Raises
    ------
    ValueError : invalid window or band, non-uniform sampling, constant signal, or a peak at
        the edge of the band (the parabola needs a neighbour on each side).

    Notes
    -----
    For one sinusoid, the error of the Hann-window log-parabola is below 0.01 of the
    unpadded bin 1/(N Δt) with zero_padding = 4 (tests), far below the bin itself.
    """
    if not (isinstance(zero_padding, int | np.integer) and zero_padding >= 1):
        raise ValueError(f"zero_padding must be an integer >= 1, got {zero_padding!r}")
    tw, xw = time_window(t, signal, t_i, t_f, interpolate_ends=False)
    dt = np.diff(tw)
    if np.ptp(dt) > 1e-6 * np.mean(dt):
        raise ValueError("dominant_frequency needs uniform sampling")
    xw = (xw - xw.mean()) * np.hanning(tw.size)
    if not np.any(xw):
        raise ValueError("the signal is constant in the window: no dominant frequency")
    n_fft = zero_padding * tw.size
    f = np.fft.rfftfreq(n_fft, d=float(np.mean(dt)))
    mag = np.abs(_rfft(xw, n_fft))
    hi = f[-1] if f_max is None else f_max
    if not 0.0 <= f_min < hi:
        raise ValueError(f"need 0 <= f_min < f_max, got f_min={f_min}, f_max={hi}")
    band = np.flatnonzero((f >= f_min) & (f <= hi) & (f > 0.0))
    if band.size < 3:
        raise ValueError("the frequency band holds fewer than three FFT bins")
    k = band[np.argmax(mag[band])]
    if k in (band[0], band[-1]):
        raise ValueError(f"the spectral peak ({f[k]} Hz) lies at the edge of the band "
                         f"[{f[band[0]]}, {f[band[-1]]}] Hz; widen it")
    a, b, c = np.log(np.maximum(mag[k - 1:k + 2], np.finfo(float).tiny))
    denom = a - 2.0 * b + c
    offset = 0.5 * (a - c) / denom if denom < 0.0 else 0.0
    return float(f[k] + offset * (f[1] - f[0]))
