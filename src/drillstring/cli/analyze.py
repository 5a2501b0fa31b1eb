"""``drillstring analyze``: a measured (or simulated) record measured as the model reports."""

from __future__ import annotations

from pathlib import Path

from drillstring.cli.common import pair, positive_float, positive_int, provenance, saved


def add_parser(sub) -> None:
    p = sub.add_parser("analyze", help="measure a record (CSV or NetCDF: bit speed and any of "
                                       "top speed, torque and weight on bit, ROP) with the "
                                       "model's own measures: stick-slip, stick fraction, "
                                       "fundamental frequency, torque/WOB statistics, rainflow")
    p.add_argument("record", type=Path, metavar="RECORD",
                   help="CSV with a header naming the columns and their units, in brackets "
                        "('time [s],bit_speed [rpm],torque_on_bit [kN m]') or as suffixes "
                        "('time_s,bit_speed_rpm,top_speed_rpm,torque_on_bit_n_m,"
                        "weight_on_bit_n,rop_m_h'); or NetCDF (e.g. simulate's response.nc)")
    p.add_argument("--window", metavar="T0:T1",
                   help="part of the record analysed, s (default: all of it)")
    p.add_argument("--stick-threshold", type=positive_float, metavar="RAD_S",
                   help="|bit speed| below it counts as stick, rad/s (default 0.5)")
    p.add_argument("--f-max", type=positive_float, metavar="HZ",
                   help="upper end of the band of the fundamental frequency, Hz (default: "
                        "Nyquist)")
    p.add_argument("--chunk-rows", type=positive_int, metavar="N",
                   help="rows read at once (default 200000); only the window's rows of the "
                        "columns used are kept")
    p.add_argument("--out", type=Path, default=Path("out/analyze"), metavar="DIR",
                   help="folder for analysis.json, analysis.nc and the figures (default "
                        "out/analyze)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=run)


def run(args) -> int:
    from drillstring.api.analysis import analyze

    result = analyze(args.record,
                     window=None if args.window is None else pair(args.window, "window"),
                     stick_threshold=args.stick_threshold, f_max=args.f_max,
                     chunk_rows=args.chunk_rows)
    written = result.save(args.out, provenance=provenance(args))
    saved(args, written)
    if args.json:
        print(result.to_json())
    elif not args.quiet:
        print(result.text())
        print(f"analysis.json, analysis.nc and {sum(p.suffix == '.png' for p in written)} "
              f"figures in {args.out}/")
    return 0
