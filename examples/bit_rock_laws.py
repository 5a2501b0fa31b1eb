"""The Table 4.1 case (100 RPM, 100 kN) under each bit-rock law, and Fig. 3.9.

Run:  python examples/bit_rock_laws.py [--t-end 100] [--out out/examples/bit_rock_laws]

Each law has parameters that give the same bit torque as the thesis' (3-31) at the steady
point (100 kN on the bit at 100 RPM, the rate of penetration that (3-30) gives there):
detournay, stribeck and rgd (4 blades) by their defaults, friction-3-33 with
mu_bit = 0.04195 (its Fig. 3.9 value 0.04 gives 4.6 % less).  Prints, over the steady
window, the mean rate of penetration, the mean torque on bit, the stick-slip factor, the
fraction of time in stick (|omega_bit| < 0.5 rad/s) and whether the bit left the rock; writes
Fig. 3.9 and the bit speed of each law.
The command-line equivalent of one run: ``drillstring simulate --bit-law detournay``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import drillstring
from drillstring.config import axial_torsional_config, with_overrides

# the law and the overrides that match its steady torque to the thesis' (docs/bit-rock-laws.md)
LAWS = {"thesis": [], "friction-3-33": ["bitrock.friction_3_33.mu_bit=0.04195"],
        "detournay": [], "stribeck": [], "rgd": []}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=100.0, help="simulated time, s")
    ap.add_argument("--out", type=Path, default=Path("out/examples/bit_rock_laws"))
    args = ap.parse_args()
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from drillstring.output.plots.bitlaws import plot_figure_3_9

    args.out.mkdir(parents=True, exist_ok=True)
    plot_figure_3_9(args.out / "fig_3_9.png")
    fig, ax = plt.subplots(figsize=(8, 4))
    print(f"{'law':14s} {'ROP m/h':>8s} {'TOB kN m':>9s} {'stick-slip':>10s} {'stick':>6s} "
          f"{'lift-off':>8s}")
    for law, over in LAWS.items():
        cfg = with_overrides(axial_torsional_config(), [f'bitrock.law="{law}"', *over])
        r = drillstring.simulate(cfg, t_end=args.t_end)
        ds = r.dataset
        t0, t1 = r.window
        win = ds.sel(time=slice(t0, t1))
        w = win["bit_speed"].values
        print(f"{law:14s} {r.summary['mean_rop_m_s'] * 3600:8.2f} "
              f"{win['torque_on_bit'].values.mean() / 1e3:9.3f} "
              f"{r.summary['stick_slip_factor']:10.3f} {np.mean(np.abs(w) < 0.5):6.2f} "
              f"{r.summary['bit_lift_off']!s:>8s}")
        ax.plot(win["time"], w, lw=0.8, label=law)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("ω_bit (rad/s)")
    ax.set_title("Table 4.1 case, 100 RPM, 100 kN: bit speed under each bit-rock law",
                 fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out / "bit_speed_by_law.png", dpi=120)
    print(f"figures in {args.out}/ (fig_3_9.png, bit_speed_by_law.png)")


if __name__ == "__main__":
    main()
