"""The Table 4.1 case (100 RPM, 100 kN) under each bit-rock law, every law given the same mean
torque on bit as the thesis' law.

    python bench/bit_laws_same_mean_torque.py [--t-end 100] [--rtol 1e-3] [--json FILE]

``examples/bit_rock_laws.py`` gives each law the thesis' torque at the steady point (100 kN
at 100 RPM and the rate of penetration of (3-30) there); the runs' mean torques then differ
(stick-slip moves them).  Here each law keeps those parameters, and its torque multiplier m
(``bitrock.torque_multiplier``, which scales the whole torque of every law, Section 3.7.3) is
solved by secant iterations so that the run's mean torque on bit over the steady window
(60-100 s) equals that of the thesis' law (m = 1), to ``--rtol``.  Prints and writes, for
each law, m, the mean rate of penetration and torque, the stick-slip factor, the stick
fraction (|omega_bit| < 0.5 rad/s) and whether the bit left the rock.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import drillstring
from drillstring.config import axial_torsional_config, with_overrides

# the overrides that match a law's steady torque to the thesis' (examples/bit_rock_laws.py)
LAWS = {"thesis": [], "friction-3-33": ["bitrock.friction_3_33.mu_bit=0.04195"],
        "detournay": [], "stribeck": [], "rgd": []}


def run(law: str, m: float, t_end: float) -> dict:
    """The measures of the Table 4.1 case under ``law`` with torque multiplier m."""
    cfg = with_overrides(axial_torsional_config(), [f'bitrock.law="{law}"', *LAWS[law],
                                                    f"bitrock.torque_multiplier={m!r}"])
    r = drillstring.simulate(cfg, t_end=t_end)
    win = r.dataset.sel(time=slice(*r.window))
    return {"torque_multiplier": m, "mean_rop_m_h": r.summary["mean_rop_m_s"] * 3600,
            "mean_torque_kn_m": float(win["torque_on_bit"].mean()) / 1e3,
            "stick_slip_factor": r.summary["stick_slip_factor"],
            "stick_fraction": float(np.mean(np.abs(win["bit_speed"].values) < 0.5)),
            "bit_lift_off": bool(r.summary["bit_lift_off"]), "status": r.status}


def matched(law: str, target: float, t_end: float, rtol: float, most: int = 12) -> dict:
    """:func:`run` with m solved (secant on the mean torque) to give the mean torque
    ``target`` (kN m)."""
    a = run(law, 1.0, t_end)
    if abs(a["mean_torque_kn_m"] / target - 1) <= rtol:
        return a | {"runs": 1}
    b = run(law, target / a["mean_torque_kn_m"], t_end)
    for k in range(2, most):
        if abs(b["mean_torque_kn_m"] / target - 1) <= rtol:
            return b | {"runs": k}
        slope = (b["mean_torque_kn_m"] - a["mean_torque_kn_m"]) / (
            b["torque_multiplier"] - a["torque_multiplier"])
        m = b["torque_multiplier"] + (target - b["mean_torque_kn_m"]) / slope
        a, b = b, run(law, m, t_end)
    raise RuntimeError(f"{law}: the mean torque did not reach {target} kN m in {most} runs")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-end", type=float, default=100.0, help="simulated time, s")
    ap.add_argument("--rtol", type=float, default=1e-3, help="relative tolerance on the mean "
                                                             "torque")
    ap.add_argument("--json", type=Path, help="write the table here")
    args = ap.parse_args()
    target = run("thesis", 1.0, args.t_end)["mean_torque_kn_m"]
    rows = {law: matched(law, target, args.t_end, args.rtol) for law in LAWS}
    print(f"target mean torque on bit {target:.4f} kN m (thesis' law, window 60-100 s)")
    print(f"{'law':14s} {'m':>7s} {'ROP m/h':>8s} {'TOB kN m':>9s} {'stick-slip':>10s} "
          f"{'stick':>6s} {'lift-off':>8s} {'runs':>4s}")
    for law, r in rows.items():
        print(f"{law:14s} {r['torque_multiplier']:7.4f} {r['mean_rop_m_h']:8.2f} "
              f"{r['mean_torque_kn_m']:9.3f} {r['stick_slip_factor']:10.3f} "
              f"{r['stick_fraction']:6.2f} {r['bit_lift_off']!s:>8s} {r['runs']:4d}")
    if args.json:
        args.json.write_text(json.dumps({"target_mean_torque_kn_m": target,
                                         "t_end_s": args.t_end, "rtol": args.rtol,
                                         "laws": rows}, indent=2) + "\n")


if __name__ == "__main__":
    main()
