"""Identify the bit-rock uncertainty level delta from a CSV of measured bit speed (4.5-4.6).

Run:  python examples/identification_from_csv.py [--samples 30] [--t-end 50]
      [--out out/examples/identification]

A field record is replaced here by a synthetic one: one realisation of the stochastic model at
delta_true = 0.06 (from a seed independent of the ensembles'), written as a CSV in RPM with a
time offset, as a rig would log it (``time [s],bit_speed [rpm]``).  The script then computes
the ensembles of the candidates delta (resumable Zarr stores), reduces the observation (the
modulus of the Fourier transform of the bit speed over the window, 4-20) by PCA (4-24 to
4-31), evaluates the likelihood (4-33, 4-34) and prints delta_opt with its credible interval.
The thesis uses 10 candidates, 150 realisations per candidate and 100 s windows; this example
uses 3 candidates, 30 realisations and 40 s windows so that it runs in well under a minute,
so its interval is wide.  Command-line equivalent (with a real record):
``drillstring identify --observed rig.csv --observed-window T0:T1 --out out/id --report``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import drillstring as dst

DELTA_TRUE = 0.06
RIG_CLOCK = 3600.0  # the record starts one hour into the rig's log (s)


def write_synthetic_record(cfg, path: Path, store: Path) -> None:
    """One realisation at delta_true, as a rig would log it: time in s, bit speed in RPM."""
    ds = dst.monte_carlo(cfg, samples=1, delta_bitrock=DELTA_TRUE, seed=12345, out=store,
                         workers=1).dataset
    t, w = ds["time"].values, ds["bit_speed"].values[0]            # s, rad/s
    rpm = w * 60.0 / (2.0 * np.pi)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w") as f:
        f.write("# synthetic rig record: one realisation at delta = 0.06\n")
        f.write("time [s],bit_speed [rpm]\n")
        for a, b in zip(t, rpm, strict=True):
            f.write(f"{a + RIG_CLOCK:.3f},{b:.6f}\n")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=30, help="realisations per candidate")
    ap.add_argument("--t-end", type=float, default=50.0, help="simulated time, s (> 20)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("out/examples/identification"))
    args = ap.parse_args()

    window = (10.0, args.t_end)  # the first 10 s (the transient) are left out
    cfg = dst.with_overrides(dst.axial_torsional_config(), [
        f"simulation.t_end={args.t_end!r}", f"simulation.window=[{window[0]!r}, {window[1]!r}]"])
    csv = args.out / "rig.csv"
    write_synthetic_record(cfg, csv, args.out / "record.zarr")
    print(f"measured record (synthetic): {csv}")

    ident = dst.identify(
        cfg, observed=csv, observed_window=(window[0] + RIG_CLOCK, window[1] + RIG_CLOCK),
        deltas=[0.02, 0.06, 0.1], samples=args.samples, t_end=args.t_end, window=window,
        ensembles=args.out / "ensembles", workers=args.workers, bootstrap=20)
    lo, hi = ident.credible_interval
    print(f"candidates {ident.delta_grid.tolist()}, N_red = {ident.n_red}: log-likelihood "
          + ", ".join(f"{v:.3g}" for v in ident.log_likelihood))
    print(f"delta_opt = {ident.delta_opt:g}, {ident.level:.0%} credible interval "
          f"[{lo:g}, {hi:g}] (the record was drawn at delta = {DELTA_TRUE})")
    (args.out / "identification.json").write_text(ident.to_json() + "\n")
    written = ident.plot(args.out)
    print(f"identification.json and {len(written)} figures in {args.out}")


if __name__ == "__main__":
    main()
