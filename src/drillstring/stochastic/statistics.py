"""Statistics of a Monte Carlo store (Section 4.4): envelopes, CoV, convergence (4-19).

Only realisations with status 'done' enter the statistics; every result says how many were
excluded and why (the failure reasons recorded in the store).  Works on the stores of both
models (:mod:`drillstring.stochastic.adapters`): the (time, position) fields of the full model
(radial displacement) get envelopes at every position, its per-position measures are reported
as ``name@<x>m``.  An off-bottom store (attribute ``operation``) has its own measures and no
lift-off; a store with random friction along the string reports the statistics of its
``friction_factor`` with the measures (an input, for comparison with its distribution).
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from drillstring.post.spectra import fourier_moduli, fourier_modulus
from drillstring.stochastic.adapters import spec_of
from drillstring.stochastic.store import DONE, FAILED, FAILURES, PENDING

__all__ = ["convergence", "envelopes", "spectrum_envelopes", "summary_statistics"]


def _done(ds: xr.Dataset) -> np.ndarray:
    return np.flatnonzero(ds["status"].values == DONE)


def _counts(ds: xr.Dataset) -> dict:
    """Attributes that say which realisations a statistic covers and which it leaves out."""
    status = ds["status"].values
    return {"n_realisations": int((status == DONE).sum()),
            "n_excluded_failed": int((status == FAILED).sum()),
            "n_pending": int((status == PENDING).sum())}


def convergence(ds: xr.Dataset, quantity: str = "bit_speed") -> np.ndarray:
    """conv(n_s) = (1/n_s) sum_j int_{t0}^{t1} ||U(t, s_j)||^2 dt, Eq. (4-19), for
    n_s = 1..n_done, over the steady window, with U the chosen response (default: bit speed,
    rad/s -> conv in rad^2/s)."""
    t0, t1 = json.loads(ds.attrs["window"])
    t = ds["time"].values
    w = (t >= t0) & (t <= t1)
    u = ds[quantity].values[_done(ds)][:, w]
    energy = np.trapezoid(u**2, t[w], axis=1)
    return np.cumsum(energy) / np.arange(1, energy.size + 1)


def envelopes(ds: xr.Dataset, quantity: str, level: float = 0.95) -> xr.Dataset:
    """Mean, standard deviation, CoV and the central ``level`` quantile envelope over the
    realisations, at each instant (and position, for a field of the full model), with the
    deterministic response."""
    x = ds[quantity].values[_done(ds)]
    dims = ds[quantity].dims[1:]
    lo, hi = np.quantile(x, [(1 - level) / 2, (1 + level) / 2], axis=0)
    mean, std = x.mean(axis=0), x.std(axis=0, ddof=1) if x.shape[0] > 1 else 0 * x[0]
    units = spec_of(ds).units(quantity)
    return xr.Dataset(
        {"mean": (dims, mean, {"units": units}), "std": (dims, std, {"units": units}),
         "cov": (dims, np.divide(std, np.abs(mean), out=np.full_like(mean, np.nan),
                                 where=np.abs(mean) > 0), {"units": "1"}),
         "lower": (dims, lo, {"units": units}), "upper": (dims, hi, {"units": units}),
         "deterministic": (dims, ds[f"deterministic_{quantity}"].values, {"units": units})},
        coords={d: ds[d] for d in dims}, attrs={"level": level, **_counts(ds)})


def spectrum_envelopes(ds: xr.Dataset, quantity: str = "bit_speed", level: float = 0.95,
                       frequencies: np.ndarray | None = None) -> xr.Dataset:
    """Envelope of the modulus of the Fourier transform (4-20) over the window."""
    t0, t1 = json.loads(ds.attrs["window"])
    t = ds["time"].values
    f = np.linspace(0.0, 3.0, 301) if frequencies is None else frequencies
    # one set of complex exponentials for every realisation (the same numbers as one
    # fourier_modulus each: the figures' spectrum took a quarter of a robust study's save)
    mods = fourier_moduli(t, ds[quantity].values[_done(ds)], t0, t1, f, remove_mean=True)[1]
    det = fourier_modulus(t, ds[f"deterministic_{quantity}"].values, t0, t1, f,
                          remove_mean=True)[1]
    lo, hi = np.quantile(mods, [(1 - level) / 2, (1 + level) / 2], axis=0)
    return xr.Dataset({"mean": ("frequency", mods.mean(axis=0)), "lower": ("frequency", lo),
                       "upper": ("frequency", hi), "deterministic": ("frequency", det)},
                      coords={"frequency": ("frequency", f, {"units": "Hz"})},
                      attrs={"level": level, **_counts(ds)})


def _finite_or_none(x) -> float | None:
    """JSON has no infinity: an infinite quantile (e.g. of the damage) becomes null."""
    return float(x) if np.isfinite(x) else None


def summary_statistics(ds: xr.Dataset) -> dict:
    """Counts, exclusions with reasons, conv(n_s), and mean / CoV of each summary measure
    (and of the friction factor, where the store holds it)."""
    status = ds["status"].values
    done = _done(ds)
    failures = json.loads(ds.attrs.get("failures", "{}"))
    spec = spec_of(ds)
    codes = ds["failure"].values
    excluded = {FAILURES[c]: int((codes[status == FAILED] == c).sum())
                for c in FAILURES if (codes[status == FAILED] == c).any()}
    out = {"model": spec.name, "operation": spec.operation, "n_requested": int(status.size),
           "n_done": int(done.size),
           "n_failed": int((status == FAILED).sum()),
           "n_pending": int((status == PENDING).sum()), "excluded": excluded,
           "failure_reasons": failures,
           # kept, not excluded: with lift_off = 'bounce' a bit that leaves the rock and comes
           # back is a valid realisation (dropping those would bias the statistics)
           "n_lifted_off_kept": (int((ds["lift_off_count"].values[done] > 0).sum())
                                 if "lift_off_count" in ds else 0),
           "uncertainty": json.loads(ds.attrs["uncertainty"]), "seed": ds.attrs["seed"],
           "conv": convergence(ds).tolist() if done.size else [], "measures": {}}
    columns = [(key, unit, ds[key].values[done]) for key, unit in spec.summary.items()]
    if "friction_factor" in ds:
        columns.append(("friction_factor", "1", ds["friction_factor"].values[done]))
    for key, unit in spec.summary_fields.items():
        v = ds[key].values[done]
        columns += [(f"{key}@{x:g}m", unit, v[:, j])
                    for j, x in enumerate(ds["position"].values)]
    for key, unit, v in columns:
        n_undefined = int(np.isnan(v).sum())  # e.g. a frequency without a clear peak (full)
        v = v[~np.isnan(v)]
        finite = v[np.isfinite(v)]  # an infinite damage: mean stress beyond the ultimate one
        if finite.size == 0:
            continue
        mean = float(finite.mean())
        std = float(finite.std(ddof=1)) if finite.size > 1 else 0.0
        out["measures"][key] = {"mean": mean, "std": std, "units": unit,
                                "cov": std / abs(mean) if mean else None,
                                "p05": _finite_or_none(np.quantile(v, 0.05, method="nearest")),
                                "p95": _finite_or_none(np.quantile(v, 0.95, method="nearest")),
                                "n_infinite": int((~np.isfinite(v)).sum())}
        if out["measures"][key]["n_infinite"]:
            out["measures"][key]["note"] = "mean, std and CoV over the finite values only"
        if n_undefined:
            out["measures"][key]["n_undefined"] = n_undefined
    return out
