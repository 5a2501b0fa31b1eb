"""Parameter studies of Section 3.7.3 (Figs 3.25-3.28): one simulation per variant.

Each variant is the base configuration with ``KEY=VALUE`` overrides
(:func:`drillstring.config.with_overrides`; ``material=NAME`` takes a Table 3.9 preset).  The
thesis' measures, over the steady window [t0, t1]:

    mean(u_dot_bit) = (1/n_t) sum_i u_dot_bit(t_i)                         (3-53)
    dimensionless ROP = mean(ROP) / ROP_ref,  ROP_ref = 10 m/h
    spectrum of the dimensionless bit speed omega_bit / mean(omega_bit)
        (modulus of its Fourier transform over the window, Eq. 4-20, mean removed)

and the abscissae of the figures: D_o,dp / L_dp (Fig. 3.25, drill-pipe length), rho / rho_steel
(Fig. 3.26, Table 3.9 materials; rho_steel = 7805 kg/m^3), t_bit / t_bit,ref (Fig. 3.27, the
mean bit torque over that of the original simulation) and D_o / D_ch (Fig. 3.28, collar outer
diameter over the borehole diameter).
"""

from __future__ import annotations

import concurrent.futures as cf
import itertools
import time
from dataclasses import dataclass

import numpy as np

from drillstring.config import MATERIAL_PRESETS, Config, ConfigError, with_overrides

__all__ = ["ROP_REF", "Variant", "abscissa", "build_variants", "parse_set", "run_sweep",
           "split_values", "variant_configs"]

ROP_REF = 10.0 / 3600.0  # m/s (10 m/h, Section 3.7.3)
RHO_STEEL = MATERIAL_PRESETS["steel"]["density"]  # kg/m^3, Table 3.9
SPECTRUM_MAX_HZ = 3.0
SPECTRUM_POINTS = 601


def split_values(text: str) -> list[str]:
    """Split ``V1,V2,...`` on the commas outside brackets and quotes (``[1, 2],[3, 4]`` is two
    values)."""
    out, depth, quote, cur = [], 0, "", []
    for ch in text:
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append("".join(cur).strip())
            cur = []
            continue
        cur.append(ch)
    out.append("".join(cur).strip())
    if quote or depth != 0 or any(not v for v in out):
        raise ConfigError(f"sets: cannot split {text!r} into values V1,V2,... (empty value "
                          "or unbalanced brackets/quotes)", parameter="sets")
    return out


def parse_set(text: str) -> tuple[str, list[str]]:
    """``KEY=V1,V2,...`` -> (KEY, [V1, V2, ...])."""
    key, sep, raw = text.partition("=")
    if not sep or not key.strip() or not raw.strip():
        raise ConfigError(f"sets: {text!r} is not of the form KEY=V1,V2,...", parameter="sets")
    return key.strip(), split_values(raw)


@dataclass(frozen=True)
class Variant:
    label: str
    overrides: tuple[str, ...]
    values: dict


def build_variants(sets: list[tuple[str, list[str]]], combine: str = "product") -> list[Variant]:
    """The variants of ``sets``, (KEY, [V1, V2, ...]) pairs (:func:`parse_set`): their
    cartesian ``product`` or ``zip`` (lists of equal length; single values are held fixed in
    both)."""
    if combine not in ("product", "zip"):
        raise ConfigError(f"combine = {combine!r} is neither 'product' nor 'zip'",
                          parameter="combine")
    keys = [k for k, _ in sets]
    dup = {k for k in keys if keys.count(k) > 1}
    if dup:
        raise ConfigError(f"sets: {sorted(dup)[0]} given twice", parameter="sets")
    if not sets:
        raise ConfigError("sets: nothing to sweep (give at least one KEY with its values)",
                          parameter="sets")
    if combine == "product":
        combos = list(itertools.product(*(v for _, v in sets)))
    else:
        lengths = {len(v) for _, v in sets if len(v) > 1}
        if len(lengths) > 1:
            raise ConfigError(f"combine = 'zip' pairs lists of one length; these have "
                              f"different lengths {sorted(lengths)}", parameter="combine")
        n = lengths.pop() if lengths else 1
        combos = [tuple(v[i] if len(v) > 1 else v[0] for _, v in sets) for i in range(n)]
    varying = [k for k, v in sets if len(v) > 1] or keys
    out = []
    for combo in combos:
        values = dict(zip(keys, combo, strict=True))
        label = ", ".join(f"{k}={values[k]}" for k in varying)
        out.append(Variant(label=label, values=values,
                           overrides=tuple(f"{k}={v}" for k, v in values.items())))
    return out


