"""Command-line interface: ``drillstring config`` and ``drillstring modes``.

Errors are one line on stderr with exit status 2 (bad input) or 1 (a failed computation);
never a traceback.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from drillstring import __version__
from drillstring.config import (
    Config,
    ConfigError,
    axial_torsional_config,
    load_config,
    with_overrides,
)
from drillstring.elements.fluid import FluidTerms
from drillstring.integrate import IntegrationError
from drillstring.model import DrillString
from drillstring.modes import Modes

# Model variants for --compare: name -> how it changes the base model (fluid terms, prestress).
VARIANTS = {
    "no-prestress": (None, False),
    "prestress": (None, True),
    "no-fluid": (FluidTerms.none(), None),
    "fluid": (FluidTerms(), None),
    "inner-flow": (FluidTerms(outer=False), None),
    "outer-flow": (FluidTerms(inner=False), None),
    "added-mass": (FluidTerms(stiffness=False), None),
    "added-stiffness": (FluidTerms(mass=False), None),
}


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line instead of usage + message
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {n}")
    return n


def _add_config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE", type=Path,
                   help="TOML configuration (default: the thesis case, Appendix F)")
    p.add_argument("--set", metavar="KEY=VALUE", action="append", default=[], dest="overrides",
                   help="override one setting, e.g. --set fluid.inlet_flow_velocity=10.0 "
                        "(SI units; repeatable)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="drillstring", description=(
        "Nonlinear stochastic drill-string dynamics (Ritto, Sampaio & Soize 2010). "
        "All quantities in SI units."))
    parser.add_argument("--version", action="version", version=f"drillstring {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    pc = sub.add_parser("config", help="print the configuration (default: the thesis case) "
                                       "as TOML")
    _add_config_args(pc)

    pm = sub.add_parser("modes", help="natural frequencies and mode shapes about the "
                                      "prestressed configuration (Eq. 3-47)")
    _add_config_args(pm)
    pm.add_argument("--count", type=_positive_int, default=20, metavar="N",
                    help="number of lowest modes, rigid-body modes included (default 20)")
    pm.add_argument("--no-fluid", action="store_true", help="drop the fluid (M_f, K_f, f_f)")
    pm.add_argument("--no-prestress", action="store_true",
                    help="drop the geometric stiffness K_g(u_S)")
    pm.add_argument("--compare", metavar="VARIANT",
                    help="compare with a variant of the model by MAC: one of "
                         f"{', '.join(VARIANTS)}, or a KEY=VALUE override "
                         "(e.g. fluid.inlet_flow_velocity=10.0)")
    pm.add_argument("--json", action="store_true", help="print JSON instead of a table")
    pm.add_argument("--plot", metavar="DIR", type=Path,
                    help="write mode-shape figures (PNG), the prestress diagram and, with "
                         "--compare, the MAC heat map into DIR")
    pm.add_argument("--save", metavar="FILE", type=Path,
                    help="write the modes (frequencies, shapes, types) to a NetCDF file")

    pd = sub.add_parser("simulate", help="nonlinear dynamics of the axial-torsional model "
                                         "(Section 4.7.1) at one operating point")
    _add_config_args(pd)
    pd.add_argument("--model", choices=["axial-torsional"], default="axial-torsional",
                    help="model (default axial-torsional; its default case is Table 4.1)")
    _add_operating_args(pd)
    pd.add_argument("--t-end", type=_positive_float, metavar="S",
                    help="simulated time, s (default 100)")
    pd.add_argument("--dt", type=_positive_float, metavar="S", help="time step, s (default 1e-3)")
    pd.add_argument("--scheme", choices=["newton", "fixed-point"],
                    help="iterations of the implicit Newmark step (default newton)")
    pd.add_argument("--lift-off", choices=["bounce", "stop"],
                    help="when the bit leaves the rock: bounce (default) or stop the run")
    pd.add_argument("--out", metavar="DIR", type=Path, default=Path("out/simulate"),
                    help="folder for response.nc, summary.json and figures (default "
                         "out/simulate)")
    pd.add_argument("--quiet", action="store_true", help="no progress bar, no summary on stdout")

    po = sub.add_parser("optimize", help="best operating point (top speed, f_c) under the "
                                         "integrity limits (Section 4.8, Eqs. 4-60, 4-61)")
    _add_config_args(po)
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
    po.add_argument("--samples", type=_positive_int, default=150, metavar="N",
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
    where = po.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_positive_int, metavar="N",
                       help="parallel processes (default: one per core)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="robust: existing Dask scheduler, e.g. tcp://10.0.0.5:8786")
    po.add_argument("--json", action="store_true", help="print JSON instead of a table")
    po.add_argument("--out", metavar="DIR", type=Path, default=Path("out/optimize"),
                    help="folder for grid.json and the figures (default out/optimize)")
    po.add_argument("--quiet", action="store_true", help="no progress on stderr")

    pm = sub.add_parser("montecarlo", help="Monte Carlo of the stochastic axial-torsional model "
                                           "(Sections 4.1-4.4) into a resumable Zarr store")
    _add_config_args(pm)
    pm.add_argument("--model", choices=["axial-torsional"], default="axial-torsional",
                    help="model (the full 3D model is not available yet)")
    _add_operating_args(pm)
    pm.add_argument("--samples", type=_positive_int, required=True, metavar="N",
                    help="number of realisations")
    for name, what, eq in (("bitrock", "the bit-rock law", "4-16"),
                           ("mass", "the reduced mass matrix", "4-7"),
                           ("damping", "the reduced damping matrix", "4-7"),
                           ("stiffness", "the reduced stiffness matrix", "4-7")):
        pm.add_argument(f"--delta-{name}", type=float, default=0.0, metavar="D",
                        help=f"dispersion of {what} ({eq}; default 0)")
    pm.add_argument("--seed", type=int, default=0, help="root seed (default 0)")
    pm.add_argument("--out", type=Path, required=True, metavar="STORE.zarr",
                    help="Zarr store; rerunning the same command resumes it")
    where = pm.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_positive_int, metavar="N",
                       help="local worker processes (default: one per core; 1: in-process)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="existing Dask scheduler, e.g. tcp://10.0.0.5:8786")
    pm.add_argument("--quiet", action="store_true", help="no progress bar")

    pst = sub.add_parser("stats", help="statistics and figures of a Monte Carlo store")
    pst.add_argument("store", type=Path, metavar="STORE.zarr")
    pst.add_argument("--json", action="store_true", help="print JSON")
    pst.add_argument("--plot", type=Path, metavar="DIR", help="write figures (PNG) into DIR")
    pst.add_argument("--level", type=float, default=0.95,
                     help="probability level of the envelopes (default 0.95)")

    pid = sub.add_parser("identify", help="identify the bit-rock uncertainty level delta by "
                                          "maximum likelihood (Sections 4.5-4.6, 4-20 to 4-34)")
    _add_config_args(pid)
    pid.add_argument("--model", choices=["axial-torsional"], default="axial-torsional",
                     help="model (the full 3D model is not available yet)")
    _add_operating_args(pid)
    what = pid.add_mutually_exclusive_group(required=True)
    what.add_argument("--synthetic-delta", type=float, metavar="D",
                      help="synthetic experiment(s): realisations of the model at delta_true = D"
                           " from a seed independent of the ensembles'")
    what.add_argument("--observed", type=Path, metavar="FILE",
                      help="measured record: CSV with header 'time [s],bit_speed [rpm]' (or "
                           "rad/s), or NetCDF with variables time, bit_speed and units")
    pid.add_argument("--observed-window", metavar="T0:T1",
                     help="part of the record to use, s (default: the model's window); it must "
                          "last as long as the model's window")
    pid.add_argument("--deltas", default="0.01:0.10:0.01", metavar="GRID",
                     help="candidate deltas: START:STOP:STEP or a list (default 0.01:0.10:0.01)")
    pid.add_argument("--samples", type=_positive_int, default=150, metavar="N",
                     help="realisations per candidate (default 150)")
    pid.add_argument("--experiments", type=_positive_int, default=1, metavar="K",
                     help="synthetic: number of independent experiments (default 1)")
    pid.add_argument("--seed", type=int, default=0,
                     help="root seed of the ensembles (and of the bootstrap; default 0)")
    pid.add_argument("--experiment-seed", type=int, metavar="S",
                     help="root seed of the synthetic experiments (default seed + 2**32)")
    pid.add_argument("--ensembles", type=Path, metavar="DIR",
                     help="folder of the per-delta Zarr stores (default OUT/ensembles); reused "
                          "and resumed")
    pid.add_argument("--t-end", type=_positive_float, default=160.0, metavar="S",
                     help="simulated time, s (default 160)")
    pid.add_argument("--window", default="60:160", metavar="T0:T1",
                     help="observation window [t_i, t_f], s (default 60:160)")
    pid.add_argument("--band", default="0:1.5", metavar="F0:F1",
                     help="frequency band B, Hz (default 0:1.5)")
    pid.add_argument("--n-omega", type=_positive_int, default=250, metavar="N",
                     help="frequencies in the band (default 250)")
    pid.add_argument("--epsilon", type=float, default=1e-4,
                     help="accuracy of the reduction (4-30; default 1e-4)")
    pid.add_argument("--n-red", type=_positive_int, metavar="N",
                     help="use N components for every delta (default: min(N_epsilon, cap))")
    pid.add_argument("--n-red-cap", type=_positive_int, metavar="N",
                     help="cap of N_red (default: samples // 20)")
    pid.add_argument("--likelihood", choices=["density", "thesis"], default="density",
                     help="density of the reduced coordinates (default) or (4-33) as printed")
    pid.add_argument("--bootstrap", type=int, default=100, metavar="B",
                     help="bootstrap replicates of L (default 100; 0: none)")
    pid.add_argument("--level", type=float, default=0.9,
                     help="probability of the HPD credible interval (default 0.9)")
    pid.add_argument("--prior", choices=["uniform", "log-uniform"], default="uniform",
                     help="prior over the candidates (default uniform)")
    pid.add_argument("--refine", action="store_true",
                     help="refine delta_opt by a local parabola through the grid optimum")
    where = pid.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_positive_int, metavar="N",
                       help="local worker processes (default: one per core; 1: in-process)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="existing Dask scheduler, e.g. tcp://10.0.0.5:8786")
    pid.add_argument("--out", type=Path, default=Path("out/identify"), metavar="DIR",
                     help="folder for identification.json and the figures (default "
                          "out/identify)")
    pid.add_argument("--json", action="store_true", help="print the result as JSON")
    pid.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return parser


def _positive_float(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not np.isfinite(x) or x <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text}")
    return x


def _add_operating_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--rpm", type=_positive_float, metavar="R",
                   help="top speed, RPM (default 100 for the axial-torsional case)")
    p.add_argument("--fc", type=_positive_float, metavar="N",
                   help="static reaction at the bit f_c, N (default 100e3)")


def _operating_overrides(args) -> list[str]:
    out = []
    if getattr(args, "rpm", None) is not None:
        out.append(f"operation.top_speed_hz={args.rpm / 60.0!r}")
    if getattr(args, "fc", None) is not None:
        out.append(f"operation.static_bit_force={args.fc!r}")
    return out


def _load(args, default: Config | None = None) -> Config:
    base = load_config(args.config) if args.config or default is None else default
    return with_overrides(base, args.overrides)


def _cmd_config(args) -> int:
    sys.stdout.write(_load(args).to_toml())
    return 0


def _compare(base_ds: DrillString, base_terms: FluidTerms, base_prestress: bool, spec: str,
             count: int) -> Modes:
    if spec in VARIANTS:
        terms, prestress = VARIANTS[spec]
        return base_ds.modes(count, terms or base_terms,
                             base_prestress if prestress is None else prestress)
    if "=" in spec:
        other = DrillString(with_overrides(base_ds.config, [spec]))
        return other.modes(count, base_terms, base_prestress)
    raise ConfigError(f"--compare: unknown variant {spec!r}; expected one of "
                      f"{', '.join(VARIANTS)} or KEY=VALUE")


def comparison_records(a: Modes, b: Modes) -> list[dict]:
    """For each mode of ``a``: the same-type mode of the same order in ``b`` and the mode of
    ``b`` best associated by MAC (as in Tables 3.1 and 3.4 to 3.7)."""
    m = a.mac(b)
    out = []
    for i in range(len(a)):
        t = a.types[i]
        order = int(np.searchsorted(a.of_type(t), i))
        same = b.of_type(t)
        j = int(same[order]) if order < same.size else None
        k = int(np.argmax(m[i]))
        rec = {"rank": i + 1, "type": t, "frequency_hz": float(a.frequency_hz[i]),
               "same_order_rank": None if j is None else j + 1,
               "same_order_frequency_hz": None if j is None else float(b.frequency_hz[j]),
               "mac_match_rank": k + 1, "mac_match_frequency_hz": float(b.frequency_hz[k]),
               "mac": float(m[i, k])}
        if j is not None and a.frequency_hz[i] > 0:
            rec["difference_percent"] = float(100 * (b.frequency_hz[j] / a.frequency_hz[i] - 1))
        out.append(rec)
    return out


def _comparison_table(recs: list[dict], a: Modes, b: Modes) -> str:
    lines = [f"comparison: [A] {a.label}  vs  [B] {b.label}",
             f"{'rank':>5} {'type':>10} {'f_A (Hz)':>10} {'f_B same order':>15} {'diff %':>8}"
             f" {'MAC match':>10} {'f_B (Hz)':>10} {'MAC':>6}", "-" * 82]
    for r in recs:
        fb = r["same_order_frequency_hz"]
        d = r.get("difference_percent")
        lines.append(f"{r['rank']:>5} {r['type']:>10} {r['frequency_hz']:>10.4f} "
                     f"{'-' if fb is None else f'{fb:.4f}':>15} "
                     f"{'-' if d is None else f'{d:+.2f}':>8} {r['mac_match_rank']:>10} "
                     f"{r['mac_match_frequency_hz']:>10.4f} {r['mac']:>6.3f}")
    return "\n".join(lines)


def _cmd_modes(args) -> int:
    from drillstring import plots

    cfg = _load(args)
    ds = DrillString(cfg)
    terms = FluidTerms.none() if args.no_fluid else FluidTerms()
    prestress = not args.no_prestress
    modes = ds.modes(args.count, terms, prestress)
    ps = ds.prestress(terms)
    other = _compare(ds, terms, prestress, args.compare, args.count) if args.compare else None
    summary = {"hook_load_n": ps.hook_load, "neutral_point_m": ps.neutral_point,
               "bit_force_n": ps.bit_force}

    if args.json:
        out = {"variant": modes.label, "modes": modes.to_records(), "prestress": summary}
        if other is not None:
            out["compare"] = {"variant": other.label, "modes": other.to_records(),
                              "association": comparison_records(modes, other)}
        print(json.dumps(out, indent=2))
    else:
        xn = ps.neutral_point
        print(f"drill string: {cfg.length:.1f} m, {ds.mesh.n_elements} elements; {modes.label}")
        print(f"prestress: hook load {ps.hook_load / 1e3:.1f} kN, bit force "
              f"{ps.bit_force / 1e3:.1f} kN, neutral point "
              + ("none" if xn is None else f"{xn:.1f} m from the top"))
        print(modes.table())
        if other is not None:
            print()
            print(_comparison_table(comparison_records(modes, other), modes, other))
    if args.plot:
        # The figures show the first modes of every type, whatever --count kept.
        shown = modes if {"axial", "torsional", "lateral"} <= set(modes.types) \
            else ds.modes(max(args.count, 300), terms, prestress)
        written = plots.plot_mode_shapes(shown, args.plot)
        written.append(plots.plot_prestress(ps, args.plot / "prestress.png"))
        if other is not None:
            written.append(plots.plot_mac(modes.mac(other), modes.label, other.label,
                                          args.plot / "mac.png"))
        print("figures: " + ", ".join(str(p) for p in written), file=sys.stderr)
    if args.save:
        args.save.parent.mkdir(parents=True, exist_ok=True)
        modes.to_dataset().to_netcdf(args.save)
        print(f"modes written to {args.save}", file=sys.stderr)
    return 0


def _simulation_config(args) -> Config:
    cfg = _load(args, axial_torsional_config())
    over = _operating_overrides(args)
    sim = cfg.simulation
    if args.t_end is not None:
        over.append(f"simulation.t_end={args.t_end!r}")
        if args.t_end < sim.window[1]:  # keep a window inside the shorter run
            over.append(f"simulation.window=[{0.6 * args.t_end!r}, {args.t_end!r}]")
            print(f"note: window set to [{0.6 * args.t_end:g}, {args.t_end:g}] s to fit "
                  "--t-end", file=sys.stderr)
    if args.dt is not None:
        over.append(f"simulation.time_step={args.dt!r}")
        if args.dt > sim.output_interval:
            over.append(f"simulation.output_interval={args.dt!r}")
    if args.scheme is not None:
        over.append(f'simulation.scheme="{args.scheme}"')
    if args.lift_off is not None:
        over.append(f'simulation.lift_off="{args.lift_off}"')
    return with_overrides(cfg, over)


def _cmd_simulate(args) -> int:
    from drillstring import plots
    from drillstring.axial_torsional import AxialTorsionalString
    from drillstring.integrate import integrate
    from drillstring.post.measures import critical_stress, summarize

    cfg = _simulation_config(args)
    model = AxialTorsionalString(cfg)
    response = integrate(model.reduced(), cfg.simulation, cfg.bitrock,
                         progress=not args.quiet and sys.stderr.isatty())
    window = tuple(cfg.simulation.window)
    ds = response.dataset
    sigma, axial, torque, e = critical_stress(model, response, cfg.integrity)
    ds["von_mises"] = ("time", sigma, {"units": "Pa", "long_name": "von Mises stress at the "
                                       f"critical point (element {e}, Appendix I)"})
    ds["critical_axial_force"] = ("time", axial, {"units": "N", "long_name": "tension > 0"})
    ds["critical_torque"] = ("time", torque, {"units": "N m"})
    if response.status == "ok":
        summary = summarize(model, response, cfg.integrity, window)
    else:
        summary = {"status": response.status, "bit_lift_off": True,
                   "lift_off_time_s": response.lift_off_time, "n_steps": response.n_steps,
                   "wall_time_s": response.wall_time_s}
    summary = {"status": response.status, "model": args.model,
               "rpm": cfg.operation.top_speed_hz * 60.0, "fc_n": cfg.operation.static_bit_force,
               **summary}
    ds.attrs.update({"config": cfg.to_toml(), "drillstring_version": __version__,
                     "summary": json.dumps(summary)})
    args.out.mkdir(parents=True, exist_ok=True)
    ds.to_netcdf(args.out / "response.nc")
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    written = plots.plot_simulation(ds, sigma, window if response.status == "ok" else None,
                                    args.out, {"stress_limit": cfg.integrity.stress_limit})
    if not args.quiet:
        for k in ("status", "mean_rop_m_s", "stick_slip_factor", "max_von_mises_pa",
                  "fatigue_damage", "fundamental_frequency_hz", "bit_lift_off",
                  "lift_off_time_s", "n_steps", "wall_time_s"):
            if k in summary:
                print(f"{k:>26}: {summary[k]}")
        print(f"results in {args.out}/ (response.nc, summary.json, "
              f"{len(written)} figures)")
    return 0


def _progress(args, what: str):
    def report(k, n):
        if not args.quiet:
            print(f"\r{what} {k}/{n}", end="" if k < n else "\n", file=sys.stderr, flush=True)
    return report


def _cmd_optimize(args) -> int:
    from drillstring import optimize

    cfg = _load(args, axial_torsional_config())
    rpms, fcs = optimize.parse_grid(args.rpm, "rpm"), optimize.parse_grid(args.fc, "fc")
    det = _deterministic_optimum(args, cfg, rpms, fcs)
    out = det if args.deterministic else _robust_optimum(args, cfg, rpms, fcs, det)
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
    from drillstring import optimize, plots

    limits = cfg.integrity
    progress = _progress(args, "deterministic grid point")
    records = optimize.run_grid(cfg, rpms, fcs, args.workers, progress)
    best = optimize.best_point(records, limits)
    if args.refine and best is not None:
        r2, f2 = optimize.refined_axes(rpms, fcs, best)
        seen = {(r["rpm"], r["fc_n"]) for r in records}
        extra = [(r, f) for r in r2 for f in f2 if (r, f) not in seen]
        records += optimize.run_pairs(cfg, extra, args.workers, progress)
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
    from drillstring import optimize, plots
    from drillstring.montecarlo import Uncertainty, open_store

    if not 0.0 < args.p_risk < 1.0:
        raise ConfigError(f"--p-risk: must lie in (0, 1), got {args.p_risk}")
    unc = Uncertainty(bitrock=args.delta_bitrock, mass=args.delta_mass,
                      damping=args.delta_damping, stiffness=args.delta_stiffness)
    store_dir = args.store or args.out / "stores"
    records = optimize.run_robust_grid(cfg, unc, rpms, fcs, args.samples, args.seed, store_dir,
                                       args.p_risk, args.workers, args.scheduler,
                                       _progress(args, "robust grid point"))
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


def _cmd_montecarlo(args) -> int:
    from tqdm.auto import tqdm

    from drillstring.montecarlo import Uncertainty, run_montecarlo

    cfg = with_overrides(_load(args, axial_torsional_config()), _operating_overrides(args))
    unc = Uncertainty(bitrock=args.delta_bitrock, mass=args.delta_mass,
                      damping=args.delta_damping, stiffness=args.delta_stiffness)
    bar = tqdm(total=args.samples, unit="realisation", disable=args.quiet, desc="monte carlo")

    def progress(done, total, rate):
        bar.n = done
        bar.set_postfix_str(f"{rate * 60:.1f}/min")
        bar.refresh()

    counts = run_montecarlo(cfg, unc, args.samples, args.seed, args.out, args.workers,
                            args.scheduler, progress)
    bar.close()
    print(json.dumps(counts))
    return 0


def _cmd_stats(args) -> int:
    from drillstring import plots
    from drillstring.montecarlo import open_store
    from drillstring.statistics import summary_statistics

    if not 0.0 < args.level < 1.0:
        raise ConfigError(f"--level: must lie in (0, 1), got {args.level}")
    ds = open_store(args.store)
    out = summary_statistics(ds)
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(f"{args.store}: {out['n_done']} done, {out['n_failed']} failed, "
              f"{out['n_pending']} pending of {out['n_requested']}; "
              f"uncertainty {out['uncertainty']}, seed {out['seed']}")
        for reason, n in out["excluded"].items():
            print(f"  excluded from the statistics: {n} ({reason})")
        for key, m in out["measures"].items():
            cov = "-" if m["cov"] is None else f"{m['cov']:.3g}"
            lo, hi = (("inf" if v is None else f"{v:.4g}") for v in (m["p05"], m["p95"]))
            print(f"  {key:>26}: mean {m['mean']:.6g} {m['units']}, CoV {cov}, "
                  f"5-95 % [{lo}, {hi}]" + (f" ({m['n_infinite']} infinite)"
                                            if m["n_infinite"] else ""))
    if args.plot and out["n_done"] > 0:
        written = plots.plot_montecarlo(ds, args.plot, args.level)
        print(f"{len(written)} figures in {args.plot}/", file=sys.stderr)
    return 0


def _pair(text: str, name: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in text.split(":"))
    except ValueError:
        raise ConfigError(f"--{name}: expected A:B, got {text!r}") from None
    if not (np.isfinite(a) and np.isfinite(b) and a < b):
        raise ConfigError(f"--{name}: need A < B, got {text!r}")
    return a, b


def _cmd_identify(args) -> int:
    from drillstring import identify, plots
    from drillstring.optimize import parse_grid

    if any(o.split("=")[0].strip() in ("simulation.t_end", "simulation.window")
           for o in args.overrides):
        raise ConfigError("identify: set the run length and window with --t-end and --window")
    if args.observed is not None and args.experiments != 1:
        raise ConfigError("--experiments: only with --synthetic-delta")
    cfg = identify.identification_config(
        with_overrides(_load(args, axial_torsional_config()), _operating_overrides(args)),
        args.t_end, _pair(args.window, "window"))
    deltas = sorted({round(d, 12) for d in parse_grid(args.deltas, "deltas")})
    prior = None if args.prior == "uniform" else 1.0 / np.array(deltas)

    def progress(name, k, n):
        if not args.quiet:
            print(f"\rmonte carlo {name}: {k}/{n}", end="" if k < n else "\n",
                  file=sys.stderr, flush=True)

    ident = identify.run(
        cfg, deltas, args.samples, args.seed, args.ensembles or args.out / "ensembles",
        synthetic_delta=args.synthetic_delta, experiments=args.experiments,
        experiment_seed=args.experiment_seed, observed=args.observed,
        observed_window=None if args.observed_window is None
        else _pair(args.observed_window, "observed-window"),
        band=_pair(args.band, "band"), n_omega=args.n_omega, workers=args.workers,
        scheduler=args.scheduler, progress=progress, epsilon=args.epsilon, n_red=args.n_red,
        cap=args.n_red_cap, kind=args.likelihood, bootstrap=args.bootstrap, level=args.level,
        refine=args.refine, prior=prior)
    ident.summary["prior"] = args.prior
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "identification.json").write_text(ident.to_json() + "\n")
    written = plots.plot_identification(ident, args.out)
    s = ident.summary
    if args.json:
        print(ident.to_json())
        return 0
    print(f"candidates {s['delta_grid']}; N_red = {s['n_red']} (N_epsilon = "
          f"{s['n_red_epsilon']} for epsilon = {s['epsilon']:g}, cap {s['n_red_cap']}); "
          f"likelihood {s['likelihood']}, tempering tau = {s['temperature']:g} (held-out "
          f"coverage {s['calibration']['coverage']:.2f})")
    for e in s["experiments"]:
        lo, hi = e["credible_interval"]
        print(f"  {e['label']}: delta_opt = {e['delta_opt']:g}"
              + (f" (refined {e['delta_opt_refined']:.4g})" if "delta_opt_refined" in e else "")
              + f", {s['level']:.0%} HPD [{lo:g}, {hi:g}]"
              + ("" if e["delta_true"] is None else f", delta_true = {e['delta_true']:g}"))
    print(f"identification.json and {len(written)} figures in {args.out}/")
    return 0


COMMANDS = {"config": _cmd_config, "modes": _cmd_modes, "simulate": _cmd_simulate,
            "optimize": _cmd_optimize, "montecarlo": _cmd_montecarlo, "stats": _cmd_stats,
            "identify": _cmd_identify}


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except ConfigError as err:
        print(f"drillstring: error: {err}", file=sys.stderr)
        return 2
    except IntegrationError as err:
        print(f"drillstring: error: {err}", file=sys.stderr)
        return 1
    except (OSError, ValueError, np.linalg.LinAlgError) as err:
        print(f"drillstring: error: {type(err).__name__}: {err}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
