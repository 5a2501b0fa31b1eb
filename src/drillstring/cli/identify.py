"""``drillstring identify``: the bit-rock uncertainty level by maximum likelihood (4.5-4.6)."""

from __future__ import annotations

from pathlib import Path

from drillstring.cli.common import (
    add_bit_law_arg,
    add_config_args,
    add_operating_args,
    add_report_arg,
    add_workers_args,
    implausible_warnings,
    load,
    pair,
    positive_float,
    positive_int,
    provenance,
    saved,
)
from drillstring.cli.common import progress as progress_callback


def add_parser(sub) -> None:
    pid = sub.add_parser("identify", help="identify the bit-rock uncertainty level delta by "
                                          "maximum likelihood (Sections 4.5-4.6, 4-20 to 4-34)")
    add_config_args(pid)
    pid.add_argument("--model", choices=["axial-torsional", "full"], default="axial-torsional",
                     help="model (default axial-torsional, Table 4.1 case; full: the 3D model "
                          "of Section 3.7.2 as in Section 4.6, ~40-90 s per 250 s realisation "
                          "on one core: use --scheduler for the full study)")
    add_operating_args(pid)
    add_bit_law_arg(pid)
    what = pid.add_mutually_exclusive_group(required=True)
    what.add_argument("--synthetic-delta", type=float, metavar="D",
                      help="synthetic experiment(s): realisations of the model at delta_true = D"
                           " from a seed independent of the ensembles'")
    what.add_argument("--observed", type=Path, metavar="FILE", action="append",
                      help="measured record: CSV with header 'time [s],bit_speed [rpm]' (or "
                           "rad/s, or 'time_s,bit_speed_rpm'; plus a column per --observe "
                           "quantity), or NetCDF with variables time, bit_speed (the --observe "
                           "quantities) and units; repeat for several records of the well "
                           "(independent realisations of the bit-rock law: one joint "
                           "posterior)")
    pid.add_argument("--observe", default="bit_speed", metavar="Q[,Q...]",
                     help="observed quantities, among bit_speed, rop, weight_on_bit, "
                          "torque_on_bit (default bit_speed, the thesis' choice); several: "
                          "their spectra (4-20) concatenated, each divided by the square root "
                          "of its mean ensemble variance (docs/identification.md); --observed "
                          "files then need a column per quantity")
    pid.add_argument("--observed-window", metavar="T0:T1",
                     help="part of the record to use, s (default: the model's window); it must "
                          "last as long as the model's window")
    pid.add_argument("--deltas", default="0.01:0.10:0.01", metavar="GRID",
                     help="candidate deltas: START:STOP:STEP or a list (default 0.01:0.10:0.01)")
    pid.add_argument("--samples", type=positive_int, default=150, metavar="N",
                     help="realisations per candidate (default 150)")
    pid.add_argument("--experiments", type=positive_int, default=1, metavar="K",
                     help="synthetic: number of independent experiments (default 1)")
    pid.add_argument("--joint", action="store_true",
                     help="the --experiments are independent records of one well: one joint "
                          "posterior (product of their likelihoods; implied by several "
                          "--observed)")
    pid.add_argument("--seed", type=int, default=0,
                     help="root seed of the ensembles (and of the bootstrap; default 0)")
    pid.add_argument("--experiment-seed", type=int, metavar="S",
                     help="root seed of the synthetic experiments (default seed + 2**32)")
    pid.add_argument("--ensembles", type=Path, metavar="DIR",
                     help="folder of the per-delta Zarr stores (default OUT/ensembles); reused "
                          "and resumed")
    pid.add_argument("--t-end", type=positive_float, metavar="S",
                     help="simulated time, s (default 160; 250 with --model full)")
    pid.add_argument("--window", metavar="T0:T1",
                     help="observation window [t_i, t_f], s (default 60:160; 150:250 with "
                          "--model full)")
    pid.add_argument("--band", default="0:1.5", metavar="F0:F1",
                     help="frequency band B, Hz (default 0:1.5)")
    pid.add_argument("--n-omega", type=positive_int, default=250, metavar="N",
                     help="frequencies in the band (default 250)")
    pid.add_argument("--epsilon", type=float, default=1e-4,
                     help="accuracy of the reduction (4-30; default 1e-4)")
    pid.add_argument("--n-red", type=positive_int, metavar="N",
                     help="use N components for every delta (default: min(N_epsilon, cap))")
    pid.add_argument("--n-red-cap", type=positive_int, metavar="N",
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
    add_workers_args(pid)
    pid.add_argument("--out", type=Path, default=Path("out/identify"), metavar="DIR",
                     help="folder for identification.json and the figures (default "
                          "out/identify)")
    pid.add_argument("--json", action="store_true", help="print the result as JSON")
    add_report_arg(pid)
    pid.set_defaults(func=run)


def run(args) -> int:
    from drillstring.api.stochastic import default_config

    if any(o.split("=")[0].strip() in ("simulation.t_end", "simulation.window")
           for o in args.overrides):
        from drillstring.config import ConfigError

        raise ConfigError("identify: set the run length and window with --t-end and --window")
    bars: dict = {}

    def progress(name, k, n):
        bars.setdefault(name, progress_callback(args, f"monte carlo {name}", "realisation"))(k, n)

    # identify() checks the configuration it runs (options applied) and the time step
    cfg = load(args, default_config(args.model), check=False)
    with implausible_warnings(args):
        s = _identify(args, cfg, progress)
    written = s.save(args.out, report=args.report, provenance=provenance(args))
    saved(args, written)
    if args.json:
        print(s.to_json())
        return 0
    _print(args, s, written)
    return 0


def _identify(args, cfg, progress):
    from drillstring.api.identification import identify

    return identify(
        cfg, ensembles=args.ensembles or args.out / "ensembles",
        model=args.model, rpm=args.rpm, fc=args.fc, synthetic_delta=args.synthetic_delta,
        observed=args.observed, observe=args.observe,
        observed_window=None if args.observed_window is None
        else pair(args.observed_window, "observed-window"),
        deltas=args.deltas, samples=args.samples, experiments=args.experiments, seed=args.seed,
        experiment_seed=args.experiment_seed, t_end=args.t_end,
        window=None if args.window is None else pair(args.window, "window"),
        band=pair(args.band, "band"), n_omega=args.n_omega, epsilon=args.epsilon,
        n_red=args.n_red, n_red_cap=args.n_red_cap, likelihood=args.likelihood,
        bootstrap=args.bootstrap, level=args.level, prior=args.prior, refine=args.refine,
        joint=args.joint,
        workers=args.workers, scheduler=args.scheduler, progress=progress,
        bit_law=args.bit_law, allow_implausible=args.allow_implausible)


def _print(args, s, written) -> None:
    print(f"{s.model} model; observed {s.observation.quantity}; candidates "
          f"{s.delta_grid.tolist()}; N_red = {s.n_red} (N_epsilon = "
          f"{s.n_red_epsilon} for epsilon = {s.epsilon:g}, cap {s.n_red_cap}); "
          f"likelihood {s.likelihood}, tempering tau = {s.temperature:g} (held-out "
          f"coverage {s.calibration.coverage:.2f})")
    for e in s.experiments:
        lo, hi = e.credible_interval
        print(f"  {e.label}: delta_opt = {e.delta_opt:g}"
              + ("" if e.delta_opt_refined is None else f" (refined {e.delta_opt_refined:.4g})")
              + f", {s.level:.0%} HPD [{lo:g}, {hi:g}]"
              + ("" if e.delta_true is None else f", delta_true = {e.delta_true:g}"))
    if s.joint is not None:
        j = s.joint
        lo, hi = j.credible_interval
        print(f"  joint ({j.records} records, tau_K = {j.temperature:g}): delta_opt = "
              f"{j.delta_opt:g}, {s.level:.0%} HPD [{lo:g}, {hi:g}]")
    print(f"identification.json and {sum(p.suffix == '.png' for p in written)} figures in "
          f"{args.out}/")