def _dimensionless(cfg: Config) -> dict:
    """The abscissae of Figs 3.25-3.28 that depend on the configuration only."""
    pipe, collar = cfg.sections[0], cfg.sections[-1]
    return {"pipe_diameter_over_length": pipe.outer_diameter / pipe.length,
            "density_ratio": cfg.material.density / RHO_STEEL,
            "diameter_ratio": collar.outer_diameter / cfg.borehole_diameter}


def abscissa(sets: list[tuple[str, list[str]]]) -> tuple[str, str]:
    """(record key, axis label) of the thesis' abscissa for the first swept key."""
    swept = [k for k, v in sets if len(v) > 1] or [k for k, _ in sets]
    key = swept[0]
    if key.startswith("sections.0.length"):
        return "pipe_diameter_over_length", "D_o,dp / L_dp (Fig. 3.25)"
    if key.startswith("material"):
        return "density_ratio", "ρ / ρ_steel (Fig. 3.26)"
    if key == "bitrock.torque_multiplier":
        return "torque_ratio", "t_bit / t_bit,ref (Fig. 3.27)"
    if key in ("borehole_diameter",) or key.endswith("outer_diameter"):
        return "diameter_ratio", "D_o / D_ch (Fig. 3.28)"
    return f"value:{key}", key


def _simulate(cfg: Config, model: str, t_end: float, window: tuple[float, float]) -> dict:
    """One variant (in a worker): the measures and the bit signals over the window."""
    from threadpoolctl import threadpool_limits

    from drillstring.dynamics.integrate import IntegrationError
    from drillstring.post.measures import fundamental_frequency
    from drillstring.post.spectra import fourier_modulus, time_window
    from drillstring.post.status import response_status

    try:
        with threadpool_limits(limits=1):
            if model == "full":
                from drillstring.dynamics.full import FullString

                resp = FullString(cfg).simulate(t_end=t_end)
            else:
                from drillstring.dynamics.axial_torsional import AxialTorsionalString

                resp = AxialTorsionalString(cfg).simulate(t_end=t_end)
    except (IntegrationError, ValueError) as err:
        return {"status": "failed", "error": str(err).splitlines()[0]}
    ds = resp.dataset
    t = ds.time.values
    out: dict = {"status": resp.status, "wall_time_s": round(resp.wall_time_s, 3)}
    if resp.status != "ok" or t[-1] < window[1] - 1e-9:
        out["error"] = f"the run ended at t = {t[-1]:.6g} s ({resp.status}) before the window"
        out["status"] = "failed"
        return out
    t0, t1 = window
    # no operating point: a bit that does not drill (lifted off at the first step, off the
    # rock, stuck) or a top drive that does not hold its set point
    status, reason = response_status(resp, cfg, window)
    if reason is not None:
        return {**out, "status": "failed", "error": f"{status}: {reason}"}
    mean = {k: float(np.mean(time_window(t, ds[k].values, t0, t1, interpolate_ends=False)[1]))
            for k in ("rop", "bit_speed", "torque_on_bit", "weight_on_bit")}
    w = ds.bit_speed.values / mean["bit_speed"]
    f, mod = fourier_modulus(t, w, t0, t1, np.linspace(0.0, SPECTRUM_MAX_HZ, SPECTRUM_POINTS),
                             remove_mean=True)
    try:        # the rule of simulate's summary: a steady rotation has none
        f0, _ = fundamental_frequency(t, ds.bit_speed.values, t0, t1, f_max=SPECTRUM_MAX_HZ)
    except ValueError:
        f0 = None
    f0 = float("nan") if f0 is None else f0
    sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    out.update({"mean_rop_m_s": mean["rop"], "dimensionless_rop": mean["rop"] / ROP_REF,
                "mean_bit_speed_rad_s": mean["bit_speed"],
                "mean_torque_on_bit_n_m": mean["torque_on_bit"],
                "mean_weight_on_bit_n": mean["weight_on_bit"],
                "fundamental_frequency_hz": f0,
                "bit_speed_min_rad_s": float(ds.bit_speed.values[sel].min()),
                "bit_speed_max_rad_s": float(ds.bit_speed.values[sel].max()),
                "_frequency": f, "_spectrum": mod, "_time": t,
                "_bit_speed": ds.bit_speed.values, "_rop": ds.rop.values})
    return out


