"""``drillstring sweep``: parameter studies of Section 3.7.3 (Figs 3.25-3.28)."""

from __future__ import annotations

import sys
from pathlib import Path

from drillstring.cli.common import (
    add_allow_implausible_arg,
    add_bit_law_arg,
    add_report_arg,
    add_top_drive_arg,
    implausible_warnings,
    info,
    pair,
    positive_float,
    positive_int,
    progress,
    provenance,
    saved,
)

HELP = """One simulation per variant, in parallel processes; per variant the dimensionless
mean ROP, mean(ROP)/ROP_ref with ROP_ref = 10 m/h (3-53), and the spectrum of the dimensionless
bit speed omega_bit/mean(omega_bit) over the steady window. Several --set options combine as
their cartesian product (--combine product, default) or element-wise (--combine zip). The
thesis studies: --set sections.0.length=500,1400,1800 (drill-pipe length, Fig. 3.25),
--set material=steel,aluminium,kevlar (Table 3.9, Fig. 3.26), --set
bitrock.torque_multiplier=1,4,8 (Fig. 3.27), --set borehole_diameter=0.25,0.27,0.312
(Fig. 3.28). With the defaults (full model, 60 s, 2 workers) three variants take about
0.5-2.5 minutes on 2 cores (a 60 s run takes 6-25 s on an idle core)."""


def add_parser(sub) -> None:
    p = sub.add_parser("sweep", help="parameter study: ROP and bit-speed spectrum per variant "
                                     "(Section 3.7.3)", description=HELP)
    p.add_argument("--config", metavar="FILE", type=Path,
                   help="TOML configuration (default: the model's thesis case)")
    p.add_argument("--set", metavar="KEY=V1,V2,...", action="append", default=[],
                   dest="sets", required=True,
                   help="a setting and its values (SI units; repeatable; one value: held "
                        "fixed), e.g. --set borehole_diameter=0.25,0.3,0.35")
    p.add_argument("--combine", choices=["product", "zip"], default="product",
                   help="how several --set lists combine")
    p.add_argument("--model", choices=["full", "axial-torsional"], default="full",
                   help="full 3D model (Chapter 3, Appendix F) or the axial-torsional model "
                        "(Table 4.1)")
    p.add_argument("--t-end", type=positive_float, metavar="S",
                   help="simulated time, s (default 60 for full, 100 for axial-torsional)")
    add_top_drive_arg(p)
    add_bit_law_arg(p)
    add_allow_implausible_arg(p)
    p.add_argument("--window", metavar="T0:T1",
                   help="steady window of the measures, s (default the second half of the "
                        "run)")
    p.add_argument("--workers", type=positive_int, default=2, metavar="N",
                   help="parallel worker processes (1: in-process)")
    p.add_argument("--out", metavar="DIR", type=Path, default=Path("out/sweep"),
                   help="folder for sweep.json, sweep.nc and the figures")
    p.add_argument("--json", action="store_true",
                   help="print sweep.json on stdout instead of the table")
    add_report_arg(p)
    p.set_defaults(func=run)


def table(result) -> str:
    n = max([7, *(len(r.label) for r in result.records)])
    lines = [f"{result.model} model, window {result.window[0]:g}-"
             f"{result.window[1]:g} s, ROP_ref = 10 m/h, t_bit,ref of "
             f"{result.reference_variant!r}",
             f"{'variant':<{n}} {'ROP/ROP_ref':>11} {'ROP m/h':>8} {'f0 Hz':>7} "
             f"{'w_bit rad/s':>11} {'t/t_ref':>7} {'WOB kN':>7} {'wall s':>7}"]
    for r in result.records:
        if r.status != "ok":
            lines.append(f"{r.label:<{n}} failed: {r.error or r.status}")
            continue
        tr = r.torque_ratio
        lines.append(f"{r.label:<{n}} {r.dimensionless_rop:11.4f} "
                     f"{r.mean_rop_m_s * 3600:8.3f} {r.fundamental_frequency_hz:7.4f} "
                     f"{r.mean_bit_speed_rad_s:11.3f} "
                     f"{'-' if tr is None else f'{tr:.3f}':>7} "
                     f"{r.mean_weight_on_bit_n / 1e3:7.1f} {r.wall_time_s:7.1f}")
    return "\n".join(lines)


def run(args) -> int:
    from drillstring.api.stochastic import default_config
    from drillstring.api.studies import sweep
    from drillstring.config import read_config

    full = args.model == "full"
    t_end = args.t_end if args.t_end is not None else (60.0 if full else 100.0)
    bar = progress(args, "variants", "run")

    def report(k, n):
        if k == 0:
            info(args, f"sweep: {n} variants of {t_end:g} s ({args.model}) on "
                       f"{min(args.workers, n)} worker(s)")
        bar(k, n)

    # sweep() checks every variant it runs (options applied) and the time step
    with implausible_warnings(args):
        result = sweep(read_config(args.config) if args.config else default_config(args.model),
                       sets=args.sets, combine=args.combine, model=args.model, t_end=t_end,
                       top_drive=args.top_drive, bit_law=args.bit_law,
                       window=pair(args.window, "window") if args.window else None,
                       workers=args.workers, progress=report,
                       allow_implausible=args.allow_implausible)
    written = result.save(args.out, report=args.report, provenance=provenance(args))
    if args.json:
        sys.stdout.write(result.to_json() + "\n")
    else:
        print(table(result))
        figures = [p.name for p in written if p.suffix == ".png"]
        info(args, f"results in {args.out}/ (sweep.json, sweep.nc, {', '.join(figures)})")
    saved(args, written)
    failed = [r for r in result.records if r.status != "ok"]
    if failed and len(failed) == len(result.records):
        print(f"drillstring: error: every variant failed ({failed[0].error})",
              file=sys.stderr)
        return 1
    return 0
