"""``drillstring report``: one self-contained HTML page from a run folder."""

from __future__ import annotations

from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser("report", help="one self-contained HTML page (provenance, results, "
                                      "figures, configuration) from a run folder or a Monte "
                                      "Carlo store")
    p.add_argument("run_dir", type=Path, metavar="RUN_DIR",
                   help="folder written by an analysis command (modes, simulate, optimize, "
                        "stats, identify, analyze, calibrate, torque-drag, top-drive-map, "
                        "sweep...; with run.json), or a Monte Carlo store (STORE.zarr)")
    p.add_argument("--out", type=Path, metavar="FILE",
                   help="HTML file to write (default RUN_DIR/report.html; for a store, "
                        "STORE-report.html beside it)")
    p.set_defaults(func=run)


def run(args) -> int:
    from drillstring.output.report import build_report

    path = build_report(args.run_dir, args.out)
    print(path)
    return 0
