"""Monte Carlo simulation of the stochastic models (Sections 4.1-4.4) and the statistics of its
store (envelopes, CoV, convergence 4-19): ``drillstring montecarlo`` and ``drillstring stats``.

>>> import tempfile
>>> from pathlib import Path
>>> import drillstring as dst
>>> cfg = dst.with_overrides(dst.axial_torsional_config(),
...                          ["simulation.t_end=4.0", "simulation.window=[2.0, 4.0]"])
>>> store = Path(tempfile.mkdtemp()) / "mc.zarr"
>>> mc = dst.monte_carlo(cfg, samples=2, delta_bitrock=0.01, out=store, workers=1)
>>> mc.requested, mc.done + mc.failed, mc.computed_now
(2, 2, 2)
>>> stats = dst.statistics(mc)
>>> stats.n_done == mc.done, stats.uncertainty.bitrock
(True, 0.01)
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from drillstring.api.preflight import check_runs, with_run_options
from drillstring.api.records import Record, call_text, write_folder
from drillstring.api.result import Provenance
from drillstring.config import Config, ConfigError, axial_torsional_config, with_overrides
from drillstring.stochastic.runner import FLUSH_INTERVAL
from drillstring.stochastic.uncertainty import Uncertainty

__all__ = ["Measure", "MonteCarloResult", "StatisticsResult", "default_config", "monte_carlo",
           "operating_point", "statistics"]

MODELS = ("axial-torsional", "full")
#: model -> the configuration whose values count as defaults (``run.json`` "defaults")
DEFAULTS = {"axial-torsional": "axial-torsional", "full": "thesis"}


def default_config(model: str) -> Config:
    """The case an analysis of ``model`` starts from, as on the command line: Table 4.1 for
    the axial-torsional model, the thesis case (Appendix F) for the full one."""
    if model not in MODELS:
        raise ConfigError(f"model = {model!r} is not a model (expected one of "
                          f"{', '.join(MODELS)})", parameter="model")
    return Config() if model == "full" else axial_torsional_config()


def operating_point(cfg: Config, rpm: float | None = None, fc: float | None = None) -> Config:
    """``cfg`` at the top speed ``rpm`` (RPM) and static bit force ``fc`` (N), where given."""
    out = []
    if rpm is not None:
        out.append(f"operation.top_speed_hz={float(rpm) / 60.0!r}")
    if fc is not None:
        out.append(f"operation.static_bit_force={float(fc)!r}")
    return with_overrides(cfg, out) if out else cfg


class MonteCarloResult(Record):
    """The counts of a :func:`monte_carlo` run and where its realisations are.

    Attributes
    ----------
    requested, done, failed : realisations of the store: asked for, finished, failed (their
        reasons are in the store; :func:`statistics` reports them).
    computed_now : realisations this call computed (0 when the store was complete).
    store : the Zarr store (:attr:`dataset` opens it).
    model : 'axial-torsional' or 'full'.
    config : the configuration of the ensemble.
    uncertainty : the dispersions.
    seed : the root seed.

    ``to_json()`` is the line ``drillstring montecarlo`` prints (the four counts); ``plot``
    draws the figures of :meth:`StatisticsResult.plot`.  The store records the call that
    filled it last (its ``run`` attribute, the ``run.json`` object of a run folder).
    """

    requested: int
    done: int
    failed: int
    computed_now: int
    store: Path
    model: str
    config: Config
    uncertainty: Uncertainty
    seed: int
    _extra = frozenset({"store", "model", "config", "uncertainty", "seed"})
    _shown = ("requested", "done", "failed", "computed_now", "store")

    def to_json(self, indent: int | None = None) -> str:
        """The counts as JSON, on one line by default (what ``drillstring montecarlo``
        prints)."""
        return super().to_json(indent)

    @property
    def dataset(self):
        """The store as an xarray Dataset (opened lazily)."""
        from drillstring.stochastic.store import open_store

        return open_store(self.store)

    def statistics(self, level: float = 0.95) -> StatisticsResult:
        """:func:`statistics` of the store."""
        return statistics(self, level=level)

    def plot(self, out_dir: str | Path, level: float = 0.95) -> list[Path]:
        """The figures of the store's statistics (:meth:`StatisticsResult.plot`)."""
        return self.statistics(level).plot(out_dir)


