"""``drillstring simulate --model full``: the reference simulation of Section 3.7.2."""

from __future__ import annotations

import json
import sys

from drillstring import __version__
from drillstring.cli.common import finish, info
from drillstring.config import Config, ConfigError, with_overrides

# --compare variant -> the overrides that make it from the base case
VARIANTS = {"no-fluid": ["full_model.fluid=false"],
            "linear-structure": ["full_model.geometric_nonlinearity=false"]}


def _variants(text: str | None) -> list[str]:
    if not text:
        return []
    names = [v.strip() for v in text.split(",") if v.strip()]
    for v in names:
        if v not in VARIANTS:
            raise ConfigError(f"--compare: unknown variant {v!r}; expected one of "
                              f"{', '.join(VARIANTS)}")
    return names


def _simulate(cfg: Config, args, label: str):
    from drillstring.dynamics.full import FullString

    model = FullString(cfg)
    info(args, f"simulating {label}: {cfg.simulation.t_end:g} s, "
               f"{model.reduced_model.reduced.size} modes, dt = {cfg.simulation.time_step:g} s")
    resp = model.simulate(progress=not getattr(args, "quiet", False) and sys.stderr.isatty())
    return model, resp


def run_full(args, cfg: Config) -> int:
    from drillstring.output.plots.full import plot_full_comparison, plot_full_simulation
    from drillstring.post.full_summary import summarize_full

    variants = _variants(args.compare)
    model, resp = _simulate(cfg, args, "the full 3D model")
    ds = resp.dataset
    window = tuple(cfg.simulation.window)
    if ds.time.values[-1] < window[1]:        # lifted off early: measure what there is
        window = (0.6 * float(ds.time.values[-1]), float(ds.time.values[-1]))
    # the basis holds the lowest torsional modes: no second eigen-solution unless it has none
    torsional = model.reduced_model.reduced.modes.frequencies_of("torsional")
    if torsional.size == 0:
        torsional = model.string.modes(fluid_terms=model.fluid_terms).frequencies_of("torsional")
    first_torsional = float(torsional[0])
    summary = {"status": resp.status, "model": "full",
               "rpm": cfg.operation.top_speed_hz * 60.0, "fc_n": cfg.operation.static_bit_force,
               "fluid": cfg.full_model.fluid,
               "geometric_nonlinearity": cfg.full_model.geometric_nonlinearity,
               **summarize_full(ds, window, first_torsional),
               "bit_lift_off": resp.lift_off_time is not None,
               "lift_off_time_s": resp.lift_off_time, "lift_off_count": resp.lift_off_count,
               "n_steps": resp.n_steps, "wall_time_s": resp.wall_time_s,
               "n_modes": int(model.reduced_model.reduced.size)}
    ds.attrs.update({"drillstring_version": __version__, "summary": json.dumps(summary)})
    args.out.mkdir(parents=True, exist_ok=True)
    ds.to_netcdf(args.out / "response.nc")
    written = plot_full_simulation(ds, window, args.out)
    runs = {"reference": ds}
    for name in variants:
        _, r = _simulate(with_overrides(cfg, VARIANTS[name]), args, name)
        r.dataset.to_netcdf(args.out / f"response_{name}.nc")
        runs[name] = r.dataset
        summary[f"compare_{name}"] = summarize_full(r.dataset, window)
    if variants:
        written += plot_full_comparison(runs, window, args.out)
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if not getattr(args, "quiet", False):
        p0 = summary["positions"][0]
        for k in ("status", "mean_rop_m_s", "fundamental_frequency_hz",
                  "first_torsional_frequency_hz", "stick_slip_field_index",
                  "max_nodes_on_wall", "bit_lift_off", "n_steps", "wall_time_s"):
            print(f"{k:>30}: {summary[k]}")
        for k in ("axial_speed_frequency_hz", "rotation_speed_frequency_hz", "v_frequency_hz",
                  "theta_z_frequency_hz", "radial_max_steady_m"):
            print(f"{k + ' @' + format(p0['x_m'], 'g') + ' m':>30}: {p0[k]}")
        print(f"results in {args.out}/ (response.nc, summary.json, {len(written)} figures)")
    finish(args, args.out, model="full", defaults="thesis", config=cfg,
           results=["summary.json", "response.nc"])
    return 0
