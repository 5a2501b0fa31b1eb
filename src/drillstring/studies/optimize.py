"""Deterministic (Section 4.8.2, Eq. 4-61) and robust (4.7.4, 4.8.3, Eq. 4-60) optimisation of
the operating point.

    s_opt = argmax J_det(s) over s = (omega_RPM, f_c) in a grid,
    subject to  max stress <= sigma_max,  damage <= d_max,  ss <= ss_max,

solved by the trial method of Section 4.7.4: every grid point is simulated (in parallel
processes), the infeasible points are eliminated and the best remaining point is kept; an
optional refined grid around it follows.
"""

from __future__ import annotations

import functools
import itertools
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from drillstring.config import Config, ConfigError, Integrity, with_overrides
from drillstring.dynamics.axial_torsional import AxialTorsionalString
from drillstring.dynamics.integrate import IntegrationError
from drillstring.post.measures import CYCLE_CHOICES, summarize
from drillstring.post.status import response_status
from drillstring.stochastic.store import DONE, FAILED

__all__ = [
    "best_point",
    "check_p_risk",
    "deterministic_study",
    "evaluate_point",
    "is_feasible",
    "optima_by_choice",
    "parse_grid",
    "point_config",
    "refined_axes",
    "robust_study",
    "run_grid",
    "run_pairs",
]


def parse_grid(text: str, name: str) -> list[float]:
    """'80:120:10' (start:stop:step, stop included) or '80,100,120' -> values.  ``name``: the
    parameter the grid is for (``rpm``, ``fc``, ``deltas``), named by the errors."""
    try:
        if ":" in text:
            start, stop, step = (float(v) for v in text.split(":"))
            if step <= 0 or stop < start:
                raise ValueError
            n = int(np.floor((stop - start) / step + 1e-9)) + 1
            values = [start + i * step for i in range(n)]
        else:
            values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ConfigError(f"{name} = {text!r} is neither START:STOP:STEP with STEP > 0 and "
                          "STOP >= START nor a comma-separated list", parameter=name) from None
    if not values or any(not np.isfinite(v) or v <= 0 for v in values):
        raise ConfigError(f"{name} = {text!r} holds a value that is not a positive number",
                          parameter=name)
    return values


def point_config(cfg: Config, rpm: float, fc: float) -> Config:
    """``cfg`` at the grid point: top speed ``rpm`` (RPM) and static bit force ``fc`` (N)."""
    return with_overrides(cfg, [f"operation.top_speed_hz={rpm / 60.0!r}",
                                f"operation.static_bit_force={float(fc)!r}"])


def evaluate_point(config_toml: str, rpm: float, fc: float) -> dict:
    """Simulate one operating point and return its measures (one grid task)."""
    return evaluate_point_response(config_toml, rpm, fc)[0]


def evaluate_point_response(config_toml: str, rpm: float, fc: float) -> tuple[dict, object]:
    """:func:`evaluate_point` and the point's deterministic response (its ``Response.dataset``;
    None when the integration failed): the robust study's stores keep that response, so it
    is not simulated a second time."""
    cfg = point_config(Config.from_toml(config_toml), rpm, fc)
    rec = {"rpm": float(rpm), "fc_n": float(fc)}
    model = AxialTorsionalString(cfg)
    try:
        response = model.simulate()       # with the top drive of cfg, if any
    except (IntegrationError, ValueError) as err:
        return {**rec, "error": str(err)}, None
    try:
        s = summarize(model, response, cfg.integrity, tuple(cfg.simulation.window))
    except (IntegrationError, ValueError) as err:
        return {**rec, "error": str(err)}, response.dataset
    # a bit that does not drill (lifted off at the first step, off the rock, stuck) or a top
    # drive off its set point is no operating point
    status, reason = response_status(response, cfg)
    if reason is not None:
        return {**rec, "error": f"{status}: {reason}"}, response.dataset
    return {**rec, "J_m_s": s["mean_rop_m_s"], "stick_slip": s["stick_slip_factor"],
            "damage": s["fatigue_damage"], "max_stress_pa": s["max_von_mises_pa"],
            "damage_by_cycles": s["fatigue_damage_by_cycles"],
            "stick_slip_by_definition": s["stick_slip_by_definition"],
            "bit_lift_off": s["bit_lift_off"], "fundamental_frequency_hz":
            s["fundamental_frequency_hz"]}, response.dataset


def is_feasible(rec: dict, limits: Integrity, cycles: str | None = None,
                definition: str | None = None) -> bool:
    """The constraints of (4-61) at one point, with the configured (or given) damage cycles
    and stick-slip definition.  A failed run is infeasible."""
    if "error" in rec:
        return False
    damage = rec["damage_by_cycles"][cycles or limits.cycles]
    ss = rec["stick_slip_by_definition"][definition or limits.stick_slip_definition]
    return bool(rec["max_stress_pa"] <= limits.stress_limit and damage <= limits.damage_limit
                and ss <= limits.stick_slip_limit)


