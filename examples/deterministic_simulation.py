"""One deterministic simulation of the axial-torsional model (Sections 4.7.1, 4.7.3; Table 4.1).

Run:  python examples/deterministic_simulation.py [--rpm 100] [--fc 100e3] [--t-end 100]
      [--out out/examples/simulation]

Integrates the reduced model (3-48 to 3-51) with the bit-rock law (3-30 to 3-32) by Newmark
(Appendix D), prints the integrity measures over the steady window (ROP, stick-slip (4-57),
von Mises stress (Appendix I), fatigue damage (4-54)), writes the figures of Figs 4.17-4.20,
and a run folder with its HTML report (``report.html``).  The command-line equivalent is
``drillstring simulate --rpm 100 --fc 100e3 --report``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import drillstring


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rpm", type=float, default=100.0, help="top speed, RPM")
    ap.add_argument("--fc", type=float, default=100e3, help="static bit force f_c, N")
    ap.add_argument("--t-end", type=float, default=100.0, help="simulated time, s")
    ap.add_argument("--out", type=Path, default=Path("out/examples/simulation"))
    args = ap.parse_args()

    # The Table 4.1 case at the chosen operating point; a run shorter than the window (60, 100)
    # s is measured over its last 40 %.
    sim = drillstring.simulate(rpm=args.rpm, fc=args.fc, t_end=args.t_end)
    for key in ("mean_rop_m_s", "stick_slip_factor", "max_von_mises_pa", "fatigue_damage",
                "fundamental_frequency_hz", "bit_lift_off"):
        print(f"{key:>26}: {sim.summary[key]}")
    written = sim.save(args.out, report=True)   # response.nc, summary.json, figures, report
    print(f"report: {written[-1]}")


if __name__ == "__main__":
    main()
