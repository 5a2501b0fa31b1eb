"""``drillstring convergence``: mesh and reduced-basis convergence of the full model
(Appendix E, Eqs. E-1 to E-8)."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from drillstring.cli.common import (
    add_bit_law_arg,
    add_config_args,
    add_report_arg,
    info,
    load,
    positive_float,
    positive_int,
    progress,
    provenance,
    saved,
)

HELP = """H1 (Sobolev) relative errors ER_r (E-3 to E-8) of the fields u, v, w, theta_x,
theta_y, theta_z along the string, averaged over the stored instants of [0, --t-end], for a
sequence of meshes (--elements) or of reduced bases (--modes), against the finest case and
(meshes) between consecutive meshes; criterion ER < 1e-3. Each variant is one full-model run
in its own process. The defaults (20 s, 2 workers) take about 20 s to 1 minute on 2 cores
for --elements 28,40,56,80 or --modes 50,100,167,all (measured: 19 s and 28 s on an idle
machine); a 20 s run takes 3-8 s (14-19 s with 'all' modes)."""


def non_negative_float(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}") from None
    if not math.isfinite(x) or x < 0:
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text}")
    return x


def add_parser(sub) -> None:
    p = sub.add_parser("convergence", help="mesh / reduced-basis convergence of the full 3D "
                                           "model (Appendix E)", description=HELP)
    add_config_args(p)
    add_bit_law_arg(p)
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--elements", metavar="SPEC",
                      help="meshes: START:STOP:STEP (inclusive), a list of totals such as "
                           "28,40,56,80 (split over the sections in the configuration's "
                           "proportion, 32:24 for the thesis) or per-section counts 16+12,32+24; "
                           "basis: every mode below --max-frequency")
    what.add_argument("--modes", metavar="SPEC",
                      help="bases of n modes counted as the thesis does (167 = 158 lateral + 4 "
                           "torsional + 3 axial + 2 rigid-body), e.g. 50,100,167, on the "
                           "configured mesh; 'all' adds the unreduced finite-element response")
    p.add_argument("--t-end", type=positive_float, default=20.0, metavar="S",
                   help="simulated window [0, S], s")
    p.add_argument("--quantity", choices=["displacement", "velocity"], default="displacement",
                   help="compare the displacements [Phi] q (Appendix E) or the velocities "
                        "[Phi] q_dot")
    p.add_argument("--from", type=non_negative_float, default=0.0, metavar="S", dest="t_from",
                   help="average the errors over the instants t >= S only, s (E-4 takes every "
                        "instant; the start, where the fields are still small, weighs much)")
    p.add_argument("--max-frequency", type=non_negative_float, default=2.5, metavar="HZ",
                   help="with --elements: keep every mode below this frequency, Hz (Appendix "
                        "E: 3 x the 0.83 Hz excitation); 0: the counts of simulation.modes "
                        "on every mesh")
    p.add_argument("--workers", type=positive_int, default=2, metavar="N",
                   help="parallel worker processes (1: in-process)")
    p.add_argument("--out", metavar="DIR", type=Path, default=Path("out/convergence"),
                   help="folder for convergence.json and convergence.png")
    p.add_argument("--json", action="store_true",
                   help="print convergence.json on stdout instead of the table")
    add_report_arg(p)
    p.set_defaults(func=run)


def table(study) -> str:
    """Text table: one row per variant, ER_r against the reference (and the previous mesh)."""
    fields = study.fields
    neg = study.negligible
    head = f"{'case':>10} {'n_el':>5} {'modes':>5} " + " ".join(
        f"{f + ('*' if f in neg else ''):>9}" for f in fields) \
        + f" {'max':>9} {'ok':>3} {'wall s':>7}"
    lines = [f"ER_r of the {study.quantity} vs {study.reference} (E-4/E-7), "
             f"{study.t_from:g}-{study.t_end:g} s, {study.n_instants} instants, "
             f"{study.n_points} points", head]
    for r in study.records:
        errs = " ".join(f"{getattr(r.reference, f):9.2e}" for f in fields)
        lines.append(f"{r.label:>10} {r.total_elements:5d} {r.n_modes:5d} {errs} "
                     f"{r.max_reference:9.2e} {'yes' if r.converged else 'no':>3} "
                     f"{r.wall_time_s:7.1f}")
    if study.kind == "elements":
        lines.append("ER_r vs the next coarser mesh (E-3/E-4, normalised by the finer):")
        for r in study.records[1:]:
            errs = " ".join(f"{getattr(r.previous, f):9.2e}" for f in fields)
            lines.append(f"{r.label:>10} {r.total_elements:5d} {r.n_modes:5d} {errs} "
                         f"{r.max_previous:9.2e} "
                         f"{'yes' if r.max_previous < study.criterion else 'no':>3}")
    lines.append("time mean of ||u_r^ref||_{1,2}: " + ", ".join(
        f"{f} {getattr(study.reference_norm, f):.3g}" for f in fields)
        + " (E-2 as printed, x in m)")
    if neg:
        lines.append(f"* negligible (below 1e-3 of its lateral partner): {', '.join(neg)}; "
                     "left out of max and the criterion")
    return "\n".join(lines)


def run(args) -> int:
    from drillstring.api.studies import convergence

    kind = "elements" if args.elements is not None else "modes"
    bar = progress(args, "runs", "run")

    def report(k, n):
        if k == 0:
            info(args, f"convergence ({kind}): {n} runs of {args.t_end:g} s on "
                       f"{min(args.workers, n)} worker(s)")
        bar(k, n)

    study = convergence(load(args), elements=args.elements, modes=args.modes,
                        t_end=args.t_end, quantity=args.quantity, t_from=args.t_from,
                        max_frequency=args.max_frequency, workers=args.workers,
                        progress=report, bit_law=args.bit_law)
    written = study.save(args.out, report=args.report, provenance=provenance(args))
    if args.json:
        sys.stdout.write(study.to_json() + "\n")
    else:
        print(table(study))
        figures = [p.name for p in written if p.suffix == ".png"]
        info(args, f"results in {args.out}/ (convergence.json, {', '.join(figures)})")
    saved(args, written)
    return 0
