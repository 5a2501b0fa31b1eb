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
import json
import sys
import time
from pathlib import Path

from drillstring.config import axial_torsional_config, with_overrides
from drillstring.dynamics.axial_torsional import AxialTorsionalString
from drillstring.dynamics.integrate import integrate
from drillstring.output import plots
from drillstring.output.report import build_report
from drillstring.output.runfolder import write_run
from drillstring.post.measures import critical_stress, summarize


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rpm", type=float, default=100.0, help="top speed, RPM")
    ap.add_argument("--fc", type=float, default=100e3, help="static bit force f_c, N")
    ap.add_argument("--t-end", type=float, default=100.0, help="simulated time, s")
    ap.add_argument("--out", type=Path, default=Path("out/examples/simulation"))
    args = ap.parse_args()
    started = time.time()

    # The Table 4.1 case at the chosen operating point; the window is the last 40 % of the run.
    cfg = with_overrides(axial_torsional_config(), [
        f"operation.top_speed_hz={args.rpm / 60.0!r}",
        f"operation.static_bit_force={args.fc!r}",
        f"simulation.t_end={args.t_end!r}",
        f"simulation.window=[{0.6 * args.t_end!r}, {args.t_end!r}]"])
    model = AxialTorsionalString(cfg)
    response = integrate(model.reduced(), cfg.simulation, cfg.bitrock)
    window = tuple(cfg.simulation.window)
    summary = summarize(model, response, cfg.integrity, window)
    sigma, _, _, _ = critical_stress(model, response, cfg.integrity)

    for key in ("mean_rop_m_s", "stick_slip_factor", "max_von_mises_pa", "fatigue_damage",
                "fundamental_frequency_hz", "bit_lift_off"):
        print(f"{key:>26}: {summary[key]}")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    plots.plot_simulation(response.dataset, sigma, window, args.out,
                          {"stress_limit": cfg.integrity.stress_limit})
    write_run(args.out, command="simulate", argv=["python", *sys.argv],
              model="axial-torsional", defaults="axial-torsional", config=cfg,
              started=started, results=["summary.json"])
    print(f"report: {build_report(args.out)}")


if __name__ == "__main__":
    main()
