"""``drillstring optimize``: deterministic (4-61) and robust (4-60) grid optimisation."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import TYPE_CHECKING

from drillstring.cli.common import (
    add_config_args,
    add_report_arg,
    add_workers_args,
    finish,
    load,
    positive_int,
    progress,
)

if TYPE_CHECKING:
    from drillstring.config import Config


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
    from drillstring.config import axial_torsional_config
    from drillstring.studies import optimize

    cfg = load(args, axial_torsional_config())
    rpms, fcs = optimize.parse_grid(args.rpm, "rpm"), optimize.parse_grid(args.fc, "fc")
    det = _deterministic_optimum(args, cfg, rpms, fcs)
    out = det if args.deterministic else _robust_optimum(args, cfg, rpms, fcs, det)
    finish(args, args.out, model="axial-torsional", defaults="axial-torsional", config=cfg,
           seed=None if args.deterministic else args.seed, results=["grid.json"],
           extra={"mode": out["mode"], "rpm_grid": rpms, "fc_grid_n": fcs})
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    limits = cfg.integrity
    print(f"{out['mode']} optimisation; damage cycles: {limits.cycles}; stick-slip: "
          f"{limits.stick_slip_definition}" + (f"; P_risk = {args.p_risk}, quantities below "
                                               f"are {1 - args.p_risk:.0%} quantiles"
                                               if args.robust else ""))
    print(f"{'RPM':>6} {'f_c (kN)':>9} {'J (m/h)':>8} {'ss':>6} {'damage':>9} "
          f"{'stress (MPa)':>12} {'feasible':>8}")
    for g in out["grid"]:
        if g.get("J_m_s") is None or "error" in g:
            print(f"{g['rpm']:>6g} {g['fc_n'] / 1e3:>9g}  failed: {g.get('error', '')}")
            continue
        cells = [("-" if v is None else fmt.format(v * sc))
                 for v, fmt, sc in ((g["stick_slip"], "{:.3f}", 1), (g["damage"], "{:.3g}", 1),
                                    (g["max_stress_pa"], "{:.1f}", 1e-6))]
        print(f"{g['rpm']:>6g} {g['fc_n'] / 1e3:>9g} {g['J_m_s'] * 3600:>8.3f} {cells[0]:>6} "
              f"{cells[1]:>9} {cells[2]:>12} {'yes' if g['feasible'] else 'no':>8}")
    for key, label in (("optimum", out["mode"]), ("deterministic_optimum", "deterministic")):
        if key in out and (key == "optimum" or args.robust):
            best = out[key]
            print(f"{label} optimum: " + ("no feasible point on this grid" if best is None
                  else f"{best['rpm']:g} RPM, f_c = {best['fc_n'] / 1e3:g} kN, "
                       f"J = {best['J_m_s'] * 3600:.3f} m/h"))
    print(f"grid.json and figures in {args.out}/")
    return 0


def _deterministic_optimum(args, cfg: Config, rpms, fcs) -> dict:
    from drillstring.output import plots
    from drillstring.studies import optimize

    limits = cfg.integrity
    report = progress(args, "deterministic grid", "point")
    records = optimize.run_grid(cfg, rpms, fcs, args.workers, report)
    best = optimize.best_point(records, limits)
    if args.refine and best is not None:
        r2, f2 = optimize.refined_axes(rpms, fcs, best)
        seen = {(r["rpm"], r["fc_n"]) for r in records}
        extra = [(r, f) for r in r2 for f in f2 if (r, f) not in seen]
        records += optimize.run_pairs(cfg, extra, args.workers, report)
        best = optimize.best_point(records, limits)
    feasible = [optimize.is_feasible(r, limits) for r in records]
    grid = [{"rpm": r["rpm"], "fc_n": r["fc_n"], "J_m_s": r.get("J_m_s"),
             "stick_slip": r.get("stick_slip"), "damage": r.get("damage"),
             "max_stress_pa": r.get("max_stress_pa"), "feasible": ok,
             **{k: r[k] for k in ("damage_by_cycles", "stick_slip_by_definition",
                                  "bit_lift_off", "error") if k in r}}
            for r, ok in zip(records, feasible, strict=True)]
    out = {"mode": "deterministic", "cycles": limits.cycles,
           "stick_slip_definition": limits.stick_slip_definition,
           "limits": {"stress_pa": limits.stress_limit, "damage": limits.damage_limit,
                      "stick_slip": limits.stick_slip_limit},
           "grid": grid, "optimum": best,
           "optimum_by_choice": optimize.optima_by_choice(records, limits)}
    if args.deterministic:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "grid.json").write_text(json.dumps(out, indent=2) + "\n")
        plots.plot_optimization(records, limits, best, feasible, args.out)
    return out


def _robust_optimum(args, cfg: Config, rpms, fcs, det: dict) -> dict:
    from drillstring.config import ConfigError
    from drillstring.output import plots
    from drillstring.stochastic.store import open_store
    from drillstring.stochastic.uncertainty import Uncertainty
    from drillstring.studies import optimize

    if not 0.0 < args.p_risk < 1.0:
        raise ConfigError(f"--p-risk: must lie in (0, 1), got {args.p_risk}")
    unc = Uncertainty(bitrock=args.delta_bitrock, mass=args.delta_mass,
                      damping=args.delta_damping, stiffness=args.delta_stiffness)
    store_dir = args.store or args.out / "stores"
    records = optimize.run_robust_grid(cfg, unc, rpms, fcs, args.samples, args.seed, store_dir,
                                       args.p_risk, args.workers, args.scheduler,
                                       progress(args, "robust grid", "point"))
    ok = [r for r in records if r["feasible"]]
    best = max(ok, key=lambda r: r["J_m_s"]) if ok else None
    best = None if best is None else {"rpm": best["rpm"], "fc_n": best["fc_n"],
                                      "J_m_s": best["J_m_s"]}
    out = {"mode": "robust", "p_risk": args.p_risk, "samples": args.samples,
           "seed": args.seed, "uncertainty": dataclasses.asdict(unc),
           "cycles": cfg.integrity.cycles,
           "stick_slip_definition": cfg.integrity.stick_slip_definition,
           "limits": det["limits"], "grid": records, "optimum": best,
           "deterministic_optimum": det["optimum"],
           "optimum_by_choice": optimize.robust_optima_by_choice(records),
           "deterministic_optimum_by_choice": det["optimum_by_choice"],
           "deterministic_grid": det["grid"]}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "grid.json").write_text(json.dumps(out, indent=2) + "\n")
    plots.plot_optimization(records, cfg.integrity, best, [r["feasible"] for r in records],
                            args.out, deterministic_optimum=det["optimum"], robust=True)
    centre = records[len(records) // 2]
    plots.plot_montecarlo(open_store(centre["store"]), args.out / "centre_point")
    return out
