"""``drillstring modes``: natural frequencies and mode shapes (Eq. 3-47), MAC comparison."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from drillstring.cli.common import (
    add_config_args,
    add_report_arg,
    debug,
    finish,
    info,
    load,
    positive_int,
)
from drillstring.config import ConfigError, with_overrides
from drillstring.fem.fluid import FluidTerms
from drillstring.fem.linear_string import DrillString
from drillstring.fem.modes import Modes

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


def add_parser(sub) -> None:
    pm = sub.add_parser("modes", help="natural frequencies and mode shapes about the "
                                      "prestressed configuration (Eq. 3-47)")
    add_config_args(pm)
    pm.add_argument("--count", type=positive_int, default=20, metavar="N",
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
    pm.add_argument("--out", metavar="DIR", type=Path,
                    help="run folder: modes.json, the figures of --plot, run.json and "
                         "config.toml (default: the --plot folder; out/modes with --report)")
    add_report_arg(pm)
    pm.set_defaults(func=run)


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


def run(args) -> int:
    from drillstring.output import plots

    cfg = load(args)
    ds = DrillString(cfg)
    terms = FluidTerms.none() if args.no_fluid else FluidTerms()
    prestress = not args.no_prestress
    modes = ds.modes(args.count, terms, prestress)
    ps = ds.prestress(terms)
    other = _compare(ds, terms, prestress, args.compare, args.count) if args.compare else None
    summary = {"hook_load_n": ps.hook_load, "neutral_point_m": ps.neutral_point,
               "bit_force_n": ps.bit_force}
    out = {"variant": modes.label, "modes": modes.to_records(), "prestress": summary}
    if other is not None:
        out["compare"] = {"variant": other.label, "modes": other.to_records(),
                          "association": comparison_records(modes, other)}
    run_dir = args.out or args.plot or (Path("out/modes") if args.report else None)
    plot_dir = args.plot or run_dir

    if args.json:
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
    if plot_dir:
        # The figures show the first modes of every type, whatever --count kept.
        shown = modes if {"axial", "torsional", "lateral"} <= set(modes.types) \
            else ds.modes(max(args.count, 300), terms, prestress)
        written = plots.plot_mode_shapes(shown, plot_dir)
        written.append(plots.plot_prestress(ps, plot_dir / "prestress.png"))
        if other is not None:
            written.append(plots.plot_mac(modes.mac(other), modes.label, other.label,
                                          plot_dir / "mac.png"))
        info(args, "figures: " + ", ".join(str(p) for p in written))
    if args.save:
        args.save.parent.mkdir(parents=True, exist_ok=True)
        modes.to_dataset().to_netcdf(args.save)
        info(args, f"modes written to {args.save}")
    if run_dir:
        run_dir.mkdir(parents=True, exist_ok=True)
        (run_dir / "modes.json").write_text(json.dumps(out, indent=2) + "\n")
        debug(args, f"modes.json written to {run_dir}")
        finish(args, run_dir, model="3d", defaults="thesis", config=cfg, results=["modes.json"],
               extra={"count": args.count, "fluid": not args.no_fluid,
                      "prestress": prestress, "compare": args.compare})
    return 0
