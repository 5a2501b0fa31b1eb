"""The observation vector of the identification (4-20), of one or several observed quantities.

The thesis observes the bit speed: w = (Ŵ(ω_1), ..., Ŵ(ω_nω)), the modulus of the Fourier
transform of ω_bit over the window (4-20).  Observing several quantities q_1 .. q_m among
``QUANTITIES`` (the time series of every Monte Carlo store: bit speed, rate of penetration,
weight on bit, torque on bit), the observation is the concatenation of their vectors (4-20),
each divided by a fixed scale s_q,

    w = (Ŵ_q1 / s_q1, ..., Ŵ_qm / s_qm),    length m n_ω,

and the reduction (4-24 to 4-31) and likelihood (4-33) are those of one quantity.

Scale (:func:`block_scales`): s_q² = (1/n_δ) Σ_δ tr[C_q(δ)], the total variance of quantity q's
block of the observations, averaged over the candidate ensembles.  The PCA ranks directions by
variance, and variances of rad s, m, N s and N m s are not comparable: with this scale every
quantity holds, on average over the candidates, the same share 1/m of the total variance, so
the N_red retained components are not all spent on the quantity with the largest numbers.  It
is one constant per quantity for every candidate, every bootstrap replicate and every
experiment (a scale varying with δ would reweight the likelihood of each candidate
differently), computed from the ensembles alone (a measured record is scaled like a synthetic
one), and it exists at every operating point, unlike the norm of the deterministic spectrum,
which is ~0 after the mean is removed when the nominal response is steady (no stick-slip).
With one quantity the scale is 1: the observation is (4-20) in its units (a scale would only
add a constant to L(δ)).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from threadpoolctl import threadpool_limits

from drillstring.config import ConfigError

__all__ = ["DEFAULT_QUANTITIES", "QUANTITIES", "block_scales", "observation_units",
           "observations", "parse_quantities", "stacked_observations"]

# the series of every Monte Carlo store and the units of the series themselves
QUANTITIES = {"bit_speed": "rad/s", "rop": "m/s", "weight_on_bit": "N", "torque_on_bit": "N m"}
DEFAULT_QUANTITIES = ("bit_speed",)  # the thesis' observation (Section 4.6)
_SPECTRUM_UNITS = {"bit_speed": "rad", "rop": "m", "weight_on_bit": "N s",
                   "torque_on_bit": "N m s"}


def parse_quantities(text: str | Sequence[str]) -> tuple[str, ...]:
    """``"bit_speed,rop"`` (or a sequence) as a tuple of known quantities, in the given order.

    Raises
    ------
    ConfigError : empty, unknown or repeated quantity.
    """
    names = [s.strip() for s in (text.split(",") if isinstance(text, str) else text)]
    names = [n.replace("-", "_") for n in names if n]
    if not names:
        raise ConfigError("observe: name at least one quantity", parameter="observe")
    unknown = [n for n in names if n not in QUANTITIES]
    if unknown:
        raise ConfigError(f"observe: unknown quantity {', '.join(unknown)}; choose among "
                          f"{', '.join(QUANTITIES)}", parameter="observe")
    if len(set(names)) != len(names):
        raise ConfigError(f"observe: a quantity is repeated in {','.join(names)}",
                          parameter="observe")
    return tuple(names)


def observation_units(quantities: Sequence[str]) -> str:
    """Units of the observation: those of Ŵ for one quantity, 1 (scaled) for several."""
    return _SPECTRUM_UNITS[quantities[0]] if len(quantities) == 1 else "1"


def observations(t: ArrayLike, signals: ArrayLike, window: tuple[float, float],
                 frequencies: ArrayLike) -> NDArray:
    """Ŵ(ω_k) = |∫_{t_i}^{t_f} exp(-iωt) W(t) dt| (4-20) of every row, ω = 2π f.

    The quadrature of :func:`drillstring.post.spectra.fourier_modulus` with ``remove_mean=True``
    (trapezoidal rule on the samples inside the window, whose time mean is removed first: the
    f = 0 line is the imposed mean speed, with no information on δ, and its side lobes would
    swamp the lowest frequencies), for all rows at once.

    Parameters
    ----------
    t : times, s, shape (n_t,), strictly increasing.
    signals : W(t), shape (n, n_t) or (n_t,), e.g. bit speed in rad/s.
    window : [t_i, t_f], s, inside the record.
    frequencies : f_k, Hz.

    Returns
    -------
    W : shape (n, n_ω) or (n_ω,), [signal] s.

    Raises
    ------
    ConfigError : the window is reversed or outside the record; non-finite samples.
    """
    t = np.asarray(t, dtype=float)
    x = np.asarray(signals, dtype=float)
    single = x.ndim == 1
    x = np.atleast_2d(x)
    t_i, t_f = (float(v) for v in window)
    if x.shape[1] != t.size or t.size < 2 or np.any(np.diff(t) <= 0.0):
        raise ConfigError("observation: the times must be strictly increasing and match the "
                          "signals")
    tol = 1e-9 * (t[-1] - t[0])
    if not (t_i < t_f and t_i >= t[0] - tol and t_f <= t[-1] + tol):
        raise ConfigError(f"observation: window [{t_i:g}, {t_f:g}] s is outside the record "
                          f"[{t[0]:g}, {t[-1]:g}] s")
    inside = (t >= t_i - tol) & (t <= t_f + tol)
    tw, xw = t[inside], x[:, inside]
    if tw.size < 2 or not np.all(np.isfinite(xw)):
        raise ConfigError("observation: the window holds fewer than two samples or non-finite "
                          "values")
    w = np.zeros_like(tw)
    w[:-1] += np.diff(tw) / 2.0
    w[1:] += np.diff(tw) / 2.0
    xw = xw - (xw @ w)[:, None] / (tw[-1] - tw[0])
    phase = _phase(tw, np.asarray(frequencies, dtype=float).ravel())
    with threadpool_limits(limits=1):  # BLAS threads on busy cores spin: 5-40x slower
        out = np.abs((xw * w) @ phase)
    return out[0] if single else out


# the last e^(-2πi t f) of :func:`observations`: every store of an identification, and each
# of its quantities and its deterministic response, has the same window's times and the same
# frequencies, and the exponentials (n_t x n_ω, 2.5 million at the thesis size) cost 10 times
# the products with them
_last_phase: tuple[NDArray, NDArray, NDArray] | None = None


def _phase(tw: NDArray, frequencies: NDArray) -> NDArray:
    """e^(-2πi t_j f_k) of the times ``tw`` and ``frequencies`` (4-20), reused while they are
    those of the previous call (the same array, hence the same observations to the bit)."""
    global _last_phase
    last = _last_phase
    if (last is not None and np.array_equal(last[0], tw)
            and np.array_equal(last[1], frequencies)):
        return last[2]
    phase = np.exp(-2j * np.pi * np.outer(tw, frequencies))
    phase.flags.writeable = False
    _last_phase = (tw.copy(), frequencies.copy(), phase)
    return phase


def stacked_observations(t: ArrayLike, series: Mapping[str, ArrayLike],
                         quantities: Sequence[str], window: tuple[float, float],
                         frequencies: ArrayLike) -> NDArray:
    """(Ŵ_q1, ..., Ŵ_qm) (4-20) of every row, unscaled: shape (n, m n_ω) or (m n_ω,)."""
    return np.concatenate([observations(t, series[q], window, frequencies)
                           for q in quantities], axis=-1)


def block_scales(ensembles: Sequence[ArrayLike], n_quantities: int) -> NDArray:
    """s_q = √((1/n_δ) Σ_δ tr[C_q(δ)]) of each block q of the stacked observations (module
    docstring), shape (m,); ones for one quantity.

    Parameters
    ----------
    ensembles : per candidate δ, the stacked observations (n_δ, m n_ω).
    n_quantities : m.

    Raises
    ------
    ConfigError : a quantity does not vary in any ensemble (it cannot be scaled, and carries
        no information on δ).
    """
    if n_quantities == 1:
        return np.ones(1)
    traces = []
    for W in ensembles:
        W = np.asarray(W, dtype=float)
        blocks = W.reshape(W.shape[0], n_quantities, -1)
        traces.append(blocks.var(axis=0, ddof=1).sum(axis=1))
    s = np.sqrt(np.mean(traces, axis=0))
    if not np.all(s > 0.0):
        raise ConfigError("observe: an observed quantity does not vary in the ensembles "
                          f"(scales {s.tolist()}); drop it", parameter="observe")
    return s