def monte_carlo(config: Config | None = None, *, samples: int, out: str | Path,
                model: str = "axial-torsional", rpm: float | None = None,
                fc: float | None = None, delta_bitrock: float = 0.0, delta_mass: float = 0.0,
                delta_damping: float = 0.0, delta_stiffness: float = 0.0, seed: int = 0,
                bit_law: str | None = None, top_drive: str | None = None,
                delta_friction: float = 0.0,
                flush_interval: float | None = None,
                workers: int | None = None,
                scheduler: str | None = None, client=None,
                progress: Callable[[int, int, float], None] | None = None,
                provenance: Provenance | None = None,
                allow_implausible: bool = False) -> MonteCarloResult:
    """Compute the missing realisations of the Monte Carlo store ``out`` (created if absent,
    resumed otherwise): random [G_b] (4-15, dispersion ``delta_bitrock``, 4-16) and random
    reduced matrices (4-7, ``delta_mass``, ``delta_damping``, ``delta_stiffness``), each
    realisation a pure function of (configuration, dispersions, ``seed``, index).

    Parameters
    ----------
    config : the deterministic case (default: Table 4.1 for the axial-torsional model, the
        thesis case for ``model="full"``).  With ``operation.off_bottom`` (axial-torsional
        model) a rotation off bottom: the store's off-bottom layout (surface torque, bit
        speed, stick-slip; docs/deviated-dynamics.md).
    samples : number of realisations.
    out : the Zarr store; calling again with the same arguments resumes it.
    model : 'axial-torsional' or 'full' (the 3D model of Section 3.7.2).
    rpm, fc : top speed (RPM) and static bit force f_c (N), if not the configuration's.
    delta_friction : coefficient of variation of the random factor (Gamma, mean 1) on the
        friction coefficients along a deviated string
        (:class:`~drillstring.stochastic.uncertainty.Uncertainty`; docs/deviated-dynamics.md);
        the store holds each realisation's factor (``friction_factor``).
    seed : root seed.
    bit_law : the bit-rock law (``bitrock.law``, default the configuration's): with
        ``"thesis"`` the germ [G_b] is that of the random law (4-15); with another law its
        diagonal gives random factors on the law's force and torque, F = G11 f, T = G22 t
        (docs/bit-rock-laws.md).
    top_drive : the top boundary (``top_drive.controller``, default the configuration's):
        ``"stiff-pi"``, ``"soft-torque"`` or ``"z-torque"`` add a top drive to every
        realisation, of either model (docs/top-drive.md); a realisation whose top drive stalls
        or runs away from its set point fails (``TOP_DRIVE_OFF``, with the reason).
    flush_interval : seconds (>= 0) a finished realisation may wait to be written with the
        others finished meanwhile (a kill loses at most these); default the runner's
        ``FLUSH_INTERVAL`` (2 s).
    workers : local worker processes (default one per core; 1: in this process).
    scheduler : address of an existing Dask scheduler, instead of local workers.
    client : an open ``dask.distributed.Client`` to run on instead (e.g. of a SLURM cluster,
        docs/cluster.md); overrides ``workers`` and ``scheduler``.
    progress : called as ``progress(done, samples, rate)`` (rate: realisations per second).
    provenance : the record of the call written into the store (default: this Python call;
        the command line passes its own).
    allow_implausible : run a configuration outside the plausible ranges, or a time step
        that cannot resolve the model, anyway (checked before the first realisation,
        :mod:`drillstring.api.preflight`): ImplausibleWarnings instead of the error, recorded
        in the store (its ``run`` record and ``warnings`` attribute).

    Returns
    -------
    MonteCarloResult
    """
    from drillstring.stochastic.runner import run_montecarlo

    values, started = dict(locals()), time.time()
    cfg = with_run_options(operating_point(default_config(model) if config is None
                                           else config, rpm, fc),
                           model=model, bit_law=bit_law, top_drive=top_drive)
    notes = check_runs(cfg, model=model, allow_implausible=allow_implausible)
    unc = Uncertainty(bitrock=delta_bitrock, mass=delta_mass, damping=delta_damping,
                      stiffness=delta_stiffness, friction=delta_friction)
    if delta_friction != 0.0 and (model != "axial-torsional" or cfg.trajectory.is_vertical):
        raise ConfigError("delta_friction: the friction along the string acts in the "
                          "axial-torsional model of a deviated well only",
                          parameter="delta_friction")
    from drillstring.stochastic.lock import Lock, store_lock_path

    # the store's lock (re-entrant: the runner takes the same one) until its record is in it
    with Lock(store_lock_path(out), f"store {Path(out)}"):
        counts = run_montecarlo(cfg, unc, samples, seed, out, workers, scheduler, progress,
                                client=client, model=model,
                                flush_interval=FLUSH_INTERVAL if flush_interval is None
                                else flush_interval, warnings=tuple(notes))
        if provenance is None:
            provenance = Provenance.of_call(
                "montecarlo", call_text(monte_carlo, config is not None, values), started)
        _record_run(Path(out), provenance.with_warnings(notes), model, seed, samples, unc)
    return MonteCarloResult.from_dict(counts, store=Path(out), model=model, config=cfg,
                                      uncertainty=unc, seed=seed)


