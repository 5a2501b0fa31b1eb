"""``drillstring montecarlo`` (Sections 4.1-4.4) and ``drillstring stats`` (envelopes, 4-19)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from drillstring.cli.common import (
    add_bit_law_arg,
    add_config_args,
    add_operating_args,
    add_report_arg,
    add_top_drive_arg,
    add_workers_args,
    implausible_warnings,
    info,
    load,
    positive_int,
    provenance,
    saved,
)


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
    add_bit_law_arg(pm)
    add_top_drive_arg(pm)
    pm.add_argument("--samples", type=positive_int, required=True, metavar="N",
                    help="number of realisations")
    for name, what, eq in (("bitrock", "the bit-rock law", "4-16"),
                           ("mass", "the reduced mass matrix", "4-7"),
                           ("damping", "the reduced damping matrix", "4-7"),
                           ("stiffness", "the reduced stiffness matrix", "4-7"),
                           ("friction", "the friction coefficients along a deviated string",
                            "Gamma factor of mean 1")):
        pm.add_argument(f"--delta-{name}", type=float, default=0.0, metavar="D",
                        help=f"dispersion of {what} ({eq}; default 0)")
    pm.add_argument("--off-bottom", action="store_true",
                    help="rotate off bottom: no bit-rock law, the bit hanging free "
                         "(operation.off_bottom; axial-torsional model): the store holds the "
                         "off-bottom measures (surface torque, bit speed, stick-slip)")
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
    from drillstring.api.stochastic import default_config, monte_carlo
    from drillstring.cli.common import progress_bar

    bar = None   # opened when the computing starts: bad input gets its one line alone

    def progress(done, total, rate):
        nonlocal bar
        if bar is None:
            bar = progress_bar(args, "monte carlo", total, "realisation")
        bar.n = done
        bar.set_postfix_str(f"{rate * 60:.1f}/min")
        bar.refresh()

    # monte_carlo() checks the configuration it runs (options applied) and the time step
    cfg = load(args, default_config(args.model), check=False)
    if args.off_bottom:
        from drillstring.config import ConfigError, with_overrides

        if args.model != "axial-torsional":
            raise ConfigError("--off-bottom: an option of the axial-torsional model")
        cfg = with_overrides(cfg, ["operation.off_bottom=true"])
    with implausible_warnings(args):
        result = monte_carlo(
            cfg, rpm=args.rpm, fc=args.fc, samples=args.samples, out=args.out,
            model=args.model, delta_bitrock=args.delta_bitrock, delta_mass=args.delta_mass,
            delta_damping=args.delta_damping, delta_stiffness=args.delta_stiffness,
            seed=args.seed, delta_friction=args.delta_friction, bit_law=args.bit_law,
            top_drive=args.top_drive,
            flush_interval=args.flush_interval, workers=args.workers,
            scheduler=args.scheduler, progress=progress, provenance=provenance(args),
            allow_implausible=args.allow_implausible)
    if bar is not None:
        bar.close()
    print(result.to_json())
    if args.report:
        from drillstring.output.report import build_report

        info(args, f"report: {build_report(args.out)}")
    return 0


def run_stats(args) -> int:
    from drillstring.api.stochastic import statistics

    out = statistics(args.store, level=args.level)
    if args.json:
        print(out.to_json())
    else:
        what = f"{out.model} model" + (", off bottom" if out.operation == "off-bottom" else "")
        print(f"{args.store} ({what}): {out.n_done} done, "
              f"{out.n_failed} failed, {out.n_pending} pending of {out.n_requested}; "
              f"uncertainty {dataclasses.asdict(out.uncertainty)}, seed {out.seed}")
        if out.operation != "off-bottom":   # no bit contact off bottom: nothing lifts off
            print(f"  n_lifted_off_kept: {out.n_lifted_off_kept} (the bit lifted off and "
                  "came back; kept in the statistics)")
        for reason, n in out.excluded.items():
            print(f"  excluded from the statistics: {n} ({reason})")
        width = max([26, *map(len, out.measures)])
        for key, m in out.measures.items():
            cov = "-" if m.cov is None else f"{m.cov:.3g}"
            lo, hi = (("inf" if v is None else f"{v:.4g}") for v in (m.p05, m.p95))
            print(f"  {key:>{width}}: mean {m.mean:.6g} {m.units}, CoV {cov}, "
                  f"5-95 % [{lo}, {hi}]" + (f" ({m.n_infinite} infinite)"
                                            if m.n_infinite else "")
                  + (f" ({m.n_undefined} undefined)" if m.n_undefined else ""))
    if args.plot:
        written = out.save(args.plot, report=args.report, provenance=provenance(args))
        figures = [p for p in written if p.suffix == ".png"]
        info(args, f"statistics.json and {len(figures)} figures in {args.plot}/")
        saved(args, written)
    elif args.report:
        from drillstring.output.report import build_report

        info(args, f"report: {build_report(args.store)}")
    return 0
