"""``drillstring simulate``: nonlinear dynamics at one operating point, of the axial-torsional
model (Section 4.7.1) or of the full 3D model (Section 3.7.2, ``--model full``); a thin layer
over :func:`drillstring.simulate`."""

from __future__ import annotations

import sys
from pathlib import Path

from drillstring.cli.common import (
    add_bit_law_arg,
    add_config_args,
    add_operating_args,
    add_report_arg,
    add_top_drive_arg,
    implausible_warnings,
    load,
    log_to_stderr,
    positive_float,
    provenance,
    saved,
)


def add_parser(sub) -> None:
    pd = sub.add_parser("simulate", help="nonlinear dynamics at one operating point: the "
                                         "axial-torsional model (Section 4.7.1) or the full "
                                         "3D model (--model full, Section 3.7.2)")
    add_config_args(pd)
    pd.add_argument("--model", choices=["axial-torsional", "full"], default="axial-torsional",
                    help="model (default axial-torsional, Table 4.1 case; full: the 3D model "
                         "of Chapter 3, Appendix F case, 250 s)")
    add_operating_args(pd)
    add_bit_law_arg(pd)
    pd.add_argument("--t-end", type=positive_float, metavar="S",
                    help="simulated time, s (default 100; full model 250)")
    pd.add_argument("--dt", type=positive_float, metavar="S", help="time step, s (default 1e-3)")
    pd.add_argument("--scheme", choices=["newton", "fixed-point"],
                    help="iterations of the implicit Newmark step (default newton)")
    pd.add_argument("--lift-off", choices=["bounce", "stop"],
                    help="when the bit leaves the rock: bounce (default) or stop the run")
    add_top_drive_arg(pd)
    pd.add_argument("--off-bottom", action="store_true",
                    help="rotate off bottom: no bit-rock law, the bit hanging free "
                         "(operation.off_bottom; with friction along a deviated well)")
    pd.add_argument("--out", metavar="DIR", type=Path, default=Path("out/simulate"),
                    help="folder for response.nc, summary.json and figures (default "
                         "out/simulate)")
    full = pd.add_argument_group("full 3D model (--model full)")
    full.add_argument("--no-fluid", action="store_true",
                      help="without the drilling fluid (M_f, C_f, K_f and its axial force)")
    full.add_argument("--linear-structure", action="store_true",
                      help="without the geometric nonlinearity f_se, f_ke (bit-rock law and "
                           "wall contact stay nonlinear)")
    full.add_argument("--compare", metavar="VARIANTS",
                      help="also run these variants and overlay them (Figs 3.22-3.24): "
                           "comma-separated from no-fluid, linear-structure")
    add_report_arg(pd)
    pd.set_defaults(func=run)


def run(args) -> int:
    from drillstring.api.simulation import simulate
    from drillstring.config import (
        ConfigError,
        axial_torsional_config,
        thesis_config,
        with_overrides,
    )

    full = args.model == "full"
    if not full and (args.no_fluid or args.linear_structure or args.compare):
        raise ConfigError("--no-fluid, --linear-structure and --compare need --model full")
    # simulate() checks the configuration it runs (options applied) and the time step
    cfg = load(args, thesis_config() if full else axial_torsional_config(), check=False)
    if args.off_bottom:
        if full:
            raise ConfigError("--off-bottom: an option of the axial-torsional model")
        cfg = with_overrides(cfg, ["operation.off_bottom=true"])
    compare = [v.strip() for v in (args.compare or "").split(",") if v.strip()]
    with log_to_stderr(args), implausible_warnings(args):
        result = simulate(cfg, model=args.model, t_end=args.t_end, rpm=args.rpm, fc=args.fc,
                          dt=args.dt, scheme=args.scheme, lift_off=args.lift_off,
                          fluid=False if args.no_fluid else None,
                          geometric_nonlinearity=False if args.linear_structure else None,
                          compare=compare, top_drive=args.top_drive, bit_law=args.bit_law,
                          progress=not args.quiet and sys.stderr.isatty(),
                          allow_implausible=args.allow_implausible)
    written = result.save(args.out, report=args.report, provenance=provenance(args))
    if not args.quiet:
        print(result.text())
        n_figures = sum(p.suffix == ".png" for p in written)
        print(f"results in {args.out}/ (response.nc, summary.json, {n_figures} figures)")
    saved(args, written)
    return 0
