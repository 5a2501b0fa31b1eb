"""``drillstring simulate``: nonlinear dynamics at one operating point, of the axial-torsional
model (Section 4.7.1) or of the full 3D model (Section 3.7.2, ``--model full``)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from drillstring import __version__
from drillstring.cli.common import (
    add_config_args,
    add_operating_args,
    add_report_arg,
    finish,
    info,
    load,
    operating_overrides,
    positive_float,
)
from drillstring.config import Config, ConfigError, axial_torsional_config, with_overrides


def add_parser(sub) -> None:
    pd = sub.add_parser("simulate", help="nonlinear dynamics at one operating point: the "
                                         "axial-torsional model (Section 4.7.1) or the full "
                                         "3D model (--model full, Section 3.7.2)")
    add_config_args(pd)
    pd.add_argument("--model", choices=["axial-torsional", "full"], default="axial-torsional",
                    help="model (default axial-torsional, Table 4.1 case; full: the 3D model "
                         "of Chapter 3, Appendix F case, 250 s)")
    add_operating_args(pd)
    pd.add_argument("--t-end", type=positive_float, metavar="S",
                    help="simulated time, s (default 100; full model 250)")
    pd.add_argument("--dt", type=positive_float, metavar="S", help="time step, s (default 1e-3)")
    pd.add_argument("--scheme", choices=["newton", "fixed-point"],
                    help="iterations of the implicit Newmark step (default newton)")
    pd.add_argument("--lift-off", choices=["bounce", "stop"],
                    help="when the bit leaves the rock: bounce (default) or stop the run")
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


def simulation_config(args) -> Config:
    """The case of ``--model`` with ``--config``/``--set`` and the simulate options."""
    full = args.model == "full"
    cfg = load(args, Config() if full else axial_torsional_config())
    over = operating_overrides(args)
    if full and args.no_fluid:
        over.append("full_model.fluid=false")
    if full and args.linear_structure:
        over.append("full_model.geometric_nonlinearity=false")
    if not full and (args.no_fluid or args.linear_structure or args.compare):
        raise ConfigError("--no-fluid, --linear-structure and --compare need --model full")
    sim = cfg.simulation
    if args.t_end is not None:
        over.append(f"simulation.t_end={args.t_end!r}")
        if args.t_end < sim.window[1]:  # keep a window inside the shorter run
            over.append(f"simulation.window=[{0.6 * args.t_end!r}, {args.t_end!r}]")
            info(args, f"note: window set to [{0.6 * args.t_end:g}, {args.t_end:g}] s to fit "
                       "--t-end")
    if args.dt is not None:
        over.append(f"simulation.time_step={args.dt!r}")
        if args.dt > sim.output_interval:
            over.append(f"simulation.output_interval={args.dt!r}")
    if args.scheme is not None:
        over.append(f'simulation.scheme="{args.scheme}"')
    if args.lift_off is not None:
        over.append(f'simulation.lift_off="{args.lift_off}"')
    return with_overrides(cfg, over)


def run(args) -> int:
    if args.model == "full":
        from drillstring.cli.simulate_full import run_full

        return run_full(args, simulation_config(args))
    from drillstring.dynamics.axial_torsional import AxialTorsionalString
    from drillstring.dynamics.integrate import integrate
    from drillstring.output import plots
    from drillstring.post.measures import critical_stress, summarize

    cfg = simulation_config(args)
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
    finish(args, args.out, model=args.model, defaults="axial-torsional", config=cfg,
           results=["summary.json", "response.nc"])
    return 0
