"""Optimisation of the operating point (Sections 4.7.4, 4.8): deterministic (4-61) and robust
(4-60), by the trial method on a grid: ``drillstring optimize``.

>>> import drillstring as dst
>>> cfg = dst.with_overrides(dst.axial_torsional_config(),
...                          ["simulation.t_end=4.0", "simulation.window=[2.0, 4.0]"])
>>> best = dst.optimize(cfg, rpm=[90, 110], fc=[95e3, 105e3], workers=1)
>>> len(best.grid), best.mode
(4, 'deterministic')
>>> best.optimum is None or (best.optimum.rpm, best.optimum.fc_n) in [
...     (g.rpm, g.fc_n) for g in best.grid if g.feasible]
True
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import ClassVar

import numpy as np

from drillstring.api.preflight import check_runs, with_run_options
from drillstring.api.records import Record, call_text, write_folder
from drillstring.api.result import Provenance
from drillstring.config import Config, ConfigError, axial_torsional_config
from drillstring.stochastic.uncertainty import Uncertainty

__all__ = ["ChoiceOptimum", "Confidence", "GridPoint", "Limits", "OptimizationResult",
           "Optimum", "optimize"]


class Limits(Record):
    """The integrity limits of (4-60, 4-61): max von Mises stress (Pa), fatigue damage and
    stick-slip factor."""

    stress_pa: float
    damage: float
    stick_slip: float


class Optimum(Record):
    """An operating point and its objective J (m/s): top speed (RPM) and f_c (N)."""

    rpm: float
    fc_n: float
    J_m_s: float


class ChoiceOptimum(Record):
    """The optimum (None: no feasible point) and the number of feasible points under one
    damage-cycle counting (``cycles``) and stick-slip definition."""

    cycles: str
    stick_slip_definition: str
    optimum: Optimum | None
    feasible_points: int
    _records: ClassVar = {"optimum": Optimum}


class Confidence(Record):
    """95 % Wilson intervals of the probabilities that each constraint holds."""

    stress: list[float]
    damage: list[float]
    stick_slip: list[float]


class GridPoint(Record):
    """One operating point of the grid.

    Attributes
    ----------
    rpm, fc_n : top speed (RPM) and static bit force f_c (N).
    J_m_s : the objective, m/s: the mean ROP over the window (deterministic) or its
        expectation E{R} (robust, 4-49, 4-50; ``J_std_error_m_s`` its standard error).
    stick_slip, damage, max_stress_pa : the constrained measures (robust: their
        (1 - P_risk) quantiles; ``stick_slip_p90``, ``damage_p90`` the same).
    feasible : all the constraints hold (robust: with probability >= 1 - P_risk).
    damage_by_cycles, stick_slip_by_definition : deterministic: the damage under every
        cycle counting and the stick-slip factor under every definition.
    bit_lift_off : deterministic: the bit lifted off in the window.
    error : deterministic: why the run failed (the point is then infeasible).
    store : robust: the point's Monte Carlo store.
    prob_stress_ok, prob_damage_ok, prob_stick_slip_ok : robust: estimated probabilities
        that each constraint holds; ``confidence_95`` (:class:`Confidence`) their intervals.
    n_done, n_failed : robust: realisations done and failed (failed ones violate).
    by_choice : robust: 'cycles/definition' -> feasible under that choice.
    """

    rpm: float
    fc_n: float
    J_m_s: float | None
    stick_slip: float | None
    damage: float | None
    max_stress_pa: float | None
    feasible: bool
    damage_by_cycles: dict[str, float] | None = None
    stick_slip_by_definition: dict[str, float] | None = None
    bit_lift_off: bool | None = None
    error: str | None = None
    store: str | None = None
    J_std_error_m_s: float | None = None
    stick_slip_p90: float | None = None
    damage_p90: float | None = None
    prob_stress_ok: float | None = None
    prob_damage_ok: float | None = None
    prob_stick_slip_ok: float | None = None
    confidence_95: Confidence | None = None
    n_done: int | None = None
    n_failed: int | None = None
    by_choice: dict[str, bool] | None = None
    _records: ClassVar = {"confidence_95": Confidence}
    _shown = ("rpm", "fc_n", "J_m_s", "feasible")


class OptimizationResult(Record):
    """The best operating point on a grid (:func:`optimize`).

    Attributes
    ----------
    mode : 'deterministic' (4-61) or 'robust' (4-60).
    p_risk, samples, seed, uncertainty : robust: the risk level, the realisations per point,
        the root seed (the same at every point) and the dispersions (else None).
    cycles, stick_slip_definition : the damage-cycle counting and stick-slip definition of
        the constraints.
    limits : :class:`Limits`.
    grid : :class:`GridPoint` per evaluated point.
    optimum : the feasible point of largest J (:class:`Optimum`; None if none is feasible).
    optimum_by_choice : :class:`ChoiceOptimum` under every counting and definition.
    deterministic_optimum, deterministic_optimum_by_choice, deterministic_grid : robust: the
        deterministic study of the same grid, for comparison (else None).
    config : the configuration; ``rpm_grid``, ``fc_grid``: the axes of the grid (RPM, N).

    ``to_json()`` is ``grid.json`` (what ``drillstring optimize --json`` prints);
    ``plot(out_dir)`` writes the command's figures, ``save(out_dir)`` its run folder.
    """

    mode: str
    p_risk: float | None = None
    samples: int | None = None
    seed: int | None = None
    uncertainty: Uncertainty | None = None
    cycles: str
    stick_slip_definition: str
    limits: Limits
    grid: list[GridPoint]
    optimum: Optimum | None
    deterministic_optimum: Optimum | None = None
    optimum_by_choice: list[ChoiceOptimum]
    deterministic_optimum_by_choice: list[ChoiceOptimum] | None = None
    deterministic_grid: list[GridPoint] | None = None
    config: Config
    rpm_grid: list[float]
    fc_grid: list[float]
    _records: ClassVar = {"limits": Limits, "grid": GridPoint, "optimum": Optimum,
                          "deterministic_optimum": Optimum, "optimum_by_choice": ChoiceOptimum,
                          "deterministic_optimum_by_choice": ChoiceOptimum,
                          "deterministic_grid": GridPoint}
    _extra = frozenset({"config", "rpm_grid", "fc_grid"})
    _shown = ("mode", "optimum", "deterministic_optimum")

    def plot(self, out_dir: str | Path) -> list[Path]:
        """Figures like Figs 4.21-4.24 (deterministic) or 4.27-4.30 (robust) into
        ``out_dir``: J, stick-slip, damage and stress against the top speed, the feasibility
        map with the optimum; robust: also the Monte Carlo figures of the centre point
        (``centre_point/``, when a realisation of it is done)."""
        from drillstring.output.plots import plot_montecarlo, plot_optimization
        from drillstring.stochastic.store import open_store

        grid = [g.to_dict() for g in self.grid]
        feasible = [g.feasible for g in self.grid]
        best = None if self.optimum is None else self.optimum.to_dict()
        if self.mode == "deterministic":
            return plot_optimization(grid, self.config.integrity, best, feasible, out_dir)
        det = None if self.deterministic_optimum is None else self.deterministic_optimum.to_dict()
        paths = plot_optimization(grid, self.config.integrity, best, feasible, out_dir,
                                  deterministic_optimum=det, robust=True)
        centre = self.grid[len(self.grid) // 2]
        if not centre.n_done:       # no realisation to draw (every one failed)
            return paths
        # in memory once: the figures read the same arrays several times each
        return paths + plot_montecarlo(open_store(centre.store).load(),
                                       Path(out_dir) / "centre_point")

    def save(self, out_dir: str | Path, *, plot: bool = True, report: bool = False,
             provenance: Provenance | None = None) -> list[Path]:
        """Write the run folder of ``drillstring optimize --out DIR``: ``grid.json``, the
        figures, ``run.json`` and ``config.toml``, and with ``report`` ``report.html``;
        returns the paths written."""
        return write_folder(self, out_dir, "grid.json", plot=plot, report=report,
                            provenance=provenance, model="axial-torsional",
                            defaults="axial-torsional", seed=self.seed,
                            extra={"mode": self.mode, "rpm_grid": self.rpm_grid,
                                   "fc_grid_n": self.fc_grid})


def _values(grid: str | Sequence[float], name: str) -> list[float]:
    from drillstring.studies.optimize import parse_grid

    if isinstance(grid, str):
        return parse_grid(grid, name)
    values = [float(v) for v in grid]
    if not values or any(not np.isfinite(v) or v <= 0 for v in values):
        raise ConfigError(f"{name} = {grid!r} holds a value that is not a positive number",
                          parameter=name)
    return values


def optimize(config: Config | None = None, *, robust: bool = False,
             rpm: str | Sequence[float] = "80:120:10",
             fc: str | Sequence[float] = "90e3:110e3:5e3", refine: bool = False,
             samples: int = 150, p_risk: float = 0.1, delta_bitrock: float = 0.005,
             delta_mass: float = 0.001, delta_damping: float = 0.001,
             delta_stiffness: float = 0.001, seed: int = 0, top_drive: str | None = None,
             store: str | Path | None = None,
             workers: int | None = None, scheduler: str | None = None,
             progress: Callable[[str, int, int], None] | None = None,
             bit_law: str | None = None,
             allow_implausible: bool = False) -> OptimizationResult:
    """The best operating point (top speed, f_c) of the axial-torsional model on a grid, by
    the trial method of Section 4.7.4: every point simulated, the infeasible ones eliminated.

    Deterministic (4-61): J = mean ROP subject to max stress, damage and stick-slip limits
    (``config.integrity``).  Robust (4-60, ``robust=True``): J = E{R} over a Monte Carlo store
    per point (common random numbers: the same ``seed`` everywhere) under chance constraints
    Prob{constraint} >= 1 - ``p_risk``; the deterministic study of the same grid comes with it.

    Parameters
    ----------
    config : the case (default: Table 4.1).
    robust : robust optimisation instead of the deterministic one.
    rpm, fc : the grid: top speeds (RPM) and static bit forces f_c (N), as 'START:STOP:STEP',
        'a,b,c' or a sequence.
    refine : deterministic study: also a 3 x 3 grid of half spacing around the best point.
    samples : robust: realisations per grid point.
    p_risk : robust: risk level of the chance constraints.
    delta_bitrock, delta_mass, delta_damping, delta_stiffness : robust: the dispersions
        (Section 4.8: 0.005 and 0.001).
    seed : robust: the root seed.
    top_drive : the top boundary (``top_drive.controller``, default the configuration's):
        ``"stiff-pi"``, ``"soft-torque"`` or ``"z-torque"`` turn the string with a top drive
        (docs/top-drive.md); a point whose top drive stalls or runs away from its set point
        fails (infeasible, with the reason).
    store : robust: folder of the per-point Monte Carlo stores (reused and resumed; required).
    workers : parallel processes (default one per core); ``scheduler``: robust, an existing
        Dask scheduler.
    progress : called as ``progress(stage, done, total)``, stage 'deterministic grid' or
        'robust grid'.
    bit_law : the bit-rock law (``bitrock.law``, default the configuration's;
        docs/bit-rock-laws.md); robust: the dispersion ``delta_bitrock`` is then that of the
        random factors on its force and torque (as in ``monte_carlo``).
    allow_implausible : run grid points outside the plausible ranges, or a time step that
        cannot resolve the model, anyway (every point is checked before the first runs,
        :mod:`drillstring.api.preflight`): ImplausibleWarnings instead of the error,
        recorded in ``run.json`` and the robust stores.
    """
    from drillstring.studies import optimize as opt

    values, started = dict(locals()), time.time()
    cfg = with_run_options(axial_torsional_config() if config is None else config,
                           bit_law=bit_law, top_drive=top_drive)
    rpms, fcs = _values(rpm, "rpm"), _values(fc, "fc")
    unc = Uncertainty(bitrock=delta_bitrock, mass=delta_mass, damping=delta_damping,
                      stiffness=delta_stiffness)
    if robust:
        opt.check_p_risk(p_risk)
        if store is None:
            raise ConfigError("store: the robust optimisation needs a folder for its Monte "
                              "Carlo stores", parameter="store")

    notes = check_runs([opt.point_config(cfg, r, f) for r in rpms for f in fcs],
                       allow_implausible=allow_implausible)
    if robust:   # the dispersions before any run, not once the grid is done (each store
        #          checks them again; every point has the same reduced model's size)
        from drillstring.stochastic.adapters import make_adapter

        unc.check(make_adapter("axial-torsional", cfg).n_modes)

    def stage(name: str):
        return None if progress is None else (lambda k, n: progress(name, k, n))

    if robust:
        from drillstring.stochastic.runner import dask_client

        # one pool for both studies: the deterministic grid runs on the robust study's
        # workers (no second set of processes to start), and its responses are the stores'
        # deterministic responses (not simulated again)
        with dask_client(workers, scheduler) as client:
            responses: dict = {}
            out = opt.deterministic_study(cfg, rpms, fcs, refine, workers,
                                          stage("deterministic grid"), client, responses)
            out = opt.robust_study(cfg, unc, rpms, fcs, samples, seed, Path(store), p_risk, out,
                                   workers, scheduler, stage("robust grid"), tuple(notes),
                                   client, responses)
        out["uncertainty"] = unc
    else:
        out = opt.deterministic_study(cfg, rpms, fcs, refine, workers,
                                      stage("deterministic grid"))
    call = call_text(optimize, config is not None, values)
    return OptimizationResult.from_dict(
        out, config=cfg, rpm_grid=rpms, fc_grid=fcs,
        _provenance=Provenance.of_call("optimize", call, started, notes))
