"""Studies: the optimisation of the operating point, deterministic (4-61) and robust (4-60),
the mesh and reduced-basis convergence of the full model (Appendix E) and parameter sweeps
(Section 3.7.3): ``drillstring optimize``, ``convergence`` and ``sweep``.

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

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import ClassVar

import numpy as np

from drillstring.api.records import Record
from drillstring.api.stochastic import default_config
from drillstring.config import Config, ConfigError, axial_torsional_config, thesis_config
from drillstring.stochastic.uncertainty import Uncertainty

__all__ = ["ChoiceOptimum", "Confidence", "ConvergenceRecord", "ConvergenceResult",
           "FieldValues", "GridPoint", "Limits", "OptimizationResult", "Optimum",
           "SweepRecord", "SweepResult", "SweepSeries", "convergence", "optimize", "sweep"]


# --- optimisation (Sections 4.7.4, 4.8) --------------------------------------------------------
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
    ``plot(out_dir)`` writes the command's figures.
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
        (``centre_point/``)."""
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
        return paths + plot_montecarlo(open_store(centre.store), Path(out_dir) / "centre_point")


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
             delta_stiffness: float = 0.001, seed: int = 0, store: str | Path | None = None,
             workers: int | None = None, scheduler: str | None = None,
             progress: Callable[[str, int, int], None] | None = None) -> OptimizationResult:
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
    store : robust: folder of the per-point Monte Carlo stores (reused and resumed; required).
    workers : parallel processes (default one per core); ``scheduler``: robust, an existing
        Dask scheduler.
    progress : called as ``progress(stage, done, total)``, stage 'deterministic grid' or
        'robust grid'.
    """
    from drillstring.studies import optimize as opt

    cfg = axial_torsional_config() if config is None else config
    rpms, fcs = _values(rpm, "rpm"), _values(fc, "fc")
    unc = Uncertainty(bitrock=delta_bitrock, mass=delta_mass, damping=delta_damping,
                      stiffness=delta_stiffness)
    if robust:
        opt.check_p_risk(p_risk)
        if store is None:
            raise ConfigError("store: the robust optimisation needs a folder for its Monte "
                              "Carlo stores", parameter="store")

    def stage(name: str):
        return None if progress is None else (lambda k, n: progress(name, k, n))

    out = opt.deterministic_study(cfg, rpms, fcs, refine, workers, stage("deterministic grid"))
    if robust:
        out = opt.robust_study(cfg, unc, rpms, fcs, samples, seed, Path(store), p_risk, out,
                               workers, scheduler, stage("robust grid"))
        out["uncertainty"] = unc
    return OptimizationResult.from_dict(out, config=cfg, rpm_grid=rpms, fc_grid=fcs)


# --- convergence (Appendix E) ----------------------------------------------------------------
class FieldValues(Record):
    """A value per field of Appendix E: displacements u, v, w and rotations theta_x, theta_y,
    theta_z (or their velocities)."""

    u: float
    v: float
    w: float
    theta_x: float
    theta_y: float
    theta_z: float


class ConvergenceRecord(Record):
    """One variant (mesh or basis) of a convergence study.

    Attributes
    ----------
    label : the variant ('32+24', '167', 'all').
    elements, total_elements : elements per section and in all.
    columns, n_modes : basis columns and modes as the thesis counts them (+ the lifting).
    status, wall_time_s, mean_rop_m_s : of its run.
    reference : :class:`FieldValues` of ER_r against the finest case (E-4/E-7);
        ``max_reference`` the largest over the fields that are not negligible; ``converged``
        max_reference < 1e-3 (E-5, E-8).
    previous, max_previous : the same against the next coarser variant (E-3; None for the
        first).
    """

    label: str
    elements: list[int]
    total_elements: int
    columns: int
    n_modes: int
    status: str
    wall_time_s: float
    mean_rop_m_s: float
    reference: FieldValues
    max_reference: float
    converged: bool
    previous: FieldValues | None = None
    max_previous: float | None = None
    _records: ClassVar = {"reference": FieldValues, "previous": FieldValues}
    _shown = ("label", "n_modes", "max_reference", "converged")


class ConvergenceResult(Record):
    """A mesh or reduced-basis convergence study of the full model (:func:`convergence`).

    Attributes
    ----------
    kind : 'elements' or 'modes'.
    quantity : 'displacement' or 'velocity'.
    t_end, t_from : the runs cover [0, t_end] s; the errors average the instants >= t_from.
    reference : label of the finest case (the reference of ER_r).
    records : :class:`ConvergenceRecord` per variant, in increasing size.
    reference_norm : :class:`FieldValues`, the time mean of ||u_r^ref||_{1,2} (E-2).
    negligible : fields left out of the maxima (far below their lateral partner).
    n_instants, n_points : instants averaged and quadrature points along the string.
    wall_time_s : of the study.
    criterion : 1e-3 (E-5, E-8); ``fields``: the field names.
    config : the base configuration.

    ``to_json()`` is ``convergence.json`` (what ``drillstring convergence --json`` prints);
    ``plot(out_dir)`` writes ``convergence.png``.
    """

    kind: str
    quantity: str
    t_end: float
    reference: str
    t_from: float
    records: list[ConvergenceRecord]
    reference_norm: FieldValues
    negligible: list[str]
    n_instants: int
    n_points: int
    wall_time_s: float
    criterion: float
    fields: list[str]
    config: Config
    _records: ClassVar = {"records": ConvergenceRecord, "reference_norm": FieldValues}
    _extra = frozenset({"config"})
    _shown = ("kind", "quantity", "reference", "records")

    def plot(self, out_dir: str | Path) -> list[Path]:
        """ER_r of each field against the size of the mesh or basis (``convergence.png``)."""
        from drillstring.output.plots import plot_convergence

        return [plot_convergence(self.to_dict(), Path(out_dir) / "convergence.png")]


def _spec(value: str | Sequence) -> str:
    """A list of meshes (totals, or per-section tuples) or of bases as the command line's
    text (``28,40`` / ``16+12,32+24`` / ``50,100,all``)."""
    if isinstance(value, str):
        return value
    return ",".join("+".join(map(str, v)) if isinstance(v, Sequence) and not isinstance(v, str)
                    else str(v) for v in value)


def convergence(config: Config | None = None, *, elements: str | Sequence | None = None,
                modes: str | Sequence | None = None, t_end: float = 20.0,
                quantity: str = "displacement", t_from: float = 0.0,
                max_frequency: float = 2.5, workers: int = 2,
                progress: Callable[[int, int], None] | None = None) -> ConvergenceResult:
    """Mesh (``elements``) or reduced-basis (``modes``) convergence of the full model
    (Appendix E): H1 relative errors ER_r (E-3 to E-8) of the fields along the string,
    averaged over the stored instants of [t_from, t_end], against the finest case and (meshes)
    between consecutive meshes; criterion ER < 1e-3.  One full-model run per variant.

    Parameters
    ----------
    config : the case (default: the thesis case).
    elements : meshes: 'START:STOP:STEP', totals such as '28,40,56,80' or [28, 40] (split over
        the sections in the configuration's proportion) or per-section counts
        '16+12,32+24' or [(16, 12), (32, 24)].
    modes : bases of n modes counted as the thesis does (167 = 158 lateral + 4 torsional + 3
        axial + 2 rigid-body), e.g. [50, 100, 167, 'all'] ('all': the unreduced response).
    t_end : simulated window [0, t_end], s.
    quantity : compare the 'displacement' [Phi] q or the 'velocity' [Phi] q_dot.
    t_from : average the errors over the instants t >= t_from only, s.
    max_frequency : with ``elements``: keep every mode below this frequency, Hz (0: the
        counts of ``simulation.modes`` on every mesh).
    workers : parallel worker processes (1: in this process).
    progress : called as ``progress(done, total)`` runs.
    """
    from drillstring.studies import convergence as cv

    cfg = thesis_config() if config is None else config
    if (elements is None) == (modes is None):
        raise ConfigError("convergence: give exactly one of elements (meshes) and modes "
                          "(reduced bases)")
    if t_from >= t_end:
        raise ConfigError(f"t_from = {t_from} s is not before the end of the runs "
                          f"({t_end} s)", parameter="t_from")
    if elements is not None:
        kind = "elements"
        variants = cv.mesh_variants(cfg, cv.parse_elements(_spec(elements), cfg),
                                    max_frequency)
    else:
        kind = "modes"
        variants = cv.mode_variants(cfg, cv.parse_modes(_spec(modes)))
    study = cv.run_study(cfg, variants, kind, t_end=t_end, quantity=quantity, t_from=t_from,
                         workers=min(workers, len(variants)), progress=progress)
    return ConvergenceResult.from_dict(study.to_dict(), config=cfg)


# --- parameter sweeps (Section 3.7.3) ----------------------------------------------------------
class SweepRecord(Record):
    """The measures of one variant over the steady window (absent where its run failed).

    Attributes
    ----------
    label : 'key=value, ...' of the swept keys; ``values``: key -> value of every set key.
    pipe_diameter_over_length, density_ratio, diameter_ratio : the abscissae of Figs 3.25,
        3.26 and 3.28 (D_o,dp / L_dp, rho / rho_steel, D_o / D_ch).
    status : 'ok' or 'failed' (``error`` says why).
    wall_time_s : of the run.
    mean_rop_m_s, dimensionless_rop : mean ROP and mean(ROP) / ROP_ref (3-53).
    mean_bit_speed_rad_s, mean_torque_on_bit_n_m, mean_weight_on_bit_n : means.
    fundamental_frequency_hz : dominant frequency of the bit speed (NaN if none).
    bit_speed_min_rad_s, bit_speed_max_rad_s : its range in the window.
    torque_ratio : mean bit torque over that of the reference variant (Fig. 3.27).
    """

    label: str
    values: dict[str, str]
    pipe_diameter_over_length: float
    density_ratio: float
    diameter_ratio: float
    status: str
    wall_time_s: float | None = None
    error: str | None = None
    mean_rop_m_s: float | None = None
    dimensionless_rop: float | None = None
    mean_bit_speed_rad_s: float | None = None
    mean_torque_on_bit_n_m: float | None = None
    mean_weight_on_bit_n: float | None = None
    fundamental_frequency_hz: float | None = None
    bit_speed_min_rad_s: float | None = None
    bit_speed_max_rad_s: float | None = None
    torque_ratio: float | None
    _shown = ("label", "status", "dimensionless_rop", "torque_ratio")


class SweepSeries(Record):
    """The signals of one variant (None where its run failed): time (s), bit speed (rad/s),
    ROP (m/s); frequency (Hz) and spectrum of omega_bit / mean(omega_bit) (s)."""

    time: np.ndarray | None = None
    bit_speed: np.ndarray | None = None
    rop: np.ndarray | None = None
    frequency: np.ndarray | None = None
    spectrum: np.ndarray | None = None


class Abscissa(Record):
    """The abscissa of the study's figure: the record attribute it reads and the axis
    label."""

    key: str
    label: str


class SweepResult(Record):
    """A parameter study (:func:`sweep`).

    Attributes
    ----------
    model : 'full' or 'axial-torsional'.
    t_end, window : simulated time and the steady window of the measures, s.
    rop_ref_m_s : ROP_ref = 10 m/h.
    reference_variant : the variant of t_bit,ref (equal to the base case, else the first).
    records : :class:`SweepRecord` per variant.
    wall_time_s : of the study.
    abscissa : :class:`Abscissa` of the thesis' figure for the first swept key.
    config : the base configuration; ``series``: :class:`SweepSeries` per variant.

    ``to_json()`` is ``sweep.json`` (what ``drillstring sweep --json`` prints); ``dataset``
    is ``sweep.nc``; ``plot(out_dir)`` writes the command's figures.
    """

    model: str
    t_end: float
    window: list[float]
    rop_ref_m_s: float
    reference_variant: str
    records: list[SweepRecord]
    wall_time_s: float
    abscissa: Abscissa
    config: Config
    series: list[SweepSeries]
    _records: ClassVar = {"records": SweepRecord, "abscissa": Abscissa}
    _extra = frozenset({"config", "series"})
    _shown = ("model", "window", "reference_variant", "records")

    @property
    def dataset(self):
        """The signals of the variants that ran (``sweep.nc``): bit speed and ROP (variant,
        time), the spectrum (variant, frequency); None if every variant failed."""
        import xarray as xr

        ok = [i for i, r in enumerate(self.records) if r.status == "ok"]
        if not ok:
            return None
        s = [self.series[i] for i in ok]
        n_t = min(x.time.size for x in s)
        return xr.Dataset(
            {"bit_speed": (("variant", "time"), np.stack([x.bit_speed[:n_t] for x in s]),
                           {"units": "rad/s"}),
             "rop": (("variant", "time"), np.stack([x.rop[:n_t] for x in s]),
                     {"units": "m/s"}),
             "spectrum": (("variant", "frequency"), np.stack([x.spectrum for x in s]),
                          {"units": "s", "long_name": "|FT of omega_bit / mean(omega_bit)|"})},
            coords={"variant": [self.records[i].label for i in ok],
                    "time": ("time", s[0].time[:n_t], {"units": "s"}),
                    "frequency": ("frequency", s[0].frequency, {"units": "Hz"})})

    def plot(self, out_dir: str | Path) -> list[Path]:
        """(a) the dimensionless ROP against the study's abscissa and (b) the spectrum of the
        dimensionless bit speed of each variant, like Figs 3.25-3.28."""
        from drillstring.output.plots import plot_sweep

        data = {**self.to_dict(), "series": [vars(x) for x in self.series]}
        return plot_sweep(data, self.abscissa.key, self.abscissa.label, out_dir)


def _sets(sets: Sequence[str] | Mapping[str, Sequence]) -> list[tuple[str, list[str]]]:
    from drillstring.studies.sweep import parse_set

    if isinstance(sets, str):
        sets = [sets]
    if isinstance(sets, Mapping):
        return [(str(k), [str(v) for v in (vs if isinstance(vs, Sequence)
                                           and not isinstance(vs, str) else [vs])])
                for k, vs in sets.items()]
    return [parse_set(s) for s in sets]


def sweep(config: Config | None = None, *, sets: Sequence[str] | Mapping[str, Sequence],
          combine: str = "product", model: str = "full", t_end: float | None = None,
          window: tuple[float, float] | None = None, workers: int = 2,
          progress: Callable[[int, int], None] | None = None) -> SweepResult:
    """A parameter study (Section 3.7.3, Figs 3.25-3.28): one simulation per variant, with
    the dimensionless mean ROP (3-53), the mean bit torque over the reference variant's and
    the spectrum of the dimensionless bit speed over the steady window.

    Parameters
    ----------
    config : the base case (default: the thesis case for the full model, Table 4.1 for the
        axial-torsional one).
    sets : the settings and their values: ``["KEY=V1,V2,..."]`` as on the command line, or
        ``{"KEY": [V1, V2]}`` (one value: held fixed), e.g. ``{"material": ["steel",
        "kevlar"]}`` or ``{"bitrock.torque_multiplier": [1, 4, 8]}``.
    combine : 'product' (cartesian product of the lists) or 'zip' (element-wise).
    model : 'full' or 'axial-torsional'.
    t_end : simulated time, s (default 60 for full, 100 for axial-torsional).
    window : steady window (t0, t1) of the measures, s (default the second half of the run).
    workers : parallel worker processes (1: in this process).
    progress : called as ``progress(done, total)`` runs.
    """
    from drillstring.studies import sweep as sw

    base = default_config(model) if config is None else config
    t_end = (60.0 if model == "full" else 100.0) if t_end is None else float(t_end)
    parsed = _sets(sets)
    variants = sw.build_variants(parsed, combine)
    result = sw.run_sweep(base, variants, model=model, t_end=t_end, window=window,
                          workers=min(workers, len(variants)), progress=progress)
    key, label = sw.abscissa(parsed)
    result["abscissa"] = {"key": key, "label": label}
    series = [SweepSeries.from_dict(x) for x in result.pop("series")]
    return SweepResult.from_dict(result, config=base, series=series)