def best_point(records: list[dict], limits: Integrity, cycles: str | None = None,
               definition: str | None = None) -> dict | None:
    """Feasible point of largest J (None when no point is feasible)."""
    ok = [r for r in records if is_feasible(r, limits, cycles, definition)]
    if not ok:
        return None
    r = max(ok, key=lambda r: r["J_m_s"])
    return {"rpm": r["rpm"], "fc_n": r["fc_n"], "J_m_s": r["J_m_s"]}


def optima_by_choice(records: list[dict], limits: Integrity) -> list[dict]:
    """The optimum under every damage-cycle counting and stick-slip definition."""
    return [{"cycles": c, "stick_slip_definition": d,
             "optimum": best_point(records, limits, c, d),
             "feasible_points": sum(is_feasible(r, limits, c, d) for r in records)}
            for c in CYCLE_CHOICES for d in ("thesis", "field")]


def run_grid(cfg: Config, rpms: list[float], fcs: list[float], workers: int | None = None,
             progress: Callable[[int, int], None] | None = None, client=None,
             responses: dict | None = None) -> list[dict]:
    """Evaluate every (rpm, f_c) pair of the grid; ``workers`` processes (default: one per
    core), or the Dask ``client``'s workers (:func:`run_pairs`)."""
    return run_pairs(cfg, list(itertools.product(rpms, fcs)), workers, progress, client,
                     responses)


def run_pairs(cfg: Config, pairs: list[tuple[float, float]], workers: int | None = None,
              progress: Callable[[int, int], None] | None = None, client=None,
              responses: dict | None = None) -> list[dict]:
    """Evaluate the given (rpm, f_c) pairs, in order: on the Dask ``client`` if given (the
    robust study's pool, already started), else on ``workers`` processes.  ``responses``, if
    given, receives each point's deterministic response: (rpm, fc) -> ``Response.dataset``
    (None where the integration failed)."""
    text = cfg.to_toml()
    workers = workers or os.cpu_count() or 1
    out: list[dict] = []
    if client is not None or responses is not None:
        if client is None:
            runs = (evaluate_point_response(text, r, f) for r, f in pairs)
        else:
            futures = [client.submit(evaluate_point_response, text, r, f, pure=False)
                       for r, f in pairs]
            runs = (fut.result() for fut in futures)
        for k, ((r, f), (rec, dataset)) in enumerate(zip(pairs, runs, strict=True)):
            out.append(rec)
            if responses is not None:
                responses[float(r), float(f)] = dataset
            if progress:
                progress(k + 1, len(pairs))
        return out
    if workers == 1:
        for k, (r, f) in enumerate(pairs):
            out.append(evaluate_point(text, r, f))
            if progress:
                progress(k + 1, len(pairs))
        return out
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(evaluate_point, text, r, f) for r, f in pairs]
        for k, fut in enumerate(futures):
            out.append(fut.result())
            if progress:
                progress(k + 1, len(pairs))
    return out


def refined_axes(rpms: list[float], fcs: list[float], best: dict) -> tuple[list[float],
                                                                           list[float]]:
    """A 3 x 3 grid with half the spacing around the best point (the refinement of 4.7.4)."""
    def around(values, x):
        step = (max(values) - min(values)) / max(len(values) - 1, 1) / 2
        return sorted({round(x + k * step, 9) for k in (-1, 0, 1) if x + k * step > 0})
    return around(rpms, best["rpm"]), around(fcs, best["fc_n"])


def deterministic_study(cfg: Config, rpms: list[float], fcs: list[float], refine: bool = False,
                        workers: int | None = None,
                        progress: Callable[[int, int], None] | None = None, client=None,
                        responses: dict | None = None) -> dict:
    """The deterministic trial method (4-61) on the grid ``rpms`` x ``fcs`` (and, with
    ``refine``, a 3 x 3 grid of half spacing around the best point), as ``grid.json``: the
    limits, every point's measures and feasibility, the optimum, and the optimum under every
    damage-cycle counting and stick-slip definition.  ``client`` and ``responses``: see
    :func:`run_pairs`."""
    limits = cfg.integrity
    records = run_grid(cfg, rpms, fcs, workers, progress, client, responses)
    best = best_point(records, limits)
    if refine and best is not None:
        r2, f2 = refined_axes(rpms, fcs, best)
        seen = {(r["rpm"], r["fc_n"]) for r in records}
        extra = [(r, f) for r in r2 for f in f2 if (r, f) not in seen]
        records += run_pairs(cfg, extra, workers, progress, client, responses)
        best = best_point(records, limits)
    feasible = [is_feasible(r, limits) for r in records]
    grid = [{"rpm": r["rpm"], "fc_n": r["fc_n"], "J_m_s": r.get("J_m_s"),
             "stick_slip": r.get("stick_slip"), "damage": r.get("damage"),
             "max_stress_pa": r.get("max_stress_pa"), "feasible": ok,
             **{k: r[k] for k in ("damage_by_cycles", "stick_slip_by_definition",
                                  "bit_lift_off", "error") if k in r}}
            for r, ok in zip(records, feasible, strict=True)]
    return {"mode": "deterministic", "cycles": limits.cycles,
            "stick_slip_definition": limits.stick_slip_definition,
            "limits": {"stress_pa": limits.stress_limit, "damage": limits.damage_limit,
                       "stick_slip": limits.stick_slip_limit},
            "grid": grid, "optimum": best,
            "optimum_by_choice": optima_by_choice(records, limits)}