def _record_run(store: Path, provenance: Provenance, model: str, seed: int, samples: int,
                unc: Uncertainty) -> None:
    """The provenance of the (last) run that filled the store, as its ``run`` attribute (the
    ``run.json`` object of :mod:`drillstring.output.runfolder`; a store holds no other
    files)."""
    import dataclasses
    import json

    import zarr

    from drillstring.output.runfolder import run_record

    rec = run_record(command=provenance.command, argv=provenance.argv, model=model,
                     defaults=DEFAULTS[model], started=provenance.started,
                     wall_time_s=provenance.wall_time_s, seed=seed,
                     extra={"samples": samples, "uncertainty": dataclasses.asdict(unc)},
                     warnings=provenance.warnings)
    zarr.open_group(str(store), mode="r+").attrs["run"] = json.dumps(rec)


class Measure(Record):
    """Statistics of one summary measure over the realisations that are done.

    Attributes
    ----------
    mean, std : over the finite values, in ``units``.
    units : SI units of the measure.
    cov : std / |mean| (None when the mean is 0).
    p05, p95 : 5 % and 95 % quantiles (nearest sample; None when infinite).
    n_infinite : realisations with an infinite value (e.g. a damage with the mean stress
        beyond the ultimate one); ``note`` then says what the mean covers.
    n_undefined : realisations where the measure is undefined (NaN), if any.
    """

    mean: float
    std: float
    units: str
    cov: float | None
    p05: float | None
    p95: float | None
    n_infinite: int
    note: str | None = None
    n_undefined: int | None = None


