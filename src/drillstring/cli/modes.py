"""``drillstring modes``: natural frequencies and mode shapes (Eq. 3-47), MAC comparison
(a thin layer over :func:`drillstring.modes`)."""

from __future__ import annotations

from pathlib import Path

from drillstring.cli.common import (
    add_config_args,
    add_report_arg,
    debug,
    implausible_warnings,
    info,
    load,
    positive_int,
    provenance,
    saved,
)

# the names of drillstring.api.modes.VARIANTS (not imported: --help stays cheap)
VARIANT_NAMES = ("no-prestress", "prestress", "no-fluid", "fluid", "inner-flow", "outer-flow",
                 "added-mass", "added-stiffness")


def add_parser(sub) -> None:
    pm = sub.add_parser("modes", help="natural frequencies and mode shapes about the "
                                      "prestressed configuration (Eq. 3-47)")
    add_config_args(pm)
    pm.add_argument("--count", type=positive_int, default=20, metavar="N",
                    help="number of lowest modes, rigid-body modes included (default 20)")
    pm.add_argument("--no-fluid", action="store_true", help="drop the fluid (M_f, K_f, f_f)")
    pm.add_argument("--no-prestress", action="store_true",
                    help="drop the geometric stiffness K_g(u_S)")
    pm.add_argument("--compare", metavar="VARIANT",
                    help="compare with a variant of the model by MAC: one of "
                         f"{', '.join(VARIANT_NAMES)}, or a KEY=VALUE override "
                         "(e.g. fluid.inlet_flow_velocity=10.0)")
    pm.add_argument("--json", action="store_true", help="print JSON instead of a table")
    pm.add_argument("--plot", metavar="DIR", type=Path,
                    help="write mode-shape figures (PNG), the prestress diagram and, with "
                         "--compare, the MAC heat map into DIR")
    pm.add_argument("--save", metavar="FILE", type=Path,
                    help="write the modes (frequencies, shapes, types) to a NetCDF file")
    pm.add_argument("--out", metavar="DIR", type=Path,
                    help="run folder: modes.json, the figures of --plot, run.json and "
                         "config.toml (default: the --plot folder; out/modes with --report)")
    add_report_arg(pm)
    pm.set_defaults(func=run)


def run(args) -> int:
    from drillstring.api.modes import modes

    with implausible_warnings(args):    # modes() checks the configuration itself
        result = modes(load(args, check=False), count=args.count,
                       fluid_terms=not args.no_fluid, prestress=not args.no_prestress,
                       compare=args.compare, allow_implausible=args.allow_implausible)
    run_dir = args.out or args.plot or (Path("out/modes") if args.report else None)
    plot_dir = args.plot or run_dir
    print(result.to_json() if args.json else result.text())
    if plot_dir:
        written = result.plot(plot_dir)
        info(args, "figures: " + ", ".join(str(p) for p in written))
    if args.save:
        args.save.parent.mkdir(parents=True, exist_ok=True)
        from drillstring.output.netcdf import write_netcdf

        write_netcdf(result.to_dataset(), args.save)
        info(args, f"modes written to {args.save}")
    if run_dir:
        written = result.save(run_dir, plot=False, report=args.report,
                              provenance=provenance(args))
        debug(args, f"modes.json written to {run_dir}")
        saved(args, written)
    return 0
