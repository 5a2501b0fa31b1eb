"""``drillstring optimize``: deterministic (4-61) and robust (4-60) grid optimisation."""

from __future__ import annotations

from pathlib import Path

from drillstring.cli.common import (
    add_bit_law_arg,
    add_config_args,
    add_report_arg,
    add_top_drive_arg,
    add_workers_args,
    implausible_warnings,
    load,
    positive_int,
    progress,
    provenance,
    saved,
)


def add_parser(sub) -> None:
    po = sub.add_parser("optimize", help="best operating point (top speed, f_c) under the "
                                         "integrity limits (Section 4.8, Eqs. 4-60, 4-61)")
    add_config_args(po)
    mode = po.add_mutually_exclusive_group(required=True)
    mode.add_argument("--deterministic", action="store_true",
                      help="deterministic optimisation (4-61)")
    mode.add_argument("--robust", action="store_true",
                      help="robust optimisation (4-60): expected ROP under chance constraints")
    po.add_argument("--rpm", default="80:120:10", metavar="GRID",
                    help="top speeds, RPM: START:STOP:STEP or a list (default 80:120:10)")
    po.add_argument("--fc", default="90e3:110e3:5e3", metavar="GRID",
                    help="static bit forces f_c, N (default 90e3:110e3:5e3)")
    add_top_drive_arg(po)
    add_bit_law_arg(po)
    po.add_argument("--refine", action="store_true",
                    help="deterministic: evaluate a 3 x 3 grid of half spacing around the best "
                         "point")
    po.add_argument("--samples", type=positive_int, default=150, metavar="N",
                    help="robust: realisations per grid point (default 150)")
    po.add_argument("--p-risk", type=float, default=0.1, metavar="P",
                    help="robust: risk level P_risk of the chance constraints (default 0.1)")
    po.add_argument("--delta-bitrock", type=float, default=0.005, metavar="D",
                    help="robust: dispersion of the bit-rock law (default 0.005, Section 4.8)")
    for name in ("mass", "damping", "stiffness"):
        po.add_argument(f"--delta-{name}", type=float, default=0.001, metavar="D",
                        help=f"robust: dispersion of the reduced {name} matrix (default 0.001)")
    po.add_argument("--seed", type=int, default=0,
                    help="robust: root seed, the same at every grid point (default 0)")
    po.add_argument("--store", type=Path, metavar="DIR",
                    help="robust: folder of the per-point Zarr stores (default OUT/stores); "
                         "rerunning resumes")
    add_workers_args(po, "parallel processes (default: one per core)",
                     "robust: existing Dask scheduler, e.g. tcp://10.0.0.5:8786")
    po.add_argument("--json", action="store_true", help="print JSON instead of a table")
    po.add_argument("--out", metavar="DIR", type=Path, default=Path("out/optimize"),
                    help="folder for grid.json and the figures (default out/optimize)")
    add_report_arg(po)
    po.set_defaults(func=run)


def run(args) -> int:
    from drillstring.api.optimization import optimize
    from drillstring.config import axial_torsional_config

    bars: dict = {}

    def report(stage, k, n):
        bars.setdefault(stage, progress(args, stage, "point"))(k, n)

    # optimize() checks every grid point it runs (options applied) and the time step
    cfg = load(args, axial_torsional_config(), check=False)
    with implausible_warnings(args):
        out = optimize(cfg, robust=args.robust, rpm=args.rpm, fc=args.fc, refine=args.refine,
                       samples=args.samples, p_risk=args.p_risk,
                       delta_bitrock=args.delta_bitrock, delta_mass=args.delta_mass,
                       delta_damping=args.delta_damping, delta_stiffness=args.delta_stiffness,
                       seed=args.seed, top_drive=args.top_drive, bit_law=args.bit_law,
                       store=args.store or args.out / "stores",
                       workers=args.workers, scheduler=args.scheduler, progress=report,
                       allow_implausible=args.allow_implausible)
    saved(args, out.save(args.out, report=args.report, provenance=provenance(args)))
    if args.json:
        print(out.to_json())
        return 0
    limits = out.config.integrity
    print(f"{out.mode} optimisation; damage cycles: {limits.cycles}; stick-slip: "
          f"{limits.stick_slip_definition}" + (f"; P_risk = {args.p_risk}, quantities below "
                                               f"are {1 - args.p_risk:.0%} quantiles"
                                               if args.robust else ""))
    print(f"{'RPM':>6} {'f_c (kN)':>9} {'J (m/h)':>8} {'ss':>6} {'damage':>9} "
          f"{'stress (MPa)':>12} {'feasible':>8}")
    for g in out.grid:
        if g.J_m_s is None or g.error is not None:
            print(f"{g.rpm:>6g} {g.fc_n / 1e3:>9g}  failed: {g.error or ''}")
            continue
        cells = [("-" if v is None else fmt.format(v * sc))
                 for v, fmt, sc in ((g.stick_slip, "{:.3f}", 1), (g.damage, "{:.3g}", 1),
                                    (g.max_stress_pa, "{:.1f}", 1e-6))]
        print(f"{g.rpm:>6g} {g.fc_n / 1e3:>9g} {g.J_m_s * 3600:>8.3f} {cells[0]:>6} "
              f"{cells[1]:>9} {cells[2]:>12} {'yes' if g.feasible else 'no':>8}")
    for best, label in ((out.optimum, out.mode),
                        *([(out.deterministic_optimum, "deterministic")] if args.robust else [])):
        print(f"{label} optimum: " + ("no feasible point on this grid" if best is None
              else f"{best.rpm:g} RPM, f_c = {best.fc_n / 1e3:g} kN, "
                   f"J = {best.J_m_s * 3600:.3f} m/h"))
    print(f"grid.json and figures in {args.out}/")
    return 0
