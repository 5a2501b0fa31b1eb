"""``drillstring calibrate``: fit a bit-rock law to a measured record (nonlinear least squares;
a thin layer over :func:`drillstring.calibrate`)."""

from __future__ import annotations

from pathlib import Path

from drillstring.cli.common import (
    add_config_args,
    add_report_arg,
    implausible_warnings,
    info,
    load,
    provenance,
    saved,
)

LAWS = ("thesis", "friction-3-33", "detournay", "stribeck")  # the stateless BIT_LAWS


def add_parser(sub) -> None:
    pc = sub.add_parser("calibrate", help="fit a bit-rock law's parameters to a measured "
                                          "record (torque on bit against bit speed and WOB)")
    pc.add_argument("record", type=Path, metavar="RECORD",
                    help="CSV or NetCDF record: time, bit_speed, torque_on_bit, weight_on_bit "
                         "(units in brackets), optionally rop")
    pc.add_argument("--law", required=True, choices=LAWS, metavar="NAME",
                    help="the law to fit: " + ", ".join(LAWS))
    pc.add_argument("--window", metavar="T0:T1", type=_window,
                    help="fit the record between these times, s (default all of it)")
    pc.add_argument("--stick-speed", type=float, default=0.5, metavar="W",
                    help="|bit speed| below which a sample is stick and excluded, rad/s "
                         "(default 0.5)")
    add_config_args(pc)
    pc.add_argument("--json", action="store_true", help="print JSON instead of a table")
    pc.add_argument("--out", metavar="DIR", type=Path, default=Path("out/calibrate"),
                    help="folder for calibration.json, calibration.png, bit_law.toml (the "
                         "fitted law, for simulate --config) and fitted_config.toml "
                         "(default out/calibrate)")
    add_report_arg(pc)
    pc.set_defaults(func=run)


def _window(text: str) -> tuple[float, float]:
    import argparse
    t0, sep, t1 = text.partition(":")
    try:
        if not sep:
            raise ValueError
        return float(t0), float(t1)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not of the form T0:T1 (s)") from None


def run(args) -> int:
    from drillstring.api.calibration import calibrate
    from drillstring.config import axial_torsional_config

    cfg = load(args, axial_torsional_config(), check=False)
    with implausible_warnings(args):
        result = calibrate(args.record, args.law, window=args.window, config=cfg,
                           stick_speed=args.stick_speed,
                           allow_implausible=args.allow_implausible)
    written = result.save(args.out, report=args.report, provenance=provenance(args))
    print(result.to_json() if args.json else result.text())
    info(args, f"results in {args.out}/ (calibration.json, calibration.png, bit_law.toml, "
               "fitted_config.toml)")
    saved(args, written)
    return 0
