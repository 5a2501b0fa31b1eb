"""``drillstring torque-drag``: soft-string torque and drag of the string in its well (hook
loads, surface torques, the broomstick plot); a thin layer over
:func:`drillstring.torque_drag`."""

from __future__ import annotations

from pathlib import Path

from drillstring.cli.common import (
    add_config_args,
    add_report_arg,
    implausible_warnings,
    load,
    positive_float,
    positive_int,
    provenance,
    saved,
)


def add_parser(sub) -> None:
    pt = sub.add_parser("torque-drag", help="soft-string torque and drag of a deviated well "
                                            "(Johancsik et al. 1984): hook loads, surface "
                                            "torques, broomstick plot")
    add_config_args(pt)
    pt.add_argument("--wob", type=float, metavar="N",
                    help="weight on bit of the drilling case, N (default "
                         "operation.static_bit_force)")
    pt.add_argument("--tob", type=float, metavar="N_m",
                    help="torque on bit of the drilling case, N m (default: the thesis "
                         "bit-rock law in steady drilling at the WOB and the top speed)")
    pt.add_argument("--friction", metavar="LIST",
                    help="comma-separated friction coefficients of the broomstick plot "
                         "(default 0,0.1,0.2,0.3,0.4); the load cases use the "
                         "configuration's trajectory.friction_coefficient and intervals")
    pt.add_argument("--step", type=positive_float, default=5.0, metavar="M",
                    help="largest integration step along the string, m")
    pt.add_argument("--depths", type=positive_int, default=40, metavar="N",
                    help="bit depths of the broomstick plot")
    pt.add_argument("--json", action="store_true",
                    help="print the result as JSON (torque_drag.json) instead of a table")
    pt.add_argument("--out", metavar="DIR", type=Path, default=Path("out/torque-drag"),
                    help="folder for torque_drag.json, the figures, run.json and config.toml "
                         "(default out/torque-drag)")
    add_report_arg(pt)
    pt.set_defaults(func=run)


def _friction(text: str | None) -> list[float] | None:
    from drillstring.config import ConfigError

    if text is None:
        return None
    try:
        return [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ConfigError(f"friction = {text!r} is not a comma-separated list of numbers",
                          parameter="friction") from None


def run(args) -> int:
    from drillstring.api.torque_drag import torque_drag

    with implausible_warnings(args):    # torque_drag() checks the configuration itself
        result = torque_drag(load(args, check=False), wob=args.wob, tob=args.tob,
                             friction=_friction(args.friction), step=args.step,
                             depths=args.depths, allow_implausible=args.allow_implausible)
    written = result.save(args.out, report=args.report, provenance=provenance(args))
    if args.json:
        print(result.to_json())
    elif not args.quiet:
        print(result.text())
        n_figures = sum(p.suffix == ".png" for p in written)
        print(f"results in {args.out}/ (torque_drag.json, {n_figures} figures)")
    saved(args, written)
    return 0
