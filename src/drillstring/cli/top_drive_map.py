"""``drillstring top-drive-map``: the four top-drive controllers compared on the
axial-torsional model (issue 15; docs/top-drive.md); a thin layer over
:func:`drillstring.top_drive_map`."""

from __future__ import annotations

import sys
from pathlib import Path

from drillstring.cli.common import (
    add_bit_law_arg,
    add_config_args,
    add_report_arg,
    implausible_warnings,
    info,
    load,
    positive_float,
    progress,
    provenance,
    saved,
)

CONTROLLERS = ("imposed", "stiff-pi", "soft-torque", "z-torque")

HELP = """The axial-torsional model (default: Table 4.1, 100 RPM, 100 kN) run with each
top-drive controller -- the imposed top speed of the thesis, a stiff PI speed loop,
SoftTorque (a PI tuned to the string's torsional impedance) and Z-Torque (the stiff loop
with torque feedback) -- at the configuration's operating point and over a range of top
speeds: the stick-slip map (stick-slip factor against top speed per controller) and the
reflection coefficient of each controller's top. The defaults (4 controllers x 9 speeds of
100 s) take about a minute on one core."""


def _rpms(text: str) -> list[float]:
    import argparse

    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a list of numbers: {text!r}") from None
    if not values or min(values) <= 0:
        raise argparse.ArgumentTypeError(f"give top speeds > 0 RPM: {text!r}")
    return values


def _controllers(text: str) -> list[str]:
    import argparse

    names = [v.strip() for v in text.split(",") if v.strip()]
    bad = [n for n in names if n not in CONTROLLERS]
    if bad or not names:
        raise argparse.ArgumentTypeError(f"unknown controller {bad[0] if bad else text!r} "
                                         f"(choose from {', '.join(CONTROLLERS)})")
    return names


def add_parser(sub) -> None:
    p = sub.add_parser("top-drive-map", help="the top-drive controllers compared: stick-slip "
                                             "against top speed, reflection coefficient",
                       description=HELP)
    add_config_args(p)
    add_bit_law_arg(p)
    p.add_argument("--rpm", type=_rpms, metavar="R1,R2,...",
                   default=[60.0, 70.0, 80.0, 90.0, 100.0, 110.0, 120.0, 130.0, 140.0],
                   help="top speeds of the map, RPM (default 60,70,...,140)")
    p.add_argument("--controllers", type=_controllers, metavar="NAMES",
                   default=list(CONTROLLERS),
                   help="comma-separated from imposed, stiff-pi, soft-torque, z-torque "
                        "(default all four)")
    p.add_argument("--t-end", type=positive_float, metavar="S",
                   help="simulated time per run, s (default 100)")
    p.add_argument("--out", metavar="DIR", type=Path, default=Path("out/top-drive-map"),
                   help="folder for top_drive_map.json and the figures (default "
                        "out/top-drive-map)")
    p.add_argument("--json", action="store_true",
                   help="print top_drive_map.json on stdout instead of the table")
    add_report_arg(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from drillstring.api.top_drive import top_drive_map
    from drillstring.config import axial_torsional_config

    cfg = load(args, axial_torsional_config(), check=False)
    bar = progress(args, "runs", "run")
    with implausible_warnings(args):
        result = top_drive_map(cfg, rpm=args.rpm, controllers=args.controllers,
                               t_end=args.t_end, progress=bar,
                               allow_implausible=args.allow_implausible,
                               bit_law=args.bit_law)
    written = result.save(args.out, report=args.report, provenance=provenance(args))
    if args.json:
        sys.stdout.write(result.to_json() + "\n")
    else:
        print(result.text())
        info(args, f"results in {args.out}/ (top_drive_map.json, stick_slip_map.png, "
                   "reflection.png)")
    saved(args, written)
    return 0
