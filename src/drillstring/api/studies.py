"""Studies of the full and axial-torsional models: the mesh and reduced-basis convergence of
the full model (Appendix E) and parameter sweeps (Section 3.7.3): ``drillstring convergence``
and ``drillstring sweep``.  The optimisation of the operating point is
:mod:`drillstring.api.optimization`.

>>> import drillstring as dst
>>> cfg = dst.with_overrides(dst.axial_torsional_config(),
...                          ["simulation.t_end=4.0", "simulation.window=[2.0, 4.0]"])
>>> sw = dst.sweep(cfg, sets={"bitrock.torque_multiplier": [1, 4]}, model="axial-torsional",
...                t_end=4.0, workers=1)
>>> [r.torque_ratio > 2.0 for r in sw.records], sw.abscissa.key
([False, True], 'torque_ratio')
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import ClassVar

import numpy as np

from drillstring.api.preflight import check_runs, with_run_options
from drillstring.api.records import Record, call_text, write_folder
from drillstring.api.result import Provenance
from drillstring.api.stochastic import default_config
from drillstring.config import Config, ConfigError, thesis_config
from drillstring.output.netcdf import write_netcdf

__all__ = ["Abscissa", "ConvergenceRecord", "ConvergenceResult", "FieldValues", "SweepRecord",
           "SweepResult", "SweepSeries", "convergence", "sweep"]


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
    ``plot(out_dir)`` writes ``convergence.png``, ``save(out_dir)`` the run folder.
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

    def save(self, out_dir: str | Path, *, plot: bool = True, report: bool = False,
             provenance: Provenance | None = None) -> list[Path]:
        """Write the run folder of ``drillstring convergence --out DIR``:
        ``convergence.json``, the figure, ``run.json`` and ``config.toml``, and with
        ``report`` ``report.html``; returns the paths written."""
        return write_folder(self, out_dir, "convergence.json", plot=plot, report=report,
                            provenance=provenance, model="3d", defaults="thesis",
                            extra={"kind": self.kind, "t_end_s": self.t_end})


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
                progress: Callable[[int, int], None] | None = None,
                bit_law: str | None = None) -> ConvergenceResult:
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
    bit_law : the bit-rock law of every run (``bitrock.law``, default the configuration's;
        docs/bit-rock-laws.md; ``"rgd"`` with the imposed top speed only).
    """
    from drillstring.studies import convergence as cv

    values, started = dict(locals()), time.time()
    cfg = with_run_options(thesis_config() if config is None else config, model="full",
                           bit_law=bit_law)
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
    return ConvergenceResult.from_dict(study.to_dict(), config=cfg, _provenance=Provenance.of_call(
        "convergence", call_text(convergence, config is not None, values), started))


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
    is ``sweep.nc``; ``plot(out_dir)`` writes the command's figures, ``save(out_dir)`` its
    run folder.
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

    def save(self, out_dir: str | Path, *, plot: bool = True, report: bool = False,
             provenance: Provenance | None = None) -> list[Path]:
        """Write the run folder of ``drillstring sweep --out DIR``: ``sweep.json``,
        ``sweep.nc`` (:attr:`dataset`, when a variant ran), the figures, ``run.json`` and
        ``config.toml``, and with ``report`` ``report.html``; returns the paths written."""
        ds = self.dataset
        full = self.model == "full"
        return write_folder(self, out_dir, "sweep.json", plot=plot, report=report,
                            provenance=provenance, model="3d" if full else "axial-torsional",
                            defaults="thesis" if full else "axial-torsional",
                            extra=self._run_extra,
                            data=[] if ds is None else [("sweep.nc", partial(write_netcdf, ds))])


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
          top_drive: str | None = None,
          progress: Callable[[int, int], None] | None = None,
          bit_law: str | None = None, allow_implausible: bool = False) -> SweepResult:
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
    top_drive : the top boundary of every variant (``top_drive.controller``, default the
        configuration's; axial-torsional model: ``"stiff-pi"``, ``"soft-torque"``,
        ``"z-torque"``; docs/top-drive.md).  A variant whose top drive stalls or runs away
        from its set point fails, with the reason.
    progress : called as ``progress(done, total)`` runs.
    bit_law : the bit-rock law of every variant (``bitrock.law``, default the
        configuration's; docs/bit-rock-laws.md; ``"rgd"`` with the imposed top speed only).
    allow_implausible : run variants outside the plausible ranges, or a time step that
        cannot resolve the model, anyway (every variant is checked before the first runs,
        :mod:`drillstring.api.preflight`): ImplausibleWarnings instead of the error,
        recorded in ``run.json``.
    """
    from drillstring.studies import sweep as sw

    values, started = dict(locals()), time.time()
    base = with_run_options(default_config(model) if config is None else config, model=model,
                            bit_law=bit_law, top_drive=top_drive)
    t_end = (60.0 if model == "full" else 100.0) if t_end is None else float(t_end)
    parsed = _sets(sets)
    variants = sw.build_variants(parsed, combine)
    notes = check_runs(sw.variant_configs(base, variants), model=model,
                       allow_implausible=allow_implausible, t_end=t_end)
    result = sw.run_sweep(base, variants, model=model, t_end=t_end, window=window,
                          workers=min(workers, len(variants)), progress=progress)
    key, label = sw.abscissa(parsed)
    result["abscissa"] = {"key": key, "label": label}
    series = [SweepSeries.from_dict(x) for x in result.pop("series")]
    given = [sets] if isinstance(sets, str) else (
        {str(k): v for k, v in sets.items()} if isinstance(sets, Mapping) else list(sets))
    return SweepResult.from_dict(
        result, config=base, series=series,
        _run_extra={"sets": given, "combine": combine, "t_end_s": t_end},
        _provenance=Provenance.of_call("sweep", call_text(sweep, config is not None, values),
                                       started, notes))