# --- robust optimisation (4-49 to 4-60) ------------------------------------------------------

@functools.lru_cache(maxsize=4096)   # a study asks for the same (k, n) at many points
def wilson_interval(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion k/n (the confidence statement on an
    estimated probability given the sample size): scipy's ``binomtest(k, n).proportion_ci``;
    (0, 1) for n = 0."""
    from scipy.stats import binomtest

    if n == 0:
        return 0.0, 1.0
    ci = binomtest(k, n).proportion_ci(confidence_level=level, method="wilson")
    return float(ci.low), float(ci.high)


def chance_constraint(samples: np.ndarray, limit: float, n_total: int, p_risk: float) -> dict:
    """Prob{X <= limit} >= 1 - P_risk (4-52, 4-55, 4-59) from the finite samples of X.

    Realisations that failed (n_total - samples.size) count as violating the constraint.  The
    (1 - P_risk) quantile uses the inverted empirical CDF, so ``quantile <= limit`` exactly when
    the estimated probability reaches 1 - P_risk.
    """
    ok = int(np.sum(samples <= limit))
    prob = ok / n_total if n_total else 0.0
    q = float(np.quantile(samples, 1 - p_risk, method="inverted_cdf")) if samples.size \
        else float("nan")
    lo, hi = wilson_interval(ok, n_total)
    return {"quantile": q if np.isfinite(q) else None, "probability": prob,
            "probability_ci95": [lo, hi], "satisfied": bool(prob >= 1 - p_risk)}


def robust_measures(ds, limits: Integrity, p_risk: float, cycles: str | None = None,
                    definition: str | None = None) -> dict:
    """J = E{R} (4-49, 4-50) and the three chance constraints of (4-60) at one grid point,
    from its Monte Carlo store."""
    status = ds["status"].values
    done = status == DONE
    n = int(status.size)
    cycles = cycles or limits.cycles
    definition = definition or limits.stick_slip_definition
    rop = ds["mean_rop_m_s"].values[done]
    stress = chance_constraint(ds["max_von_mises_pa"].values[done], limits.stress_limit, n,
                               p_risk)
    damage = chance_constraint(ds[f"fatigue_damage_{cycles}"].values[done],
                               limits.damage_limit, n, p_risk)
    ss = chance_constraint(ds[f"stick_slip_{definition}"].values[done],
                           limits.stick_slip_limit, n, p_risk)
    return {"J_m_s": float(rop.mean()) if rop.size else float("nan"),
            "J_std_error_m_s": float(rop.std(ddof=1) / np.sqrt(rop.size)) if rop.size > 1
            else None,
            "stick_slip": ss["quantile"], "damage": damage["quantile"],
            "max_stress_pa": stress["quantile"],
            "stick_slip_p90": ss["quantile"], "damage_p90": damage["quantile"],
            "prob_stress_ok": stress["probability"], "prob_damage_ok": damage["probability"],
            "prob_stick_slip_ok": ss["probability"],
            "confidence_95": {"stress": stress["probability_ci95"],
                              "damage": damage["probability_ci95"],
                              "stick_slip": ss["probability_ci95"]},
            "feasible": stress["satisfied"] and damage["satisfied"] and ss["satisfied"],
            "n_done": int(done.sum()), "n_failed": int((status == FAILED).sum())}


def point_store(store_dir: Path, rpm: float, fc: float) -> Path:
    return Path(store_dir) / f"rpm{rpm:g}_fc{fc:g}.zarr"


def run_robust_grid(cfg: Config, unc, rpms: list[float], fcs: list[float], samples: int,
                    seed: int, store_dir: Path, p_risk: float, workers: int | None = None,
                    scheduler: str | None = None,
                    progress: Callable[[int, int], None] | None = None,
                    warnings: tuple[str, ...] = (), client=None,
                    deterministic: dict | None = None) -> list[dict]:
    """Robust trial method (4.7.4): one resumable Monte Carlo store per grid point, all with
    the same seed (common random numbers: the same germs at every point), on one Dask client
    (``client`` if given, else one started from ``workers`` / ``scheduler``); ``warnings`` (of
    the checks before the study) are recorded in every store.  ``deterministic``: (rpm, fc)
    -> the point's deterministic response where already computed (:func:`run_pairs`), stored
    as it is instead of being simulated again."""
    from drillstring.stochastic.runner import StoreJob, run_stores
    from drillstring.stochastic.store import per_sample

    pairs = list(itertools.product(rpms, fcs))
    stores = [point_store(store_dir, rpm, fc) for rpm, fc in pairs]
    known = deterministic or {}
    jobs = [StoreJob(point_config(cfg, rpm, fc), unc, samples, seed, store,
                     deterministic=known.get((float(rpm), float(fc))),
                     warnings=tuple(warnings))
            for (rpm, fc), store in zip(pairs, stores, strict=True)]
    finished = 0

    def point_done(_k: int, _counts: dict) -> None:
        nonlocal finished
        finished += 1
        if progress:
            progress(finished, len(pairs))

    # every point's realisations on one pool, the next point's starting while the last tasks
    # of the current one run (no worker waits for a point's tail)
    run_stores(jobs, workers, scheduler, client, finished=point_done)
    out = []
    for (rpm, fc), store in zip(pairs, stores, strict=True):
        ds = per_sample(store)   # read once: the 7 evaluations below read each several times
        rec = {"rpm": float(rpm), "fc_n": float(fc), "store": str(store),
               **robust_measures(ds, cfg.integrity, p_risk)}
        rec["by_choice"] = {f"{c}/{d}": robust_measures(ds, cfg.integrity, p_risk, c, d)
                            ["feasible"] for c in CYCLE_CHOICES for d in ("thesis", "field")}
        out.append(rec)
    return out


def robust_optima_by_choice(records: list[dict]) -> list[dict]:
    """The robust optimum under every damage-cycle counting and stick-slip definition."""
    out = []
    for c in CYCLE_CHOICES:
        for d in ("thesis", "field"):
            ok = [r for r in records if r["by_choice"][f"{c}/{d}"]]
            best = max(ok, key=lambda r: r["J_m_s"]) if ok else None
            out.append({"cycles": c, "stick_slip_definition": d, "feasible_points": len(ok),
                        "optimum": None if best is None else
                        {"rpm": best["rpm"], "fc_n": best["fc_n"], "J_m_s": best["J_m_s"]}})
    return out


def check_p_risk(p_risk: float) -> None:
    """The risk level of the chance constraints (4-60) lies in (0, 1)."""
    if not 0.0 < p_risk < 1.0:
        raise ConfigError(f"p_risk = {p_risk} is outside (0, 1)", parameter="p_risk")


def robust_study(cfg: Config, unc, rpms: list[float], fcs: list[float], samples: int,
                 seed: int, store_dir: Path, p_risk: float, deterministic: dict,
                 workers: int | None = None, scheduler: str | None = None,
                 progress: Callable[[int, int], None] | None = None,
                 warnings: tuple[str, ...] = (), client=None,
                 deterministic_responses: dict | None = None) -> dict:
    """The robust trial method (4-60) on the grid (:func:`run_robust_grid`), as ``grid.json``:
    every point's J = E{R} and chance constraints, the robust optimum, the optima under every
    choice, and beside them the deterministic study ``deterministic``
    (:func:`deterministic_study` of the same grid; ``deterministic_responses``: its points'
    responses, kept in the stores, and ``client``: see :func:`run_robust_grid`)."""
    import dataclasses

    check_p_risk(p_risk)
    records = run_robust_grid(cfg, unc, rpms, fcs, samples, seed, store_dir, p_risk, workers,
                              scheduler, progress, warnings, client, deterministic_responses)
    ok = [r for r in records if r["feasible"]]
    best = max(ok, key=lambda r: r["J_m_s"]) if ok else None
    return {"mode": "robust", "p_risk": p_risk, "samples": samples, "seed": seed,
            "uncertainty": dataclasses.asdict(unc), "cycles": cfg.integrity.cycles,
            "stick_slip_definition": cfg.integrity.stick_slip_definition,
            "limits": deterministic["limits"], "grid": records,
            "optimum": None if best is None else {"rpm": best["rpm"], "fc_n": best["fc_n"],
                                                  "J_m_s": best["J_m_s"]},
            "deterministic_optimum": deterministic["optimum"],
            "optimum_by_choice": robust_optima_by_choice(records),
            "deterministic_optimum_by_choice": deterministic["optimum_by_choice"],
            "deterministic_grid": deterministic["grid"]}