class StatisticsResult(Record):
    """Statistics of a Monte Carlo store (:func:`statistics`; Section 4.4).

    Attributes
    ----------
    model : the model of the store.
    operation : "drilling", or "off-bottom" (a rotation with no bit contact: its own
        measures, :mod:`drillstring.stochastic.adapters`).
    n_requested, n_done, n_failed, n_pending : realisations by status.
    excluded : failure reason -> realisations left out of the statistics for it.
    failure_reasons : index of a failed realisation -> its message.
    n_lifted_off_kept : done realisations whose bit lifted off and came back (kept).
    uncertainty : the dispersions of the ensemble.
    seed : its root seed.
    conv : conv(n_s), n_s = 1 .. n_done (4-19), rad^2/s.
    measures : name -> :class:`Measure` of each summary measure (full model: per position,
        ``name@<x>m``); with random friction along the string also of ``friction_factor``.
    store : the store (None when given as a Dataset); ``level``: probability level of the
        envelopes; ``config``: the configuration of the ensemble; ``run``: the provenance of
        the run that filled it (``run.json`` content; empty if none was recorded).

    ``to_json()`` is ``statistics.json`` (what ``drillstring stats --json`` prints);
    ``plot(out_dir)`` writes the figures of ``stats --plot``, ``save(out_dir)`` its run
    folder.
    """

    model: str
    operation: str
    n_requested: int
    n_done: int
    n_failed: int
    n_pending: int
    excluded: dict[str, int]
    failure_reasons: dict[str, str]
    n_lifted_off_kept: int
    uncertainty: Uncertainty
    seed: int
    conv: np.ndarray
    measures: dict[str, Measure]
    store: Path | None
    level: float
    config: Config
    run: dict
    _record_maps: ClassVar = {"measures": Measure}
    _arrays = frozenset({"conv"})
    _extra = frozenset({"store", "level", "config", "run"})
    _shown = ("model", "n_requested", "n_done", "n_failed", "n_pending", "uncertainty")

    @property
    def dataset(self):
        """The store as an xarray Dataset (lazy)."""
        return self._dataset

    def envelopes(self, quantity: str = "bit_speed"):
        """Mean, std, CoV, the central ``level`` envelope and the deterministic response of a
        stored quantity at each instant (:func:`drillstring.stochastic.statistics.envelopes`)."""
        from drillstring.stochastic.statistics import envelopes

        return envelopes(self._dataset, quantity, self.level)

    def spectrum_envelopes(self, quantity: str = "bit_speed"):
        """The envelope of the modulus of the Fourier transform (4-20) over the window."""
        from drillstring.stochastic.statistics import spectrum_envelopes

        return spectrum_envelopes(self._dataset, quantity, self.level)

    def plot(self, out_dir: str | Path) -> list[Path]:
        """Figures like Figs 4.2-4.11 into ``out_dir`` (none when no realisation is done):
        convergence (4-19), envelopes of every stored quantity, realisations and the
        spectrum envelope of the bit speed (full model: the radial displacement too)."""
        from drillstring.output.plots import plot_montecarlo

        return plot_montecarlo(self._dataset, out_dir, self.level) if self.n_done > 0 else []

    def save(self, out_dir: str | Path, *, plot: bool = True, report: bool = False,
             provenance: Provenance | None = None) -> list[Path]:
        """Write the run folder of ``drillstring stats STORE --plot DIR``: ``statistics.json``,
        the figures, ``run.json`` (with the provenance of the Monte Carlo run) and
        ``config.toml``, and with ``report`` ``report.html``; returns the paths written."""
        return write_folder(self, out_dir, "statistics.json", plot=plot, report=report,
                            provenance=provenance, model=self.model,
                            defaults=DEFAULTS[self.model], seed=int(self.seed),
                            extra={"store": None if self.store is None else str(self.store),
                                   "level": self.level, "montecarlo_run": self.run})


def statistics(store: str | Path | MonteCarloResult | Any, *,
               level: float = 0.95) -> StatisticsResult:
    """Statistics of a Monte Carlo store (Section 4.4): counts, exclusions with their
    reasons, conv(n_s) (4-19), and mean, CoV and 5-95 % quantiles of each summary measure.
    Only the realisations that are done enter them.

    Parameters
    ----------
    store : the Zarr store (path), a :class:`MonteCarloResult` or the store's Dataset.
    level : probability level of the envelopes (figures, :meth:`StatisticsResult.envelopes`).
    """
    import json

    import xarray as xr

    from drillstring.stochastic.statistics import summary_statistics
    from drillstring.stochastic.store import open_store

    values, started = dict(locals()), time.time()
    if not 0.0 < level < 1.0:
        raise ConfigError(f"level = {level} is outside (0, 1)", parameter="level")
    if isinstance(store, MonteCarloResult):
        store = store.store
    ds = store if isinstance(store, xr.Dataset) else open_store(store)
    out = summary_statistics(ds)
    out["uncertainty"] = Uncertainty(**out["uncertainty"])
    return StatisticsResult.from_dict(
        out, store=None if isinstance(store, xr.Dataset) else Path(store), level=level,
        config=Config.from_toml(ds.attrs["config"]), run=json.loads(ds.attrs.get("run", "{}")),
        _dataset=ds, _provenance=Provenance.of_call("stats", call_text(statistics, False, {
            **values, "store": "<Dataset>" if isinstance(store, xr.Dataset) else str(store)}),
            started))
