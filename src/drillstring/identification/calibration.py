"""Calibration of a bit-rock law to a measured record: nonlinear least squares.

The law's parameters (:data:`FITTED`) are fitted to the measured torque on bit -- and the
weight on bit and rate of penetration where the law predicts them and the record has them --
against the measured bit speed and weight on bit, by ``scipy.optimize.least_squares`` (trust
region reflective) within the plausible ranges of the configuration reference.  Each measured
quantity's residuals are divided by its standard deviation so that N m, N and m/s weigh alike.
Standard errors: s^2 (J^T J)^-1 with J the Jacobian of the weighted residuals at the optimum
and s^2 = SSR / (n - p).

Samples in stick (|omega_bit| below ``stick_speed``) are excluded: there the torque is a
reaction below the static limit, not the law's; samples off bottom (weight on bit <= 0) too.

What each law predicts from the measured (omega, W[, u_dot]):

thesis : T = -t_bit(u_dot, omega) of (3-31); with a measured ROP also u_dot from (3-30)
    regularised (a1..a5 fitted); without, u_dot from (3-30) with the configuration's a1..a3
    (a4, a5 fitted).
friction-3-33 : T = m mu_bit W g(omega) (3-33) (mu_bit, alpha1, alpha2).
detournay : with a ROP, T and W from (u_dot, omega) (eps, zeta, sigma, mu); without,
    T = a (W - W_f) / (2 zeta) + 1/2 mu gamma a W_f Z, W_f = sigma a l (zeta, sigma).
stribeck : T = B [T_k + (T_s - T_k) exp(-|omega|/omega_s)] Z + c_v omega, B = W or 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from drillstring.config import BIT_LAWS, BitRock, ConfigError, plausible_range
from drillstring.interactions.bit import friction_3_33
from drillstring.interactions.bit.laws import evaluate, law_parameters
from drillstring.interactions.bit.thesis import rate_of_penetration

__all__ = ["FITTED", "LawFit", "RecordSamples", "fit_law", "fitted_names", "get_value"]

#: the parameters fitted, by law: (with a measured ROP, without); keys within ``bitrock``
FITTED = {
    "thesis": (("a1", "a2", "a3", "a4", "a5"), ("a4", "a5")),
    "friction-3-33": (("friction_3_33.mu_bit", "friction_3_33.alpha1",
                       "friction_3_33.alpha2"),) * 2,
    "detournay": (("detournay.specific_energy", "detournay.force_ratio",
                   "detournay.contact_strength", "detournay.friction"),
                  ("detournay.force_ratio", "detournay.contact_strength")),
    "stribeck": (("stribeck.static_friction", "stribeck.kinetic_friction",
                  "stribeck.stribeck_speed", "stribeck.viscous"),) * 2,
}
_STRIBECK_CONSTANT = ("stribeck.static_torque", "stribeck.kinetic_torque",
                      "stribeck.stribeck_speed", "stribeck.viscous")


@dataclass(frozen=True)
class RecordSamples:
    """The samples of a record used by a fit (SI): bit speed omega (rad/s), torque on bit T
    (N m), weight on bit W (N), rate of penetration (m/s) or None."""

    omega: NDArray
    torque: NDArray
    wob: NDArray
    rop: NDArray | None = None


@dataclass(frozen=True)
class LawFit:
    """The fitted law: ``bitrock`` (the configuration section with the fitted values),
    parameters and standard errors by key, torque R^2 and RMS residual (N m), samples used,
    residual statistics and the predicted torque at the samples."""

    law: str
    bitrock: BitRock
    parameters: dict[str, float]
    standard_errors: dict[str, float]
    r_squared: float
    rms_residual_n_m: float
    residual_mean_n_m: float
    residual_max_n_m: float
    n_samples: int
    fitted_quantities: tuple[str, ...]
    predicted_torque: NDArray
    cost: float
    status: str


def fitted_names(law: str, bitrock: BitRock, has_rop: bool) -> tuple[str, ...]:
    """The keys (within ``bitrock``) fitted for ``law``."""
    if law not in BIT_LAWS:
        raise ConfigError(f"law: unknown bit-rock law {law!r}; expected one of "
                          f"{', '.join(BIT_LAWS)}", parameter="law")
    if law not in FITTED:
        raise ConfigError(f"law = {law!r}: calibrate fits the stateless laws "
                          f"({', '.join(FITTED)}), not the regenerative one", parameter="law")
    if law == "stribeck" and not bitrock.stribeck.proportional_to_wob:
        return _STRIBECK_CONSTANT
    return FITTED[law][0 if has_rop else 1]


def _field(bitrock: BitRock, key: str):
    *sections, name = key.split(".")
    model = bitrock
    for s in sections:
        model = getattr(model, s)
    return type(model).model_fields[name]


def get_value(bitrock: BitRock, key: str) -> float:
    """The value of ``key`` (e.g. ``"stribeck.viscous"``) in ``bitrock``."""
    model = bitrock
    for s in key.split("."):
        model = getattr(model, s)
    return float(model)


def _with(bitrock: BitRock, values: dict[str, float]) -> BitRock:
    data = bitrock.model_dump()
    for key, v in values.items():
        *sections, name = key.split(".")
        node = data
        for s in sections:
            node = node[s]
        node[name] = float(v)
    return BitRock.model_validate(data)


def _predict(law: str, br: BitRock, s: RecordSamples) -> dict[str, NDArray]:
    """Predicted measured quantities (torque N m, weight N, ROP m/s) of the law ``br``."""
    m, w = br.torque_multiplier, s.omega
    e = br.regularization
    z = w / np.sqrt(w * w + e * e)
    if law == "friction-3-33":
        c = br.friction_3_33
        g = np.array([friction_3_33.speed_function(x, c.alpha1, c.alpha2)[0] for x in w])
        return {"torque": m * c.mu_bit * s.wob * g}
    if law == "stribeck":
        c = br.stribeck
        if c.proportional_to_wob:
            b, ts, tk = s.wob, c.static_friction * c.radius, c.kinetic_friction * c.radius
        else:
            b, ts, tk = 1.0, c.static_torque, c.kinetic_torque
        return {"torque": m * (b * (tk + (ts - tk) * np.exp(-np.abs(w) / c.stribeck_speed)) * z
                               + c.viscous * w)}
    if law == "detournay" and s.rop is None:
        c = br.detournay
        wf = c.contact_strength * c.radius * c.wear_flat_length
        mu = c.friction * (1 + c.weakening * np.exp(-(w / c.weakening_speed) ** 2))
        return {"torque": m * (c.radius * (s.wob - wf) / (2 * c.force_ratio)
                               + 0.5 * mu * c.gamma * c.radius * wf * z)}
    p = law_parameters(br.model_copy(update={"law": law}))
    if law == "thesis":
        rop = rate_of_penetration(-s.wob, w, br)
        out = evaluate(np.ascontiguousarray(s.rop if s.rop is not None else rop, float),
                       np.ascontiguousarray(w, float), p)
        pred = {"torque": -out[1]}
        if s.rop is not None:
            pred["rop"] = rop
        return pred
    out = evaluate(np.ascontiguousarray(s.rop, float), np.ascontiguousarray(w, float), p)
    return {"torque": -out[1], "wob": -out[0]}


def fit_law(law: str, samples: RecordSamples, bitrock: BitRock | None = None) -> LawFit:
    """Fit the parameters of ``law`` to ``samples`` (already windowed, stick excluded),
    starting from ``bitrock`` (default: the defaults of the law).

    Raises
    ------
    ConfigError : an unknown law, a starting value outside the bounds of the fit (the
        plausible range of its configuration field), fewer samples than twice the parameters.
    """
    br = (BitRock() if bitrock is None else bitrock).model_copy(update={"law": law})
    names = fitted_names(law, br, samples.rop is not None)
    lo, hi, x0 = [], [], []
    for key in names:
        a, b, _ = plausible_range(_field(br, key))
        v = get_value(br, key)
        if not a <= v <= b:
            raise ConfigError(f"bitrock.{key} = {v:g} is outside the bounds [{a:g}, {b:g}] of "
                              "the fit (its plausible range)", parameter=f"bitrock.{key}")
        lo.append(a)
        hi.append(b)
        x0.append(v)
    n = samples.omega.size
    if n < 2 * len(names):
        raise ConfigError(f"record: {n} sample(s) outside stick, fewer than twice the "
                          f"{len(names)} parameters of {law}", parameter="record")
    measured = {"torque": samples.torque, "wob": samples.wob, "rop": samples.rop}
    quantities = tuple(_predict(law, br, samples))
    scale = {q: float(np.std(measured[q])) or float(np.mean(np.abs(measured[q]))) or 1.0
             for q in quantities}

    def residuals(x):
        pred = _predict(law, _with(br, dict(zip(names, x, strict=True))), samples)
        return np.concatenate([(pred[q] - measured[q]) / scale[q] for q in quantities])

    x_scale = np.array([abs(v) if v != 0 else b - a for v, a, b in zip(x0, lo, hi,
                                                                        strict=True)])
    sol = least_squares(residuals, np.array(x0), bounds=(lo, hi), x_scale=x_scale,
                        method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=400)
    fitted = _with(br, dict(zip(names, sol.x, strict=True)))
    dof = max(sol.fun.size - len(names), 1)
    s2 = float(sol.fun @ sol.fun) / dof
    js = sol.jac * x_scale          # in units of x_scale: J^T J is well conditioned
    cov = np.linalg.pinv(js.T @ js) * s2
    se = x_scale * np.sqrt(np.clip(np.diag(cov), 0.0, None))
    t_pred = _predict(law, fitted, samples)["torque"]
    res = samples.torque - t_pred
    ss_tot = float(np.sum((samples.torque - samples.torque.mean()) ** 2))
    return LawFit(
        law=law, bitrock=fitted,
        parameters={k: float(v) for k, v in zip(names, sol.x, strict=True)},
        standard_errors={k: float(v) for k, v in zip(names, se, strict=True)},
        r_squared=1.0 - float(res @ res) / ss_tot if ss_tot > 0 else math.nan,
        rms_residual_n_m=float(np.sqrt(np.mean(res**2))),
        residual_mean_n_m=float(res.mean()), residual_max_n_m=float(np.abs(res).max()),
        n_samples=n, fitted_quantities=quantities, predicted_torque=t_pred,
        cost=float(sol.cost), status=sol.message)
