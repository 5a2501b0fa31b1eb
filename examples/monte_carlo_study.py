"""A small Monte Carlo study of the stochastic axial-torsional model (Sections 4.1-4.4).

Run:  python examples/monte_carlo_study.py [--samples 24] [--delta 0.01] [--t-end 40]
      [--workers 2] [--out out/examples/montecarlo]

Draws realisations of the random bit-rock law (4-11 to 4-16, dispersion delta_G) and of the
random reduced matrices (4-1 to 4-7; dispersion delta_M = delta_C = delta_K, default 0),
computes them on a local Dask cluster into a resumable Zarr store (rerunning the script
resumes), and prints the convergence conv(n_s) (4-19) and the mean, CoV and 5-95 % range of
the measures; the figures (Figs 4.2-4.11: convergence, envelopes, spectrum) and the HTML
report go next to the store.  The thesis uses 150 realisations and 100 s; this example is
smaller so that it runs in about a minute.  Command-line equivalent:
``drillstring montecarlo --samples 24 --delta-bitrock 0.01 --out STORE.zarr --report``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import drillstring as dst
from drillstring.output.report import build_report


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=24, help="number of realisations")
    ap.add_argument("--delta", type=float, default=0.01, help="dispersion of the bit-rock law")
    ap.add_argument("--delta-matrices", type=float, default=0.0,
                    help="dispersion of the reduced mass, damping and stiffness matrices")
    ap.add_argument("--t-end", type=float, default=40.0, help="simulated time, s")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2, help="local processes (1: in-process)")
    ap.add_argument("--out", type=Path, default=Path("out/examples/montecarlo"))
    args = ap.parse_args()

    cfg = dst.with_overrides(dst.axial_torsional_config(), [
        f"simulation.t_end={args.t_end!r}",
        f"simulation.window=[{0.5 * args.t_end!r}, {args.t_end!r}]"])
    store = args.out / f"d{args.delta:g}_n{args.samples}.zarr"
    mc = dst.monte_carlo(cfg, samples=args.samples, delta_bitrock=args.delta,
                         delta_mass=args.delta_matrices, delta_damping=args.delta_matrices,
                         delta_stiffness=args.delta_matrices, seed=args.seed, out=store,
                         workers=args.workers)
    print(f"{store}: {mc.to_json()}")

    stats = dst.statistics(mc)
    conv = stats.conv
    print(f"conv(n_s) (4-19): {conv[len(conv) // 2]:.4g} at n_s = {len(conv) // 2 + 1}, "
          f"{conv[-1]:.4g} at n_s = {len(conv)} rad^2/s")
    for key, m in stats.measures.items():
        cov = "-" if m.cov is None else f"{m.cov:.3g}"
        print(f"  {key:>26}: mean {m.mean:.5g} {m.units}, CoV {cov}")
    written = stats.plot(args.out / "figures")
    print(f"{len(written)} figures in {args.out / 'figures'}; report: {build_report(store)}")


if __name__ == "__main__":
    main()