def variant_configs(base: Config, variants: list[Variant]) -> list[Config]:
    """The validated configuration of each variant (ConfigError names the variant)."""
    out = []
    for v in variants:
        try:
            out.append(with_overrides(base, list(v.overrides)))
        except ConfigError as err:
            raise ConfigError(f"variant {v.label}: {err}") from None
    return out


def run_sweep(base: Config, variants: list[Variant], model: str = "full",
              t_end: float = 60.0, window: tuple[float, float] | None = None,
              workers: int = 1, progress=None) -> dict:
    """Run the variants over [0, t_end] s (``workers`` processes) and return
    ``{"records": [...], "series": [...]}``: one record of measures per variant (JSON-ready)
    and its signals (time, bit speed, ROP; frequency, spectrum of omega_bit/mean).

    The window defaults to [t_end / 2, t_end].  ``torque_ratio`` is the mean bit torque over
    that of the reference variant: the one equal to the base configuration, else the first.
    A variant whose run fails (no convergence, lift-off with lift_off = 'stop') is recorded
    with its error; invalid overrides raise ConfigError before anything runs.
    """
    if model not in ("full", "axial-torsional"):
        raise ConfigError(f"model = {model!r} is neither 'full' nor 'axial-torsional'",
                          parameter="model")
    window = (0.5 * t_end, t_end) if window is None else tuple(window)
    if not 0.0 <= window[0] < window[1] <= t_end:
        raise ConfigError(f"window = {window} s does not satisfy 0 <= t0 < t1 <= t_end "
                          f"({t_end} s)", parameter="window")
    start = time.perf_counter()
    cfgs = variant_configs(base, variants)
    res: list[dict] = [{}] * len(cfgs)
    if progress:
        progress(0, len(cfgs))
    if workers <= 1:
        for i, c in enumerate(cfgs):
            res[i] = _simulate(c, model, t_end, window)
            if progress:
                progress(i + 1, len(cfgs))
    else:
        with cf.ProcessPoolExecutor(max_workers=min(workers, len(cfgs))) as pool:
            futs = {pool.submit(_simulate, c, model, t_end, window): i
                    for i, c in enumerate(cfgs)}
            for k, fut in enumerate(cf.as_completed(futs)):
                res[futs[fut]] = fut.result()
                if progress:
                    progress(k + 1, len(cfgs))
    base_dump = base.model_dump()
    ref = next((i for i, c in enumerate(cfgs) if c.model_dump() == base_dump), 0)
    t_ref = res[ref].get("mean_torque_on_bit_n_m")
    records, series = [], []
    for v, c, r in zip(variants, cfgs, res, strict=True):
        rec = {"label": v.label, "values": v.values, **_dimensionless(c),
               **{k: val for k, val in r.items() if not k.startswith("_")}}
        rec["torque_ratio"] = (rec["mean_torque_on_bit_n_m"] / t_ref
                               if t_ref and "mean_torque_on_bit_n_m" in rec else None)
        records.append(rec)
        series.append({k[1:]: val for k, val in r.items() if k.startswith("_")})
    return {"model": model, "t_end": float(t_end), "window": list(window),
            "rop_ref_m_s": ROP_REF, "reference_variant": variants[ref].label,
            "records": records, "series": series,
            "wall_time_s": round(time.perf_counter() - start, 3)}
