"""``drillstring montecarlo`` (Sections 4.1-4.4) and ``drillstring stats`` (envelopes, 4-19)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

from drillstring.cli.common import (
    add_config_args,
    add_operating_args,
    add_report_arg,
    add_workers_args,
    finish,
    info,
    load,
    operating_overrides,
    positive_int,
)

if TYPE_CHECKING:
    from drillstring.config import Config

# --model -> the configuration whose values count as defaults (run.json "defaults")
_DEFAULTS = {"axial-torsional": "axial-torsional", "full": "thesis"}


def add_parser(sub) -> None:
    pm = sub.add_parser("montecarlo", help="Monte Carlo of the stochastic axial-torsional or "
                                           "full 3D model (Sections 4.1-4.4) into a resumable "
                                           "Zarr store")
    add_config_args(pm)
    pm.add_argument("--model", choices=["axial-torsional", "full"], default="axial-torsional",
                    help="model (default axial-torsional, Table 4.1 case; full: the 3D model "
                         "of Section 3.7.2, thesis case, 250 s, ~40-90 s per realisation on "
                         "one core)")
    add_operating_args(pm)
    pm.add_argument("--samples", type=positive_int, required=True, metavar="N",
                    help="number of realisations")
    for name, what, eq in (("bitrock", "the bit-rock law", "4-16"),
                           ("mass", "the reduced mass matrix", "4-7"),
                           ("damping", "the reduced damping matrix", "4-7"),
                           ("stiffness", "the reduced stiffness matrix", "4-7")):
        pm.add_argument(f"--delta-{name}", type=float, default=0.0, metavar="D",
                        help=f"dispersion of {what} ({eq}; default 0)")
    pm.add_argument("--seed", type=int, default=0, help="root seed (default 0)")
    pm.add_argument("--out", type=Path, required=True, metavar="STORE.zarr",
                    help="Zarr store; rerunning the same command resumes it")
    # default None: the runner's FLUSH_INTERVAL, stated here without importing the runner
    # (Dask, Zarr) to build the parser; tests/test_startup.py checks that the two agree.
    pm.add_argument("--flush-interval", type=float, metavar="S",
                    help="seconds (>= 0) a finished realisation may wait to be written with "
                         "the others finished meanwhile; a kill loses at most these "
                         "(default 2 s; 0: each as soon as possible)")
    add_workers_args(pm)
    pm.add_argument("--report", action="store_true",
                    help="also write STORE-report.html beside the store: statistics, figures, "
                         "provenance and configuration in one self-contained HTML page")
    pm.set_defaults(func=run_montecarlo)

    pst = sub.add_parser("stats", help="statistics and figures of a Monte Carlo store")
    pst.add_argument("store", type=Path, metavar="STORE.zarr")
    pst.add_argument("--json", action="store_true", help="print JSON")
    pst.add_argument("--plot", type=Path, metavar="DIR",
                     help="run folder: write statistics.json, the figures (PNG), run.json and "
                          "config.toml into DIR")
    pst.add_argument("--level", type=float, default=0.95,
                     help="probability level of the envelopes (default 0.95)")
    add_report_arg(pst)
    pst.set_defaults(func=run_stats)


def run_montecarlo(args) -> int:
    from drillstring.cli.common import progress_bar
    from drillstring.config import Config, axial_torsional_config, with_overrides
    from drillstring.stochastic.runner import FLUSH_INTERVAL, run_montecarlo
    from drillstring.stochastic.uncertainty import Uncertainty

    base = Config() if args.model == "full" else axial_torsional_config()
    cfg = with_overrides(load(args, base), operating_overrides(args))
    unc = Uncertainty(bitrock=args.delta_bitrock, mass=args.delta_mass,
                      damping=args.delta_damping, stiffness=args.delta_stiffness)
    bar = None   # opened when the computing starts: bad input gets its one line alone

    def progress(done, total, rate):
        nonlocal bar
        if bar is None:
            bar = progress_bar(args, "monte carlo", total, "realisation")
        bar.n = done
        bar.set_postfix_str(f"{rate * 60:.1f}/min")
        bar.refresh()

    counts = run_montecarlo(cfg, unc, args.samples, args.seed, args.out, args.workers,
                            args.scheduler, progress, model=args.model,
                            flush_interval=FLUSH_INTERVAL if args.flush_interval is None
                            else args.flush_interval)
    if bar is not None:
        bar.close()
    _record_run(args, cfg)
    print(json.dumps(counts))
    if args.report:
        from drillstring.output.report import build_report

        info(args, f"report: {build_report(args.out)}")
    return 0


def _record_run(args, cfg: Config) -> None:
    """The provenance of the (last) run that filled the store, as its ``run`` attribute (the
    ``run.json`` object of :mod:`drillstring.output.runfolder`; a store holds no other files)."""
    import zarr

    from drillstring.output.runfolder import run_record

    rec = run_record(command="montecarlo", argv=args.argv, model=args.model,
                     defaults=_DEFAULTS[args.model], started=args.started, seed=args.seed,
                     extra={"samples": args.samples, "uncertainty": {
                         k: getattr(args, f"delta_{k}")
                         for k in ("bitrock", "mass", "damping", "stiffness")}})
    zarr.open_group(str(args.out), mode="r+").attrs["run"] = json.dumps(rec)


def run_stats(args) -> int:
    from drillstring.config import Config, ConfigError
    from drillstring.output import plots
    from drillstring.stochastic.statistics import summary_statistics
    from drillstring.stochastic.store import open_store

    if not 0.0 < args.level < 1.0:
        raise ConfigError(f"--level: must lie in (0, 1), got {args.level}")
    ds = open_store(args.store)
    out = summary_statistics(ds)
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"{args.store} ({out['model']} model): {out['n_done']} done, "
              f"{out['n_failed']} failed, {out['n_pending']} pending of {out['n_requested']}; "
              f"uncertainty {out['uncertainty']}, seed {out['seed']}")
        print(f"  n_lifted_off_kept: {out['n_lifted_off_kept']} (the bit lifted off and came "
              "back; kept in the statistics)")
        for reason, n in out["excluded"].items():
            print(f"  excluded from the statistics: {n} ({reason})")
        width = max([26, *map(len, out["measures"])])
        for key, m in out["measures"].items():
            cov = "-" if m["cov"] is None else f"{m['cov']:.3g}"
            lo, hi = (("inf" if v is None else f"{v:.4g}") for v in (m["p05"], m["p95"]))
            print(f"  {key:>{width}}: mean {m['mean']:.6g} {m['units']}, CoV {cov}, "
                  f"5-95 % [{lo}, {hi}]" + (f" ({m['n_infinite']} infinite)"
                                            if m["n_infinite"] else "")
                  + (f" ({m['n_undefined']} undefined)" if m.get("n_undefined") else ""))
    if args.plot:
        written = plots.plot_montecarlo(ds, args.plot, args.level) if out["n_done"] > 0 else []
        (args.plot / "statistics.json").write_text(json.dumps(out, indent=2) + "\n")
        info(args, f"statistics.json and {len(written)} figures in {args.plot}/")
        finish(args, args.plot, model=out["model"], defaults=_DEFAULTS[out["model"]],
               config=Config.from_toml(ds.attrs["config"]), seed=int(ds.attrs["seed"]),
               results=["statistics.json"],
               extra={"store": str(args.store), "level": args.level,
                      "montecarlo_run": json.loads(ds.attrs.get("run", "{}"))})
    elif args.report:
        from drillstring.output.report import build_report

        info(args, f"report: {build_report(args.store)}")
    return 0
