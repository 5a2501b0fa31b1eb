"""Deterministic optimisation of the operating point (Section 4.8.2, Eq. 4-61).

    s_opt = argmax J_det(s) over s = (omega_RPM, f_c) in a grid,
    subject to  max stress <= sigma_max,  damage <= d_max,  ss <= ss_max,

solved by the trial method of Section 4.7.4: every grid point is simulated (in parallel
processes), the infeasible points are eliminated and the best remaining point is kept; an
optional refined grid around it follows.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from drillstring.axial_torsional import AxialTorsionalString
from drillstring.config import Config, ConfigError, Integrity, with_overrides
from drillstring.integrate import IntegrationError, integrate
from drillstring.post.measures import CYCLE_CHOICES, summarize

__all__ = [
    "best_point",
    "evaluate_point",
    "is_feasible",
    "optima_by_choice",
    "parse_grid",
    "refined_axes",
    "run_grid",
    "run_pairs",
]


def parse_grid(text: str, name: str) -> list[float]:
    """'80:120:10' (start:stop:step, stop included) or '80,100,120' -> values."""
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
        raise ConfigError(f"--{name}: expected START:STOP:STEP with STEP > 0 and STOP >= START, "
                          f"or a comma-separated list, got {text!r}") from None
    if not values or any(not np.isfinite(v) or v <= 0 for v in values):
        raise ConfigError(f"--{name}: values must be positive numbers, got {text!r}")
    return values


def evaluate_point(config_toml: str, rpm: float, fc: float) -> dict:
    """Simulate one operating point and return its measures (one grid task)."""
    cfg = with_overrides(Config.from_toml(config_toml),
                         [f"operation.top_speed_hz={rpm / 60.0!r}",
                          f"operation.static_bit_force={float(fc)!r}"])
    rec = {"rpm": float(rpm), "fc_n": float(fc)}
    model = AxialTorsionalString(cfg)
    try:
        response = integrate(model.reduced(), cfg.simulation, cfg.bitrock)
        s = summarize(model, response, cfg.integrity, tuple(cfg.simulation.window))
    except (IntegrationError, ValueError) as err:
        return {**rec, "error": str(err)}
    return {**rec, "J_m_s": s["mean_rop_m_s"], "stick_slip": s["stick_slip_factor"],
            "damage": s["fatigue_damage"], "max_stress_pa": s["max_von_mises_pa"],
            "damage_by_cycles": s["fatigue_damage_by_cycles"],
            "stick_slip_by_definition": s["stick_slip_by_definition"],
            "bit_lift_off": s["bit_lift_off"], "fundamental_frequency_hz":
            s["fundamental_frequency_hz"]}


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
             progress: Callable[[int, int], None] | None = None) -> list[dict]:
    """Evaluate every (rpm, f_c) pair of the grid; ``workers`` processes (default: one per
    core)."""
    return run_pairs(cfg, list(itertools.product(rpms, fcs)), workers, progress)


def run_pairs(cfg: Config, pairs: list[tuple[float, float]], workers: int | None = None,
              progress: Callable[[int, int], None] | None = None) -> list[dict]:
    """Evaluate the given (rpm, f_c) pairs, in order."""
    text = cfg.to_toml()
    workers = workers or os.cpu_count() or 1
    out: list[dict] = []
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
